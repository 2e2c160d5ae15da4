"""The README's troubleshooting table quotes lines the workbench really prints.

Each backticked phrase in the table's first column must occur in the package's source, so a
reworded message fails here until the README is changed with it.
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _phrases() -> list[str]:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    table = text.split("### When something goes wrong", 1)[1].split("\n#", 1)[0]
    rows = [line for line in table.splitlines() if line.startswith("| `")]
    return [p for row in rows for p in re.findall(r"`([^`]+)`", row.split("|")[1])]


def _missing(phrases: list[str]) -> list[str]:
    source = "\n".join(p.read_text(encoding="utf-8") for p in (ROOT / "workbench").rglob("*.py"))
    return [p for p in phrases if p not in source]


def test_every_quoted_line_is_printed_by_the_workbench():
    phrases = _phrases()
    assert len(phrases) >= 20 and "run folder busy" in phrases
    assert not _missing(phrases), f"README troubleshooting phrases no message contains: {_missing(phrases)}"


def test_a_reworded_message_is_caught():
    assert _missing(["run folder is busy", "run folder busy"]) == ["run folder is busy"]
