"""Fold guard: scale a displacement field down locally until no triangle turns over.

Waters' fields and a weighted jaw rotation are smooth, but nothing in Eq. (7)-(11) or in the jaw
keeps them from folding the skin: close to a muscle's attachment the cone narrows and its
fall-off gets steep, a thin crease (the lip corners, the mouth cavity behind them) shears
across its own thickness, and a jaw weight that drops from 1 to 0 over less than
``r * angle`` mm (r the distance from the axis) under the chin makes the front of that skin
overtake the back. A folded triangle renders as a black seam and breaks the normals.

The guard (our addition; the paper has no such step) moves each vertex by ``s_i * dX_i`` with a
per-vertex scale s_i in [0, 1], starting at 1: while some triangle's normal points away from its
neutral normal (by more than 90 degrees), the scales of its vertices are halved and the cut is
spread over the neighbourhood (``smooth`` rounds of s <- min(s, mean of the one-ring's s), so the
scale varies gently and does not tear the skin; scales above 0.995 are reset to 1); after
``max_halvings`` rounds the remaining offenders and their one-rings are set to s = 0, ring by
ring, until nothing this displacement causes is folded. Where the field folds nothing, it is left exactly as it was, so the guarded shape is
Eq. (7)-(11) (or the jaw rotation) wherever they are valid, and deterministic.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp


def _normals(X: np.ndarray, F: np.ndarray) -> np.ndarray:
    return np.cross(X[F[:, 1]] - X[F[:, 0]], X[F[:, 2]] - X[F[:, 0]])


def flipped(N0: np.ndarray, X: np.ndarray, F: np.ndarray) -> np.ndarray:
    """(#F,) bool: triangles whose normal on X is more than 90 degrees from the neutral normal N0."""
    return np.einsum("ij,ij->i", N0, _normals(X, F)) < 0


def vertex_adjacency(F: np.ndarray, n: int) -> sp.csr_matrix:
    """(#V, #V) boolean sparse adjacency (with the diagonal) of a triangle mesh."""
    i = np.concatenate([F[:, 0], F[:, 1], F[:, 2], F[:, 0], F[:, 1], F[:, 2], np.arange(n)])
    j = np.concatenate([F[:, 1], F[:, 2], F[:, 0], F[:, 2], F[:, 0], F[:, 1], np.arange(n)])
    return sp.csr_matrix((np.ones(len(i), dtype=bool), (i, j)), shape=(n, n))


def fold_guard(V0: np.ndarray, F: np.ndarray, X0: np.ndarray, dX: np.ndarray, max_halvings: int = 10,
               adjacency: sp.csr_matrix | None = None, smooth: int = 4) -> tuple[np.ndarray, np.ndarray, int]:
    """Apply ``X0 + s * dX`` with per-vertex scales s reduced where the result would fold.

    Parameters
    ----------
    V0 : (#V, 3) neutral positions (the reference orientation of every triangle), mm.
    F : (#F, 3) triangles.
    X0 : (#V, 3) start positions (the neutral mesh, or an already guarded pose), mm.
    dX : (#V, 3) displacement to apply, mm.
    max_halvings : rounds of halving before the offenders' vertices are held at X0.
    adjacency : optional :func:`vertex_adjacency` of F (computed when absent).

    Returns
    -------
    X : (#V, 3) guarded positions; s : (#V,) scales in [0, 1];
    remaining : triangles this displacement still flips (those already flipped in X0 are not
        counted: the guard cannot unflip them).
    """
    F = np.asarray(F, dtype=np.int64)
    moving = np.any(dX != 0, axis=1)
    s = np.ones(len(X0))
    X = X0 + dX
    act = np.flatnonzero(moving[F].any(axis=1))  # only triangles with a moving corner can turn over
    Fa = F[act]
    N0 = _normals(np.asarray(V0, dtype=np.float64), Fa)
    bad = flipped(N0, X, Fa)
    if not bad.any():
        return X, s, 0
    base = flipped(N0, X0, Fa)  # already folded before this displacement: not ours to fix
    bad &= ~base
    # Work on the moving vertices and their one-ring only: a still vertex's scale changes nothing.
    sub = np.unique(Fa)
    A = adjacency if adjacency is not None else vertex_adjacency(F, len(X0))
    As = A[sub][:, sub].astype(np.float64)
    W = sp.diags(1.0 / np.asarray(As.sum(axis=1)).ravel()) @ As
    local = np.full(len(X0), -1, dtype=np.int64)
    local[sub] = np.arange(sub.size)
    Fl = local[Fa]
    ss = np.ones(sub.size)
    P0, dP = X0[sub], dX[sub]
    round_ = 0
    prev = ss.copy()
    while bad.any() and round_ < max_halvings + 50:
        hit = np.zeros(sub.size, dtype=bool)
        hit[Fl[bad].ravel()] = True
        if round_ < max_halvings:
            ss[hit] *= 0.5
            for _ in range(smooth):  # spread the cut so the scale varies gently, never rising
                ss = np.minimum(ss, W @ ss)
            ss[ss > 0.995] = 1.0  # far from any fold the field stays exactly as given
        else:  # last resort: hold the offenders and their one-ring where they started
            ss[(W @ hit.astype(np.float64)) > 0] = 0.0
        changed = ss != prev
        redo = np.flatnonzero(changed[Fl].any(axis=1))  # only triangles whose corners moved
        bad[redo] = flipped(N0[redo], P0 + ss[:, None] * dP, Fl[redo]) & ~base[redo]
        prev = ss.copy()
        round_ += 1
    s[sub] = ss
    X = X0 + s[:, None] * dX
    remaining = int(np.count_nonzero(bad))
    return X, s, remaining
