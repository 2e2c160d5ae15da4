"""core.lm: the batched Levenberg-Marquardt solves Rosenbrock-like problems, and each caller's
schedule gives exactly the iterates of the loop it replaces (written out here as the oracle)."""

import numpy as np
import pytest
from scipy.sparse import csr_matrix

from workbench.core.lm import Schedule, inv3, jacobi_scaled_step, levenberg_marquardt, marquardt_step_3x3


class Rosenbrock:
    """B independent problems r = (10 (y - x^2), 1 - x): minimum (1, 1), cost 0."""

    damped_step = staticmethod(jacobi_scaled_step)

    def __init__(self):
        self.trials = []

    @staticmethod
    def residuals(p):
        return np.stack([10 * (p[:, 1] - p[:, 0] ** 2), 1 - p[:, 0]], axis=1)

    def evaluate(self, p, idx):
        self.trials.append(p.copy())
        r = self.residuals(p)
        return np.sum(r * r, axis=1), (r,)

    def linearize(self, p, idx, aux):
        J = np.zeros((len(p), 2, 2))
        J[:, 0, 0], J[:, 0, 1], J[:, 1, 0] = -20 * p[:, 0], 10.0, -1.0
        return np.einsum("nki,nkj->nij", J, J), np.einsum("nki,nk->ni", J, aux[0])


def test_solves_a_batch_of_rosenbrock_problems_from_different_starts():
    x0 = np.array([[-1.2, 1.0], [2.0, -1.0], [0.0, 0.0], [1.0, 1.0]])
    s = Schedule(lam0=1e-3, up=10.0, cost_rtol=None, step_rtol=1e-14, step_atol=1e-14, max_iter=500)
    sol = levenberg_marquardt(Rosenbrock(), x0, s)
    assert np.abs(sol.x - 1.0).max() < 1e-10
    assert sol.cost.max() < 1e-20
    assert sol.nit[3] <= 2  # starting at the optimum stops at once


def test_inactive_problems_keep_their_start():
    x0 = np.array([[-1.2, 1.0], [2.0, -1.0]])
    sol = levenberg_marquardt(Rosenbrock(), x0, Schedule(lam0=1e-3, up=10.0, max_iter=100), active=np.array([True, False]))
    assert np.array_equal(sol.x[1], x0[1]) and sol.nit[1] == 0
    assert np.abs(sol.x[0] - 1).max() < 1e-6


def test_max_iter_counts_linearizations_or_trials():
    x0 = np.array([[-1.2, 1.0]])
    for count in (True, False):
        sol = levenberg_marquardt(Rosenbrock(), x0, Schedule(lam0=1e-3, up=10.0, max_iter=3, count_linearizations=count))
        assert sol.nit[0] == 3


# ---------------------------------------------------------------- the bundle adjustment's old loop
def _old_dense_lm(fun, jac, x0, max_iter=200, tol=1e-10, lam0=1e-7):
    x = np.array(x0, dtype=np.float64)
    r = fun(x)
    cost = float(r @ r)
    lam, nit, trials = lam0, 0, [x.copy()]
    for nit in range(1, max_iter + 1):
        J = jac(x)
        A = (J.T @ J).toarray()
        g = J.T @ r
        D = 1.0 / np.sqrt(np.maximum(np.diag(A), 1e-300))
        As, gs = A * D[:, None] * D[None, :], g * D
        while True:
            step = -D * np.linalg.solve(As + lam * np.eye(len(x)), gs)
            r_new = fun(x + step)
            trials.append(x + step)
            cost_new = float(r_new @ r_new)
            if np.isfinite(cost_new) and cost_new <= cost:
                break
            lam *= 4.0
            if lam > 1e16:
                return x, r, nit, trials
        x, r = x + step, r_new
        done = cost - cost_new <= tol * cost or np.linalg.norm(step) <= tol * (np.linalg.norm(x) + tol)
        cost, lam = cost_new, max(lam / 10.0, 1e-12)
        if done:
            break
    return x, r, nit, trials


class _Dense:
    damped_step = staticmethod(jacobi_scaled_step)

    def __init__(self, fun, jac):
        self.fun, self.jac, self.trials = fun, jac, []

    def evaluate(self, x, idx):
        self.trials.append(x[0].copy())
        r = self.fun(x[0])
        return np.array([float(r @ r)]), (r[None],)

    def linearize(self, x, idx, aux):
        J = self.jac(x[0])
        return (J.T @ J).toarray()[None], (J.T @ aux[0][0])[None]


