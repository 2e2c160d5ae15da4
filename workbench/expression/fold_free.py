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
tests only the triangles with a corner whose S_i, this step included, reaches that triangle's
limit at it, and those triangles' margins are then taken afresh at the accepted positions (with
S_i(T) the sum after this step). Every other watched triangle provably keeps its orientation, so the flip test
over all of them would report the same triangles and the halving would go the same way. Held
corners do not move and never reach a limit.

Rounding. h is lowered by a slack of 1e-9 (P + 1) (max |x| + 1) mm^2 before the root, and every
step length is summed with a relative excess of 1e-9 plus 1e-9 mm: both are orders of magnitude
above the float64 rounding of the flip test (about 1e-16 of |x| |e|), so a triangle the margin
test leaves out is one the flip test computes as not turned, and the relaxation is the same,
to the last bit, as one that tests every watched triangle every step.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

_REL, _ABS = 1e-9, 1e-9
_NEXT, _LAST = np.array([1, 2, 0]), np.array([2, 0, 1])  # (i + 1) % 3, (i + 2) % 3


def _corners(X: np.ndarray, F: np.ndarray):
    """Corner 0 and the edge vectors e1 = x1 - x0, e2 = x2 - x0 of triangles F (#F, 3) on
    positions X (3, #V) by coordinate; each (3, #F)."""
    P0 = np.take(X, F[:, 0], axis=1)
    return P0, np.take(X, F[:, 1], axis=1) - P0, np.take(X, F[:, 2], axis=1) - P0


def _cross(e1: np.ndarray, e2: np.ndarray) -> np.ndarray:
    """(3, #F) e1 x e2 by coordinate, component by component as ``np.cross`` forms it."""
    return np.stack([e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]])


def turn_margin(X: np.ndarray, F: np.ndarray, N: np.ndarray, scale: float | None = None) -> np.ndarray:
    """(#F,) D* of every triangle, mm: each corner can move by less than this without the
    triangle turning over against its reference normal (module doc); 0 where the triangle is
    (within rounding) already degenerate or turned, inf where its reference normal is zero
    (the flip test never reports it).

    Parameters
    ----------
    X : (3, #V) positions by coordinate, mm; F : (#F, 3) triangles; N : (3, #F) reference normals (any length).
    scale : max |x| + 1 (mm) for the rounding slack, or at least it (default: from X).
    """
    _, e1, e2 = _corners(X, F)
    n_len = np.sqrt((N * N).sum(axis=0))
    P = np.sqrt((e1 * e1).sum(axis=0)) + np.sqrt((e2 * e2).sum(axis=0))
    if scale is None:
        scale = float(np.abs(X).max()) + 1.0 if X.size else 1.0
    with np.errstate(invalid="ignore", divide="ignore"):
        h = (N * _cross(e1, e2)).sum(axis=0) / n_len - _REL * (P + 1.0) * scale
    D = np.where(h > 0, 0.25 * (np.sqrt(P * P + 4.0 * np.maximum(h, 0.0)) - P), 0.0)
    return np.where(n_len > 0, D, np.inf)


