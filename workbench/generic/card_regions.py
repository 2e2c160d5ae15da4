"""The regions of a head mesh of any topology, from its landmarks and its connectivity (``workbench card``).

Everything is in mm in the head frame (+x subject's left, +y up, +z out of the face, midline at
x = 0). ``ex`` is the outer eye-corner distance |L36 - L45|, ``h`` the eye-mouth height (mean y
of iBUG 36-47 minus that of 48-67): the rules scale with the head.

Parts (connected components, triangles sharing a vertex):

- skin: the component with the most vertices (face, scalp, ears, neck and the skin that folds
  into the mouth and the eye sockets);
- eyeballs: a component within ``0.3 ex`` of an eye's landmark centre (iBUG 36-41, 42-47) that is
  a sphere: a least-squares sphere of radius 8-20 mm leaves a mean residual under 5 % of its
  radius and the component spans at least 80 % as much in its narrowest axis as in its widest
  (lid shells, lashes and tear ducts are thin and fail);
- mouth parts (teeth, gums, tongue): a component whose centroid lies behind the lips' parting
  line, within the mouth corners' half width + ``0.2 ex`` of the midline and between the chin
  (iBUG 8) and the nose base (33);
- any other component (lashes, lid and tear-duct shells, hair cards, a body) is not part of the
  card: the stages would treat it as skin.

Regions of the skin, with the ray test "enclosed": a skin vertex is enclosed when at most one of
16 rays in the hemisphere about its normal, from 0.05 mm off the surface, escapes the whole
mesh (outer skin sees open space, the inside of the mouth and the eye sockets do not):

- ``mouth_cavity``: the enclosed skin's connected patches whose centroid lies behind the lips'
  parting line within the mouth box above, from ``0.07 ex`` (about 6 mm, where the shipped head's
  starts) behind the line, plus the mouth parts: the expressions' fold test leaves it free;
- ``mouth_slit``: the rest of those patches, the lips' inner faces of the slit: no surface error
  is measured on them (:data:`workbench.generic.skin.INTERIOR_REGIONS`), but they bend with the
  lips, so the fold test watches them;
- ``eye_sockets``: the enclosed patches whose centroid lies within ``0.3 ex`` of an eye's
  landmark centre;
- ``face``: the other skin in front of the jaw line's top (z above the mean z of iBUG 0 and 16
  minus ``0.1 ex``), between ``0.8 h`` above the eyes (the hairline) and ``0.3 h`` below the chin,
  within the jaw line's width + ``0.1 ex`` of the midline, minus the ears;
- ``skull``: the rest of the outer skin (scalp, back of the head, ears, neck): what stays put;
- ``neck``: skin more than ``0.35 h`` below the chin (a head mask ends there in a cut);
- ``ears`` (with a side's three ear points): skin within ``0.75`` of the lobule-helix distance of
  the side's ear points' centre and lateral of the tragus minus ``0.1 ex``;
- ``lips``: face skin within ``0.1 ex`` of the outer lip contour's box (iBUG 48-59) and no more
  than ``0.2 ex`` behind the parting line;
- ``eyeballs`` and ``teeth`` (the mouth parts).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from workbench.core.mesh import vertex_normals
from workbench.core.rayscene import RayScene
from workbench.generic.rigging import mouth_line_depth, mouth_line_height

RAYS = 16
"""Rays per skin vertex in the enclosed test."""
SLIT_SHARE = 0.07
"""Depth behind the lips' parting line where the mouth cavity starts, as a share of ex (about 6 mm,
where the shipped head's starts)."""


@dataclass(frozen=True)
class Parts:
    """The mesh's components sorted into parts (vertex ids, int64).

    Attributes
    ----------
    skin, eyeballs : vertex ids of the skin shell and of the eyeball components.
    mouth_parts : one vertex-id array per mouth part (component).
    dropped : number of components left out.  dropped_vertices : their vertex count.
    """

    skin: np.ndarray
    eyeballs: np.ndarray
    mouth_parts: tuple[np.ndarray, ...]
    dropped: int
    dropped_vertices: int

    @property
    def mouth(self) -> np.ndarray:
        """Sorted vertex ids of every mouth part."""
        return np.sort(np.concatenate(self.mouth_parts)).astype(np.int64) if self.mouth_parts else np.zeros(0, np.int64)

    def kept(self) -> np.ndarray:
        """Sorted vertex ids of every part the card keeps."""
        return np.sort(np.concatenate([self.skin, self.eyeballs, self.mouth]))


def _sizes(L: dict[str, np.ndarray]) -> tuple[float, float]:
    ex = float(np.linalg.norm(L["36"] - L["45"]))
    h = float(np.mean([L[str(i)][1] for i in range(36, 48)]) - np.mean([L[str(i)][1] for i in range(48, 68)]))
    return ex, h


