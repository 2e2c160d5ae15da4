"""RBF with affine term (Eq. 2-5): interpolation, affine precision, equivariance, SciPy parity, errors."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import RBFInterpolator
from scipy.spatial.transform import Rotation

from workbench.core.errors import FieldError
from workbench.core.rbf import KERNELS, SCIPY_NAMES, rbf_fit


def _cloud(n=40, d=3, seed=0, spread=50.0):
    rng = np.random.default_rng(seed)
    P = rng.normal(size=(n, d)) * spread
    Q = P + rng.normal(size=(n, d)) * 4.0
    X = rng.normal(size=(500, d)) * spread * 1.2
    return P, Q, X


@pytest.mark.parametrize("kernel", sorted(KERNELS))
@pytest.mark.parametrize("d", [2, 3])
def test_interpolates_the_centres_exactly(kernel, d):
    P, Q, _ = _cloud(d=d)
    f = rbf_fit(P, Q, kernel)
    np.testing.assert_allclose(f(P), Q, rtol=0, atol=1e-9 * np.abs(Q).max())
    assert f.solver == "cholesky" and np.isfinite(f.cond) and f.cond >= 1


@pytest.mark.parametrize("kernel", sorted(KERNELS))
def test_affine_map_reproduced_at_every_point(kernel):
    P, _, X = _cloud()
    A = np.array([[1.1, 0.2, -0.1], [0.05, 0.9, 0.3], [-0.2, 0.1, 1.3]])
    b = np.array([5.0, -3.0, 12.0])
    f = rbf_fit(P, P @ A.T + b, kernel)
    np.testing.assert_allclose(f(X), X @ A.T + b, rtol=0, atol=1e-8 * 200)
    np.testing.assert_allclose(f.M, A, atol=1e-9)
    assert np.abs(f.coeffs).max() < 1e-8 * np.abs(P).max()


@pytest.mark.parametrize("kernel", ["linear", "cubic", "thin_plate", "gaussian"])
def test_rigid_motion_equivariance(kernel):
    """f fitted to (R p + t, R q + t) equals R f(x) + t at R x + t."""
    P, Q, X = _cloud()
    R = Rotation.from_rotvec([0.3, -0.7, 0.4]).as_matrix()
    t = np.array([100.0, -20.0, 7.0])
    f = rbf_fit(P, Q, kernel, epsilon=0.02 if kernel == "gaussian" else None)
    g = rbf_fit(P @ R.T + t, Q @ R.T + t, kernel, epsilon=f.epsilon)
    np.testing.assert_allclose(g(X @ R.T + t), f(X) @ R.T + t, rtol=0, atol=1e-8 * 300)


@pytest.mark.parametrize("kernel", sorted(KERNELS))
@pytest.mark.parametrize("smoothing", [0.0, 5.0])
@pytest.mark.parametrize("d", [2, 3])
def test_same_as_scipy_rbfinterpolator(kernel, smoothing, d):
    P, Q, X = _cloud(d=d, seed=3)
    f = rbf_fit(P, Q, kernel, smoothing=smoothing)
    g = RBFInterpolator(P, Q, kernel=SCIPY_NAMES[kernel], epsilon=f.epsilon, degree=1, smoothing=smoothing)
    ref = g(X)
    assert np.abs(f(X) - ref).max() <= 1e-8 * np.abs(ref).max()


def test_per_centre_weights_match_scipy_per_point_smoothing():
    P, Q, X = _cloud(seed=4)
    w = np.linspace(0.2, 3.0, len(P))
    f = rbf_fit(P, Q, "linear", smoothing=4.0, weights=w)
    g = RBFInterpolator(P, Q, kernel="linear", degree=1, smoothing=4.0 / w)
    ref = g(X)
    assert np.abs(f(X) - ref).max() <= 1e-8 * np.abs(ref).max()
    # Heavier weight -> closer to its target.
    r = np.linalg.norm(f(P) - Q, axis=1)
    assert np.median(r[w > 2]) < np.median(r[w < 1])


def test_smoothing_trades_interpolation_for_smoothness():
    P, Q, _ = _cloud(seed=5)
    exact, smooth = rbf_fit(P, Q), rbf_fit(P, Q, smoothing=50.0)
    assert np.abs(exact(P) - Q).max() < 1e-9 * 100
    assert np.abs(smooth(P) - Q).max() > 0.1
    assert np.abs(smooth.coeffs).sum() < np.abs(exact.coeffs).sum()


def test_chunking_does_not_change_the_result():
    P, Q, X = _cloud()
    f = rbf_fit(P, Q, "thin_plate")
    np.testing.assert_allclose(f(X, chunk=7), f(X, chunk=10_000), rtol=0, atol=1e-12 * np.abs(X).max() * 10)
    np.testing.assert_array_equal(f(X), f(X))  # deterministic


def test_minimal_centres_give_the_affine_map():
    P = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
    Q = P * 2 + 1
    f = rbf_fit(P, Q)
    np.testing.assert_allclose(f(np.array([[0.3, 0.3, 0.3]])), [[1.6, 1.6, 1.6]])


@pytest.mark.parametrize(
    "case, field",
    [("coplanar", "centers"), ("duplicate", "centers"), ("nan_p", "centers"), ("nan_q", "targets"),
     ("few", "centers"), ("shape", "targets"), ("kernel", "kernel"), ("weights", "weights"),
     ("smoothing", "smoothing"), ("epsilon", "epsilon")],
)
def test_degenerate_input_raises(case, field):
    P, Q, _ = _cloud(n=12)
    kw = {}
    if case == "coplanar":
        P[:, 2] = 3.0
    elif case == "duplicate":
        P[7] = P[2]
    elif case == "nan_p":
        P[4, 1] = np.nan
    elif case == "nan_q":
        Q[4, 1] = np.nan
    elif case == "few":
        P, Q = P[:3], Q[:3]
    elif case == "shape":
        Q = Q[:-1]
    elif case == "kernel":
        kw["kernel"] = "quintic"
    elif case == "weights":
        kw.update(smoothing=1.0, weights=-np.ones(len(P)))
    elif case == "smoothing":
        kw["smoothing"] = -1.0
    elif case == "epsilon":
        kw["epsilon"] = 0.0
    with pytest.raises(FieldError) as err:
        rbf_fit(P, Q, **kw)
    assert err.value.field == field


def test_ill_conditioning_is_reported():
    P, Q, _ = _cloud(seed=6)
    good = rbf_fit(P, Q, "gaussian", epsilon=0.02)
    flat = rbf_fit(P, Q, "gaussian", epsilon=1e-4)  # nearly constant kernel: ill-conditioned
    assert not good.ill_conditioned and flat.ill_conditioned
    assert flat.cond > 1e6 * good.cond


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(4, 30), d=st.sampled_from([2, 3]))
def test_property_interpolation_and_translation(seed, n, d):
    rng = np.random.default_rng(seed)
    P = rng.uniform(-100, 100, size=(n, d))
    Q = P + rng.normal(size=(n, d)) * 5
    f = rbf_fit(P, Q)
    np.testing.assert_allclose(f(P), Q, atol=1e-7 * max(1.0, f.cond))
    shift = rng.normal(size=d) * 30
    g = rbf_fit(P + shift, Q + shift)
    X = rng.uniform(-100, 100, size=(20, d))
    np.testing.assert_allclose(g(X + shift), f(X) + shift, atol=1e-7 * max(1.0, f.cond))
