"""Levenberg-Marquardt on the normal equations, batched over independent problems.

One loop serves one large problem (bundle adjustment: one problem, hundreds of unknowns) and many
small ones (triangulation: thousands of points, 3 unknowns each, solved together). Each problem
has its own damping ``lambda``, its own accept/reject history and stops on its own.

Per iteration and active problem: solve the damped normal equations for a step (the problem's
:meth:`LeastSquares.damped_step`), evaluate the cost at ``x + step``, accept the step when the
cost is not worse (up to :attr:`Schedule.accept_rtol`), then divide ``lambda`` by
:attr:`Schedule.down` (accepted) or multiply it by :attr:`Schedule.up` (rejected). The normal
equations are formed again only at an accepted point, and only when the next step needs them.

The schedule is an option because the two kinds of problem want different ones: a bundle
adjustment in Jacobi-scaled unknowns starts almost undamped (the scaled curvature of some
directions is 1e-6 .. 1e-8, so a large start throttles them for several iterations) and raises
lambda gently (x4); a point triangulation starts at 1e-6 and raises it x10.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np


@dataclass(frozen=True)
class Schedule:
    """Damping schedule and stopping rules of :func:`levenberg_marquardt`.

    Attributes
    ----------
    lam0 : initial damping.
    up : lambda is multiplied by it after a rejected step.
    down : lambda is divided by it after an accepted step (never below ``lam_min``).
    lam_min : smallest lambda.
    lam_max : a problem whose lambda exceeds it stops (no step lowers its cost).
    accept_rtol, accept_atol : a step is accepted when the new cost is finite and
        ``<= cost * (1 + accept_rtol) + accept_atol`` (a small tolerance accepts the Gauss-Newton
        steps near the optimum whose cost change is below float resolution).
    cost_rtol : stop after an accepted step that lowers the cost by at most this fraction of it
        (None: no such test).
    step_rtol, step_atol : stop when ``|step| <= step_rtol * (|x| + step_atol)`` (x after the step).
    step_test_on_reject : apply the step test to rejected steps too (else to accepted ones only).
    max_iter : most iterations of a problem.
    count_linearizations : ``max_iter`` counts the times the normal equations are formed (else
        the trial steps).
    """

    lam0: float
    up: float
    down: float = 10.0
    lam_min: float = 1e-12
    lam_max: float = 1e16
    accept_rtol: float = 0.0
    accept_atol: float = 0.0
    cost_rtol: float | None = None
    step_rtol: float = 1e-10
    step_atol: float = 1.0
    step_test_on_reject: bool = False
    max_iter: int = 200
    count_linearizations: bool = False


class LeastSquares(Protocol):
    """A batch of B least-squares problems with n unknowns each, as :func:`levenberg_marquardt` sees it.

    ``idx`` (k,) are the problems' indices in the batch; ``aux`` is a tuple of arrays with a leading
    dimension k, whatever :meth:`evaluate` keeps for :meth:`linearize` (e.g. the residuals).
    """

    def evaluate(self, x: np.ndarray, idx: np.ndarray) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
        """Costs (k,) (sum of squared residuals) and aux at x (k, n)."""

    def linearize(self, x: np.ndarray, idx: np.ndarray, aux: tuple[np.ndarray, ...]) -> tuple[np.ndarray, np.ndarray]:
        """Normal equations at x (k, n): ``J^T J`` (k, n, n) and ``J^T r`` (k, n)."""

    def damped_step(self, H: np.ndarray, g: np.ndarray, lam: np.ndarray) -> np.ndarray:
        """(k, n) the step of the damped normal equations (non-finite where they are singular)."""


@dataclass(frozen=True)
class LMResult:
    """Result of :func:`levenberg_marquardt`.

    Attributes
    ----------
    x : (B, n) solutions. cost : (B,) their costs. aux : the problems' aux at x.
    nit : (B,) iterations (linearizations or trial steps, as :attr:`Schedule.count_linearizations`).
    """

    x: np.ndarray
    cost: np.ndarray
    aux: tuple[np.ndarray, ...]
    nit: np.ndarray


def levenberg_marquardt(problem: LeastSquares, x0: np.ndarray, schedule: Schedule, active: np.ndarray | None = None) -> LMResult:
    """Minimise every problem's cost by Levenberg-Marquardt.

    Parameters
    ----------
    problem : the batch (:class:`LeastSquares`).
    x0 : (B, n) starts.
    schedule : :class:`Schedule`.
    active : (B,) bool, the problems to solve (default all); the others keep x0 (their cost and
        aux are still evaluated at x0).

    Returns
    -------
    :class:`LMResult`.
    """
    s = schedule
    x = np.array(x0, dtype=np.float64)
    B = len(x)
    active = np.ones(B, bool) if active is None else np.array(active, dtype=bool)
    cost, aux = problem.evaluate(x, np.arange(B))
    aux = tuple(np.array(a) for a in aux)
    H = g = None
    stale = np.ones(B, bool)
    lam = np.full(B, float(s.lam0))
    nit = np.zeros(B, dtype=np.int64)
    while active.any():
        if s.count_linearizations:
            active &= ~(stale & (nit >= s.max_iter))
        else:
            active &= nit < s.max_iter
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        H, g = _linearized(problem, x, aux, idx[stale[idx]], H, g)
        if s.count_linearizations:
            nit[idx[stale[idx]]] += 1
        else:
            nit[idx] += 1
        stale[idx] = False
        step = problem.damped_step(H[idx], g[idx], lam[idx])
        trial = x[idx] + step
        finite = np.all(np.isfinite(step), axis=1)
        ct = np.full(idx.size, np.inf)
        if finite.any():
            ct[finite], aux_t = problem.evaluate(trial[finite], idx[finite])
        better = finite & np.isfinite(ct) & (ct <= cost[idx] * (1 + s.accept_rtol) + s.accept_atol)
        acc, rej = idx[better], idx[~better]
        done = np.zeros(idx.size, bool)
        if s.cost_rtol is not None:
            done |= better & (cost[idx] - ct <= s.cost_rtol * cost[idx])
        x[acc], cost[acc], stale[acc] = trial[better], ct[better], True
        if acc.size:
            keep = better[finite]
            for a, at in zip(aux, aux_t):
                a[acc] = at[keep]
        lam[acc] = np.maximum(lam[acc] / s.down, s.lam_min)
        lam[rej] *= s.up
        small = np.linalg.norm(step, axis=1) <= s.step_rtol * (np.linalg.norm(x[idx], axis=1) + s.step_atol)
        done |= small if s.step_test_on_reject else small & better
        done |= lam[idx] > s.lam_max
        active[idx[done]] = False
    return LMResult(x, cost, aux, nit)


def _linearized(problem: LeastSquares, x, aux, which: np.ndarray, H, g):
    """H, g with the normal equations of the problems ``which`` formed at x."""
    if which.size == 0:
        return H, g
    Hw, gw = problem.linearize(x[which], which, tuple(a[which] for a in aux))
    if H is None:
        B, n = x.shape
        H, g = np.zeros((B, n, n)), np.zeros((B, n))
    H[which], g[which] = Hw, gw
    return H, g


def jacobi_scaled_step(H: np.ndarray, g: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """(k, n) steps ``-D (D H D + lam I)^-1 D g`` with ``D = diag(H)^-1/2`` (Marquardt's scaling).

    Solving in unknowns scaled to a unit diagonal lets focal lengths in px and distortion terms
    ~0.1 meet one conditioning. A singular system gives a NaN step (rejected).
    """
    out = np.empty_like(g)
    for k in range(len(g)):
        D = 1.0 / np.sqrt(np.maximum(np.diag(H[k]), 1e-300))
        As, gs = H[k] * D[:, None] * D[None, :], g[k] * D
        try:
            out[k] = -D * np.linalg.solve(As + lam[k] * np.eye(len(D)), gs)
        except np.linalg.LinAlgError:
            out[k] = np.nan
    return out


def marquardt_step_3x3(H: np.ndarray, g: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """(k, 3) steps ``-(H + lam diag(H))^-1 g`` of a stack of 3-unknown problems, by :func:`inv3`."""
    Hd = H + lam[:, None, None] * np.einsum("nii->ni", H)[:, :, None] * np.eye(3)
    return -np.einsum("nij,nj->ni", inv3(Hd), g)


def inv3(A: np.ndarray) -> np.ndarray:
    """Inverses of a stack of 3x3 matrices (N, 3, 3) by the adjugate (inf/NaN where singular).

    Closed form: for thousands of tiny systems it is several times faster than a LAPACK call
    per matrix, and exact enough for well-conditioned normal equations.
    """
    a, b, c = A[:, 0, 0], A[:, 0, 1], A[:, 0, 2]
    d, e, f = A[:, 1, 0], A[:, 1, 1], A[:, 1, 2]
    g, h, i = A[:, 2, 0], A[:, 2, 1], A[:, 2, 2]
    adj = np.stack(
        [
            np.stack([e * i - f * h, c * h - b * i, b * f - c * e], axis=1),
            np.stack([f * g - d * i, a * i - c * g, c * d - a * f], axis=1),
            np.stack([d * h - e * g, b * g - a * h, a * e - b * d], axis=1),
        ],
        axis=1,
    )
    det = a * adj[:, 0, 0] + b * adj[:, 1, 0] + c * adj[:, 2, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        return adj / det[:, None, None]
