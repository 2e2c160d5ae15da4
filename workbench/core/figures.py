"""Figures for JSON: rounding to a stated number of digits, and the summary of a set of values.

A figure is rounded once, when it is written, to the digits it can honestly carry (e.g. a PSNR to
3 decimals, a fraction to 6): last-bit differences of BLAS or thread count then never reach the
files, so outputs stay byte-identical across machines of the same build. Each caller keeps its
figure's digits; this module only does the rounding the one same way (Python's correctly rounded
``round`` of a float; NaN and inf become None, which JSON can hold).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def round_figure(x: Any, digits: int) -> float | None:
    """``x`` as a float rounded to ``digits`` decimals (None for None, NaN or inf)."""
    if x is None:
        return None
    x = float(x)
    return round(x, digits) if math.isfinite(x) else None


def significant(x: Any, digits: int) -> float | None:
    """``x`` as a float rounded to ``digits`` significant digits (None for None, NaN or inf)."""
    if x is None:
        return None
    x = float(x)
    return float(f"{x:.{digits}g}") if math.isfinite(x) else None


def json_figures(x: Any, digits: int) -> Any:
    """Nested figures (dicts, lists, tuples, arrays, NumPy scalars) as plain JSON values, every float
    rounded to ``digits`` significant digits (:func:`significant`)."""
    if isinstance(x, dict):
        return {k: json_figures(v, digits) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [json_figures(v, digits) for v in x]
    if isinstance(x, np.ndarray):
        return json_figures(x.tolist(), digits)
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (float, np.floating)):
        return significant(x, digits)
    if isinstance(x, np.integer):
        return int(x)
    return x


def summary(values: np.ndarray, digits: int | None = None) -> dict[str, float | None]:
    """``{"median", "p95", "max"}`` of the finite ``values`` (None each when there are none).

    ``digits``: decimals to round to (:func:`round_figure`); None keeps full precision.
    """
    v = np.asarray(values, dtype=np.float64).reshape(-1)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return {"median": None, "p95": None, "max": None}
    out = {"median": float(np.median(v)), "p95": float(np.percentile(v, 95)), "max": float(v.max())}
    return out if digits is None else {k: round_figure(x, digits) for k, x in out.items()}
