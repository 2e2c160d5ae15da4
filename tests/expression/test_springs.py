"""Mass-spring relaxation Eq. (12)-(13) and the jaw rotation: rest, equilibrium, the enforced stability bound."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from workbench.generic.jaw import jaw_axis_direction, jaw_displacement, rotate_about_axis
from workbench.core.mesh import edge_lengths, edges, flipped
from workbench.expression.springs import SpringOptions, max_stable_dt, relax, spring_forces

C, M, G = 10.0, 1e-3, 0.05


def opts(**kw) -> SpringOptions:
    """These tests' relaxation: c, m, gamma = C, M, G, every spring active, run to 1e-6 kinetic energy."""
    return SpringOptions(**({"stiffness": C, "mass": M, "damping": G, "ke_tol": 1e-6, "max_steps": 5000, "tension_only": False} | kw))


def chain(n=52, spacing=10.0):
    X = np.zeros((n, 3))
    X[:, 0] = np.arange(n) * spacing
    E = np.stack([np.arange(n - 1), np.arange(1, n)], 1)
    pinned = np.zeros(n, bool)
    pinned[[0, -1]] = True
    return X, E, np.full(n - 1, spacing), pinned


def grid(n=12):
    u, v = np.meshgrid(np.arange(n, dtype=float), np.arange(n, dtype=float), indexing="ij")
    X = np.stack([u.ravel() * 5, v.ravel() * 5, np.sin(u.ravel() / 3) * 4], 1)
    idx = np.arange(n * n).reshape(n, n)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    F = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    return X, F


def test_edges_are_unique_and_forces_match_eq13():
    X, F = grid(5)
    E = edges(F)
    assert len(E) == len({tuple(sorted(e)) for e in E.tolist()}) == 3 * 16 + 2 * 4
    rest = edge_lengths(X, E) * 0.9
    g = spring_forces(X, E, rest, C)
    i = 6
    expect = np.zeros(3)
    for (a, b), l0 in zip(E, rest):
        if i in (a, b):
            r = X[i] - X[b if a == i else a]
            expect += C * (np.linalg.norm(r) - l0) / np.linalg.norm(r) * r
    np.testing.assert_allclose(g[i], expect, atol=1e-12)
    np.testing.assert_allclose(g.sum(0), 0.0, atol=1e-9)  # internal forces balance


def test_springs_at_rest_stay_at_rest():
    X, F = grid()
    E = edges(F)
    pinned = np.zeros(len(X), bool)
    pinned[:12] = True
    res = relax(X, E, edge_lengths(X, E), pinned, opts(stiffness=C, mass=M, damping=G))
    assert res.converged and res.steps == 1
    np.testing.assert_allclose(res.X, X, rtol=0, atol=1e-12)


def test_relaxation_reaches_the_equilibrium():
    # three masses in a line under tension, the middle one displaced: it returns to the midpoint
    X = np.array([[0.0, 0, 0], [3.0, 2.0, 0], [10.0, 0, 0]])
    E = np.array([[0, 1], [1, 2]])
    res = relax(X, E, np.array([4.0, 4.0]), np.array([True, False, True]), opts(stiffness=C, mass=M, damping=G, ke_tol=1e-14, max_steps=20000))
    assert res.converged
    np.testing.assert_allclose(res.X[1], [5.0, 0, 0], atol=1e-4)
    np.testing.assert_array_equal(res.X[[0, 2]], X[[0, 2]])


@pytest.mark.parametrize("damping", [0.02, 0.05, 0.3])
def test_stability_bound_is_sharp(damping):
    X, E, rest, pinned = chain()
    X0 = X.copy()
    X0[1:-1, 0] += np.random.default_rng(0).normal(0, 0.5, len(X) - 2)
    bound = max_stable_dt(E, len(X), C, M, damping, ~pinned)
    assert bound == pytest.approx((np.sqrt((damping / M) ** 2 + 16 * C / M) - damping / M) / (4 * C / M))
    above = relax(X0, E, rest, pinned, opts(stiffness=C, mass=M, damping=damping, dt=1.02 * bound, ke_tol=0, max_steps=3000, on_unstable="ignore"))
    assert not above.converged and np.abs(above.X - X).max() > 5.0  # blew up from 0.5 mm
    below = relax(X0, E, rest, pinned, opts(stiffness=C, mass=M, damping=damping, dt=0.98 * bound, ke_tol=0, max_steps=3000))
    assert np.abs(below.X - X).max() < 0.05  # settled from 0.5 mm


def test_dt_beyond_bound_is_an_error_or_clamped():
    X, E, rest, pinned = chain(10)
    bound = max_stable_dt(E, len(X), C, M, G, ~pinned)
    with pytest.raises(ValueError, match="stability bound"):
        relax(X, E, rest, pinned, opts(stiffness=C, mass=M, damping=G, dt=1.5 * bound))
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        res = relax(X, E, rest, pinned, opts(stiffness=C, mass=M, damping=G, dt=1.5 * bound, on_unstable="clamp", safety=0.8))
    assert any("stability bound" in str(x.message) for x in w)
    assert res.dt == pytest.approx(0.8 * bound)


