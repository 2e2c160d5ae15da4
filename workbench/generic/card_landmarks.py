"""The landmarks of a head mesh for ``workbench card``: the landmark file, the units, snapping and plausibility.

The landmark file is JSON ``{name: vertex_index}`` or ``{name: [x, y, z]}`` (the two may be
mixed), names from :mod:`workbench.landmarks.scheme`: the 68 iBUG points ``"0"``..``"67"`` are
required (the jaw, the mouth frame and every muscle are placed from them), the six ear points
are optional (they only outline the ``ears`` region). A vertex index counts the mesh file's
vertices from 0; a point is in the mesh file's units and is snapped to a vertex of the skin
(:func:`snap_to_skin`).

Rules (each a one-line :class:`~workbench.errors.InputError` when broken):

- Units (``auto``): the outer eye corners (iBUG 36, 45; biocular width ex-ex, about 90 mm in
  adults, Farkas) decide: the unit of mm, cm, m that puts ex-ex nearest 90 mm (in ratio); with
  any unit, ex-ex must come to 45-180 mm.
- Snapping: a point goes to the vertex of the closest skin triangle nearest to the point's
  foot on it (never across a lip gap); a point farther than :data:`SNAP_MAX_MM` from the skin is
  an error.
- Frame (the head frame the card is in: +x to the subject's left, +y up, +z out of the face):
  every iBUG pair's subject's-left point has the larger x, the eyes lie above the mouth by at
  least a quarter of ex-ex, the nose tip (30) lies in front of the outer eye corners by a tenth
  of ex-ex, and every mirror pair is symmetric about the midline within
  :data:`SYMMETRY_SHARE` of ex-ex in x (their midpoint's offset), y and z (a head turned by more
  than about 8 degrees fails the z test).
- No two landmarks on one vertex.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from workbench.core.rayscene import RayScene
from workbench.errors import InputError
from workbench.io.jsonfile import read_json
from workbench.landmarks.scheme import EARS, IBUG68, MIRROR, NAMES

EX_EX_MM = 90.0
"""Adult biocular width (outer eye corner to outer eye corner), mm: the scale of ``--units auto``."""
EX_EX_RANGE_MM = (45.0, 180.0)
"""The ex-ex widths a head may have, mm (half and twice the adult width)."""
UNITS_TO_MM = {"mm": 1.0, "cm": 10.0, "m": 1000.0}
SNAP_MAX_MM = 3.0
"""Largest distance of a landmark point from the skin, mm."""
SYMMETRY_SHARE = 0.15
"""Largest asymmetry of a mirror pair, as a share of ex-ex (about 13 mm on an adult)."""
RIGHT_SIDE = tuple(str(i) for i in (*range(0, 8), *range(17, 22), 31, 32, *range(36, 42), 48, 49, 50, 58, 59, 60, 61, 67))
"""iBUG points on the subject's right, one of each mirror pair (:data:`~workbench.landmarks.scheme.MIRROR`)."""


def read_landmark_file(path: str | Path, complete: bool = True) -> dict[str, int | np.ndarray]:
    """Name -> vertex index (int) or point ((3,) float64, mesh file units), every name known and,
    with ``complete``, every iBUG-68 point present (a card needs them all; the annotation page
    also reads a file it is still filling in)."""
    data = read_json(path)
    if not isinstance(data, dict) or not data:
        raise InputError(path, "", "expected a JSON object {name: vertex_index} or {name: [x, y, z]}")
    out: dict[str, int | np.ndarray] = {}
    for name, v in data.items():
        if name not in NAMES:
            raise InputError(path, name, "unknown landmark name (iBUG '0'..'67' or ear_<r|l>_<tragus|helix_top|lobule>)")
        if isinstance(v, int) and not isinstance(v, bool):
            out[name] = int(v)
        elif (isinstance(v, list) and len(v) == 3 and all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in v)
              and np.all(np.isfinite(v))):
            out[name] = np.asarray(v, dtype=np.float64)
        else:
            raise InputError(path, name, f"expected a vertex index or a finite point [x, y, z], got {v!r}")
    missing = [n for n in IBUG68 if n not in out]
    if missing and complete:
        raise InputError(path, missing[0], f"missing: every iBUG-68 point is required ({len(missing)} absent: "
                                           f"{', '.join(missing[:8])}{' ...' if len(missing) > 8 else ''})")
    return out


def file_positions(entries: dict[str, int | np.ndarray], V: np.ndarray, file_vertex: np.ndarray, source) -> dict[str, np.ndarray]:
    """Name -> (3,) position in the mesh file's units: the indexed vertex (``file_vertex`` maps the
    file's numbering onto ``V``, index checked) or the point as given."""
    out = {}
    for name, v in entries.items():
        if isinstance(v, int):
            if not 0 <= v < len(file_vertex):
                raise InputError(source, name, f"vertex index {v} out of range 0..{len(file_vertex) - 1}")
            out[name] = V[file_vertex[v]]
        else:
            out[name] = v
    return out


