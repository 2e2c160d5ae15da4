"""The calibrate stage on the shipped sample rig (skipped until sample_rigs/synthetic_3cam exists)."""

from pathlib import Path

import pytest
from calib_stagectx import run_stage

SAMPLE = Path(__file__).resolve().parents[1] / "sample_rigs" / "synthetic_3cam" / "rig.yaml"


@pytest.mark.slow
@pytest.mark.skipif(not SAMPLE.is_file(), reason="sample_rigs/synthetic_3cam not present (synth branch not merged)")
def test_sample_rig_calibrates_within_the_data_limited_bounds(tmp_path):
    m, cams = run_stage(SAMPLE, tmp_path / "run" / "calibrate", method="dlt")
    assert len(cams) == 3
    assert m["rms_px"]["overall"] < 0.3
    assert m["focal_err_pct"]["max"] < 0.2
    assert m["center_err_mm"]["max"] < 1.0
    assert m["rot_err_deg"]["max"] < 0.2
    # the principal point is only weakly determined by this rig's target views (f ~ 2.9 x image
    # width, boards near the image centre): with ideal i.i.d. 0.07 px noise on the very same corner
    # sets the solver still lands 1-7 px off (4 noise seeds), so this bound is the data's, not ours
    assert m["pp_err_px"]["max"] < 8.0
