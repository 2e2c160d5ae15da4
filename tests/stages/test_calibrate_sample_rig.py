"""The calibrate stage on the shipped sample rig."""

from pathlib import Path

import pytest
from tests.support.stage_context import run_calibrate

SAMPLE = Path(__file__).resolve().parents[2] / "sample_rigs" / "synthetic_3cam" / "rig.yaml"


@pytest.mark.slow
@pytest.mark.parametrize("method,extrinsics", [("dlt", "from_target"), ("zhang", "epipolar")])
def test_sample_rig_calibrates_within_the_targets(tmp_path, method, extrinsics):
    m, cams = run_calibrate(SAMPLE, tmp_path / "run" / "calibrate", method=method, extrinsics=extrinsics, allow_weak=False)
    assert len(cams) == 3
    # the README's calibration targets (the sample's 18 x 13 board keeps the principal point's Cramer-Rao bound below them)
    assert m["rms_px"]["overall"] < 0.3
    assert m["focal_err_pct"]["max"] < 0.2
    assert m["pp_err_px"]["max"] < 1.0
    assert m["rot_err_deg"]["max"] < 0.05
    assert m["center_err_mm"]["max"] < 0.5
    # the lenses' tangential terms are estimated where they are strong enough to matter
    assert m["distortion_model"].startswith("auto: ")


@pytest.fixture(scope="module")
def left_without_board_views(tmp_path_factory):
    """A copy of the sample rig whose left camera's 24 board views are all its face photo (no board)."""
    import shutil

    rig = tmp_path_factory.mktemp("weak") / "rig"
    shutil.copytree(SAMPLE.parent, rig)
    for p in (rig / "calib").glob("board_left_*.png"):
        shutil.copyfile(rig / "images" / "left.png", p)
    return rig / "rig.yaml"


def test_a_camera_without_usable_board_views_is_refused_in_one_line(left_without_board_views, tmp_path):
    from workbench.errors import InputError

    out = tmp_path / "calibrate"
    with pytest.raises(InputError) as e:
        run_calibrate(left_without_board_views, out, allow_weak=False)
    line = str(e.value)
    assert "\n" not in line
    assert line.startswith(f"{left_without_board_views}: cameras[2]: camera 'left' is not determined"), line
    assert "calibrate.max_sigma_pp_px" in line and "calibrate.max_sigma_center_mm" in line and "allow_weak" in line
    assert not any(out.iterdir())  # nothing written


def test_allow_weak_calibrates_it_with_a_loud_warning(left_without_board_views, tmp_path, caplog):
    with caplog.at_level("WARNING", logger="workbench"):
        m, _ = run_calibrate(left_without_board_views, tmp_path / "calibrate", allow_weak=True)
    warned = [r.getMessage() for r in caplog.records if r.levelname == "WARNING"]
    assert len(warned) == 1 and "WEAK CALIBRATION" in warned[0] and "cameras[2]" in warned[0], warned
    s = m["sigma"]
    assert set(s) == {"right", "center", "left"} and set(s["left"]) == {"fx", "fy", "cx", "cy", "rot_deg", "center_mm"}
    assert s["left"]["center_mm"] > 1.0 > s["right"]["center_mm"]
