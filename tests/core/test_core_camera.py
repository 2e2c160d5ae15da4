"""core.camera: projection conventions (pixel centres, cam_from_world), distortion inverse, rays."""

import numpy as np
import pytest

from workbench.core.camera import Camera, distort_normalized, undistort_normalized


def _cam(model="OPENCV"):
    a = np.radians(15.0)
    R = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    dist = np.array([-0.1, 0.02, 5e-4, -3e-4]) if model == "OPENCV" else np.zeros(0)
    return Camera("c", 640, 480, np.array([[800.0, 0, 319.5], [0, 805.0, 239.5], [0, 0, 1]]), R, np.array([5.0, -3.0, 500.0]), dist, model)


def test_principal_ray_hits_the_principal_point_and_centre_is_minus_rt():
    cam = _cam("PINHOLE")
    X = cam.center + 300.0 * cam.R[2]  # along the optical axis
    uv, z = cam.project(X[None])
    assert np.allclose(uv[0], cam.K[:2, 2], atol=1e-9) and z[0] == pytest.approx(300.0)
    assert np.allclose(cam.to_camera(cam.center[None]), 0.0, atol=1e-12)


def test_behind_the_camera_is_nan():
    cam = _cam()
    uv, z = cam.project((cam.center - 100.0 * cam.R[2])[None])
    assert z[0] < 0 and np.isnan(uv).all()


def test_rays_invert_project_through_distortion():
    cam = _cam()
    X = np.random.default_rng(0).uniform(-60, 60, (50, 3))
    uv, _ = cam.project(X)
    d = cam.rays(uv)
    expect = X - cam.center
    expect /= np.linalg.norm(expect, axis=1, keepdims=True)
    assert np.abs(d - expect).max() < 1e-12


def test_undistort_inverts_distort():
    x = np.random.default_rng(1).uniform(-0.4, 0.4, (100, 2))
    dist = np.array([-0.2, 0.05, 1e-3, -2e-3])
    assert np.abs(undistort_normalized(distort_normalized(x, dist), dist) - x).max() < 1e-14


def test_image_bounds_are_pixel_edges():
    cam = _cam()
    uv = np.array([[-0.5, -0.5], [639.5, 479.5], [-0.51, 0.0], [0.0, 479.51]])
    assert cam.in_image(uv).tolist() == [True, True, False, False]
