"""landmarks + triangulate through the real stage runner: metrics.json keys, caching, check-colmap."""

import json

import pytest

from tests.support.landmark_rig import write_rig_folder
from workbench.commands.check_colmap import check_colmap
from workbench.config import load_pipeline  # noqa: E402
from workbench.errors import InputError  # noqa: E402
from workbench.landmarks.scheme import NAMES  # noqa: E402
from workbench.pipeline import run_pipeline  # noqa: E402
from workbench.stages import landmarks, triangulate  # noqa: E402
from workbench.synth.three_views import head_points, three_cameras

STAGES = (landmarks, triangulate)


def test_pipeline_metrics_and_cache(tmp_path):
    write_rig_folder(tmp_path / "rig", three_cameras(), head_points(len(NAMES)), list(NAMES), noise_px=0.5)
    (tmp_path / "card.yaml").write_text("{}\n")
    (tmp_path / "p.yaml").write_text(
        "name: t\nrig: rig/rig.yaml\ngeneric: card.yaml\nstages: [landmarks, triangulate]\n"
        "triangulate: {overlay_magnify: 10}\n"
    )
    pipe = load_pipeline(tmp_path / "p.yaml", STAGES)
    run = tmp_path / "runs" / "t"
    m = run_pipeline(pipe, STAGES, run)
    t = m["triangulate"]
    for key in ("reproj_rms_px", "rmse_mm", "max_err_mm", "sigma_pred_mm", "colmap_max_diff_mm"):
        assert isinstance(t[key], float), key
    assert t["colmap_max_diff_mm"] < 1e-4
    assert json.loads((run / "metrics.json").read_text())["triangulate"]["n_points"] == len(NAMES)
    m2 = run_pipeline(pipe, STAGES, run)
    assert m2["triangulate"]["skipped"] and m2["triangulate"]["rmse_mm"] == t["rmse_mm"]
    res = check_colmap(run)
    assert res.max_diff_mm < 1e-4 and res.names == list(NAMES)
    with pytest.raises(InputError):
        load_pipeline(tmp_path / "p.yaml", STAGES, ["triangulate.outlier_px=-1"])
