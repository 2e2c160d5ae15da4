"""Per-view corner noise model of the joint refinement (workbench.calib.weights) and weighted adjustment."""

import numpy as np
from tests.support.calib_scenes import board_poses, observe, rig

from workbench.calib import refine as rf
from workbench.calib.observations import Observations
from workbench.calib.solve import calibrate
from workbench.calib.verify import errors_vs_truth
from workbench.calib.weights import FLOOR, view_sigmas, view_weights


def _views(obs):
    return obs.cam * 1000 + obs.frame


def test_view_sigmas_recover_each_views_noise_level():
    truth, B = rig(), board_poses(6)
    obs = observe(truth, B)
    rng = np.random.default_rng(0)
    keys, inv = np.unique(_views(obs), return_inverse=True)
    true_sig = rng.uniform(0.08, 0.3, len(keys))  # above the floor (0.25 x median)
    r = rng.normal(0, 1, (len(obs), 2)) * true_sig[inv][:, None]
    sig = view_sigmas(r, obs)
    rel = np.abs(sig / true_sig[inv] - 1)  # >= 47 corners per view: ~7 % standard error
    assert rel.max() < 0.3 and np.median(rel) < 0.1
    w = view_weights(r, obs)
    assert abs(w.mean() - 1) < 1e-12 and np.allclose(w * sig, (w * sig)[0])


def test_view_sigmas_floor_a_view_without_residual():
    truth, B = rig(), board_poses(4)
    obs = observe(truth, B)
    r = np.random.default_rng(1).normal(0, 0.1, (len(obs), 2))
    first = _views(obs) == _views(obs)[0]
    r[first] = 0.0
    sig = view_sigmas(r, obs)
    assert np.allclose(sig[first], FLOOR * np.median(np.unique(sig[~first])), rtol=0.05)
    assert np.all(sig > 0)


def test_uniform_weights_change_nothing_and_a_zero_weight_drops_a_view():
    truth, B = rig(), board_poses(6)
    obs = observe(truth, B, noise=0.2, seed=3)
    plain = rf.bundle_adjust(truth, B, obs)
    scaled = rf.bundle_adjust(truth, B, obs, weights=np.full(len(obs), 3.0))
    for a, b in zip(plain.cameras, scaled.cameras):
        assert np.abs(a.K - b.K).max() < 1e-6 and np.linalg.norm(a.center - b.center) < 1e-6
    assert np.allclose(plain.residuals, scaled.residuals, atol=1e-8)  # residuals are unweighted px
    drop = (obs.cam == 1) & (obs.frame == 2)
    w = np.where(drop, 1e-9, 1.0)
    weighted = rf.bundle_adjust(truth, B, obs, weights=w)
    without = rf.bundle_adjust(truth, B, obs.select(~drop))
    for a, b in zip(weighted.cameras, without.cameras):
        assert np.abs(a.K - b.K).max() < 1e-4 and np.linalg.norm(a.center - b.center) < 1e-4


def test_covariance_does_not_depend_on_the_weights_scale():
    truth, B = rig(), board_poses(6)
    obs = observe(truth, B, noise=0.2, seed=4)
    res = rf.bundle_adjust(truth, B, obs)
    w = np.random.default_rng(5).uniform(0.5, 2.0, len(obs))
    _, _, C1 = rf.parameter_covariance(res.cameras, res.world_from_board, obs, res.residuals, weights=w)
    _, _, C2 = rf.parameter_covariance(res.cameras, res.world_from_board, obs, res.residuals, weights=7 * w)
    assert np.abs(C1 - C2).max() < 1e-5 * np.abs(C1).max()


def test_reweighting_down_weights_noisy_views():
    truth, B = rig(), board_poses(12)
    obs = observe(truth, B, noise=0.05, seed=6)
    rng = np.random.default_rng(7)
    noisy = np.isin(obs.frame, [1, 4, 7, 10])  # a third of the views 20x noisier (blurred, grazing)
    uv = obs.uv + noisy[:, None] * rng.normal(0, 1.0, obs.uv.shape)
    obs = Observations(obs.cam, obs.frame, obs.point, obs.X, uv)
    err = lambda sol: [errors_vs_truth(a, g) for a, g in zip(sol.cameras, truth)]
    w, u = err(calibrate(truth, obs, len(B), "zhang", "from_target")), err(calibrate(truth, obs, len(B), "zhang", "from_target", reweight=False))
    for key in ("pp_err_px", "center_err_mm"):
        assert np.sqrt(np.mean([e[key] ** 2 for e in w])) < 0.6 * np.sqrt(np.mean([e[key] ** 2 for e in u]))
