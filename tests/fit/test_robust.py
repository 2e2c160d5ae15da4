"""Detection uncertainty in the fit (sigma combination, the landmarks stage's reader) and the
robust leave-one-out fit (workbench.fit.robust)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from workbench.fit.model_fit import combined_sigma, fit_model, landmark_weights
from workbench.fit.robust import FLOOR_MM, RobustOptions, loo_scores, robust_fit

ROOT = Path(__file__).resolve().parents[2]


def _bend(X: np.ndarray) -> np.ndarray:
    """A smooth non-affine 'individual' deformation of the generic head (mm)."""
    c = X.mean(axis=0)
    d = X - c
    return c + 1.04 * d + np.stack([2.0 * np.sin(d[:, 1] / 40.0), 1.5 * np.cos(d[:, 0] / 50.0), 0.002 * d[:, 0] ** 2], axis=1)


def _local_error(generic_model, fitted, truth, name: str) -> float:
    """Median vertex distance to the truth over the generic vertices within 30 mm of landmark ``name``, mm."""
    near = np.linalg.norm(generic_model.V - generic_model.V[generic_model.landmarks[name]], axis=1) < 30.0
    return float(np.median(np.linalg.norm(fitted.V[near] - truth.V[near], axis=1)))


def test_robust_fit_ignores_one_landmark_moved_15_mm(generic_model):
    truth = generic_model.warp(_bend)
    points = {n: truth.V[i].copy() for n, i in generic_model.landmarks.items()}
    bad = "6"  # a jaw point, as the detector gets them wrong
    clean = _local_error(generic_model, fit_model(generic_model, points)[0], truth, bad)
    points[bad] = points[bad] + 15.0 * np.array([0.6, -0.8, 0.0])
    plain = _local_error(generic_model, fit_model(generic_model, points)[0], truth, bad)
    fitted, fit = fit_model(generic_model, points, robust=RobustOptions())
    robust = _local_error(generic_model, fitted, truth, bad)
    assert fit.robust.dropped == (bad,) and bad not in fit.names
    assert plain > clean + 2.0  # the interpolant follows the moved point (clean ~0.3 mm, plain ~3.8 mm)
    assert robust < clean + 0.2  # the robust fit is (nearly) the clean one
    # a clean fit drops nothing (every leave-one-out error is below the floor)
    _, fit_clean = fit_model(generic_model, {n: truth.V[i] for n, i in generic_model.landmarks.items()}, robust=RobustOptions())
    assert fit_clean.robust.dropped == ()


def test_loo_gate_needs_both_the_relative_and_the_absolute_test():
    rng = np.random.default_rng(3)
    P = rng.normal(size=(40, 3)) * 50.0
    Q = P * 1.1 + rng.normal(size=(40, 3)) * 0.3
    Q[7] += [0.0, 0.0, 3.0]  # relatively large (>> 0.3 mm noise) but below the 5 mm floor
    names = tuple(str(i) for i in range(40))
    _, rep = robust_fit(P, Q, names)
    assert rep.dropped == ()
    Q[7] += [0.0, 0.0, 2.0 * FLOOR_MM]
    fit, rep = robust_fit(P, Q, names)
    assert rep.dropped == ("7",) and rep.loo_mm[0] > FLOOR_MM and rep.z[0] > 4.0
    z, e = loo_scores(fit)
    assert np.median(z) == pytest.approx(1.0) and e.max() < FLOOR_MM


def test_robust_fit_drops_at_most_ten_percent():
    rng = np.random.default_rng(4)
    P = rng.normal(size=(30, 3)) * 50.0
    Q = P + rng.normal(size=(30, 3)) * 0.2
    Q[:6] += np.eye(3)[np.arange(6) % 3] * 30.0  # a fifth of the points are 30 mm off
    _, rep = robust_fit(P, Q, tuple(str(i) for i in range(30)))
    assert len(rep.dropped) == 3 and min(rep.loo_mm) > FLOOR_MM


def test_sigma_combination():
    tri = np.array([0.3, 0.4, 1.0])
    np.testing.assert_allclose(combined_sigma(tri, np.array([0.4, 0.3, np.nan])), [0.5, 0.5, 1.0])
    np.testing.assert_array_equal(combined_sigma(tri, None), tri)
    w = landmark_weights(combined_sigma(tri, np.array([0.4, 0.3, 10.0])))
    assert w[0] == w[1] and w[2] < 0.01


def _stage_dirs(tmp_path, sigma_det):
    """A triangulate folder (sigma 0.3 mm) and a landmarks folder (with detections.json if sigma_det)."""
    names = ["0", "1", "2"]
    tri = tmp_path / "triangulate"
    tri.mkdir()
    pts = {n: {"xyz": [float(i), 0.0, 0.0], "sigma_mm": 0.3, "cov_mm2": (np.eye(3) * 0.03).tolist()} for i, n in enumerate(names)}
    (tri / "points3d.json").write_text(json.dumps({"sigma_px": 0.5, "points": pts, "skipped": []}))
    lm = tmp_path / "landmarks"
    lm.mkdir()
    cam = {"name": "c0", "width": 64, "height": 48, "model": "PINHOLE", "K": [[50, 0, 32], [0, 50, 24], [0, 0, 1]],
           "dist": [], "R": np.eye(3).tolist(), "t": [0, 0, 0]}
    (lm / "landmarks.json").write_text(json.dumps({"names": names, "views": [
        {"camera": cam, "source": "images/c0.png", "observed": {}, "undistorted": {}}]}))
    if sigma_det is not None:
        (lm / "detections.json").write_text(json.dumps({"names": names, "sigma_mm": sigma_det}))
    return {"landmarks": lm, "triangulate": tri}


def test_fit_stage_reads_detection_sigma_through_the_landmarks_reader(tmp_path):
    from workbench.stages import context, fit, landmarks

    inputs = _stage_dirs(tmp_path, {"0": 0.4, "1": 2.0})
    lv = landmarks.load(inputs["landmarks"])
    assert lv.sigma_mm[0] == 0.4 and np.isnan(lv.sigma_mm[2])
    _, sigma, detected = fit._load_points(context(out=tmp_path, inputs=inputs, rig=None, generic_card=None, pipeline=None))
    assert detected and sigma["0"] == pytest.approx(0.5) and sigma["2"] == pytest.approx(0.3)
    assert sigma["1"] == pytest.approx(np.hypot(0.3, 2.0))
    (tmp_path / "files").mkdir()
    plain = _stage_dirs(tmp_path / "files", None)
    _, sigma, detected = fit._load_points(context(out=tmp_path, inputs=plain, rig=None, generic_card=None, pipeline=None))
    assert not detected and landmarks.load(plain["landmarks"]).sigma_mm is None
    assert sigma == {"0": 0.3, "1": 0.3, "2": 0.3}


def test_detect_pipeline_config_parses():
    from workbench.config import load_pipeline
    from workbench.stages import STAGES

    pipe = load_pipeline(ROOT / "pipelines" / "detect.yaml", STAGES)
    cfg = pipe.section("fit")
    assert cfg.use_weights and cfg.rbf.smoothing == "auto" and cfg.robust
    assert cfg.contour_landmarks == "exclude" and cfg.silhouette_rounds > 0  # detected jaw = occluding contour
    assert pipe.section("landmarks").source == "detect"
    sample = load_pipeline(ROOT / "pipelines" / "sample.yaml", STAGES).section("fit")
    assert not sample.robust and sample.contour_landmarks == "keep"  # true jaw points are surface points


def test_fit_stage_reports_dropped_landmarks_and_final_weights(tmp_path, generic_model):
    from tests.support.stage_context import stage_context
    from workbench.rig.rigfile import load_rig
    from workbench.stages import fit as stage

    truth = generic_model.warp(_bend)
    points = {n: truth.V[i].copy() for n, i in generic_model.landmarks.items()}
    points["6"] += [9.0, -12.0, 0.0]  # 15 mm
    tri = tmp_path / "triangulate"
    tri.mkdir()
    doc = {n: {"xyz": p.tolist(), "sigma_mm": 0.3, "cov_mm2": (np.eye(3) * 0.03).tolist()} for n, p in points.items()}
    (tri / "points3d.json").write_text(json.dumps({"sigma_px": 0.5, "points": doc, "skipped": []}))
    (tmp_path / "rig.yaml").write_text("cameras:\n  - {name: c0, width: 64, height: 48}\n")
    ctx = stage_context(tmp_path / "fit", load_rig(tmp_path / "rig.yaml"), {"triangulate": tri})
    figs = stage.run(ctx, stage.Config(robust=True, use_weights=True, rbf={"smoothing": "auto"}, heatmap_png=False))
    assert figs["robust"]["dropped"] == ["6"] and figs["robust"]["residual_mm"][0] > 10.0
    assert figs["weights"]["6"] == 0.0 and figs["weights"]["0"] == pytest.approx(1.0)
    assert not figs["sigma_detection"] and figs["n_landmarks"] == len(points) - 1
    assert stage.load_fit(tmp_path / "fit")["robust"]["dropped"] == ["6"]
