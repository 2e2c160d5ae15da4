"""Joint bundle adjustment and the whole-rig solver on synthetic observations."""

import numpy as np
import pytest
from tests.support.calib_scenes import board_poses, observe, rig
from scipy.spatial.transform import Rotation

from workbench.calib import distortion as dm
from workbench.calib import refine as rf
from workbench.calib.solve import calibrate, opencv_route
from workbench.calib.verify import errors_vs_truth
from workbench.calib.weights import view_weights
from workbench.core.camera import Camera


def _perturb(c: Camera, rng) -> Camera:
    K = c.K.copy()
    K[0, 0] *= 1.02
    K[1, 1] *= 0.99
    K[:2, 2] += [5, -4]
    R = Rotation.from_rotvec(rng.normal(0, 0.01, 3)).as_matrix() @ c.R
    return Camera(c.name, c.width, c.height, K, R, c.t + rng.normal(0, 5, 3), np.zeros(c.dist.size), c.model)


def test_analytic_jacobian_matches_finite_differences():
    cams, B = rig(), board_poses(3)
    obs = observe(cams, B)
    rng = np.random.default_rng(0)
    cams = [_perturb(c, rng) for c in cams]
    x = rf._pack(cams, B)
    J = rf._jacobian(x, cams, len(B), obs, np.arange(x.size), x.size).toarray()
    Jn = np.zeros_like(J)
    for j in range(x.size):
        h = 1e-6 * max(1.0, abs(x[j]))
        xp, xm = x.copy(), x.copy()
        xp[j] += h
        xm[j] -= h
        Jn[:, j] = (rf._project(xp, cams, len(B), obs) - rf._project(xm, cams, len(B), obs)).ravel() / (2 * h)
    assert np.abs(J - Jn).max() < 1e-5 * np.abs(Jn).max()


@pytest.mark.parametrize("dense_max", [rf.DENSE_MAX, 0])  # MINPACK LM and sparse trf + LSMR
def test_bundle_adjustment_recovers_truth_from_noise_free_observations(dense_max, monkeypatch):
    monkeypatch.setattr(rf, "DENSE_MAX", dense_max)
    truth, B = rig(), board_poses(4)
    obs = observe(truth, B)
    rng = np.random.default_rng(1)
    B0 = B.copy()
    B0[:, :3, 3] += rng.normal(0, 5, (len(B), 3))
    res = rf.bundle_adjust([_perturb(c, rng) for c in truth], B0, obs)
    assert res.rms_before > 5 and res.rms_after < 1e-6
    for a, g in zip(res.cameras, truth):
        e = errors_vs_truth(a, g)
        assert e["focal_err_pct"] < 1e-5 and e["pp_err_px"] < 1e-4 and e["rot_err_deg"] < 1e-6 and e["center_err_mm"] < 1e-4
        assert np.allclose(a.dist, g.dist, atol=1e-8)


def test_bundle_adjustment_reduces_error_with_noise():
    truth, B = rig(), board_poses(12)
    obs = observe(truth, B, noise=0.2)
    rng = np.random.default_rng(2)
    start = [_perturb(c, rng) for c in truth]
    res = rf.bundle_adjust(start, B, obs)
    assert res.rms_after < 0.3 < res.rms_before
    for a, s, g in zip(res.cameras, start, truth):
        e, e0 = errors_vs_truth(a, g), errors_vs_truth(s, g)
        assert e["center_err_mm"] < e0["center_err_mm"] and e["focal_err_pct"] < e0["focal_err_pct"]
        assert e["focal_err_pct"] < 0.2 and e["rot_err_deg"] < 0.2 and e["center_err_mm"] < 2


