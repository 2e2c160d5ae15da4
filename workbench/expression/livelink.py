"""Live Link Face takes: the CSV files Epic's iOS app records from ARKit face tracking.

Columns (by name, any order, any case): ``Timecode`` (``HH:MM:SS:FF.fff``, frames FF at the
take's rate and a fraction of a frame), ``BlendShapeCount``, the 52 ARKit weights in [0, 1]
(``EyeBlinkLeft`` ... ``TongueOut``: :data:`workbench.expression.arkit.NAMES` capitalised) and,
when present, the head's ``HeadYaw``, ``HeadPitch``, ``HeadRoll`` and the eyes' rotations
(radians). The first row is time 0.
"""

from __future__ import annotations

import csv
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from workbench.errors import InputError
from workbench.expression.arkit import NAMES

HEAD = ("HeadYaw", "HeadPitch", "HeadRoll")
RATES = (24.0, 25.0, 30.0, 48.0, 50.0, 60.0, 120.0)
"""Frame rates a take's rate is rounded up to when it is inferred from its timecodes."""
_TIMECODE = re.compile(r"^(\d+):(\d\d):(\d\d)[:;](\d+)(?:\.(\d+))?$")


@dataclass(frozen=True)
class Take:
    """A take: ``times (K,)`` s from the first frame, ``weights (K, 52)`` in ARKit order, ``head
    (K, 3)`` yaw, pitch, roll in radians (None without those columns) and the frame rate ``fps``."""

    times: np.ndarray
    weights: np.ndarray
    head: np.ndarray | None
    fps: float


def _timecode(text: str, path: Path, row: int) -> tuple[int, float]:
    """(whole seconds, frames incl. the fraction) of a ``HH:MM:SS:FF.fff`` timecode."""
    m = _TIMECODE.match(text.strip())
    if not m:
        raise InputError(path, f"row {row}: Timecode", f"expected HH:MM:SS:FF.fff, got {text!r}")
    h, mi, s, f, frac = m.groups()
    return int(h) * 3600 + int(mi) * 60 + int(s), int(f) + (float(f"0.{frac}") if frac else 0.0)


def read_take(path: str | Path, fps: float | None = None) -> Take:
    """Read a Live Link Face CSV take; ``fps`` (default: inferred from the largest frame number,
    rounded up to one of :data:`RATES`). Bad files raise :class:`InputError` naming the row and column."""
    path = Path(path)
    if not path.is_file():
        raise InputError(path, "TAKE", "take file not found")
    with path.open(newline="", encoding="utf-8-sig") as f:
        rows = list(csv.reader(f))
    if len(rows) < 2:
        raise InputError(path, "rows", "a take needs a header and at least one frame")
    header = {name.strip().lower(): k for k, name in enumerate(rows[0])}
    wanted = ["timecode", *(n.lower() for n in NAMES)]
    missing = [n for n in wanted if n not in header]
    if missing:
        raise InputError(path, "columns", f"missing {len(missing)} column(s): {', '.join(missing[:6])}{' ...' if len(missing) > 6 else ''}")
    has_head = all(h.lower() in header for h in HEAD)
    cols = [n.lower() for n in NAMES] + ([h.lower() for h in HEAD] if has_head else [])
    stamps, values, numbers = [], [], []  # numbers: each frame's row in the file
    for r, row in enumerate(rows[1:], start=2):
        if not any(c.strip() for c in row):
            continue
        stamps.append(_timecode(row[header["timecode"]], path, r))
        numbers.append(r)
        vals = []
        for c in cols:
            text = row[header[c]] if header[c] < len(row) else ""
            try:
                v = float(text)
            except ValueError:
                raise InputError(path, f"row {r}: {rows[0][header[c]]}", f"not a number: {text!r}") from None
            if not math.isfinite(v):
                raise InputError(path, f"row {r}: {rows[0][header[c]]}", f"not a finite number: {text!r}")
            vals.append(v)
        values.append(vals)
    rate = fps or next((x for x in RATES if x > max(f for _, f in stamps) - 1e-9), RATES[-1])
    t = np.array([s + f / rate for s, f in stamps])
    back = np.flatnonzero(np.diff(t) <= 0)
    if back.size:
        raise InputError(path, f"row {numbers[int(back[0]) + 1]}: Timecode", "timecodes must increase from row to row")
    A = np.asarray(values, dtype=np.float64)
    return Take(t - t[0], np.clip(A[:, :len(NAMES)], 0.0, 1.0), A[:, len(NAMES):] if has_head else None, float(rate))
