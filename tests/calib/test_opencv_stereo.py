"""Real photographs: OpenCV's stereo chessboard samples; our stereo RMS vs cv2.stereoCalibrate."""

import pytest
from tests.support.paths import asset

from workbench.calib.solve import calibrate, opencv_route


@pytest.fixture(scope="module")
def stereo():
    from workbench.calib.stereo_photos import load_observations

    return load_observations(asset("opencv_stereo", "left01.jpg").parent)


def test_all_pairs_detected(stereo):
    _, obs, n = stereo
    assert n == 13 and len(obs) == 13 * 2 * 54


def test_stereo_rms_within_two_percent_of_opencv(stereo):
    tmpl, obs, n = stereo
    ours = calibrate(tmpl, obs, n, "zhang", "from_target", refine=True)
    cv = opencv_route(tmpl, obs, n)
    r_ours, r_cv = ours.rms_px["overall"], cv.info["stereo_rms_px"]["left-right"]
    assert abs(cv.rms_px["overall"] - r_cv) < 1e-3 * r_cv  # our RMS of OpenCV's cameras = OpenCV's figure
    assert r_ours <= r_cv * 1.02  # the joint solve may only be better
    assert r_ours >= r_cv * 0.98  # ... and not by more than a refinement of intrinsics can give
    assert 0.3 < r_cv < 0.6
    # baseline ~3.34 squares, nearly pure x-translation (SOURCE.md)
    t = ours.cameras[1].t - ours.cameras[1].R @ ours.cameras[0].R.T @ ours.cameras[0].t
    assert abs(abs(t[0]) - 3.34) < 0.1 and abs(t[1]) < 0.2 and abs(t[2]) < 0.2
