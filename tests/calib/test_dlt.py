"""Normalized DLT and RQ decomposition (workbench.calib.dlt)."""

import numpy as np
import pytest
from tests.support.calib_scenes import object_points, rig
from scipy.spatial.transform import Rotation

from workbench.calib.dlt import decompose_projection, dlt_projection, normalize_points, rq3
from workbench.core.errors import FieldError


def test_dlt_recovers_camera_exactly_from_noise_free_points():
    X = object_points()
    for cam in rig("PINHOLE"):
        uv, _ = cam.project(X)
        K, R, t = decompose_projection(dlt_projection(X, uv))
        assert np.allclose(K, cam.K, atol=1e-6 * cam.K[0, 0])
        assert np.allclose(R, cam.R, atol=1e-9)
        assert np.allclose(t, cam.t, atol=1e-6)


def test_dlt_is_invariant_to_the_scale_and_sign_of_P():
    cam = rig("PINHOLE")[1]
    K1, R1, t1 = decompose_projection(cam.P)
    K2, R2, t2 = decompose_projection(-3.7 * cam.P)
    assert np.allclose(K1, K2) and np.allclose(R1, R2) and np.allclose(t1, t2)


@pytest.mark.parametrize("seed", range(20))
def test_rq_gives_positive_diagonal_and_a_proper_rotation(seed):
    rng = np.random.default_rng(seed)
    K = np.triu(rng.normal(size=(3, 3)))
    K[np.diag_indices(3)] = np.abs(K[np.diag_indices(3)]) + 0.1
    R = Rotation.random(random_state=seed).as_matrix()
    M = K @ R * rng.uniform(0.1, 10)
    K2, R2 = rq3(M)
    assert np.all(np.diag(K2) > 0)
    assert np.allclose(np.tril(K2, -1), 0)
    assert np.isclose(np.linalg.det(R2), 1.0)
    assert np.allclose(R2 @ R2.T, np.eye(3), atol=1e-12)
    assert np.allclose(K2 @ R2, M)


def test_normalization_centres_and_scales():
    x = np.random.default_rng(0).uniform(0, 1000, (50, 2))
    xn, T = normalize_points(x)
    assert np.allclose(xn.mean(0), 0)
    assert np.isclose(np.linalg.norm(xn, axis=1).mean(), np.sqrt(2))
    assert np.allclose((np.column_stack([x, np.ones(50)]) @ T.T)[:, :2], xn)


def test_coplanar_points_raise_input_error():
    g = np.stack(np.meshgrid(np.arange(6.0), np.arange(5.0)), -1).reshape(-1, 2) * 30
    X = np.column_stack([g, np.zeros(len(g))]) @ Rotation.from_euler("xy", [20, 30], degrees=True).as_matrix().T
    uv, _ = rig("PINHOLE")[0].project(X)
    with pytest.raises(FieldError, match="coplanar"):
        dlt_projection(X, uv, "calibration.object")


def test_too_few_points_raise_input_error():
    X = object_points()[:5]
    uv, _ = rig("PINHOLE")[0].project(X)
    with pytest.raises(FieldError, match="at least 6"):
        dlt_projection(X, uv)
