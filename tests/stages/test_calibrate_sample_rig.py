"""The calibrate stage on the shipped sample rig."""

from pathlib import Path

import pytest
from tests.support.stage_context import run_calibrate

SAMPLE = Path(__file__).resolve().parents[2] / "sample_rigs" / "synthetic_3cam" / "rig.yaml"


@pytest.mark.slow
@pytest.mark.parametrize("method,extrinsics", [("dlt", "from_target"), ("zhang", "epipolar")])
def test_sample_rig_calibrates_within_the_targets(tmp_path, method, extrinsics):
    m, cams = run_calibrate(SAMPLE, tmp_path / "run" / "calibrate", method=method, extrinsics=extrinsics)
    assert len(cams) == 3
    # the README's calibration targets (the sample's 18 x 13 board keeps the principal point's Cramer-Rao bound below them)
    assert m["rms_px"]["overall"] < 0.3
    assert m["focal_err_pct"]["max"] < 0.2
    assert m["pp_err_px"]["max"] < 1.0
    assert m["rot_err_deg"]["max"] < 0.05
    assert m["center_err_mm"]["max"] < 0.5
    # the lenses' tangential terms are estimated where they are strong enough to matter
    assert m["distortion_model"].startswith("auto: ")
