"""The triangulate stage end to end on a synthetic rig folder: files, metrics, determinism, overlays."""

import numpy as np
import pytest
from tests.support.landmark_rig import write_rig_folder
from workbench.synth.three_views import head_points, three_cameras
from tests.support.stage_context import stage_context

from workbench.io.images import read_image, write_png  # noqa: E402
from workbench.io.jsonfile import read_json  # noqa: E402
from workbench.render.legend import PANEL_W  # noqa: E402
from workbench.landmarks.scheme import NAMES  # noqa: E402
from workbench.pipeline import produce  # noqa: E402
from workbench.rig.rigfile import load_rig  # noqa: E402
from workbench.stages import landmarks, triangulate  # noqa: E402


def _run(tmp_path, noise, edit=None, tag="a", cfg=None):
    cams = three_cameras()
    X = head_points(len(NAMES), seed=5)
    rig = load_rig(write_rig_folder(tmp_path / f"rig_{tag}", cams, X, list(NAMES), noise_px=noise, edit=edit))
    lm = tmp_path / f"run_{tag}" / "landmarks"
    landmarks.run(stage_context(lm, rig), landmarks.Config())
    out = tmp_path / f"run_{tag}" / "triangulate"
    m = produce(triangulate, stage_context(out, rig, {"landmarks": lm}), cfg or triangulate.Config(), has_ground_truth=True)
    return m, out, X, rig


def test_noise_free_rig_is_recovered_exactly(tmp_path):
    m, out, X, _ = _run(tmp_path, 0.0)
    assert m["n_points"] == len(NAMES) and m["n_dropped_views"] == 0
    assert m["rmse_mm"] < 1e-6 and m["max_err_mm"] < 1e-6
    assert m["colmap_max_diff_mm"] < 1e-6 and m["colmap_tri_max_diff_mm"] < 1e-6
    pts = triangulate.load(out)
    assert pts.names == list(NAMES)
    np.testing.assert_allclose(pts.X, X, atol=1e-6)
    assert (out / "points3d.ply").stat().st_size > 0


def test_noisy_rig_with_a_misplaced_view(tmp_path):
    def edit(obs):
        obs[1, 33] += [22.0, 14.0]

    m, out, X, rig = _run(tmp_path, 0.5, edit)
    doc = read_json(out / "points3d.json")
    assert m["n_dropped_views"] == 1 and m["outlier_px"] == 4.0 and doc["points"]["33"]["dropped_views"] == ["front"]
    assert doc["points"]["33"]["views"] == ["right", "left"]
    assert m["colmap_max_diff_mm"] < 1e-4
    assert m["colmap_tri_max_diff_mm"] > m["colmap_max_diff_mm"]  # pycolmap's angular start differs
    assert 0.75 < m["sigma_pred_mm"] / m["rmse_mm"] < 1.33
    assert 2.0 < m["nees_mean"] < 4.0  # chi-square with 3 dof: mean 3
    assert 0.3 < m["sigma_px"] < 0.7 and m["reproj_rms_px"] < 1.0
    # overlays: one per view, marks drawn where the landmarks are
    for cam in ("right", "front", "left"):
        img = read_image(out / "overlays" / f"{cam}.png")
        assert img.shape == (1024, 1024 + PANEL_W, 3)  # the view, then its legend
        xy = np.round(np.array(read_json(rig.root / "landmarks" / f"{cam}.json")["30"])).astype(int)
        patch = img[xy[1] - 6 : xy[1] + 7, xy[0] - 6 : xy[0] + 7]
        assert (patch != 64).any()
    # deterministic: the same inputs give byte-identical files
    m2, out2, _, _ = _run(tmp_path, 0.5, edit, tag="b")
    for f in ("points3d.json", "points3d.ply", "overlays/front.png"):
        assert (out / f).read_bytes() == (out2 / f).read_bytes(), f
    assert {k: v for k, v in m.items()} == m2


def test_overlay_uses_the_capture_image(tmp_path):
    cams = three_cameras()
    rig_path = write_rig_folder(tmp_path / "rig", cams, head_points(len(NAMES)), list(NAMES))
    doc = rig_path.read_text()
    (tmp_path / "rig" / "images").mkdir()
    for c in cams:
        write_png(tmp_path / "rig" / "images" / f"{c.name}.png", np.full((c.height, c.width, 3), 200, np.uint8))
        doc = doc.replace(f"landmarks: landmarks/{c.name}.json", f"image: images/{c.name}.png\n  landmarks: landmarks/{c.name}.json")
    rig_path.write_text(doc)
    rig = load_rig(rig_path)
    assert rig.entry("front").image == "images/front.png"
    lm = tmp_path / "run" / "landmarks"
    landmarks.run(stage_context(lm, rig), landmarks.Config())
    out = tmp_path / "run" / "tri"
    triangulate.run(stage_context(out, rig, {"landmarks": lm}), triangulate.Config(colmap_check=False))
    img = read_image(out / "overlays" / "front.png")
    assert np.median(img) == 200


def test_outlier_gate_auto_tests_marked_landmarks_and_leaves_detected_ones_to_the_landmarks_stage():
    from workbench.stages.triangulate import AUTO_OUTLIER_PX, Config, outlier_gate

    assert Config().outlier_px == "auto"
    assert outlier_gate("auto", detected=False) == AUTO_OUTLIER_PX == 4.0
    assert outlier_gate("auto", detected=True) is None
    assert outlier_gate(6.0, detected=True) == 6.0 and outlier_gate(None, detected=False) is None  # explicit wins
    with pytest.raises(ValueError):
        Config(outlier_px=0)
