"""Triangle-mesh operations: face and vertex normals, edges, adjacency, the flip test, triangle quality.

libigl conventions: ``V`` (#V, 3) float64 positions (mm), ``F`` (#F, 3) int vertex indices, counter-
clockwise winding seen from outside (the face normal follows the right-hand rule).

Vertex normals are area-weighted (each triangle adds its cross product, twice its area times its
unit normal), so a sliver next to a large triangle barely tilts the normal. A vertex whose sum is zero
(in no triangle, or only in zero-area ones) has no defined normal and gets +z: every vertex normal
is a unit vector, as glTF requires of its ``NORMAL`` attribute and shading assumes.
"""

from __future__ import annotations

import igl
import numpy as np
import scipy.sparse as sp

from workbench.core.topology import compact

UNDEFINED_NORMAL = np.array([0.0, 0.0, 1.0])
"""The normal of a vertex whose area-weighted sum is zero."""


def face_cross(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """(#F, 3) ``(V1 - V0) x (V2 - V0)`` of every triangle: its unit normal times twice its area.

    The unnormalised normal is what sign tests need (a flipped triangle, a back face): it is
    exact for any non-degenerate triangle and zero for a degenerate one.
    """
    V = np.asarray(V)
    F = np.asarray(F)
    return np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])


def face_normals(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """(#F, 3) unit face normals from the winding (right-hand rule); zero for a zero-area triangle."""
    n = face_cross(np.asarray(V, dtype=np.float64), F)
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)


def face_areas(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """(#F,) triangle areas (mm^2 for V in mm)."""
    return 0.5 * np.linalg.norm(face_cross(np.asarray(V, dtype=np.float64), F), axis=1)


def vertex_normals(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """(#V, 3) area-weighted unit vertex normals; +z (:data:`UNDEFINED_NORMAL`) where undefined.

    Each vertex sums the :func:`face_cross` of its triangles (the face normals weighted by area)
    and the sum is normalised. A vertex whose sum is zero (unused, or only in zero-area
    triangles) gets +z, so the result is unit everywhere.
    """
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F)
    n = face_cross(V, F)
    N = np.zeros_like(V)
    for k in range(3):
        np.add.at(N, F[:, k], n)
    length = np.linalg.norm(N, axis=1, keepdims=True)
    return np.where(length > 0, N / np.where(length > 0, length, 1.0), UNDEFINED_NORMAL)


def edges(F: np.ndarray) -> np.ndarray:
    """(#E, 2) int64 unique undirected edges of a triangle mesh (libigl ``edges``)."""
    return np.asarray(igl.edges(np.asarray(F, dtype=np.int64)), dtype=np.int64)


def edge_lengths(X: np.ndarray, E: np.ndarray) -> np.ndarray:
    """(#E,) lengths of edges E (#E, 2) on positions X (#V, 3)."""
    return np.linalg.norm(X[E[:, 0]] - X[E[:, 1]], axis=1)


def vertex_adjacency(F: np.ndarray, n: int) -> sp.csr_matrix:
    """(n, n) boolean sparse vertex adjacency of a triangle mesh, with the diagonal (a vertex is its own neighbour).

    ``A @ mask`` then marks every vertex in or next to the masked set in one product.
    """
    F = np.asarray(F)
    i = np.concatenate([F[:, 0], F[:, 1], F[:, 2], F[:, 0], F[:, 1], F[:, 2], np.arange(n)])
    j = np.concatenate([F[:, 1], F[:, 2], F[:, 0], F[:, 2], F[:, 0], F[:, 1], np.arange(n)])
    return sp.csr_matrix((np.ones(len(i), dtype=bool), (i, j)), shape=(n, n))


def flipped(N0: np.ndarray, X: np.ndarray, F: np.ndarray) -> np.ndarray:
    """(#F,) bool: triangles whose normal on X is more than 90 degrees from the reference normal N0.

    Parameters
    ----------
    N0 : (#F, 3) reference normals (any length, e.g. :func:`face_cross` of the rest mesh).
    X : (#V, 3) deformed positions; F : (#F, 3) triangles.

    A triangle squeezed to zero area counts as not flipped (its normal is zero).
    """
    return np.einsum("ij,ij->i", N0, face_cross(X, F)) < 0


def triangle_quality(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """(#F,) sliver quality ``2 sqrt(3) |n| / sum l^2``: 1 for an equilateral triangle, 0 for a collinear one.

    ``|n|`` is twice the area and ``l`` the three edge lengths; the measure is scale-free, so one
    threshold serves any mesh size.
    """
    P = np.asarray(V, dtype=np.float64)[np.asarray(F, dtype=np.int64)]
    E = np.roll(P, -1, axis=1) - P  # edge k runs from corner k to corner k + 1
    L2 = np.einsum("ijk,ijk->ij", E, E)
    return 2.0 * np.sqrt(3.0) * np.linalg.norm(np.cross(E[:, 0], E[:, 1]), axis=1) / np.maximum(L2.sum(axis=1), 1e-300)


def unit_square_uv(UV: np.ndarray, FUV: np.ndarray, rescale: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """The texture coordinates the faces use, and (``rescale``) a multi-tile atlas fitted into the unit square.

    Parameters
    ----------
    UV : (#T, 2) texture coordinates; FUV : (#F, 3) their indices per face corner.
    rescale : when the used coordinates leave [0, 1]^2, shift them by the whole tiles below the
        lowest one and scale by the largest tile extent (the tiles keep their layout and aspect;
        the texture stages bake into the unit square only).

    Returns
    -------
    UV' (#T', 2) float64, the used coordinates in index order; FUV' (#F, 3) int32 into them.
    """
    used, FUV = compact(FUV, len(UV))
    UV = np.asarray(UV, dtype=np.float64)[used]
    lo = np.floor(UV.min(axis=0))
    ext = np.ceil(UV.max(axis=0)) - lo
    if rescale and (np.any(lo != 0) or np.any(ext > 1)):
        UV = (UV - lo) / ext.max()
    return UV, FUV
