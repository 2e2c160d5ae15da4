"""core.similarity: Umeyama recovers a known similarity, honours weights, and rejects degenerate input."""

import numpy as np
import pytest

from workbench.core.errors import FieldError
from workbench.core.similarity import Similarity, umeyama


def _random_similarity(rng, d=3):
    Q, _ = np.linalg.qr(rng.normal(size=(d, d)))
    if np.linalg.det(Q) < 0:
        Q[:, 0] *= -1
    return Similarity(float(rng.uniform(0.3, 4.0)), Q, rng.normal(size=d) * 40)


@pytest.mark.parametrize("seed", range(5))
def test_recovers_a_noise_free_similarity_to_1e10(seed):
    rng = np.random.default_rng(seed)
    truth = _random_similarity(rng)
    X = rng.normal(size=(20, 3)) * 30
    S = umeyama(X, truth(X))
    assert abs(S.scale - truth.scale) < 1e-10 * truth.scale
    assert np.abs(S.R - truth.R).max() < 1e-10
    assert np.abs(S.t - truth.t).max() < 1e-10 * 100
    assert np.abs(S(X) - truth(X)).max() < 1e-10 * 100
    assert np.linalg.det(S.R) == pytest.approx(1.0, abs=1e-12)


def test_rigid_keeps_unit_scale_and_inverse_undoes():
    rng = np.random.default_rng(7)
    X = rng.normal(size=(10, 3))
    truth = _random_similarity(rng)
    S = umeyama(X, truth(X), with_scale=False)
    assert S.scale == 1.0
    T = umeyama(X, truth(X))
    assert np.abs(T.inverse()(T(X)) - X).max() < 1e-12


def test_reflection_is_not_returned():
    X = np.random.default_rng(3).normal(size=(8, 3))
    Y = X * np.array([1.0, 1.0, -1.0])  # a mirror image: the best rotation has det +1
    assert np.linalg.det(umeyama(X, Y).R) == pytest.approx(1.0)


def test_weights_pull_towards_the_heavy_points():
    rng = np.random.default_rng(4)
    X = rng.normal(size=(10, 3)) * 10
    Y = X.copy()
    Y[0] += 50.0  # one outlier
    w = np.ones(10)
    w[0] = 1e-9
    assert np.abs(umeyama(X, Y, w)(X[1:]) - Y[1:]).max() < 1e-3


@pytest.mark.parametrize("case, field", [("collinear", "points"), ("nan", "points"), ("shape", "points"), ("weights", "weights")])
def test_bad_input_raises_field_error(case, field):
    X = np.random.default_rng(5).normal(size=(10, 3))
    Y, w = X.copy(), None
    if case == "collinear":
        X = np.outer(np.arange(10.0), [1, 2, 3])
        Y = X + 1
    elif case == "nan":
        Y[3, 0] = np.nan
    elif case == "shape":
        Y = Y[:5]
    else:
        w = -np.ones(10)
    with pytest.raises(FieldError) as e:
        umeyama(X, Y, w)
    assert isinstance(e.value, ValueError) and e.value.field == field
