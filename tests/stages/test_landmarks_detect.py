"""landmarks (source: detect) + triangulate + masks (source: detect) through the stage runner."""

import json

import numpy as np
import pytest

pytest.importorskip("dlib", reason="the 'detect' extra is not installed (pip install '.[detect]')")
pytest.importorskip("face_recognition_models", reason="the 'detect' extra is not installed (pip install '.[detect]')")

from tests.support import detect_scene as scene  # noqa: E402

from workbench.config import load_pipeline  # noqa: E402
from workbench.errors import InputError  # noqa: E402
from workbench.io.images import write_png  # noqa: E402
from workbench.io.jsonfile import write_json  # noqa: E402
from workbench.pipeline import run_pipeline  # noqa: E402
from workbench.rig.rigfile import camera_entry, write_rig  # noqa: E402
from workbench.stages import landmarks, masks, triangulate  # noqa: E402

STAGES = (landmarks, triangulate, masks)


def write_rig_folder(folder):
    head, cams, rendered = scene.rendered(seed=1, size=512)
    for sub in ("images", "masks", "ground_truth"):
        (folder / sub).mkdir(parents=True, exist_ok=True)
    entries, truth = [], []
    for cam, (rgb, mask, _) in zip(cams, rendered):
        write_png(folder / "images" / f"{cam.name}.png", rgb)
        write_png(folder / "masks" / f"{cam.name}.png", mask)
        entries.append(camera_entry(cam, image=f"images/{cam.name}.png", mask=f"masks/{cam.name}.png"))
        truth.append(camera_entry(cam))
    write_json(folder / "ground_truth" / "landmarks.json", {str(i): [float(v) for v in x] for i, x in enumerate(head.landmarks)})
    doc = {"units": "mm", "cameras": entries, "ground_truth": "ground_truth"}
    write_rig(folder / "rig.yaml", doc)
    write_rig(folder / "ground_truth" / "rig.yaml", {"units": "mm", "cameras": truth})
    return head


def test_detect_chain_without_landmark_or_mask_files(tmp_path):
    if not scene.available():
        pytest.skip(f"third-party asset {scene.ICT} is absent")
    head = write_rig_folder(tmp_path / "rig")
    (tmp_path / "card.yaml").write_text("{}\n")
    (tmp_path / "p.yaml").write_text(
        "name: t\nrig: rig/rig.yaml\ngeneric: card.yaml\nstages: [landmarks, triangulate, masks]\n"
        "landmarks: {source: detect}\nmasks: {source: detect}\ntriangulate: {colmap_check: false, overlays: false}\n"
    )
    pipe = load_pipeline(tmp_path / "p.yaml", STAGES)
    run = tmp_path / "runs" / "t"
    m = run_pipeline(pipe, STAGES, run)
    lm = m["landmarks"]
    assert lm["faces_found"] == 3 and lm["detected"] == 3 * 68
    assert 0 < lm["rejected"] < lm["detected"] // 4  # the silhouette-sliding jaw points of turned views
    assert set(lm["per_view"]) == {"right", "front", "left"}
    assert lm["per_view"]["front"]["residual_px"]["median"] < lm["per_view"]["front"]["threshold_px"]
    assert lm["gt_err_mm"]["median"] < 8.0 and lm["gt_err_px"]["all"]["median"] < 8.0
    assert set(lm["gt_err_mm"]["groups"]) == {"jaw", "brows", "nose", "eyes", "lips"} and "p95" in lm["gt_err_mm_raw"]
    assert lm["convention"] and lm["low_confidence"] == 0
    # the observations moved to the card's convention triangulate to the mapped points the landmarks stage scored
    med = _triangulated_median_err(run)
    assert abs(med - lm["gt_err_mm"]["median"]) < 0.01 and abs(med - lm["gt_err_mm_raw"]["median"]) > 0.1
    assert m["triangulate"]["n_dropped_views"] == 0 and m["triangulate"]["outlier_px"] is None  # auto: one test
    # the triangulate stage consumed the kept observations
    assert m["triangulate"]["n_points"] == lm["n_names"] >= 60
    assert m["masks"]["iou"]["min"] >= 0.95
    det = json.loads((run / "landmarks" / "detections.json").read_text())
    kept = sum(p["kept"] for v in det["views"].values() for p in v["points"].values())
    assert kept == lm["kept"] == lm["detected"] - lm["rejected"]
    assert all(0.0 <= c <= 1.0 for c in det["confidence"].values())
    assert set(det["sigma_mm"]) == set(lm_names := json.loads((run / "landmarks" / "landmarks.json").read_text())["names"])
    jaw = [det["sigma_mm"][n] for n in lm_names if int(n) < 17]
    assert np.median(jaw) > np.median([det["sigma_mm"][n] for n in lm_names if int(n) >= 27])  # the jaw is trusted least
    # byte-identical on a forced re-run
    before = (run / "landmarks" / "landmarks.json").read_bytes(), (run / "masks" / "masks" / "front.png").read_bytes()
    run_pipeline(pipe, STAGES, run, force=True)
    assert before == ((run / "landmarks" / "landmarks.json").read_bytes(), (run / "masks" / "masks" / "front.png").read_bytes())


def _triangulated_median_err(run):
    """Median error (mm) of the triangulate stage's points against the true landmarks."""
    pts = json.loads((run / "triangulate" / "points3d.json").read_text())["points"]
    truth = json.loads((run.parent.parent / "rig" / "ground_truth" / "landmarks.json").read_text())
    return float(np.median([np.linalg.norm(np.array(p["xyz"]) - truth[n]) for n, p in pts.items()]))


def test_detect_needs_images(tmp_path):
    if not scene.available():
        pytest.skip(f"third-party asset {scene.ICT} is absent")
    write_rig_folder(tmp_path / "rig")
    doc = (tmp_path / "rig" / "rig.yaml").read_text().replace("image: images/front.png", "")
    (tmp_path / "rig" / "rig.yaml").write_text(doc)
    (tmp_path / "card.yaml").write_text("{}\n")
    (tmp_path / "p.yaml").write_text("name: t\nrig: rig/rig.yaml\ngeneric: card.yaml\nstages: [landmarks]\nlandmarks: {source: detect}\n")
    pipe = load_pipeline(tmp_path / "p.yaml", STAGES)
    with pytest.raises(InputError, match="names no image"):
        run_pipeline(pipe, STAGES, tmp_path / "runs" / "t")
    assert not (tmp_path / "runs" / "t" / "landmarks").exists()