def test_jaw_rotation_by_weighted_angle():
    axis = np.array([[60.0, 0, 0], [-60.0, 0, 0]])  # given right-to-left: oriented to +x anyway
    o, k = jaw_axis_direction(axis)
    np.testing.assert_allclose(k, [1, 0, 0])
    V = np.array([[0.0, -60, 80], [0.0, -60, 80], [0.0, -60, 80], [10.0, 30, 0]])
    w = np.array([1.0, 0.5, 0.0, 1.0])
    X = V + jaw_displacement(V, w, axis, 20.0)
    assert X[0, 1] < V[0, 1] - 20  # the chin goes down: the mouth opens
    for i, frac in [(0, 1.0), (1, 0.5)]:
        np.testing.assert_allclose(X[i], rotate_about_axis(V[i:i + 1], o, k, np.deg2rad(20 * frac))[0])
        assert np.linalg.norm(X[i] - o) == pytest.approx(np.linalg.norm(V[i] - o))  # stays on the arc
        cosang = (X[i, 1:] @ V[i, 1:]) / (np.linalg.norm(X[i, 1:]) * np.linalg.norm(V[i, 1:]))
        assert np.degrees(np.arccos(cosang)) == pytest.approx(20 * frac)
    np.testing.assert_array_equal(X[2], V[2])
    assert X[3, 0] == pytest.approx(10.0)  # no motion along the axis
    np.testing.assert_array_equal(jaw_displacement(V, w, axis, 0.0), 0.0)


def test_fold_guard_unfolds_and_leaves_good_fields_alone():
    from workbench.expression.guard import fold_guard

    X, F = grid(20)
    n0 = np.cross(X[F[:, 1]] - X[F[:, 0]], X[F[:, 2]] - X[F[:, 0]])
    smooth = np.zeros_like(X)
    smooth[:, 2] = 0.1 * X[:, 0]  # a gentle tilt folds nothing
    Xg, s, rem = fold_guard(X, F, X, smooth)
    np.testing.assert_array_equal(Xg, X + smooth)
    assert rem == 0 and np.all(s == 1)
    fold = np.zeros_like(X)
    centre = np.argmin(np.linalg.norm(X[:, :2] - [47.5, 47.5], axis=1))
    fold[centre, 0] = 12.0  # drags one vertex across its neighbours
    assert flipped(n0, X + fold, F).any()
    Xg, s, rem = fold_guard(X, F, X, fold)
    assert rem == 0 and not flipped(n0, Xg, F).any()
    assert 0 < s[centre] < 1 and Xg[centre, 0] > X[centre, 0] + 1.0  # still moved, just less
    far = np.linalg.norm(X[:, :2] - X[centre, :2], axis=1) > 40
    assert np.all(s[far] == 1)


def test_sliver_hinge_keeps_a_collinear_triangle_and_the_pull():
    """A sliver 0.01 mm high riding a 10 mm pull turns over at a 0.05 mm bump: the plain guard
    cuts the pull around it, the hinged guard moves its middle with its long edge instead."""
    from workbench.expression.guard import fold_guard, sliver_hinges

    V = np.array([[0.0, 0, 0], [2.0, 0, 0], [1.0, -0.01, 0], [1.0, 1.0, 0], [1.0, -1.0, 0]])
    F = np.array([[0, 2, 1], [0, 1, 3], [0, 4, 2], [2, 4, 1]])  # a, m, b the sliver; c above, d below
    n0 = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    assert np.all(n0[:, 2] > 0)
    m, a, b, u = sliver_hinges(V, F, 0.1)
    assert m.tolist() == [2] and {a[0], b[0]} == {0, 1} and u[0] == pytest.approx(0.5)
    dX = np.tile([10.0, 0.0, 0.0], (5, 1))
    dX[2, 1] = 0.05  # the field's curvature lifts the middle past its long edge
    assert flipped(n0, V + dX, F)[0]
    X, s, rem = fold_guard(V, F, V, dX)
    assert rem == 0 and not flipped(n0, X, F).any() and s[0] < 1  # folds mended by cutting the pull
    X, s, rem = fold_guard(V, F, V, dX, hinges=(m, a, b, u))
    assert rem == 0 and not flipped(n0, X, F).any() and np.all(s == 1)
    np.testing.assert_allclose(X - V, np.tile([10.0, 0.0, 0.0], (5, 1)))  # the whole pull, the middle on its edge


def test_jaw_fold_counts_see_a_steep_weight_step():
    from workbench.generic.jaw import jaw_fold_counts

    X, F = grid(12)
    X = X[:, [2, 1, 0]] + [0.0, -60.0, 40.0]  # a sheet in front of and below the axis, facing +x
    axis = np.array([[-60.0, 0, 0], [60.0, 0, 0]])
    smooth = np.clip((X[:, 2] - 40.0) / 55.0, 0, 1)  # weight ramps over the whole sheet
    steep = (X[:, 2] > 67.0).astype(float)  # 0 -> 1 across one row of triangles
    assert jaw_fold_counts(X, F, smooth, axis, (5, 20)) == {"5": 0, "20": 0}
    c = jaw_fold_counts(X, F, steep, axis, (1, 20))
    assert c["20"] > 0


def test_relaxation_with_triangles_never_turns_one_over():
    # a free vertex pulled by a long spring through the opposite edge of its triangle
    V = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, 1.0, 0.0], [0.5, -3.0, 0.0]])
    F = np.array([[0, 1, 2]])
    E = np.array([[0, 2], [1, 2], [2, 3]])
    rest = np.linalg.norm(V[E[:, 0]] - V[E[:, 1]], axis=1)
    X0 = V.copy()
    X0[3] = [0.5, -10.0, 0.0]  # the far end is dragged away: the spring pulls vertex 2 down
    pinned = np.array([True, True, False, True])
    N0 = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    free = relax(X0, E, rest, pinned, opts(tension_only=True, max_steps=3000))
    assert free.X[2, 1] < 0  # without the triangles it crosses the edge 0-1: the triangle folds
    held = relax(X0, E, rest, pinned, opts(tension_only=True, max_steps=3000), F=F, N0=N0)
    assert 0 < held.X[2, 1] < 0.5 and held.converged  # with them it stops short of the edge