def eye_centres(L: dict[str, np.ndarray]) -> np.ndarray:
    """(2, 3) centres of the eye openings (subject's right, left): the means of iBUG 36-41 and 42-47."""
    return np.array([np.mean([L[str(i)] for i in range(36, 42)], axis=0), np.mean([L[str(i)] for i in range(42, 48)], axis=0)])


def _in_mouth(P: np.ndarray, L: dict[str, np.ndarray], ex: float) -> np.ndarray:
    """(N,) bool: behind the parting line, within the mouth's half width + 0.2 ex, between chin and nose base."""
    half = 0.5 * abs(L["54"][0] - L["48"][0])
    return ((mouth_line_depth(P, L) > 0) & (np.abs(P[:, 0]) < half + 0.2 * ex)
            & (P[:, 1] > L["8"][1]) & (P[:, 1] < L["33"][1]))


def _is_eyeball(P: np.ndarray, eyes: np.ndarray, ex: float) -> bool:
    """Whether the points (k, 3) of one component make an eyeball (see the module docstring)."""
    if len(P) < 8 or np.min(np.linalg.norm(eyes - P.mean(axis=0), axis=1)) > 0.3 * ex:
        return False
    A = np.c_[2.0 * P, np.ones(len(P))]
    s = np.linalg.lstsq(A, (P * P).sum(axis=1), rcond=None)[0]
    c = s[:3]
    r = float(np.sqrt(max(s[3] + c @ c, 0.0)))
    resid = np.abs(np.linalg.norm(P - c, axis=1) - r).mean()
    ext = np.ptp(P, axis=0)
    return 8.0 <= r <= 20.0 and resid < 0.05 * r and ext.min() >= 0.8 * ext.max()


def sort_parts(V: np.ndarray, labels: np.ndarray, L: dict[str, np.ndarray]) -> Parts:
    """Sort the components (``labels`` (#V,), :func:`workbench.core.topology.components`) into parts."""
    ex, _ = _sizes(L)
    eyes = eye_centres(L)
    counts = np.bincount(labels)
    skin_label = int(np.argmax(counts))
    order = np.argsort(labels, kind="stable")
    groups = np.split(order, np.cumsum(counts)[:-1])
    eyeballs, mouth, dropped, dropped_v = [], [], 0, 0
    for lab, ids in enumerate(groups):
        if lab == skin_label:
            continue
        P = V[ids]
        if _is_eyeball(P, eyes, ex):
            eyeballs.append(ids)
        elif _in_mouth(P.mean(axis=0)[None], L, ex)[0]:
            mouth.append(ids)
        else:
            dropped, dropped_v = dropped + 1, dropped_v + len(ids)
    cat = lambda xs: np.sort(np.concatenate(xs)).astype(np.int64) if xs else np.zeros(0, np.int64)  # noqa: E731
    return Parts(groups[skin_label].astype(np.int64), cat(eyeballs), tuple(m.astype(np.int64) for m in mouth), dropped, dropped_v)


def _hemisphere(k: int) -> np.ndarray:
    """(k, 3) unit vectors spread over the upper (+z) hemisphere (a Fibonacci spiral)."""
    i = np.arange(k) + 0.5
    z = 1.0 - i / k
    phi = np.pi * (3.0 - np.sqrt(5.0)) * i
    r = np.sqrt(1.0 - z * z)
    return np.c_[r * np.cos(phi), r * np.sin(phi), z]


