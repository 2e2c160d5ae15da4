"""Normalized 8-point F, E decomposition and cheirality, Sampson error (workbench.calib.epipolar)."""

import cv2
import numpy as np
import pycolmap
import pytest
from tests.support.calib_scenes import board_poses, board_points, object_points, observe, rig

from workbench.calib.epipolar import (
    decompose_essential,
    essential_from_fundamental,
    fundamental_8point,
    fundamental_from_cameras,
    metric_scale,
    pose_from_essential,
    sampson_distance,
    triangulate_pair,
)
from workbench.calib.poses import epipolar_tree
from workbench.calib.solve import calibrate
from workbench.core.errors import FieldError


def _pairs(noise=0.0, seed=0):
    """Correspondences of cameras 0 and 2 on the object and several board poses (non-planar)."""
    c1, _, c2 = rig("PINHOLE")
    X = np.vstack([object_points()] + [board_points() @ T[:3, :3].T + T[:3, 3] for T in board_poses(4)])
    rng = np.random.default_rng(seed)
    x1 = c1.project(X)[0] + rng.normal(0, noise, (len(X), 2))
    x2 = c2.project(X)[0] + rng.normal(0, noise, (len(X), 2))
    return c1, c2, X, x1, x2


def _same_up_to_scale(A, B):
    A, B = A / np.linalg.norm(A), B / np.linalg.norm(B)
    return min(np.abs(A - B).max(), np.abs(A + B).max())


def test_eight_point_equals_opencv_fm_8point():
    _, _, _, x1, x2 = _pairs(noise=0.5)
    F = fundamental_8point(x1, x2)
    Fcv, _ = cv2.findFundamentalMat(x1, x2, cv2.FM_8POINT)
    assert _same_up_to_scale(F, Fcv) < 1e-6
    assert np.linalg.matrix_rank(F, tol=1e-9) == 2


def test_eight_point_exact_on_noise_free_points():
    c1, c2, _, x1, x2 = _pairs()
    F = fundamental_8point(x1, x2)
    assert _same_up_to_scale(F, fundamental_from_cameras(c1.K, c1.R, c1.t, c2.K, c2.R, c2.t)) < 1e-7
    assert sampson_distance(F, x1, x2).max() < 1e-6


def test_pycolmap_estimator_agrees_on_sampson_error():
    _, _, _, x1, x2 = _pairs(noise=0.5)
    F = fundamental_8point(x1, x2)
    ans = pycolmap.estimate_fundamental_matrix(x1, x2, pycolmap.RANSACOptions(max_error=4.0, random_seed=0))
    Fpc = ans["F"]
    ours = sampson_distance(F, x1, x2)
    theirs = sampson_distance(Fpc, x1, x2)
    assert np.allclose(ours**2, pycolmap.compute_squared_sampson_error(x1, x2, F), rtol=1e-6)
    assert ours.mean() < 0.5 and theirs.mean() < 0.5  # noise 0.5 px per axis in each image
    assert abs(ours.mean() - theirs.mean()) < 0.1 * theirs.mean()


def test_essential_decomposition_picks_the_true_pose_of_four():
    c1, c2, X, x1, x2 = _pairs()
    R_true = c2.R @ c1.R.T
    t_true = c2.t - R_true @ c1.t
    E = essential_from_fundamental(fundamental_8point(x1, x2), c1.K, c2.K)
    cands = decompose_essential(E)
    hits = [np.allclose(R, R_true, atol=1e-6) and np.allclose(t, t_true / np.linalg.norm(t_true), atol=1e-6) for R, t in cands]
    assert sum(hits) == 1
    R, t, n_front = pose_from_essential(E, c1.pixels_to_normalized(x1), c2.pixels_to_normalized(x2))
    assert np.allclose(R, R_true, atol=1e-6) and np.allclose(t, t_true / np.linalg.norm(t_true), atol=1e-6)
    assert n_front == len(X)


def test_metric_scale_recovers_the_baseline():
    c1, c2, X, x1, x2 = _pairs()
    E = essential_from_fundamental(fundamental_8point(x1, x2), c1.K, c2.K)
    R, t, _ = pose_from_essential(E, c1.pixels_to_normalized(x1), c2.pixels_to_normalized(x2))
    Xr = triangulate_pair(R, t, c1.pixels_to_normalized(x1), c2.pixels_to_normalized(x2))
    s = metric_scale(Xr, X)
    assert np.isclose(s, np.linalg.norm(c2.center - c1.center), rtol=1e-8)


def test_too_few_correspondences_raise_input_error():
    _, _, _, x1, x2 = _pairs()
    with pytest.raises(FieldError, match="at least 8"):
        fundamental_8point(x1[:7], x2[:7])


def _chained_observations(link: bool = True):
    """Boards 0-5 seen by cameras 0 and 1 only, boards 6-11 by cameras 1 and 2 (if ``link``) or 2 alone."""
    truth, B = rig(), board_poses(12)
    obs = observe(truth, B, noise=0.05, with_object=False)
    drop = ((obs.cam == 2) & (obs.frame < 6)) | ((obs.cam == 0) & (obs.frame >= 6)) | ((obs.cam == 1) & (obs.frame >= 6) & (not link))
    return truth, B, obs.select(~drop)


def test_epipolar_route_chains_a_camera_that_never_sees_a_view_with_the_reference():
    truth, B, obs = _chained_observations()
    assert len(obs.common(0, 2)[0]) == 0
    assert epipolar_tree(obs, [c.name for c in truth]) == [(0, 1), (1, 2)]
    sol = calibrate(truth, obs, len(B), "zhang", "epipolar", refine=False)  # the chained initial poses
    rel = lambda a, b: b.cam_from_world @ np.linalg.inv(a.cam_from_world)
    for j in (1, 2):
        T, Tg = rel(sol.cameras[0], sol.cameras[j]), rel(truth[0], truth[j])
        assert np.linalg.norm(T[:3, 3] - Tg[:3, 3]) < 5.0  # mm, from 8-point F of 0.05 px corners
        assert np.degrees(np.arccos(np.clip((np.trace(T[:3, :3] @ Tg[:3, :3].T) - 1) / 2, -1, 1))) < 0.2


def test_epipolar_route_names_a_camera_it_cannot_chain():
    truth, _, obs = _chained_observations(link=False)
    with pytest.raises(FieldError, match="'cam2' shares fewer than 8"):
        epipolar_tree(obs, [c.name for c in truth])
