"""Multi-view consistency of detections (no detector needed): outlier views, rejection, confidence."""

import numpy as np
from workbench.synth.three_views import head_points, observe, three_cameras, view_camera

from workbench.landmarks.consistency import check_views, view_thresholds


def four_cameras():
    cams = three_cameras()
    return cams + [view_camera("top", (0.0, 350.0, 500.0))]


def test_corrupted_view_is_dropped_and_the_point_kept():
    cams = four_cameras()
    X = head_points(40, seed=3)
    obs = observe(cams, X, noise_px=0.7, seed=4)
    bad = np.arange(0, 40, 4)
    obs[1, bad] += [25.0, -18.0]  # one view's detector slid on 10 points
    chk = check_views(cams, obs, np.full(4, 5.0))
    assert chk.rejected[1, bad].all()
    assert chk.rejected.sum() == len(bad)  # nothing else is dropped
    assert chk.valid.all()
    assert np.max(np.linalg.norm(chk.X - X, axis=1)) < 2.0  # the good views still give the point
    good = np.setdiff1d(np.arange(40), bad)
    assert chk.confidence[bad].max() < chk.confidence[good].min()


def test_two_disagreeing_views_reject_the_point_everywhere():
    cams = three_cameras()
    X = head_points(12, seed=5)
    obs = observe(cams, X, noise_px=0.3, seed=6)
    obs[2, :] = np.nan  # only two views see the points
    obs[0, 3] += [0.0, 40.0]  # vertical: off the epipolar line of a horizontal baseline
    chk = check_views(cams, obs, np.full(3, 4.0))
    assert not chk.valid[3] and not chk.inlier[:, 3].any() and chk.confidence[3] == 0.0
    assert np.isnan(chk.X[3]).all()
    assert chk.valid[np.arange(12) != 3].all()


def test_threshold_scales_with_the_face_box_and_deterministic():
    thr = view_thresholds(np.array([300.0, 600.0, np.nan]), frac=0.03, min_px=3.0)
    assert np.allclose(thr, [9.0, 18.0, 3.0])
    cams = three_cameras()
    obs = observe(cams, head_points(20), noise_px=1.0)
    a, b = check_views(cams, obs, thr), check_views(cams, obs, thr)
    assert np.array_equal(a.inlier, b.inlier) and np.array_equal(a.X, b.X, equal_nan=True)


def test_shape_prior_breaks_a_two_view_tie_and_gates_far_points():
    cams = three_cameras()
    X = head_points(10, seed=7)
    obs = observe(cams, X, noise_px=0.2, seed=8)
    # view 0 sees a wrong point W on view 1's ray (a silhouette slide): pair (0, 1) agrees on W,
    # pair (1, 2) on X; both hypotheses have two inliers
    W = X + 40.0 * (X - cams[1].center) / np.linalg.norm(X - cams[1].center, axis=1, keepdims=True)
    obs[0] = cams[0].project(W)[0]
    prior = X + np.random.default_rng(9).normal(0, 3.0, X.shape)  # the aligned generic head: a few mm off
    chk = check_views(cams, obs, np.full(3, 4.0), prior=prior)
    assert chk.valid.all() and chk.rejected[0].all() and not chk.rejected[1:].any()
    assert np.max(np.linalg.norm(chk.X - X, axis=1)) < 1.0
    far = check_views(cams, obs, np.full(3, 4.0), prior=prior + [0.0, 0.0, 60.0], prior_mm=20.0)
    assert not far.valid.any()  # no hypothesis lies near a prior 60 mm away
    nan_prior = check_views(cams, obs, np.full(3, 4.0), prior=np.full_like(X, np.nan))
    plain = check_views(cams, obs, np.full(3, 4.0))
    assert np.array_equal(nan_prior.inlier, plain.inlier)  # NaN rows: no prior, the plain check