def enclosed(V: np.ndarray, F: np.ndarray, ids: np.ndarray) -> np.ndarray:
    """(len(ids),) bool: at most one of :data:`RAYS` rays about vertex ``ids``' outward normal escapes the mesh ``V, F``."""
    N = vertex_normals(V, F)[ids]
    t = np.where(np.abs(N[:, 0:1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    t1 = np.cross(N, t)
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    t2 = np.cross(N, t1)
    H = _hemisphere(RAYS)
    D = H[None, :, 0:1] * t1[:, None] + H[None, :, 1:2] * t2[:, None] + H[None, :, 2:3] * N[:, None]
    O = np.repeat(V[ids] + 0.05 * N, RAYS, axis=0)
    hit = RayScene(V, F).occluded(O, D.reshape(-1, 3)).reshape(len(ids), RAYS)
    return (~hit).sum(axis=1) <= 1


def _patches(F: np.ndarray, mask: np.ndarray) -> tuple[int, np.ndarray]:
    """Connected patches of the vertices ``mask`` (#V,) over the edges of ``F`` whose ends are both in it."""
    E = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]).astype(np.int64)
    E = E[mask[E[:, 0]] & mask[E[:, 1]]]
    n = len(mask)
    A = sp.coo_matrix((np.ones(len(E), dtype=np.int8), (E[:, 0], E[:, 1])), shape=(n, n))
    return connected_components(A, directed=False)


def inner_skin(V: np.ndarray, F: np.ndarray, parts: Parts, L: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """(#V,) bool masks (mouth skin, eye socket skin): the enclosed skin patches by where they lie."""
    ex, _ = _sizes(L)
    inside = np.zeros(len(V), bool)
    inside[parts.skin[enclosed(V, F, parts.skin)]] = True
    _, lab = _patches(F, inside)
    cavity, sockets = np.zeros(len(V), bool), np.zeros(len(V), bool)
    eyes = eye_centres(L)
    for p in np.unique(lab[inside]):
        ids = np.flatnonzero(inside & (lab == p))
        c = V[ids].mean(axis=0)
        if np.min(np.linalg.norm(eyes - c, axis=1)) <= 0.3 * ex:
            sockets[ids] = True
        elif _in_mouth(c[None], L, ex)[0]:
            cavity[ids] = True
    return cavity, sockets


def _ears(V: np.ndarray, skin: np.ndarray, L: dict[str, np.ndarray], ex: float) -> np.ndarray:
    out = np.zeros(len(V), bool)
    for side, sign in (("r", -1.0), ("l", 1.0)):
        names = [f"ear_{side}_{p}" for p in ("tragus", "helix_top", "lobule")]
        if not all(n in L for n in names):
            continue
        c = np.mean([L[n] for n in names], axis=0)
        r = 0.75 * np.linalg.norm(L[names[1]] - L[names[2]])
        out |= skin & (np.linalg.norm(V - c, axis=1) < r) & (sign * V[:, 0] > sign * L[names[0]][0] - 0.1 * ex)
    return out


def skin_regions(V: np.ndarray, F: np.ndarray, parts: Parts, L: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Region name -> sorted vertex ids (int64): the card's regions (see the module docstring)."""
    ex, h = _sizes(L)
    skin = np.zeros(len(V), bool)
    skin[parts.skin] = True
    mouth_skin, sockets = inner_skin(V, F, parts, L)
    deep = mouth_line_depth(V, L) > SLIT_SHARE * ex
    cavity, slit = mouth_skin & deep, mouth_skin & ~deep
    outer = skin & ~mouth_skin & ~sockets
    ears = _ears(V, outer, L, ex)
    eye_y = float(np.mean([L[str(i)][1] for i in range(36, 48)]))
    chin_y = float(L["8"][1])
    half = max(abs(L["0"][0]), abs(L["16"][0])) + 0.1 * ex
    front = 0.5 * (L["0"][2] + L["16"][2]) - 0.1 * ex
    face = (outer & ~ears & (V[:, 2] > front) & (V[:, 1] < eye_y + 0.8 * h) & (V[:, 1] > chin_y - 0.3 * h)
            & (np.abs(V[:, 0]) < half))
    outer_lip = np.array([L[str(i)] for i in range(48, 60)])
    lo, hi = outer_lip.min(axis=0) - 0.1 * ex, outer_lip.max(axis=0) + 0.1 * ex
    lips = face & np.all((V[:, :2] > lo[:2]) & (V[:, :2] < hi[:2]), axis=1) & (mouth_line_depth(V, L) < 0.2 * ex)
    mouth = np.zeros(len(V), bool)
    mouth[parts.mouth] = True
    ids = lambda m: np.flatnonzero(m).astype(np.int64)  # noqa: E731
    regions = {"face": ids(face), "skull": ids(outer & ~face), "mouth_cavity": ids(cavity | mouth),
               "mouth_slit": ids(slit), "eye_sockets": ids(sockets), "eyeballs": parts.eyeballs, "teeth": parts.mouth,
               "neck": ids(outer & (V[:, 1] < chin_y - 0.35 * h)), "lips": ids(lips)}
    if ears.any():
        regions["ears"] = ids(ears)
    return regions


def part_jaw_weights(w: np.ndarray, V: np.ndarray, parts: Parts, L: dict[str, np.ndarray]) -> np.ndarray:
    """(#V,) jaw weights ``w`` with the parts off the skin made rigid: eyeballs 0, each mouth part
    1 when its centroid lies below the lips' parting line (the lower teeth turn with the jaw),
    else 0. A rigid part folds no triangle at any angle."""
    w = np.asarray(w, dtype=np.float64).copy()
    w[parts.eyeballs] = 0.0
    for ids in parts.mouth_parts:
        w[ids] = 1.0 if mouth_line_height(V[ids].mean(axis=0)[None], L)[0] < 0 else 0.0
    return w
