"""Fold-free Euler steps of the spring relaxation (``springs.py``, "Folds"): the halving rule and
the margin test that says which triangles a step has to check.

The rule. After a step, a free vertex of a watched triangle that is turned over (normal more
than 90 degrees from its reference normal) takes half its step instead, then a quarter, ...
(its velocity scaled alike), and after ``halvings`` halvings stays where it was; each round
re-checks only the triangles at a vertex it moved back. The previous positions are fold-free,
so the result is.

Which triangles can turn (the margin test). Take a watched triangle at positions x0, x1, x2
with edges e1 = x1 - x0, e2 = x2 - x0, unit reference normal n and height
h = n . (e1 x e2) > 0 (not turned). Move every corner by at most D: then e_k' = e_k + d_k with
|d_k| <= 2 D and::

    n . (e1' x e2') >= h - |d1| |e2| - |e1| |d2| - |d1| |d2| >= h - 2 D P - 4 D^2,   P = |e1| + |e2|,

so the triangle keeps its orientation while no corner has moved D* = (sqrt(P^2 + 4 h) - P) / 4
or more (the positive root of 4 D^2 + 2 P D = h) from where it was when D* was taken. Each
free vertex i sums the lengths of its steps, S_i (a halved step moves it less than its full
step, which is what is summed), so its displacement since time T is at most S_i - S_i(T). A
triangle whose margin was taken at time T is therefore safe as long as every corner has
S_i < S_i(T) + D*; each vertex keeps the smallest such limit over its watched triangles. A step
tests only the triangles at a vertex whose S_i, this step included, reaches its limit, and
those triangles' margins are then taken afresh at the accepted positions (with S_i(T) the sum
after this step). Every other watched triangle provably keeps its orientation, so the flip test
over all of them would report the same triangles and the halving would go the same way. Held
corners do not move and never reach a limit.

Rounding. h is lowered by a slack of 1e-9 (P + 1) (max |x| + 1) mm^2 before the root, and every
step length is summed with a relative excess of 1e-9 plus 1e-9 mm: both are orders of magnitude
above the float64 rounding of the flip test (about 1e-16 of |x| |e|), so a triangle the margin
test leaves out is one the flip test computes as not turned, and the relaxation is the same,
to the last bit, as one that tests every watched triangle every step.
"""

from __future__ import annotations

import numpy as np

from workbench.core.mesh import flipped

_REL, _ABS = 1e-9, 1e-9


def turn_margin(X: np.ndarray, F: np.ndarray, N: np.ndarray) -> np.ndarray:
    """(#F,) D* of every triangle, mm: each corner can move by less than this without the
    triangle turning over against its reference normal (module doc); 0 where the triangle is
    (within rounding) already degenerate or turned, inf where its reference normal is zero
    (the flip test never reports it).

    Parameters
    ----------
    X : (#V, 3) positions, mm; F : (#F, 3) triangles; N : (#F, 3) reference normals (any length).
    """
    e1 = X[F[:, 1]] - X[F[:, 0]]
    e2 = X[F[:, 2]] - X[F[:, 0]]
    n_len = np.sqrt(np.einsum("ij,ij->i", N, N))
    P = np.sqrt(np.einsum("ij,ij->i", e1, e1)) + np.sqrt(np.einsum("ij,ij->i", e2, e2))
    scale = float(np.abs(X).max()) + 1.0 if X.size else 1.0
    with np.errstate(invalid="ignore", divide="ignore"):
        h = np.einsum("ij,ij->i", N, np.cross(e1, e2)) / n_len - _REL * (P + 1.0) * scale
    D = np.where(h > 0, 0.25 * (np.sqrt(P * P + 4.0 * np.maximum(h, 0.0)) - P), 0.0)
    return np.where(n_len > 0, D, np.inf)


class FoldWatch:
    """The watched triangles of a (batched) relaxation and the per-vertex limits of the margin test.

    Parameters
    ----------
    X : (#rows, 3) start positions, the free rows first (0 .. n_free - 1), the held ones after.
    F : (#W, 3) watched triangles in those rows; N : (#W, 3) their reference normals.
    n_free : number of free rows.
    """

    def __init__(self, X: np.ndarray, F: np.ndarray, N: np.ndarray, n_free: int):
        self.F, self.N, self.n_free = F, N, n_free
        nW = len(F)
        self.walked = np.zeros(n_free + 1)  # S_i; the extra row stands for every held corner
        self.corner = np.where(F < n_free, F, n_free)  # (#W, 3) free row of each corner, n_free if held
        self.limit = np.full(3 * nW + 1, np.inf)  # per (triangle, corner): S_i(T) + D*; last: none
        order = np.argsort(self.corner.ravel(), kind="stable")
        rows = self.corner.ravel()[order]
        counts = np.bincount(rows, minlength=n_free + 1)[:n_free]
        width = int(counts.max()) if counts.size and nW else 0
        self.at = np.full((n_free, width), 3 * nW, dtype=np.int64)  # (#free, max degree) (triangle, corner) slots
        if width:
            first = np.concatenate([[0], np.cumsum(counts)[:-1]])
            keep = rows < n_free
            r = rows[keep]
            self.at[r, np.arange(r.size) - first[r]] = order[keep]
        self.vertex_limit = np.full(n_free + 1, np.inf)
        self._retake(X, np.arange(nW))

    def _retake(self, X: np.ndarray, tri: np.ndarray) -> None:
        """New margins at positions X for triangles ``tri`` and the limits of their free corners."""
        if not tri.size:
            return
        D = turn_margin(X, self.F[tri], self.N[tri])
        c = self.corner[tri]
        lim = self.walked[c] + D[:, None]
        lim[c == self.n_free] = np.inf
        self.limit[(3 * tri[:, None] + np.arange(3)).ravel()] = lim.ravel()
        rows = np.unique(c[c < self.n_free])
        self.vertex_limit[rows] = self.limit[self.at[rows]].min(axis=1)

    def step(self, X: np.ndarray, step: np.ndarray, v: np.ndarray, halvings: int = 8) -> None:
        """Move the free rows ``X[:n_free]`` by ``step`` (#free, 3) under the halving rule, scaling
        the velocities ``v`` (#free, 3) of the vertices that were held back alike (module doc)."""
        nf = self.n_free
        self.walked[:nf] += np.sqrt(np.einsum("ij,ij->i", step, step)) * (1.0 + _REL) + _ABS
        due = np.flatnonzero(self.walked[:nf] >= self.vertex_limit[:nf])
        Xf = X[:nf]
        if not due.size:
            Xf += step
            return
        tri = self.at[due].ravel() // 3
        tri = np.unique(tri[tri < len(self.F)])  # the triangles at a vertex that reached its limit
        Fc, Nc = self.F[tri], self.N[tri]
        prev = Xf.copy()
        Xf += step
        bad = np.flatnonzero(flipped(Nc, X, Fc))
        if bad.size:
            frac = np.ones(nf)
            floor = 0.5 ** halvings
            moved = np.zeros(len(X), dtype=bool)
            while bad.size:
                loc = Fc[bad].ravel()
                loc = np.unique(loc[loc < nf])
                frac[loc] = np.where(frac[loc] > floor, 0.5 * frac[loc], 0.0)
                Xf[loc] = prev[loc] + frac[loc, None] * step[loc]
                moved[loc] = True
                check = np.flatnonzero(moved[Fc].any(axis=1))  # only triangles at a vertex just moved back
                moved[loc] = False
                bad = check[flipped(Nc[check], X, Fc[check])]
            v *= frac[:, None]
        self._retake(X, tri)
