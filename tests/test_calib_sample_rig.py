"""The calibrate stage on the shipped sample rig (skipped until sample_rigs/synthetic_3cam exists)."""

from pathlib import Path

import pytest
from calib_stagectx import run_stage

SAMPLE = Path(__file__).resolve().parents[1] / "sample_rigs" / "synthetic_3cam" / "rig.yaml"


@pytest.mark.skipif(not SAMPLE.is_file(), reason="sample_rigs/synthetic_3cam not present (synth branch not merged)")
def test_sample_rig_calibrates_within_the_data_limited_bounds(tmp_path):
    m, cams = run_stage(SAMPLE, tmp_path / "run" / "calibrate", method="dlt")
    assert len(cams) == 3
    assert m["rms_px"]["overall"] < 0.3
    assert m["focal_err_pct"]["max"] < 0.2
    assert m["center_err_mm"]["max"] < 1.0
    assert m["rot_err_deg"]["max"] < 0.2
    # the principal point is only weakly determined by this rig's target views (narrow field of
    # view, boards near the image centre): ~2 px standard deviation (see the benchmark)
    assert m["pp_err_px"]["max"] < 8.0
