"""Property tests (hypothesis, small example counts) that complement the owners' example tests:
RBF affine precision for every kernel under random affine maps, RBF rotation equivariance;
triangulation equivariance under random rigid motions and scales with noisy, distorted views;
Waters muscles move nothing outside their zone or at zero activation; a spring network at rest
stays at rest wherever it is pinned.
"""

from __future__ import annotations

import dataclasses


import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from workbench.core.camera import Camera
from workbench.core.mesh import edge_lengths, edges
from workbench.synth.three_views import head_points, observe, three_cameras
from workbench.expression.muscles import (
    expression_displacement,
    linear_muscle_displacement,
    sphincter_displacement,
)
from workbench.expression.springs import SpringOptions, relax
from workbench.core.rbf import KERNELS, rbf_fit
from workbench.generic.model import LinearMuscle, Sphincter
from workbench.reconstruct.triangulate import triangulate

FAST = settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
seeds = st.integers(0, 2**31 - 1)


def _rotation(seed: int) -> np.ndarray:
    return Rotation.random(random_state=seed).as_matrix()


# ---------------------------------------------------------------------------- RBF (Eq. 2-5)
def _centres(rng, n, d, spread=60.0):
    return rng.uniform(-spread, spread, size=(n, d))


@FAST
@given(seed=seeds, n=st.integers(5, 40), d=st.sampled_from([2, 3]), kernel=st.sampled_from(sorted(KERNELS)),
       smoothing=st.sampled_from([0.0, 3.0]))
def test_rbf_reproduces_any_affine_map_exactly(seed, n, d, kernel, smoothing):
    """Affine precision: targets that are an affine image of the centres give that affine map
    everywhere (any kernel, with or without smoothing), with zero kernel weights."""
    rng = np.random.default_rng(seed)
    P = _centres(rng, n, d)
    A = np.eye(d) + rng.normal(scale=0.3, size=(d, d))
    b = rng.normal(scale=50.0, size=d)
    f = rbf_fit(P, P @ A.T + b, kernel, smoothing=smoothing)
    X = _centres(rng, 50, d, spread=90.0)
    scale = 1e-7 * max(1.0, f.cond) ** 0.5 * (1 + np.abs(X @ A.T + b).max())
    np.testing.assert_allclose(f(X), X @ A.T + b, rtol=0, atol=scale)


@FAST
@given(seed=seeds, n=st.integers(5, 30), kernel=st.sampled_from(["linear", "cubic", "thin_plate"]))
def test_rbf_interpolates_and_is_rotation_equivariant(seed, n, kernel):
    """f interpolates its centres, and the fit to rotated data is the rotated fit (radial kernels
    and an affine term only see distances and affine structure)."""
    rng = np.random.default_rng(seed)
    P = _centres(rng, n, 3)
    Q = P + rng.normal(scale=5.0, size=P.shape)
    f = rbf_fit(P, Q, kernel)
    tol = 1e-8 * max(1.0, f.cond) * (1 + np.abs(Q).max())
    np.testing.assert_allclose(f(P), Q, rtol=0, atol=tol)
    R, t = _rotation(seed), rng.normal(scale=100.0, size=3)
    g = rbf_fit(P @ R.T + t, Q @ R.T + t, kernel, epsilon=f.epsilon)
    X = _centres(rng, 30, 3, spread=80.0)
    np.testing.assert_allclose(g(X @ R.T + t), f(X) @ R.T + t, rtol=0, atol=tol)


# ---------------------------------------------------------------------------- triangulation
def _moved(cam: Camera, Rw: np.ndarray, tw: np.ndarray, s: float) -> Camera:
    """The camera after the world moves by X' = s Rw X + tw (its images unchanged)."""
    R = cam.R @ Rw.T
    return Camera(cam.name, cam.width, cam.height, cam.K, R, s * cam.t - R @ tw, cam.dist, cam.model)


@FAST
@given(seed=seeds, scale=st.floats(0.05, 20.0), noise=st.floats(0.0, 1.0), n=st.integers(3, 30))
def test_triangulation_is_equivariant_under_similarity(seed, scale, noise, n):
    """Moving the world (and the cameras with it) by X' = s R X + t moves the triangulated points
    the same way, noise and distortion included; per-point sigma scales by s."""
    cams = three_cameras()
    X = head_points(n, seed=seed % 1000)
    obs = observe(cams, X, noise_px=noise, seed=seed % 997)
    base = triangulate(cams, obs, outlier_px=None)
    Rw, tw = _rotation(seed), np.random.default_rng(seed).normal(scale=500.0, size=3)
    moved = triangulate([_moved(c, Rw, tw, scale) for c in cams], obs, outlier_px=None)
    np.testing.assert_allclose(moved.X, scale * base.X @ Rw.T + tw, rtol=0, atol=1e-6 * max(1.0, scale) * 1000)
    ok = np.isfinite(base.sigma_mm) & (base.sigma_mm > 1e-9)
    np.testing.assert_allclose(moved.sigma_mm[ok], scale * base.sigma_mm[ok], rtol=1e-4)