@pytest.mark.parametrize("start", [[-1.2, 1.0, 0.5, 3.0], [3.0, -2.0, 1.0, 1.0]])
def test_the_adjustment_schedule_reproduces_the_old_iterates_exactly(start):
    # a chained Rosenbrock (4 unknowns, 6 residuals) with a sparse Jacobian, like the adjustment's
    def fun(x):
        return np.concatenate([10 * (x[1:] - x[:-1] ** 2), 1 - x[:-1]])

    def jac(x):
        n = len(x)
        J = np.zeros((2 * (n - 1), n))
        for i in range(n - 1):
            J[i, i], J[i, i + 1] = -20 * x[i], 10.0
            J[n - 1 + i, i] = -1.0
        return csr_matrix(J)

    x_old, r_old, nit_old, trials_old = _old_dense_lm(fun, jac, start)
    from workbench.calib.refine import SCHEDULE
    from dataclasses import replace

    prob = _Dense(fun, jac)
    s = replace(SCHEDULE, cost_rtol=1e-10, step_rtol=1e-10, step_atol=1e-10, max_iter=200, count_linearizations=True)
    sol = levenberg_marquardt(prob, np.array([start], dtype=float), s)
    assert np.array_equal(sol.x[0], x_old) and np.array_equal(sol.aux[0][0], r_old) and sol.nit[0] == nit_old
    assert len(prob.trials) == len(trials_old) and all(np.array_equal(a, b) for a, b in zip(prob.trials, trials_old))


# ---------------------------------------------------------------- the triangulation's old loop
def _old_batched_lm(evaluate, X0, active, max_iter=50, tol=1e-12):
    X = np.array(X0, dtype=np.float64)
    N = len(X)
    lam = np.full(N, 1e-6)
    cost, H, g = evaluate(X, np.arange(N))
    for _ in range(max_iter):
        if not active.any():
            break
        idx = np.flatnonzero(active)
        Hd = H[idx] + lam[idx, None, None] * np.einsum("nii->ni", H[idx])[:, :, None] * np.eye(3)
        step = -np.einsum("nij,nj->ni", inv3(Hd), g[idx])
        Xt = X[idx] + step
        ct, Ht, gt = evaluate(Xt, idx)
        better = ct <= cost[idx] * (1 + 1e-12) + 1e-300
        acc = idx[better]
        X[acc], cost[acc], H[acc], g[acc] = Xt[better], ct[better], Ht[better], gt[better]
        lam[acc] = np.maximum(lam[acc] / 10, 1e-12)
        lam[idx[~better]] *= 10
        small = np.linalg.norm(step, axis=1) <= tol * (1 + np.linalg.norm(X[idx], axis=1))
        active[idx[small | (lam[idx] > 1e12)]] = False
    return X, H


def test_the_triangulation_schedule_reproduces_the_old_iterates_exactly():
    # 200 3-unknown problems: r = (10 (y - x^2), 1 - x, z^2 - 2, 0.1 (x + y + z))
    def evaluate(P, idx):
        x, y, z = P.T
        r = np.stack([10 * (y - x**2), 1 - x, z**2 - 2, 0.1 * (x + y + z)], axis=1)
        J = np.zeros((len(P), 4, 3))
        J[:, 0, 0], J[:, 0, 1], J[:, 1, 0], J[:, 2, 2] = -20 * x, 10, -1, 2 * z
        J[:, 3] = 0.1
        return np.sum(r * r, axis=1), np.einsum("nki,nkj->nij", J, J), np.einsum("nki,nk->ni", J, r)

    class Points:
        damped_step = staticmethod(marquardt_step_3x3)

        def evaluate(self, P, idx):
            c, H, g = evaluate(P, idx)
            return c, (H, g)

        def linearize(self, P, idx, aux):
            return aux

    X0 = np.random.default_rng(0).uniform(-3, 3, (200, 3))
    active = np.ones(200, bool)
    active[::17] = False
    X_old, H_old = _old_batched_lm(evaluate, X0, active.copy())
    from workbench.reconstruct.triangulate import SCHEDULE
    from dataclasses import replace

    sol = levenberg_marquardt(Points(), X0, replace(SCHEDULE, step_rtol=1e-12, max_iter=50), active)
    assert np.array_equal(sol.x, X_old) and np.array_equal(sol.aux[0], H_old)


def test_inv3_and_the_damped_steps():
    A = np.random.default_rng(1).normal(size=(20, 3, 3))
    A = A @ A.transpose(0, 2, 1) + np.eye(3)
    np.testing.assert_allclose(inv3(A), np.linalg.inv(A), rtol=1e-10, atol=1e-12)
    g = np.random.default_rng(2).normal(size=(20, 3))
    lam = np.full(20, 0.3)
    a = marquardt_step_3x3(A, g, lam)
    b = jacobi_scaled_step(A, g, lam)  # the same system, solved in scaled unknowns
    np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12)
    assert not np.isfinite(jacobi_scaled_step(np.zeros((1, 3, 3)), np.ones((1, 3)), np.zeros(1))).all()
