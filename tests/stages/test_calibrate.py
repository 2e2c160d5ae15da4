"""The calibrate stage on a rendered synthetic rig: outputs, metrics, bad input, determinism."""

from pathlib import Path

import cv2
import numpy as np
import pycolmap
import pytest
from tests.support.stage_context import run_calibrate
from tests.support.calib_scenes import write_image_rig

from workbench.errors import InputError
from workbench.rig.rigfile import load_rig


@pytest.fixture(scope="module")
def rigdir(tmp_path_factory):
    d = tmp_path_factory.mktemp("calibrig")
    truth = write_image_rig(d, n_boards=5)
    return d, truth


def test_dlt_stage_writes_a_calibrated_rig_and_colmap_model(rigdir, tmp_path):
    d, truth = rigdir
    out = tmp_path / "run" / "calibrate"
    m, cams = run_calibrate(d / "rig.yaml", out, method="dlt")
    assert m["rms_px"]["overall"] < 0.3
    assert m["focal_err_pct"]["max"] < 1.5 and m["center_err_mm"]["max"] < 5 and m["rot_err_deg"]["max"] < 0.5
    for name, e in m["reproj_px"].items():  # pycolmap's projection agrees with ours
        assert abs(e["rms"] - m["rms_px"][name]) < 1e-6
    assert all(v["mean"] < 0.3 for v in m["sampson_px"].values())
    # the written rig is a valid rig file whose paths resolve from the stage folder
    rig = load_rig(out / "rig.yaml")
    assert rig.resolve(rig.doc.calibration.object.images["cam0"]).is_file()
    assert [c.name for c in cams] == [c.name for c in truth]
    # COLMAP model: +0.5 principal point, same focal length, binary and text agree
    for sub in ("bin", "text"):
        rec = pycolmap.Reconstruction(str(out / "colmap" / sub))
        cam = rec.cameras[1]
        assert np.allclose(cam.params[:4], [cams[0].K[0, 0], cams[0].K[1, 1], cams[0].K[0, 2] + 0.5, cams[0].K[1, 2] + 0.5])
        assert rec.num_points3D() > 50


def test_zhang_epipolar_stage_and_determinism(rigdir, tmp_path):
    d, _ = rigdir
    a, b = tmp_path / "a" / "calibrate", tmp_path / "b" / "calibrate"
    m, _ = run_calibrate(d / "rig.yaml", a, method="zhang", extrinsics="epipolar")
    run_calibrate(d / "rig.yaml", b, method="zhang", extrinsics="epipolar")
    assert m["rms_px"]["overall"] < 0.3 and m["center_err_mm"]["max"] < 5
    for f in ["rig.yaml", "colmap/bin/cameras.bin", "colmap/bin/images.bin", "colmap/bin/points3D.bin", "colmap/text/images.txt"]:
        assert (a / f).read_bytes() == (b / f).read_bytes(), f


def _copy_rig(src: Path, dst: Path) -> Path:
    import shutil

    shutil.copytree(src, dst)
    return dst / "rig.yaml"


def test_wrong_image_size_names_camera_and_file(rigdir, tmp_path):
    rig = _copy_rig(rigdir[0], tmp_path / "rig")
    p = tmp_path / "rig/calib/object_cam1.png"
    cv2.imwrite(str(p), cv2.resize(cv2.imread(str(p)), (320, 240)))
    out = tmp_path / "out"
    with pytest.raises(InputError) as e:
        run_calibrate(rig, out, method="dlt")
    assert "object_cam1.png" in str(e.value) and "cam1" in str(e.value) and "320x240" in str(e.value)
    assert not any(out.iterdir())  # nothing half-written


def test_camera_that_never_sees_the_target(rigdir, tmp_path):
    rig = _copy_rig(rigdir[0], tmp_path / "rig")
    p = tmp_path / "rig/calib/object_cam2.png"
    cv2.imwrite(str(p), np.full((480, 640), 128, np.uint8))
    with pytest.raises(InputError) as e:
        run_calibrate(rig, tmp_path / "out", method="dlt")
    assert "object_cam2.png" in str(e.value) and "'cam2'" in str(e.value) and "0 corners" in str(e.value)


def test_too_few_corners(rigdir, tmp_path):
    rig = _copy_rig(rigdir[0], tmp_path / "rig")
    p = tmp_path / "rig/calib/object_cam0.png"
    img = cv2.imread(str(p), 0)
    img[:, : int(img.shape[1] * 0.6)] = 128  # hide most of the object
    cv2.imwrite(str(p), img)
    with pytest.raises(InputError, match=r"object_cam0.png.*'cam0': \d+ corners"):
        run_calibrate(rig, tmp_path / "out", method="dlt", min_corners=40)


def test_zhang_camera_without_board_views(rigdir, tmp_path):
    rig = _copy_rig(rigdir[0], tmp_path / "rig")
    for p in (tmp_path / "rig/calib").glob("board_cam1_*.png"):
        cv2.imwrite(str(p), np.full((480, 640), 128, np.uint8))
    with pytest.raises(InputError, match=r"'cam1' sees the board in 0 views.*board_cam1_00.png"):
        run_calibrate(rig, tmp_path / "out", method="zhang")


def test_dlt_needs_an_object(rigdir, tmp_path):
    from workbench.io.yamlfile import read_yaml, write_yaml

    rig = _copy_rig(rigdir[0], tmp_path / "rig")
    doc = read_yaml(rig)
    del doc["calibration"]["object"]
    write_yaml(rig, doc)
    with pytest.raises(InputError, match="calibration.object"):
        run_calibrate(rig, tmp_path / "out", method="dlt")


def test_camera_seeing_one_plane_only_is_refused_by_dlt(rigdir, tmp_path):
    from workbench.io.yamlfile import read_yaml, write_yaml

    rig = _copy_rig(rigdir[0], tmp_path / "rig")
    doc = read_yaml(rig)
    doc["calibration"]["object"]["planes"] = doc["calibration"]["object"]["planes"][:1]  # a planar "object"
    write_yaml(rig, doc)
    with pytest.raises(InputError, match=r"object_cam0.png.*cam0.*coplanar"):
        run_calibrate(rig, tmp_path / "out", method="dlt", min_corners=6)


def test_compare_opencv_reports_the_peer(rigdir, tmp_path):
    m, _ = run_calibrate(rigdir[0] / "rig.yaml", tmp_path / "calibrate", method="zhang", compare_opencv=True)
    peer = m["opencv_alone"]
    assert set(peer) >= {"rms_px", "focal_err_pct", "pp_err_px", "rot_err_deg", "center_err_mm"}
    assert m["rms_px"]["overall"] <= peer["rms_px"]["overall"]


def test_check_refuses_a_missing_calibration_image_before_any_work(rigdir, tmp_path):
    rig = _copy_rig(rigdir[0], tmp_path / "rig")
    (tmp_path / "rig/calib/board_cam2_03.png").unlink()
    with pytest.raises(InputError, match=r"calibration.board.images.cam2\[3\].*not found"):
        run_calibrate(rig, tmp_path / "out", method="zhang")