@pytest.mark.parametrize("method,extrinsics", [("dlt", "from_target"), ("dlt", "epipolar"), ("zhang", "from_target"), ("zhang", "epipolar")])
def test_every_route_converges_to_the_same_optimum(method, extrinsics):
    truth, B = rig(), board_poses(8)
    obs = observe(truth, B, noise=0.1)
    sol = calibrate(truth, obs, len(B), method, extrinsics, refine=True, distortion="full")
    assert sol.rms_px["overall"] < 0.15
    # the optimum of the same (full) model reached from the truth, then re-weighted per view like calibrate does
    ref = rf.bundle_adjust(truth, B, obs)
    ref = rf.bundle_adjust(ref.cameras, ref.world_from_board, obs, weights=view_weights(ref.residuals, obs))
    for a, b in zip(sol.cameras, ref.cameras):
        assert np.linalg.norm(a.center - b.center) < 1e-3
        assert np.abs(a.K - b.K).max() < 1e-3


def test_board_only_rig_uses_the_first_board_pose_as_world():
    truth, B = rig(), board_poses(8)
    obs = observe(truth, B, noise=0.05, with_object=False)
    sol = calibrate(truth, obs, len(B), "zhang", "from_target", refine=True)
    assert np.allclose(sol.world_from_board[0], np.eye(4))
    # relative poses equal the truth expressed in board 0's frame
    for a, g in zip(sol.cameras, truth):
        g_in_b0 = g.cam_from_world @ B[0]
        assert np.linalg.norm(a.t - g_in_b0[:3, 3]) < 2.0


def test_joint_refinement_beats_opencv_alone():
    truth, B = rig(), board_poses(12)
    obs = observe(truth, B, noise=0.3)
    ours = calibrate(truth, obs, len(B), "dlt", "from_target", refine=True)
    cv = opencv_route(truth, obs, len(B))
    assert ours.rms_px["overall"] < cv.rms_px["overall"]
    err = lambda sol: max(errors_vs_truth(a, g)["center_err_mm"] for a, g in zip(sol.cameras, truth))
    assert err(ours) < err(cv)


def _with_dist(cams, dist):
    return [Camera(c.name, c.width, c.height, c.K, c.R, c.t, np.asarray(dist, float), c.model) for c in cams]


@pytest.mark.parametrize("tangential", [False, True])
def test_auto_estimates_tangential_terms_only_where_the_data_show_them(tangential):
    truth, B = _with_dist(rig(), (-0.1, 0.05, 0.003 * tangential, -0.002 * tangential)), board_poses(12)
    obs = observe(truth, B, noise=0.2)
    start = _with_dist(truth, np.zeros(4))
    res, name = dm.adjust_distortion_model(start, B, obs)
    assert name.startswith("auto: ")
    per_cam = dict(kv.split("=") for kv in name[6:].split())
    assert [("p1+p2" in per_cam[g.name]) for g in truth] == [tangential] * 3
    assert all(per_cam[g.name].startswith("k1") for g in truth)
    for a in res.cameras:
        assert np.any(a.dist[2:]) == tangential
    # the principal point stays put: without tangential terms in the data, estimating them anyway
    # (the full model) scatters it more than auto's choice; with them, dropping them biases it
    pp = lambda cams: max(errors_vs_truth(a, g)["pp_err_px"] for a, g in zip(cams, truth))
    forced = dm.adjust_distortion_model(start, B, obs, "k1k2" if tangential else "full")[0]
    assert pp(res.cameras) < pp(forced.cameras)


def test_wald_statistics_are_chi2_sized_for_absent_terms():
    truth, B = rig(), board_poses(12)
    truth = [Camera(c.name, c.width, c.height, c.K, c.R, c.t, np.array([-0.1, 0.0, 0.0, 0.0]), c.model) for c in truth]
    obs = observe(truth, B, noise=0.2)
    full = rf.bundle_adjust(truth, B, obs)
    stats = dm.wald_statistics(full, full.world_from_board, obs, [(0, 1, 2, 3)] * 3)
    for st in stats:
        assert st["radial"] > 1e3  # k1 = -0.1 is hundreds of standard errors from zero
        assert st["tangential"] < 13.8  # chi2(2) 0.999 quantile: absent terms are not kept
    assert dm.select_distortion_terms(stats) == [(0,)] * 3
