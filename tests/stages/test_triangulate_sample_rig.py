"""The shipped synthetic sample rig (sample_rigs/synthetic_3cam): landmarks + triangulate with its true cameras."""

from pathlib import Path

import pytest
from tests.support.stage_context import stage_context

from workbench.io.yamlfile import read_yaml
from workbench.rig.rigfile import load_rig

RIG = Path(__file__).resolve().parents[2] / "sample_rigs" / "synthetic_3cam"


@pytest.fixture(scope="module")
def sample(tmp_path_factory):
    from workbench.pipeline import produce
    from workbench.stages import landmarks, triangulate

    rig = load_rig(RIG / "rig.yaml")
    truth = load_rig(RIG / "ground_truth" / "rig.yaml")
    cams = [truth.camera(e.name) for e in rig.entries()]  # the true calibration (no calibrate stage here)
    run = tmp_path_factory.mktemp("sample_run")
    landmarks.run(stage_context(run / "landmarks", rig, cameras=cams), landmarks.Config())
    m = produce(triangulate, stage_context(run / "triangulate", rig, {"landmarks": run / "landmarks"}), triangulate.Config(), has_ground_truth=True)
    synth = RIG / "ground_truth" / "synth.yaml"
    noise = float(read_yaml(synth).get("noise_px", 0.5)) if synth.is_file() else 0.5
    return m, noise


def test_sample_rig_triangulates_to_the_truth(sample):
    m, noise = sample
    assert m["n_truth"] == m["n_points"] >= 60  # landmarks seen in one view only are skipped
    assert 2.0 < m["nees_mean"] < 4.0
    assert m["colmap_max_diff_mm"] < 1e-4
    if noise == 0:
        assert m["rmse_mm"] < 1e-3  # landmark files carry 0.001 px rounding
    else:
        assert m["rmse_mm"] < 2 * noise
        assert 0.75 < m["sigma_pred_over_rmse"] < 1.33
        assert m["sigma_px"] == pytest.approx(noise, rel=0.25)
