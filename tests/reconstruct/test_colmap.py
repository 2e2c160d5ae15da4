"""pycolmap cross-check: model round trip, pycolmap triangulation, BA with fixed cameras = our refinement."""

import numpy as np
import pytest
from workbench.synth.three_views import head_points, observe, three_cameras


from workbench.core.colmap import read_model, write_model  # noqa: E402
from workbench.reconstruct.colmap import (  # noqa: E402
    build_reconstruction,
    colmap_bundle_adjust,
    colmap_triangulate,
    compare_reconstructions,
    points_of,
)
from workbench.reconstruct.triangulate import triangulate  # noqa: E402


def _setup(noise, n=68, seed=1):
    cams = three_cameras()
    X = head_points(n, seed=seed)
    obs = observe(cams, X, noise_px=noise, seed=seed + 1)
    obs[0, :5] = np.nan  # a few two-view points
    return cams, X, obs, triangulate(cams, obs)


def test_model_round_trip_text_and_binary(tmp_path):
    cams, X, obs, tri = _setup(0.5)
    tri.used[2, 7] = False  # an observation that is a keypoint without a track element
    rec, ids = build_reconstruction(cams, obs, tri.used, tri.X)
    assert (ids >= 0).all() and rec.num_points3D() == 68
    assert rec.compute_num_observations() == tri.used.sum()
    write_model(rec, tmp_path / "bin", tmp_path / "txt")
    assert (tmp_path / "bin" / "points3D.bin").is_file() and (tmp_path / "txt" / "images.txt").is_file()
    for folder in ("bin", "txt"):
        diff = compare_reconstructions(rec, read_model(tmp_path / folder))
        assert all(v == 0.0 for v in diff.values()), (folder, diff)
    # the COLMAP pixel convention: keypoints and principal point carry +0.5
    img = rec.image(1)
    assert img.points2D[0].xy[0] == pytest.approx(obs[0, 5, 0] + 0.5, abs=0)
    assert rec.camera(1).params[2] == cams[0].K[0, 2] + 0.5


def test_pycolmap_projection_matches_ours():
    cams, X, obs, tri = _setup(0.0)
    rec, _ = build_reconstruction(cams, obs, tri.used, tri.X)
    for v, cam in enumerate(cams):
        Xc = cam.to_camera(X)
        uv = np.array([rec.camera(v + 1).img_from_cam(x) for x in Xc]) - 0.5
        np.testing.assert_allclose(uv, cam.project(X)[0], atol=1e-9)


def test_noise_free_pycolmap_triangulation_agrees():
    cams, X, obs, tri = _setup(0.0)
    Xc = colmap_triangulate(cams, obs, tri.used)
    assert np.linalg.norm(Xc - tri.X, axis=1).max() < 1e-6
    assert np.linalg.norm(tri.X - X, axis=1).max() < 1e-6


def test_bundle_adjustment_with_fixed_cameras_agrees_with_our_refinement():
    cams, X, obs, tri = _setup(0.8, n=100, seed=3)
    Xc = colmap_triangulate(cams, obs, tri.used)  # pycolmap's start: a different (angular) objective
    assert np.linalg.norm(Xc - tri.X, axis=1).max() > 1e-3
    rec, ids = build_reconstruction(cams, obs, tri.used, Xc)
    colmap_bundle_adjust(rec)
    Xb = points_of(rec, ids)
    assert np.linalg.norm(Xb - tri.X, axis=1).max() < 1e-4
    # cameras really stayed fixed
    assert compare_reconstructions(rec, build_reconstruction(cams, obs, tri.used, Xb)[0])["camera_params"] == 0.0
    rec.update_point_3d_errors()
    per_point = np.nanmean(np.where(tri.used, tri.residual_norms, np.nan), axis=0)  # COLMAP: mean over points
    assert rec.compute_mean_reprojection_error() == pytest.approx(np.mean(per_point), rel=1e-9)


@pytest.mark.parametrize("mismatch", ["undistorted_space", "pixel_offset"])
def test_the_tolerance_detects_a_different_objective(mismatch):
    """The 1e-4 mm agreement is not vacuous: a subtly different objective misses it."""
    from workbench.core.camera import Camera

    cams, X, obs, tri = _setup(0.5)
    if mismatch == "undistorted_space":  # refine pinhole cameras on undistorted points
        pin = [Camera(c.name, c.width, c.height, c.K, c.R, c.t) for c in cams]
        und = np.stack([c.undistort_pixels(o) for c, o in zip(cams, obs)])
        other = triangulate(pin, und).X
    else:  # COLMAP keypoints without the +0.5 convention shift
        rec, ids = build_reconstruction(cams, obs - 0.5, tri.used, tri.X)
        colmap_bundle_adjust(rec)
        other = points_of(rec, ids)
    assert np.linalg.norm(other - tri.X, axis=1).max() > 1e-3