class FoldWatch:
    """The watched triangles of a (batched) relaxation and the per-vertex limits of the margin test.

    Parameters
    ----------
    X : (3, #rows) start positions by coordinate, the free rows first (0 .. n_free - 1), the held ones after.
    F : (#W, 3) watched triangles in those rows; N : (#W, 3) their reference normals.
    n_free : number of free rows.
    """

    def __init__(self, X: np.ndarray, F: np.ndarray, N: np.ndarray, n_free: int):
        self.F, self.N, self.n_free = F, np.ascontiguousarray(np.asarray(N, dtype=np.float64).T), n_free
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
        # the slack's |x| bound for the whole relaxation: the start's, doubled (the skin moves millimetres)
        self.scale = 2.0 * (float(np.abs(X).max()) if X.size else 0.0) + 1.0
        self._retake(X, np.arange(nW))

    def _retake(self, X: np.ndarray, tri: np.ndarray) -> None:
        """New margins at positions X (3, #rows) for triangles ``tri`` and the limits of their free corners."""
        if not tri.size:
            return
        D = turn_margin(X, self.F[tri], self.N[:, tri], self.scale)
        c = self.corner[tri]
        lim = self.walked[c] + D[:, None]
        lim[c == self.n_free] = np.inf
        self.limit[(3 * tri[:, None] + np.arange(3)).ravel()] = lim.ravel()
        rows = np.unique(c[c < self.n_free])
        self.vertex_limit[rows] = self.limit[self.at[rows]].min(axis=1)

    def step(self, X: np.ndarray, step: np.ndarray, v: np.ndarray, halvings: int = 8) -> None:
        """Move the free rows ``X[:, :n_free]`` (X (3, #rows) by coordinate) by ``step`` (3, #free)
        under the halving rule, scaling the velocities ``v`` (3, #free) of the vertices that were
        held back alike (module doc)."""
        nf = self.n_free
        q = step * step
        n = np.add(q[0], q[1], out=q[0])
        n += q[2]
        np.sqrt(n, out=n)
        n *= 1.0 + _REL
        n += _ABS
        self.walked[:nf] += n
        due = np.flatnonzero(self.walked[:nf] >= self.vertex_limit[:nf])
        Xf = X[:, :nf]
        if not due.size:
            Xf += step
            return
        slots = self.at[due]  # (triangle, corner) slots of the vertices at their limit
        tri = np.unique(slots[self.limit[slots] <= self.walked[due, None]] // 3)  # the triangles past a corner's limit
        Fc = self.F[tri]
        rows, Fl = np.unique(Fc, return_inverse=True)  # their corners, and each corner's index among them
        free = rows < nf
        h = _Halving(Fl.reshape(Fc.shape), self.N[:, tri], X[:, rows],
                     np.where(free, 1.0, 0.0) * np.take(step, np.minimum(rows, nf - 1), axis=1), free, halvings)
        Xf += step
        XL, frac = _hold_back(h)
        if frac is not None:
            X[:, rows[free]] = XL[:, free]
            v[:, rows[free]] *= frac[free]
        self._retake(X, tri)


@dataclass(frozen=True)
class _Halving:
    """One step's tested triangles for the halving rule, over their own corners: Fl (#T, 3)
    the corners' indices into the arrays below, N (3, #T) reference normals, prev (3, #C)
    the corners' positions before the step, step (3, #C) their steps (0 for a held corner),
    free (#C,) bool, and the number of halvings before a vertex stays where it was."""

    Fl: np.ndarray
    N: np.ndarray
    prev: np.ndarray
    step: np.ndarray
    free: np.ndarray
    halvings: int


def _hold_back(h: _Halving) -> tuple[np.ndarray, np.ndarray | None]:
    """The halving rule on one step's tested triangles: (positions (3, #C), fractions (#C,) of
    the step each corner kept), or (positions, None) when no triangle turns.

    A round halves the fraction of every free corner of a turned triangle (to 0 after
    ``halvings`` halvings) and tests the triangles again. All of them are tested each round:
    one that touches no corner the round moved is in the state it was tested in before, not
    turned, so this finds the same turned triangles as testing only those at a moved corner.
    The positions are ``prev + fraction * step``, the arithmetic of a vertex moved back.
    """
    frac = np.ones(h.free.size)
    XL = h.prev + h.step
    Fk = np.ascontiguousarray(h.Fl.T)  # corner by corner, for the gathers
    bad = _turned(h.N, XL, Fk)
    if not bad.any():
        return XL, None
    floor = 0.5 ** h.halvings
    while bad.any():
        hit = np.zeros(h.free.size, dtype=bool)
        hit[h.Fl[bad].ravel()] = True
        hit &= h.free
        frac = np.where(hit, np.where(frac > floor, 0.5 * frac, 0.0), frac)
        XL = h.prev + frac * h.step
        bad = _turned(h.N, XL, Fk)
    return XL, frac


def _turned(N: np.ndarray, X: np.ndarray, F: np.ndarray) -> np.ndarray:
    """(#T,) bool: :func:`workbench.core.mesh.flipped` of triangles F (3, #T) (corner by corner) on positions X (3, #C)
    by coordinate against normals N (3, #T), with the same result: the cross product formed as
    ``np.cross`` forms it, the dot product summed (x + z) + y, the order NumPy's ``einsum`` sums
    a contiguous row of three on this platform."""
    G = np.take(X, F, axis=1)  # (3, 3, #T): coordinate, corner, triangle
    e = G[:, 1:] - G[:, :1]  # (3, 2, #T): e1 and e2
    a, b = e[_NEXT, 0], e[_LAST, 1]  # the cross product's terms, component by component as np.cross pairs them
    c = a * b - e[_LAST, 0] * e[_NEXT, 1]
    p = N * c
    return (p[0] + p[2]) + p[1] < 0
