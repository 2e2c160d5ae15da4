"""The calibration's predicted standard deviations (workbench.calib.determination) against the
spread of the estimates over seeded noise draws of the true corners."""

import numpy as np
import pytest

from workbench.calib import verify
from workbench.calib.determination import SIGMA_KEYS, camera_sigmas, principal_point_sigma
from workbench.calib.observations import OBJECT, Observations
from workbench.calib.solve import calibrate
from workbench.calib.targets import board_corners
from workbench.core.camera import Camera
from workbench.synth.cameras import rig_cameras
from workbench.synth.rig import OBJECT_BOARD, PLANAR_BOARD
from workbench.synth.targets import board_poses, ridge_object

SIGMA_RANGE_PX = (0.03, 0.14)  # per-view corner noise (per axis) like the sample rig's detections


def _truth(n_poses: int = 6):
    """3 cameras at 1 m (f = 2900 px, 640 px images), the ridge object, ``n_poses`` board poses."""
    target = np.zeros(3)
    cams, _ = rig_cameras(3, target, np.random.default_rng([7, 1]), image_size=640)
    Xo, No = [], []
    for p in ridge_object(target, OBJECT_BOARD):
        B = board_corners(p["squares"], p["square_mm"])
        o, x, y = (np.asarray(p[k], float) for k in ("origin", "x_axis", "y_axis"))
        Xo.append(o + B[:, :1] * x + B[:, 1:2] * y)
        No.append(np.tile(np.cross(y, x), (len(B), 1)))
    poses = board_poses(PLANAR_BOARD, target, cams, n_poses, np.random.default_rng([7, 2]))
    W = np.stack([np.block([[R, np.asarray(t, float)[:, None]], [np.zeros((1, 3)), np.ones((1, 1))]]) for R, t in poses])
    return cams, np.vstack(Xo), np.vstack(No), board_corners(PLANAR_BOARD.squares, PLANAR_BOARD.square_mm), W


def _draw(truth, rng) -> Observations:
    """Every visible corner of the object and the boards, with Gaussian noise of one standard deviation per view."""
    cams, Xo, No, Xb, W = truth
    parts = []
    for ci, c in enumerate(cams):
        views = [(OBJECT, Xo, Xo, No)] + [(k, Xb, Xb @ T[:3, :3].T + T[:3, 3], np.tile(-T[:3, 2], (len(Xb), 1))) for k, T in enumerate(W)]
        for k, X, Xw, N in views:
            uv, z = c.project(Xw)
            ok = (z > 0) & c.in_image(uv, 5.0) & (np.sum(N * (c.center - Xw), axis=1) > 0)
            if ok.sum() >= 12:
                s = rng.uniform(*SIGMA_RANGE_PX)
                parts.append(Observations.of(ci, k, np.flatnonzero(ok), X[ok], uv[ok] + rng.normal(0, s, (ok.sum(), 2))))
    return Observations.concat(parts)


def _errors(est: Camera, gt: Camera) -> dict[str, float]:
    """Signed intrinsic errors, rotation angle (deg) and centre distance (mm)."""
    e = verify.errors_vs_truth(est, gt)
    d = est.K[[0, 1, 0, 1], [0, 1, 2, 2]] - gt.K[[0, 1, 0, 1], [0, 1, 2, 2]]
    return dict(zip(SIGMA_KEYS[:4], d.tolist())) | {"rot_deg": e["rot_err_deg"], "center_mm": e["center_err_mm"]}


@pytest.mark.slow  # 40 calibrations, ~17 s
def test_predicted_sigmas_match_the_spread_over_noise_draws():
    """Over 40 seeded draws (full distortion model, so that every draw estimates the same unknowns)
    the predicted sigmas agree with the spread of the estimates within 30 % (measured: within 25 %)."""
    truth = _truth()
    cams = truth[0]
    tmpl = [Camera(c.name, c.width, c.height, np.eye(3), np.eye(3), np.zeros(3), np.zeros(4), c.model) for c in cams]
    n_draws = 40
    errs = {c.name: {k: [] for k in SIGMA_KEYS} for c in cams}
    pred = {c.name: {k: [] for k in SIGMA_KEYS} for c in cams}
    for d in range(n_draws):
        obs = _draw(truth, np.random.default_rng([7, 100 + d]))
        sol = calibrate(tmpl, obs, len(truth[4]), "dlt", "from_target", distortion="full")
        for est, gt in zip(sol.cameras, cams):
            for k, v in _errors(est, gt).items():
                errs[gt.name][k].append(v)
                pred[gt.name][k].append(sol.sigma[gt.name][k])
    for name in errs:
        for k in SIGMA_KEYS:
            e = np.asarray(errs[name][k])
            # the intrinsics' spread: their standard deviation; the rotation and the centre: the
            # root mean square of the error's length (what camera_sigmas predicts for them)
            spread = float(np.std(e)) if k in SIGMA_KEYS[:4] else float(np.sqrt(np.mean(e**2)))
            predicted = float(np.sqrt(np.mean(np.square(pred[name][k]))))
            assert predicted == pytest.approx(spread, rel=0.3), (name, k, predicted, spread)


def test_a_camera_without_board_views_is_determined_worse():
    truth = _truth()
    cams = truth[0]
    tmpl = [Camera(c.name, c.width, c.height, np.eye(3), np.eye(3), np.zeros(3), np.zeros(4), c.model) for c in cams]
    obs = _draw(truth, np.random.default_rng([7, 3]))
    full = calibrate(tmpl, obs, len(truth[4]), "dlt", "from_target").sigma
    object_only = obs.select((obs.cam != 2) | (obs.frame == OBJECT))  # camera 2 keeps its view of the object only
    weak = calibrate(tmpl, object_only, len(truth[4]), "dlt", "from_target").sigma
    name = cams[2].name
    assert principal_point_sigma(weak[name]) > 3 * principal_point_sigma(full[name])
    assert weak[name]["center_mm"] > 3 * full[name]["center_mm"]


def test_without_the_final_adjustment_the_sigmas_are_still_given():
    """refine: false linearises the joint problem at the initial solution: finite sigmas for every camera."""
    truth = _truth(3)
    cams = truth[0]
    tmpl = [Camera(c.name, c.width, c.height, np.eye(3), np.eye(3), np.zeros(3), np.zeros(4), c.model) for c in cams]
    sol = calibrate(tmpl, _draw(truth, np.random.default_rng([7, 4])), len(truth[4]), "dlt", "from_target", refine=False)
    assert set(sol.sigma) == {c.name for c in cams}
    assert all(np.isfinite(v) and v > 0 for s in sol.sigma.values() for v in s.values())
