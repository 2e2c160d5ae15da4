"""The README's targets, by the metrics.json figure each judges (``targets.yaml`` beside this file).

The report puts a target beside a figure of a run with ground truth and says whether the run
meets it. ``tests/report/test_targets.py`` keeps the file and the README's table in agreement.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import yaml

TARGETS_YAML = Path(__file__).with_name("targets.yaml")


@dataclass(frozen=True)
class Target:
    """One target: ``figure`` (dotted metrics path), its rule and the README row stating it."""

    figure: str
    low: float | None
    high: float | None
    readme: str
    stated: str

    def met(self, value: float) -> bool:
        """Whether ``value`` meets the target (bounds inclusive)."""
        return (self.low is None or value >= self.low) and (self.high is None or value <= self.high)

    def text(self) -> str:
        """The rule in words, e.g. ``<= 0.5``, ``>= 36``, ``0.75 .. 1.25``."""
        if self.low is not None and self.high is not None:
            return f"{self.low:g} .. {self.high:g}"
        return f"<= {self.high:g}" if self.high is not None else f">= {self.low:g}"


def load_targets(path: Path = TARGETS_YAML) -> dict[str, Target]:
    """Every target by its figure's dotted path."""
    out = {}
    for row in yaml.safe_load(path.read_text(encoding="utf-8")):
        low, high = row.get("at_least"), row.get("at_most")
        if "within" in row:
            low, high = row["within"]
        value = high if high is not None and low is None else low if high is None else None
        stated = row.get("stated", f"{value:g}" if value is not None else f"{low:g}")
        out[row["figure"]] = Target(row["figure"], low, high, row["readme"], stated)
    return out
