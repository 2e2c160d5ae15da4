"""The spring relaxation as implemented (batched, fold test limited by the margin bound) against a
straightforward one on the shipped generic head: the same positions and step counts.

The reference below is the plain form of Eq. (12)-(13) with fold-free steps: the spring vectors
gathered per edge, the forces summed by a sparse incidence, and every watched triangle tested
after every step, the halving re-testing every triangle at a vertex it moved back. Tolerance:
1e-9 mm on the positions (the implementation is meant to agree to the last bit; 1e-9 mm leaves
room only for rounding), steps equal.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from workbench.core.mesh import flipped
from workbench.expression.fold_free import turn_margin
from workbench.expression.pose import ExpressionRig
from workbench.expression.presets import Expression, load_presets
from workbench.expression.springs import SpringOptions, max_stable_dt, relax, relax_many

TOL_MM = 1e-9


def reference_relax(X0, E, rest, pinned, o: SpringOptions, F, N0):
    """(X, steps): Eq. (12)-(13), semi-implicit Euler, every watched triangle tested every step."""
    X = np.array(X0, dtype=np.float64)
    free = ~pinned
    fidx = np.flatnonzero(free)
    dt = o.safety * max_stable_dt(E, len(X), o.stiffness, o.mass, o.damping, free)
    active = free[E[:, 0]] | free[E[:, 1]]
    Ea, la = E[active], rest[active]
    row = np.full(len(X), -1)
    row[fidx] = np.arange(fidx.size)
    r0, r1 = row[Ea[:, 0]], row[Ea[:, 1]]
    cols = np.arange(len(Ea))
    B = sp.csr_matrix((np.r_[np.ones((r0 >= 0).sum()), -np.ones((r1 >= 0).sum())],
                       (np.r_[r0[r0 >= 0], r1[r1 >= 0]], np.r_[cols[r0 >= 0], cols[r1 >= 0]])), shape=(fidx.size, len(Ea)))
    w = free[F].any(axis=1)
    Fw, Nw = F[w], N0[w]
    keep = ~flipped(Nw, X, Fw)
    Fw, Nw = Fw[keep], Nw[keep]
    v = np.zeros((fidx.size, 3))
    for steps in range(1, o.max_steps + 1):
        r = X[Ea[:, 0]] - X[Ea[:, 1]]
        L = np.sqrt(np.einsum("ij,ij->i", r, r))
        with np.errstate(invalid="ignore", divide="ignore"):
            k = np.where(L > 0, (L - la) / L, 0.0)
        if o.tension_only:
            k = np.maximum(k, 0.0)
        v *= 1.0 - dt * o.damping / o.mass
        v -= dt * o.stiffness / o.mass * (B @ (k[:, None] * r))
        step = dt * v
        prev = X[fidx].copy()
        X[fidx] += step
        frac = np.ones(fidx.size)
        bad = flipped(Nw, X, Fw)
        while bad.any():
            hit = np.zeros(len(X), bool)
            hit[Fw[bad].ravel()] = True
            loc = np.flatnonzero(hit[fidx])
            frac[loc] = np.where(frac[loc] > 0.5 ** 8, 0.5 * frac[loc], 0.0)
            X[fidx[loc]] = prev[loc] + frac[loc, None] * step[loc]
            bad = flipped(Nw, X, Fw)
        v *= frac[:, None]
        if 0.5 * o.mass * np.einsum("ij,ij->", v, v) / fidx.size < o.ke_tol:
            break
    return X, steps


@pytest.fixture(scope="module")
def rig(generic_model):
    return ExpressionRig(generic_model)


def _shapes(rig, names):
    """Driven positions and held vertices of the presets ``names`` (and ``jaw20``) as the rig relaxes them."""
    lib = load_presets()
    out = []
    for n in names:
        X, dM, _ = rig.driven(Expression("jaw20", {}, 20.0) if n == "jaw20" else lib[n])
        near = rig.near_stretched(rig.V + dM) if dM.any() else None
        out.append((X, rig.pinned(X, dM, near)))
    return out


def test_relaxation_matches_the_straightforward_one(rig):
    opts = rig.springs.model_copy(update={"max_steps": 120})
    F, N0 = rig.network.F, rig.network.N0
    for X0, pinned in _shapes(rig, ["jaw20", "smile"]):
        Xr, steps = reference_relax(X0, rig.E, rig.rest, pinned, opts, F, N0)
        res = relax(X0, rig.E, rig.rest, pinned, opts, F, N0)
        assert res.steps == steps
        assert np.abs(res.X - Xr).max() <= TOL_MM
        assert np.abs(res.X - X0).max() > 0.1  # it did relax something


def test_batched_relaxations_are_the_single_ones(rig):
    opts = rig.springs.model_copy(update={"max_steps": 150})
    shapes = _shapes(rig, ["jaw20", "pucker", "anger"])
    batch = relax_many(rig.network, [s[0] for s in shapes], [s[1] for s in shapes], opts)
    for (X0, pinned), b in zip(shapes, batch):
        one = relax_many(rig.network, [X0], [pinned], opts)[0]
        assert (b.steps, b.converged, b.dt) == (one.steps, one.converged, one.dt)
        assert np.abs(b.X - one.X).max() <= TOL_MM


def test_batch_stops_each_relaxation_by_its_own_rule(rig):
    shapes = _shapes(rig, ["jaw20", "smile"])
    res = relax_many(rig.network, [s[0] for s in shapes], [s[1] for s in shapes], rig.springs)
    assert all(r.converged for r in res) and res[0].steps != res[1].steps
    for (X0, pinned), r in zip(shapes, res):
        np.testing.assert_array_equal(r.X[pinned], X0[pinned])


def test_turn_margin_is_a_true_bound():
    # random moves of every corner by less than the margin never turn a triangle over
    rng = np.random.default_rng(3)
    V = rng.normal(size=(3, 3000))
    F = np.arange(3000).reshape(-1, 3)
    P = V.T
    N = np.cross(P[F[:, 1]] - P[F[:, 0]], P[F[:, 2]] - P[F[:, 0]])
    D = turn_margin(V, F, N.T.copy())
    assert np.all(D > 0)
    for _ in range(20):
        d = rng.normal(size=(3, 3000))
        d *= 0.999 * D[np.arange(3000) // 3] / np.linalg.norm(d, axis=0)
        assert not flipped(N, (V + d).T, F).any()
