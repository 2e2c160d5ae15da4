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

Slivers (``hinges``). A nearly collinear triangle (quality ``2 sqrt(3) |n| / sum l^2`` near 0;
a mesh made by marching cubes and decimation has some, a hundredth of a millimetre high)
turns over under any displacement that is not affine across it: the field's own curvature,
and the guard's own scale gradient (a scale difference of 1e-3 across a sliver riding a 12 mm
pull moves its middle vertex 0.012 mm, more than its height). The guard would then halve and
spread the cut over the whole neighbourhood, e.g. hold a mouth corner of a smile for one
sliver beside it. With :func:`sliver_hinges` the middle vertex of each
sliver follows its long edge: it moves by the interpolation of the edge ends' (scaled)
displacements at its foot on that edge, so the sliver keeps its orientation under any moderate
stretch or turn of the edge and the guard does not cut for it. A hinge is used only where the
field moves all three corners (a still vertex, an eyeball or the deep cavity, stays still), and
the flip test still covers every triangle, slivers too.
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


def sliver_hinges(V0: np.ndarray, F: np.ndarray, min_quality: float = 0.05) -> tuple[np.ndarray, ...]:
    """Slivers of a mesh as hinges: each one's middle vertex and the long edge it lies along.

    Parameters
    ----------
    V0 : (#V, 3) neutral positions, mm; F : (#F, 3) triangles.
    min_quality : triangles with ``2 sqrt(3) |n| / sum l^2`` (1 equilateral, 0 collinear) below it.

    Returns
    -------
    m, a, b : (#S,) int the middle vertex and the long edge's ends (a middle vertex shared by
        several slivers is taken once, with the first; an end that is itself a middle is skipped);
    u : (#S,) float in [0, 1], the foot of m on a -> b.
    """
    F = np.asarray(F, dtype=np.int64)
    P = np.asarray(V0, dtype=np.float64)[F]
    E = np.roll(P, -1, axis=1) - P  # edge k runs from corner k to corner k + 1
    L2 = np.einsum("ijk,ijk->ij", E, E)
    q = 2.0 * np.sqrt(3.0) * np.linalg.norm(np.cross(E[:, 0], E[:, 1]), axis=1) / np.maximum(L2.sum(axis=1), 1e-300)
    t = np.flatnonzero(q < min_quality)
    k = np.argmax(L2[t], axis=1)
    a, b, m = F[t, k], F[t, (k + 1) % 3], F[t, (k + 2) % 3]
    m, first = np.unique(m, return_index=True)
    a, b = a[first], b[first]
    keep = ~(np.isin(a, m) | np.isin(b, m))  # one level: a hinge never hangs on another hinge
    m, a, b = m[keep], a[keep], b[keep]
    e = V0[b] - V0[a]
    u = np.clip(np.einsum("ij,ij->i", V0[m] - V0[a], e) / np.maximum(np.einsum("ij,ij->i", e, e), 1e-300), 0.0, 1.0)
    return m, a, b, u


def _hinged(D: np.ndarray, hinges) -> np.ndarray:
    """D (#V, 3) with each hinge's middle row replaced by its long edge's interpolated rows."""
    if hinges is None or len(hinges[0]) == 0:
        return D
    m, a, b, u = hinges
    D = D.copy()
    D[m] = (1.0 - u)[:, None] * D[a] + u[:, None] * D[b]
    return D


def fold_guard(V0: np.ndarray, F: np.ndarray, X0: np.ndarray, dX: np.ndarray, max_halvings: int = 10,
               adjacency: sp.csr_matrix | None = None, smooth: int = 4,
               hinges: tuple[np.ndarray, ...] | None = None) -> tuple[np.ndarray, np.ndarray, int]:
    """Apply ``X0 + s * dX`` with per-vertex scales s reduced where the result would fold.

    Parameters
    ----------
    V0 : (#V, 3) neutral positions (the reference orientation of every triangle), mm.
    F : (#F, 3) triangles.
    X0 : (#V, 3) start positions (the neutral mesh, or an already guarded pose), mm.
    dX : (#V, 3) displacement to apply, mm.
    max_halvings : rounds of halving before the offenders' vertices are held at X0.
    adjacency : optional :func:`vertex_adjacency` of F (computed when absent).
    hinges : optional :func:`sliver_hinges` of (V0, F): their middle vertices follow their long
        edge's (scaled) displacement.

    Returns
    -------
    X : (#V, 3) guarded positions ``X0 + s dX`` (hinge middles: interpolated); s : (#V,) scales in [0, 1];
    remaining : triangles this displacement still flips (those already flipped in X0 are not
        counted: the guard cannot unflip them).
    """
    F = np.asarray(F, dtype=np.int64)
    moving = np.any(dX != 0, axis=1)
    if hinges is not None and len(hinges[0]):  # only slivers the field moves all of: a still corner stays still
        ok = moving[hinges[0]] & moving[hinges[1]] & moving[hinges[2]]
        hinges = tuple(h[ok] for h in hinges)
        dX = _hinged(dX, hinges)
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
    hl = None  # the hinges in local indices (those with a corner outside sub never move)
    if hinges is not None and len(hinges[0]):
        ml, al, bl = local[hinges[0]], local[hinges[1]], local[hinges[2]]
        ok = (ml >= 0) & (al >= 0) & (bl >= 0)
        hl = (ml[ok], al[ok], bl[ok], hinges[3][ok]) if ok.any() else None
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
        if hl is not None:  # a hinge's middle moves with its edge's ends
            changed[hl[0]] |= changed[hl[1]] | changed[hl[2]]
        redo = np.flatnonzero(changed[Fl].any(axis=1))  # only triangles whose corners moved
        bad[redo] = flipped(N0[redo], P0 + _hinged(ss[:, None] * dP, hl), Fl[redo]) & ~base[redo]
        prev = ss.copy()
        round_ += 1
    s[sub] = ss
    X = X0 + _hinged(s[:, None] * dX, hinges)
    remaining = int(np.count_nonzero(bad))
    return X, s, remaining
