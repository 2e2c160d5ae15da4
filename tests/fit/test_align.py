"""Umeyama similarity alignment."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from workbench.core.similarity import umeyama


def test_recovers_a_known_similarity():
    rng = np.random.default_rng(1)
    X = rng.normal(size=(30, 3)) * 40
    R = Rotation.from_rotvec([0.5, -1.2, 2.0]).as_matrix()
    Y = 1.37 * X @ R.T + [10.0, -4.0, 33.0]
    S = umeyama(X, Y)
    assert S.scale == pytest.approx(1.37, rel=1e-12)
    np.testing.assert_allclose(S.R, R, atol=1e-12)
    np.testing.assert_allclose(S(X), Y, atol=1e-10)
    np.testing.assert_allclose(S.inverse()(Y), X, atol=1e-10)


def test_never_returns_a_reflection():
    rng = np.random.default_rng(2)
    X = rng.normal(size=(20, 3))
    Y = X * [1, 1, -1]  # a mirror image: best proper rotation, not the reflection
    S = umeyama(X, Y)
    assert np.linalg.det(S.R) == pytest.approx(1.0)


def test_weights_prefer_trusted_points():
    rng = np.random.default_rng(3)
    X = rng.normal(size=(20, 3)) * 30
    Y = X.copy()
    Y[0] += 40.0  # one outlier
    w = np.ones(20)
    w[0] = 1e-6
    assert np.abs(umeyama(X, Y, w)(X[1:]) - Y[1:]).max() < 1e-3
    assert np.abs(umeyama(X, Y)(X[1:]) - Y[1:]).max() > 1.0


def test_rigid_mode_keeps_unit_scale():
    X = np.random.default_rng(4).normal(size=(10, 3))
    assert umeyama(X, 2 * X, with_scale=False).scale == 1.0


@pytest.mark.parametrize("case", ["collinear", "nan", "shape"])
def test_degenerate_input_raises(case):
    X = np.random.default_rng(5).normal(size=(10, 3))
    Y = X.copy()
    if case == "collinear":
        X = np.outer(np.arange(10.0), [1, 2, 3])
        Y = X + 1
    elif case == "nan":
        Y[3, 0] = np.nan
    else:
        Y = Y[:5]
    with pytest.raises(ValueError):
        umeyama(X, Y)


from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 100_000), scale=st.floats(0.2, 5.0), d=st.sampled_from([2, 3]))
def test_property_recovers_random_similarities(seed, scale, d):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(12, d)) * 30
    Q, _ = np.linalg.qr(rng.normal(size=(d, d)))
    if np.linalg.det(Q) < 0:
        Q[:, 0] *= -1
    t = rng.normal(size=d) * 50
    S = umeyama(X, scale * X @ Q.T + t)
    assert S.scale == pytest.approx(scale, rel=1e-9)
    np.testing.assert_allclose(S.R, Q, atol=1e-9)
    np.testing.assert_allclose(S.t, t, atol=1e-7)
