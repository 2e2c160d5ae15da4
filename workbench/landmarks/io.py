"""Per-view landmark files: JSON ``{name: [x, y]}`` in pixels, read with validation, written stably.

A landmark file belongs to one camera view. Names come from :mod:`workbench.landmarks.scheme`;
coordinates are pixels with (0, 0) at the centre of the top-left pixel, as observed (distortion
not removed). A point that is not marked is absent (``null`` is accepted as "absent" too, so
tools that write a fixed key set still load).

Validation (each failure is an :class:`~workbench.errors.InputError` naming the file and the
landmark): the file parses as a JSON object; every key is a known name; every value is a pair of
finite numbers; every point lies inside the image (pixel centres ``-0.5 .. W-0.5``); no name
appears twice; five or more points are not all on one line (:data:`MIN_SPREAD_PX`).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from workbench.errors import InputError
from workbench.io.atomic import write_text_atomic
from workbench.io.jsonfile import read_json
from workbench.landmarks.scheme import NAMES

_ORDER = {n: i for i, n in enumerate(NAMES)}


def read_landmarks(path: str | Path, width: int | None = None, height: int | None = None) -> dict[str, np.ndarray]:
    """Read and validate one view's landmark file.

    Parameters
    ----------
    path : the JSON file.
    width, height : image size in pixels; when given, every point must lie inside the image.

    Returns
    -------
    dict name -> (2,) float64 pixel position, in the scheme's canonical order.

    Raises
    ------
    InputError
        Missing file, not JSON, not an object, unknown name, not two finite numbers, outside the image.
    """
    return parse_landmarks(read_json(path), path, width, height)


def parse_landmarks(
    doc: object, source: str | Path, width: int | None = None, height: int | None = None
) -> dict[str, np.ndarray]:
    """Validate an already-parsed landmark document (see :func:`read_landmarks`)."""
    if not isinstance(doc, dict):
        raise InputError(source, "", f"expected a JSON object {{name: [x, y]}}, got {type(doc).__name__}")
    out: dict[str, np.ndarray] = {}
    for name, value in doc.items():
        if name not in _ORDER:
            raise InputError(
                source, name, "unknown landmark name (expected iBUG-68 '0'..'67' or ear_{r,l}_{tragus,helix_top,lobule})"
            )
        if value is None:
            continue
        if (
            not isinstance(value, (list, tuple))
            or len(value) != 2
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
        ):
            raise InputError(source, name, f"expected [x, y] (two numbers, pixels), got {json.dumps(value)[:60]}")
        x, y = float(value[0]), float(value[1])
        if not (math.isfinite(x) and math.isfinite(y)):
            raise InputError(source, name, f"coordinates must be finite, got [{x}, {y}]")
        if width is not None and height is not None:
            if not (-0.5 <= x <= width - 0.5 and -0.5 <= y <= height - 0.5):
                raise InputError(source, name, f"point [{_px(x)}, {_px(y)}] lies outside the {width}x{height} image")
        out[name] = np.array([x, y])
    _check_spread(out, source)
    return {n: out[n] for n in sorted(out, key=_ORDER.__getitem__)}


MIN_SPREAD_PX = 0.5
"""A view's points whose RMS distance from their best-fitting line is below this (px) are
degenerate: no face's landmarks are collinear or all in one spot (a tool or export bug)."""


def _check_spread(points: dict[str, np.ndarray], source: str | Path) -> None:
    if len(points) < 5:
        return
    xy = np.array(list(points.values()))
    sv = np.linalg.svd(xy - xy.mean(axis=0), compute_uv=False)
    if sv[1] / np.sqrt(len(xy)) < MIN_SPREAD_PX:
        what = "in one spot" if sv[0] / np.sqrt(len(xy)) < MIN_SPREAD_PX else "on one line"
        raise InputError(source, "", f"all {len(xy)} landmarks lie {what} (a degenerate view: wrong file or export bug)")


def write_landmarks(path: str | Path, points: dict[str, np.ndarray | list[float]]) -> None:
    """Write a landmark file: canonical name order, one point per line, ``repr``-exact floats.

    The output is byte-identical for the same input and reads back to the same float64 values.
    The file is replaced atomically (a reader never sees half a file).
    """
    path = Path(path)
    for name in points:
        if name not in _ORDER:
            raise ValueError(f"unknown landmark name {name!r}")
    write_text_atomic(path, dumps_landmarks(points))


def dumps_landmarks(points: dict[str, np.ndarray | list[float]]) -> str:
    """The text :func:`write_landmarks` writes (``{}`` for no points)."""
    names = sorted(points, key=lambda n: _ORDER.get(n, len(_ORDER)))
    if not names:
        return "{}\n"
    lines = [f"  {json.dumps(n)}: [{_num(points[n][0])}, {_num(points[n][1])}]" for n in names]
    return "{\n" + ",\n".join(lines) + "\n}\n"


def _num(v: float) -> str:
    v = float(v)
    if not math.isfinite(v):
        raise ValueError(f"landmark coordinates must be finite, got {v}")
    return repr(v)


def read_points3d(path: str | Path) -> dict[str, np.ndarray]:
    """Read 3D landmarks ``{name: [x, y, z]}`` (mm), e.g. a synthetic rig's ground truth.

    Raises :class:`InputError` naming the file and landmark for unknown names and values that
    are not three finite numbers.
    """
    path = Path(path)
    doc = read_json(path)
    if not isinstance(doc, dict):
        raise InputError(path, "", f"expected a JSON object {{name: [x, y, z]}}, got {type(doc).__name__}")
    out = {}
    for name, value in doc.items():
        if name not in _ORDER:
            raise InputError(path, name, "unknown landmark name")
        try:
            xyz = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError):
            xyz = np.zeros(0)
        if xyz.shape != (3,) or not np.all(np.isfinite(xyz)):
            raise InputError(path, name, f"expected [x, y, z] (three finite numbers, mm), got {json.dumps(value)[:60]}")
        out[name] = xyz
    return {n: out[n] for n in sorted(out, key=_ORDER.__getitem__)}


def _px(v: float) -> str:
    """A pixel coordinate for a message: two decimals, or three significant digits when huge
    (``1e+300``, not a 300-digit number)."""
    return f"{v:.2f}" if abs(v) < 1e7 else f"{v:.3g}"