# ---------------------------------------------------------------------------- muscles (Eq. 7-11)
# the card's own muscle types, under the short names these tests use
Linear, Ring = LinearMuscle, Sphincter


def _linear(rng) -> Linear:
    V1 = rng.normal(scale=50.0, size=3)
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    rs = rng.uniform(5.0, 40.0)
    return Linear("m", V1, V1 + axis * rng.uniform(5, 50), float(rng.uniform(10.0, 170.0)), float(rs),
                  float(rs + rng.uniform(1.0, 30.0)))


@FAST
@given(seed=seeds, K=st.floats(-20.0, 20.0), form=st.sampled_from(["paper", "waters"]))
def test_linear_muscle_moves_nothing_outside_its_zone(seed, K, form):
    rng = np.random.default_rng(seed)
    m = _linear(rng)
    P = m.attachment + rng.normal(scale=m.rf_mm, size=(400, 3))
    d = P - m.attachment
    D = np.linalg.norm(d, axis=1)
    axis = (m.insertion - m.attachment) / np.linalg.norm(m.insertion - m.attachment)
    mu = np.degrees(np.arccos(np.clip(d @ axis / D, -1, 1)))
    outside = (D > m.rf_mm) | (mu >= m.zone_deg / 2)
    dV = linear_muscle_displacement(P, m, K, form)
    assert np.all(dV[outside] == 0.0)
    assert np.all(np.isfinite(dV))
    np.testing.assert_array_equal(linear_muscle_displacement(P, m, 0.0, form), 0.0)


@FAST
@given(seed=seeds, K=st.floats(-1.0, 1.0), depth=st.one_of(st.none(), st.floats(1.0, 20.0)))
def test_sphincter_moves_nothing_outside_its_ellipse_and_slab(seed, K, depth):
    rng = np.random.default_rng(seed)
    axes = _rotation(seed)
    lM, lm = sorted(rng.uniform(5.0, 40.0, size=2), reverse=True)
    ring = Ring("o", rng.normal(scale=30.0, size=3), axes, (float(lM), float(lm)))
    P = ring.center + rng.normal(scale=lM, size=(400, 3))
    q = (P - ring.center) @ axes.T
    slab = min(lM, lm) if depth is None else depth
    outside = ((q[:, 0] / lM) ** 2 + (q[:, 1] / lm) ** 2 >= 1) | (np.abs(q[:, 2]) >= slab)
    dV = sphincter_displacement(P, ring, K, depth)
    assert np.all(dV[outside] == 0.0)
    np.testing.assert_allclose(dV @ axes[2], 0.0, atol=1e-9)  # in-plane pull only
    np.testing.assert_array_equal(sphincter_displacement(P, ring, 0.0, depth), 0.0)


@FAST
@given(seed=seeds)
def test_expression_at_zero_activation_and_fixed_vertices_do_not_move(seed):
    rng = np.random.default_rng(seed)
    muscles = [dataclasses.replace(_linear(rng), name=f"m{i}") for i in range(3)]
    V = muscles[0].attachment + rng.normal(scale=30.0, size=(300, 3))
    zero = expression_displacement(V, muscles, {m.name: 0.0 for m in muscles})
    np.testing.assert_array_equal(zero, 0.0)
    movable = rng.random(len(V)) < 0.5
    dV = expression_displacement(V, muscles, {m.name: 5.0 for m in muscles}, movable=movable)
    np.testing.assert_array_equal(dV[~movable], 0.0)


# ---------------------------------------------------------------------------- springs (Eq. 12-13)
def _sheet(rng, n):
    u, v = np.meshgrid(np.arange(n, dtype=float), np.arange(n, dtype=float), indexing="ij")
    X = np.stack([u.ravel(), v.ravel(), np.zeros(n * n)], 1) * 5.0
    X += rng.normal(scale=1.0, size=X.shape)
    idx = np.arange(n * n).reshape(n, n)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    F = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    R = _rotation(int(rng.integers(1 << 30)))
    return X @ R.T + rng.normal(scale=100.0, size=3), F


@FAST
@given(seed=seeds, n=st.integers(3, 10), stiffness=st.floats(1.0, 100.0), damping=st.floats(0.01, 0.5),
       pinned_frac=st.floats(0.0, 0.9), tension_only=st.booleans())
def test_spring_network_at_rest_stays_at_rest(seed, n, stiffness, damping, pinned_frac, tension_only):
    rng = np.random.default_rng(seed)
    X, F = _sheet(rng, n)
    E = edges(F)
    pinned = rng.random(len(X)) < pinned_frac
    res = relax(X, E, edge_lengths(X, E), pinned,
                SpringOptions(stiffness=stiffness, damping=damping, tension_only=tension_only, ke_tol=1e-6, max_steps=5000))
    assert res.converged
    np.testing.assert_allclose(res.X, X, rtol=0, atol=1e-9)