def mm_per_unit(P: dict[str, np.ndarray], units: str, source) -> float:
    """Millimetres per mesh unit: ``units``' factor, or for ``auto`` the one of mm, cm, m putting
    ex-ex (|P36 - P45|) nearest :data:`EX_EX_MM`; ex-ex must then lie in :data:`EX_EX_RANGE_MM`."""
    ex = float(np.linalg.norm(P["36"] - P["45"]))
    if units == "auto":
        units = min(UNITS_TO_MM, key=lambda u: abs(np.log(max(ex, 1e-300) * UNITS_TO_MM[u] / EX_EX_MM)))
    s = UNITS_TO_MM[units]
    lo, hi = EX_EX_RANGE_MM
    if not lo <= ex * s <= hi:
        raise InputError(source, "36", f"the outer eye corners 36 and 45 are {ex:.4g} mesh units apart, {ex * s:.4g} mm "
                                       f"in {units}: a head's are {lo:g}-{hi:g} mm (give --units, or check the landmarks)")
    return s


def snap_to_skin(points: np.ndarray, V: np.ndarray, skin_F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(k,) vertex index and (k,) distance (mm) of each point (k, 3) to the vertex it snaps to:
    the corner nearest to the point's foot on the closest skin triangle."""
    q, prim, _ = RayScene(V, skin_F).closest(points)
    tri = np.asarray(skin_F, dtype=np.int64)[prim]
    best = np.argmin(np.linalg.norm(V[tri] - q[:, None, :], axis=2), axis=1)
    idx = tri[np.arange(len(tri)), best]
    return idx, np.linalg.norm(V[idx] - points, axis=1)


def midline_x(L: dict[str, np.ndarray]) -> float:
    """x of the face's midline: the mean over the iBUG points of their mirror pair's midpoint x
    (a midline point is its own pair)."""
    return float(np.mean([0.5 * (L[n][0] + L[MIRROR[n]][0]) for n in IBUG68]))


def check_frame(L: dict[str, np.ndarray], source) -> None:
    """Raise :class:`InputError` unless the landmarks (mm, midline at x = 0) sit in the head frame
    (see the module docstring)."""
    ex = float(np.linalg.norm(L["36"] - L["45"]))
    for r in RIGHT_SIDE:
        l_ = MIRROR[r]
        if L[l_][0] <= L[r][0]:
            raise InputError(source, r, f"lies to the subject's left of its mirror point {l_} (x {L[r][0]:.1f} >= "
                                        f"{L[l_][0]:.1f} mm): +x must point to the subject's left, or the two are swapped")
    for n in EARS:
        if n in L and (L[n][0] > 0) != (n.startswith("ear_l")):
            raise InputError(source, n, f"lies on the wrong side of the midline (x {L[n][0]:.1f} mm)")
    eyes = np.mean([L[str(i)] for i in range(36, 48)], axis=0)
    mouth = np.mean([L[str(i)] for i in range(48, 68)], axis=0)
    if eyes[1] - mouth[1] < 0.25 * ex:
        raise InputError(source, "36", f"the eyes lie {eyes[1] - mouth[1]:.1f} mm above the mouth, less than a quarter of "
                                       f"the eye-corner distance {ex:.1f} mm: +y must point up")
    if L["30"][2] - 0.5 * (L["36"][2] + L["45"][2]) < 0.1 * ex:
        raise InputError(source, "30", "the nose tip is not in front of the outer eye corners: +z must point out of the face")
    for r in RIGHT_SIDE + tuple(n for n in EARS if n.startswith("ear_r") and MIRROR[n] in L and n in L):
        p, q = L[r], L[MIRROR[r]]
        off = np.array([0.5 * (p[0] + q[0]), p[1] - q[1], p[2] - q[2]])
        k = int(np.argmax(np.abs(off)))
        if abs(off[k]) > SYMMETRY_SHARE * ex:
            raise InputError(source, r, f"and its mirror point {MIRROR[r]} differ by {abs(off[k]):.1f} mm in {'xyz'[k]} "
                                        f"(more than {SYMMETRY_SHARE:.0%} of the eye-corner distance): a turned head, or a misplaced point")


def check_distinct(idx: dict[str, int], source) -> None:
    """Raise :class:`InputError` when two landmarks share a vertex."""
    seen: dict[int, str] = {}
    for n, i in idx.items():
        if i in seen:
            raise InputError(source, n, f"is on vertex {i}, as {seen[i]} is: two landmarks need two vertices")
        seen[i] = n
