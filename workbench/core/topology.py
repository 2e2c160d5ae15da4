"""Mesh topology over arrays: connected components, open boundaries, orientation, enclosed volume.

``F`` (#F, 3) int triangles over ``n`` vertices (libigl conventions). Two triangles are
connected when they share a vertex. An edge is a boundary edge when one triangle uses it; a
consistently oriented mesh uses every interior edge once in each direction.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components


def components(F: np.ndarray, n: int) -> np.ndarray:
    """(n,) int component label of every vertex (vertices sharing a triangle share a label; labels
    are numbered by their lowest vertex; a vertex in no triangle is a component of its own)."""
    F = np.asarray(F, dtype=np.int64)
    i = np.concatenate([F[:, 0], F[:, 1], F[:, 2]])
    j = np.concatenate([F[:, 1], F[:, 2], F[:, 0]])
    A = sp.coo_matrix((np.ones(len(i), dtype=np.int8), (i, j)), shape=(n, n))
    _, labels = connected_components(A, directed=False)
    return in_order_of_appearance(labels)  # by the lowest vertex, whatever SciPy's order


def in_order_of_appearance(labels: np.ndarray) -> np.ndarray:
    """(n,) int64 ``labels`` renumbered 0, 1, ... in the order each first appears (ids that name
    the same groups, independent of how the labels were numbered)."""
    _, first, inverse = np.unique(np.asarray(labels), return_index=True, return_inverse=True)
    rank = np.empty(len(first), dtype=np.int64)
    rank[np.argsort(first, kind="stable")] = np.arange(len(first))
    return rank[inverse.reshape(-1)]


def _directed_edges(F: np.ndarray) -> np.ndarray:
    F = np.asarray(F, dtype=np.int64)
    return np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])


def boundary_loops(F: np.ndarray, n: int) -> tuple[int, int]:
    """(number of open boundary loops, number of boundary edges): edges one triangle alone uses,
    grouped into loops by shared vertices."""
    E = np.sort(_directed_edges(F), axis=1)
    uniq, count = np.unique(E, axis=0, return_counts=True)
    B = uniq[count == 1]
    if len(B) == 0:
        return 0, 0
    A = sp.coo_matrix((np.ones(len(B), dtype=np.int8), (B[:, 0], B[:, 1])), shape=(n, n))
    _, labels = connected_components(A, directed=False)
    return int(len(np.unique(labels[B[:, 0]]))), int(len(B))


def orientation_faults(F: np.ndarray) -> tuple[int, int]:
    """(edges two triangles run the same way, edges more than two triangles share).

    Both are 0 on a consistently oriented edge-manifold mesh: the first counts neighbours whose
    windings disagree (a flipped patch), the second non-manifold edges.
    """
    D = _directed_edges(F)
    _, dcount = np.unique(D, axis=0, return_counts=True)
    _, ucount = np.unique(np.sort(D, axis=1), axis=0, return_counts=True)
    return int(np.sum(dcount > 1)), int(np.sum(ucount > 2))


def signed_volume(V: np.ndarray, F: np.ndarray) -> float:
    """Volume the triangles enclose, signed: > 0 when they wind counter-clockwise seen from outside.

    Each triangle adds the signed volume of its tetrahedron with the vertices' centroid, so a
    small open boundary (a neck cut) changes the figure little and the sign not at all.
    """
    V = np.asarray(V, dtype=np.float64)
    P = V[np.asarray(F, dtype=np.int64)] - V[np.unique(F)].mean(axis=0)
    return float(np.einsum("ij,ij->i", P[:, 0], np.cross(P[:, 1], P[:, 2])).sum() / 6.0)


def compact(F: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Drop the vertices no triangle uses: (used (#V',) int64 vertex ids kept, in order; F (#F, 3) int32 into them)."""
    used = np.unique(np.asarray(F))
    remap = np.full(n, -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    return used.astype(np.int64), remap[np.asarray(F)].astype(np.int32)
