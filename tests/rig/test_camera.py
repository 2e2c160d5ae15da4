"""Camera model: projection, distortion round trip, rays, rig-file validation."""

import numpy as np
import pytest

from workbench.core.camera import Camera, distort_normalized, undistort_normalized
from workbench.core.errors import FieldError
from workbench.errors import InputError
from workbench.rig.rigfile import camera_from_entry


def rot(axis, deg):
    a = np.radians(deg)
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    Kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(a) * Kx + (1 - np.cos(a)) * Kx @ Kx


@pytest.fixture
def cam():
    K = np.array([[3600.0, 0, 511.3], [0, 3590.0, 520.7], [0, 0, 1]])
    R = rot([0, 1, 0], 25.0)
    return Camera("c", 1024, 1024, K, R, np.array([10.0, -5.0, 1000.0]), np.array([-0.12, 0.08, 0.001, -0.0005]), "OPENCV")


def test_project_matches_opencv(cam):
    import cv2

    X = np.random.default_rng(1).normal(scale=80, size=(200, 3))
    uv, z = cam.project(X)
    ref, _ = cv2.projectPoints(X, cv2.Rodrigues(cam.R)[0], cam.t, cam.K, np.r_[cam.dist, 0.0])
    assert np.all(z > 0)
    assert np.abs(uv - ref[:, 0]).max() < 1e-8


def test_undistort_inverts_distort():
    dist = np.array([-0.25, 0.1, 0.002, -0.001])
    x = np.random.default_rng(2).uniform(-0.35, 0.35, size=(1000, 2))
    back = undistort_normalized(distort_normalized(x, dist), dist)
    assert np.abs(back - x).max() < 1e-12


def test_rays_point_at_the_projected_points(cam):
    X = np.random.default_rng(3).normal(scale=80, size=(100, 3))
    uv, _ = cam.project(X)
    d = (X - cam.center) / np.linalg.norm(X - cam.center, axis=1, keepdims=True)
    assert np.abs(cam.rays(uv) - d).max() < 1e-12


def test_centre_and_projection_matrix(cam):
    X = np.array([[1.0, 2.0, 3.0]])
    Xc = cam.to_camera(X)
    h = cam.P @ np.r_[X[0], 1.0]
    assert np.allclose(h[:2] / h[2], cam.K[:2, :2] @ (Xc[0, :2] / Xc[0, 2]) + cam.K[:2, 2])
    assert np.allclose(cam.to_camera(cam.center[None])[0], 0, atol=1e-9)


def test_behind_camera_is_nan(cam):
    uv, z = cam.project(cam.center[None] - 100 * cam.R[2][None])
    assert z[0] < 0 and np.all(np.isnan(uv))


def test_pixel_grid_centres():
    c = Camera("g", 3, 2, np.diag([1.0, 1, 1]), np.eye(3), np.zeros(3))
    g = c.pixel_grid(1)
    assert g.tolist() == [[0, 0], [1, 0], [2, 0], [0, 1], [1, 1], [2, 1]]
    g2 = c.pixel_grid(2)
    assert len(g2) == 24 and np.allclose(g2[:2], [[-0.25, -0.25], [0.25, -0.25]])


def test_round_trip_dict(cam):
    back = Camera.from_dict(cam.to_dict())
    for a in ("K", "R", "t", "dist"):
        assert np.array_equal(getattr(back, a), getattr(cam, a))


@pytest.mark.parametrize(
    "change, field",
    [
        ({"K": [[-100, 0, 5], [0, 100, 5], [0, 0, 1]]}, "K"),
        ({"R": [[1, 0, 0], [0, 1, 0], [0, 0.1, 1]]}, "R"),
        ({"R": [[1, 0, 0], [0, 1, 0], [0, 0, -1]]}, "R"),
        ({"t": [0, 0, float("nan")]}, "t"),
        ({"width": -4}, "width"),
        ({"dist": [0.1]}, "dist"),
        ({"model": "FISHEYE"}, "model"),
    ],
)
def test_from_dict_rejects(cam, change, field):
    d = cam.to_dict() | change
    with pytest.raises(FieldError) as e:
        Camera.from_dict(d, "cameras[0]")
    assert e.value.field == f"cameras[0].{field}"
    with pytest.raises(InputError) as e:
        camera_from_entry(d, "rig.yaml", "cameras[0]")
    assert str(e.value).startswith(f"rig.yaml: cameras[0].{field}:")
