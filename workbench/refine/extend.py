"""Carry the skin's displacement to the card's other parts, and keep every triangle unflipped.

The eyeballs, mouth cavity, teeth and sockets are not matched (the cameras see them little or
not at all), but they must follow the skin, or the eyes end up inside the lids and the teeth
through the lips. Their displacement is built in two steps:

1. a smooth 3D field fitted to the skin's displacements: the RBF with affine term of
   :mod:`workbench.core.rbf` (linear kernel: the biharmonic spline, the same interpolant as the
   landmark warp) on the skin vertices thinned to one per ``spacing_mm`` voxel (a few hundred
   centres keep its dense solve well below a second), evaluated at every vertex that is not
   skin. A rigid part such as an eyeball, small against the field's scale of variation, moves
   almost rigidly;
2. a seam correction: where a part is joined to the skin (the mouth cavity at the lips, the
   sockets at the lids), the RBF differs a little from the skin's own displacement at the shared
   edges. That difference is spread into the part by a harmonic extension (uniform graph
   Laplacian, Dirichlet values on the skin neighbours, a small decay so that a part with no skin
   neighbour gets none), so the surface stays continuous across the seam.

No triangle may flip. :func:`unflip` compares every triangle's normal with its normal before
the move (:func:`workbench.core.mesh.flipped`); the vertices of a flipped triangle get their
displacement halved, and again, until nothing is flipped; after ``max_halvings`` halvings the
vertices of triangles still flipped return to their positions before the move. What remains
flipped (none unless the input itself was folded against its own winding) is for the caller to
report (``Refined.info["flipped"]``).
"""

from __future__ import annotations

from typing import Callable

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from workbench.core.mesh import face_cross, flipped
from workbench.core.rbf import rbf_fit
from workbench.refine.prior import laplacian


def thinned(V: np.ndarray, spacing_mm: float) -> np.ndarray:
    """(k,) sorted indices of the rows of ``V`` (n, 3) kept one per ``spacing_mm`` voxel (the lowest index)."""
    cell = np.floor(np.asarray(V, dtype=np.float64) / spacing_mm).astype(np.int64)
    _, first = np.unique(cell, axis=0, return_index=True)
    return np.sort(first)


def skin_field(V: np.ndarray, D: np.ndarray, skin: np.ndarray, spacing_mm: float = 15.0) -> Callable[[np.ndarray], np.ndarray]:
    """The smooth 3D displacement field of step 1 (module docstring): ``points (N, 3) -> (N, 3)`` mm.

    The RBF fitted to ``D`` at the skin vertices thinned to one per ``spacing_mm`` voxel; the zero
    field when those centres are coplanar (a flat skin has no 3D RBF with affine term). It also
    moves points that are not vertices (a card's muscle attachments, its jaw axis).
    """
    V = np.asarray(V, dtype=np.float64)
    src = np.flatnonzero(skin)
    centres = src[thinned(V[src], spacing_mm)]
    if not _spans_space(V[centres]):
        return lambda X: np.zeros((len(X), 3))
    f = rbf_fit(V[centres], np.asarray(D, dtype=np.float64)[centres], kernel="linear")
    return lambda X: f(np.asarray(X, dtype=np.float64).reshape(-1, 3))


def extend_displacement(V: np.ndarray, F: np.ndarray, D: np.ndarray, skin: np.ndarray,
                        spacing_mm: float = 15.0) -> np.ndarray:
    """(#V, 3) displacement of every vertex: ``D`` on the skin, the extension elsewhere (module docstring).

    Parameters
    ----------
    V : (#V, 3) vertices before the move, mm; F : (#F, 3) triangles (the whole card).
    D : (#V, 3) displacements, mm (only the rows of ``skin`` are read).
    skin : (#V,) bool, the vertices whose displacement is known.
    spacing_mm : voxel size of the thinned RBF centres (:func:`skin_field`).
    """
    V = np.asarray(V, dtype=np.float64)
    out = np.where(skin[:, None], np.asarray(D, dtype=np.float64), 0.0)
    rest = np.flatnonzero(~skin)
    if len(rest) == 0:
        return out
    smooth = skin_field(V, out, skin, spacing_mm)(V)
    residual = np.where(skin[:, None], out - smooth, 0.0)
    out[rest] = smooth[rest] + _harmonic(F, skin, residual)[rest]
    return out


def _spans_space(P: np.ndarray) -> bool:
    """The points (n, 3) are affinely independent enough for the RBF's affine term (not collinear
    or coplanar): a flat skin leaves the whole extension to the harmonic step."""
    if len(P) < 4:
        return False
    sv = np.linalg.svd(P - P.mean(axis=0), compute_uv=False)
    return bool(sv[-1] > 1e-6 * sv[0])


def _harmonic(F: np.ndarray, known: np.ndarray, X: np.ndarray, decay: float = 1e-3) -> np.ndarray:
    """(#V, k) ``X`` on the ``known`` vertices, its harmonic extension (uniform Laplacian, with a
    ``decay`` pull to 0) on the others."""
    L = -laplacian(np.zeros((len(known), 3)), F, "uniform")
    u, k = np.flatnonzero(~known), np.flatnonzero(known)
    A = (L[u][:, u] + decay * sp.identity(len(u))).tocsc()
    out = X.copy()
    out[u] = spla.splu(A).solve(np.asarray(-(L[u][:, k] @ X[k])))
    return out


def unflip(V0: np.ndarray, V1: np.ndarray, F: np.ndarray, max_halvings: int = 8) -> tuple[np.ndarray, int]:
    """Move ``V1`` back towards ``V0`` until no triangle of ``F`` is flipped relative to ``V0``.

    Returns
    -------
    (#V, 3) the corrected positions, and the number of vertices whose displacement was reduced.
    """
    V0 = np.asarray(V0, dtype=np.float64)
    X = np.asarray(V1, dtype=np.float64).copy()
    N0 = face_cross(V0, F)
    touched = np.zeros(len(V0), dtype=bool)
    for k in range(max_halvings + 1):
        bad = flipped(N0, X, F)
        if not bad.any():
            break
        idx = np.unique(F[bad])
        touched[idx] = True
        X[idx] = V0[idx] if k == max_halvings else 0.5 * (X[idx] + V0[idx])
    return X, int(touched.sum())
