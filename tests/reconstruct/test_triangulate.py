"""Triangulation core: exact recovery, equivariance, outlier views, cheirality, predicted sigma."""

import numpy as np
import pytest
from workbench.synth.three_views import head_points, view_camera, observe, three_cameras

from workbench.core.camera import Camera
from workbench.core.errors import FieldError
from workbench.reconstruct.reprojection import project_jacobian
from workbench.reconstruct.triangulate import triangulate, triangulate_linear


def _moved(cam: Camera, Rw: np.ndarray, tw: np.ndarray, s: float = 1.0) -> Camera:
    """The camera after the world moves by X' = s Rw X + tw (same images)."""
    R = cam.R @ Rw.T
    t = s * cam.t - R @ tw
    return Camera(cam.name, cam.width, cam.height, cam.K, R, t, cam.dist, cam.model)


def _rotation(seed: int) -> np.ndarray:
    q = np.random.default_rng(seed).normal(size=4)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def test_jacobian_matches_finite_differences():
    cam = three_cameras()[0]
    X = head_points(20, seed=4)
    _, J, _ = project_jacobian(cam, X)
    h = 1e-5
    for k in range(3):
        d = np.zeros(3)
        d[k] = h
        num = (cam.project(X + d)[0] - cam.project(X - d)[0]) / (2 * h)
        np.testing.assert_allclose(J[:, :, k], num, rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize("distorted", [True, False])
def test_noise_free_recovery_is_exact(distorted):
    cams = three_cameras()
    if not distorted:
        cams = [Camera(c.name, c.width, c.height, c.K, c.R, c.t) for c in cams]
    X = head_points(300)
    obs = observe(cams, X)
    obs[0, :100] = np.nan  # some points in two views only
    tri = triangulate(cams, obs)
    assert tri.valid.all()
    assert np.abs(tri.X - X).max() < 1e-6
    assert tri.reproj_rms_px() < 1e-8
    # the linear solution alone is exact too (normalization + undistortion right)
    und = np.stack([c.undistort_pixels(o) for c, o in zip(cams, np.nan_to_num(obs))])
    XL = triangulate_linear(cams, und, np.all(np.isfinite(obs), axis=2))
    assert np.abs(XL - X).max() < 1e-6


def test_single_view_points_are_skipped():
    cams = three_cameras()
    X = head_points(10)
    obs = observe(cams, X)
    obs[:2, 3] = np.nan
    tri = triangulate(cams, obs)
    assert not tri.valid[3] and tri.valid.sum() == 9 and np.isnan(tri.X[3]).all()


def test_rigid_motion_and_scale_equivariance():
    cams = three_cameras()
    X = head_points(50, seed=2)
    obs = observe(cams, X, noise_px=0.7, seed=5)  # noisy: the optimum is not the truth
    base = triangulate(cams, obs).X
    Rw, tw, s = _rotation(9), np.array([120.0, -40.0, 900.0]), 2.5
    moved = triangulate([_moved(c, Rw, tw, s) for c in cams], obs).X
    np.testing.assert_allclose(moved, s * base @ Rw.T + tw, atol=1e-7)


def test_a_misplaced_view_is_dropped():
    cams = three_cameras()
    X = head_points(68, seed=7)
    obs = observe(cams, X, noise_px=0.3, seed=8)
    obs[1, 20] += [18.0, -9.0]
    obs[2, 41] += [-6.0, 25.0]
    tri = triangulate(cams, obs, outlier_px=4.0)
    assert sorted((n, v) for n, v, _ in tri.dropped) == [(20, 1), (41, 2)]
    assert not tri.used[1, 20] and not tri.used[2, 41] and tri.used.sum() == 3 * 68 - 2
    assert all(r > 10 for _, _, r in tri.dropped)
    assert not tri.inconsistent.any()
    assert np.linalg.norm(tri.X - X, axis=1).max() < 1.5
    # without outlier handling the misplaced views pull their points away
    bad = triangulate(cams, obs, outlier_px=None)
    assert np.linalg.norm(bad.X[20] - X[20]) > 3 * np.linalg.norm(tri.X[20] - X[20])


def test_a_misplacement_along_the_epipolar_lines_is_flagged_not_guessed():
    # cameras in a horizontal arc: a horizontal shift in one view is explained equally well by
    # dropping any of the three views, so no view is dropped and the point is marked
    cams = three_cameras()
    X = head_points(68, seed=7)
    obs = observe(cams, X, noise_px=0.3, seed=8)
    obs[2, 41] += [20.0, 0.0]
    tri = triangulate(cams, obs, outlier_px=4.0)
    assert tri.dropped == [] and tri.used.all()
    assert np.flatnonzero(tri.inconsistent).tolist() == [41]
    # the pooled pixel noise ignores the inconsistent point
    assert tri.sigma_px == pytest.approx(0.3, rel=0.2)


def test_point_behind_a_camera_is_an_input_error():
    cams = [view_camera("a", (-300, 0, 600), f=300, dist=np.zeros(4)), view_camera("b", (300, 0, 600), f=300, dist=np.zeros(4))]
    X = np.array([[0.0, 0.0, 0.0], [0.0, 10.0, 1400.0]])  # the second point lies behind both cameras
    obs = np.stack([c.normalized_to_pixels(c.to_camera(X)[:, :2] / c.to_camera(X)[:, 2:]) for c in cams])
    with pytest.raises(FieldError) as e:
        triangulate(cams, obs, names=["30", "8"], sources=["a.json", "b.json"])
    assert e.value.field == "8" and e.value.where == "a.json"
    assert "behind" in e.value.message


def test_predicted_sigma_matches_monte_carlo():
    cams = three_cameras()
    X = head_points(40, seed=11)
    noise = 0.5
    err2, pred_known, pred_est = [], [], []
    for trial in range(60):
        obs = observe(cams, X, noise_px=noise, seed=100 + trial)
        tri = triangulate(cams, obs, pixel_sigma=noise, outlier_px=None)
        err2.append(np.sum((tri.X - X) ** 2, axis=1))
        pred_known.append(tri.sigma_mm**2)
        pred_est.append(triangulate(cams, obs, outlier_px=None).sigma_mm ** 2)
    measured = np.sqrt(np.mean(err2))
    for pred in (pred_known, pred_est):
        ratio = np.sqrt(np.mean(pred)) / measured
        assert 0.85 < ratio < 1.15, ratio
    # per point too, within ~25 % (each point has its own geometry)
    per_point = np.sqrt(np.mean(pred_known, axis=0)) / np.sqrt(np.mean(err2, axis=0))
    assert np.percentile(np.abs(per_point - 1), 90) < 0.25


def test_triangulation_angle():
    cams = [view_camera("a", (-300, 0, 519.6152422706632)), view_camera("b", (300, 0, 519.6152422706632))]
    tri = triangulate(cams, observe(cams, np.zeros((1, 3))))
    assert tri.angle_deg[0] == pytest.approx(60.0, abs=1e-9)


def test_inv3_matches_lapack():
    from workbench.core.lm import inv3

    A = np.random.default_rng(0).normal(size=(50, 3, 3)) + 3 * np.eye(3)
    np.testing.assert_allclose(inv3(A), np.linalg.inv(A), rtol=1e-10, atol=1e-12)
    assert not np.isfinite(inv3(np.zeros((1, 3, 3)))).any()
