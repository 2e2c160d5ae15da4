"""The landmarks stage: loads every capture view's file, validates, undistorts, writes landmarks.json."""

import json

import numpy as np
import pytest
from tests.support.landmark_rig import write_rig_folder
from workbench.synth.three_views import head_points, three_cameras
from tests.support.stage_context import stage_context

from workbench.errors import InputError  # noqa: E402
from workbench.landmarks.scheme import NAMES  # noqa: E402
from workbench.rig.rigfile import load_rig  # noqa: E402
from workbench.stages import landmarks as stage  # noqa: E402


def _rig(tmp_path, **kw):
    cams = three_cameras()
    return cams, load_rig(write_rig_folder(tmp_path / "rig", cams, head_points(len(NAMES)), list(NAMES), **kw))


def test_loads_validates_and_undistorts(tmp_path):
    cams, rig = _rig(tmp_path, noise_px=0.3)
    m = stage.run(stage_context(tmp_path / "out", rig), stage.Config())
    assert m["n_views"] == 3 and m["n_triangulable"] == len(NAMES)
    lv = stage.load(tmp_path / "out")
    assert lv.names == list(NAMES) and [c.name for c in lv.cameras] == [c.name for c in cams]
    for v, cam in enumerate(cams):
        np.testing.assert_array_equal(lv.cameras[v].K, cam.K)
        # undistorted points map back onto the marked ones through the lens model
        back = cam.normalized_to_pixels(cam.distort(cam.pixels_to_normalized(lv.undistorted[v])))
        np.testing.assert_allclose(back, lv.observed[v], atol=1e-9)
        assert np.abs(lv.undistorted[v] - lv.observed[v]).max() > 0.5  # the lens really distorts
    first = (tmp_path / "out" / "landmarks.json").read_bytes()
    stage.run(stage_context(tmp_path / "out2", rig), stage.Config())
    assert (tmp_path / "out2" / "landmarks.json").read_bytes() == first


def test_bad_landmark_in_a_view_names_file_and_landmark(tmp_path):
    _, rig = _rig(tmp_path)
    path = rig.root / "landmarks" / "front.json"
    doc = json.loads(path.read_text())
    doc["30"] = [4000.0, 10.0]
    path.write_text(json.dumps(doc), encoding="utf-8")
    with pytest.raises(InputError) as e:
        stage.run(stage_context(tmp_path / "out", rig), stage.Config())
    assert e.value.source == str(path) and e.value.field == "30" and "outside" in e.value.message


def test_camera_without_landmark_file(tmp_path):
    _, rig = _rig(tmp_path)
    rig.doc.cameras[1].landmarks = None
    with pytest.raises(InputError) as e:
        stage.run(stage_context(tmp_path / "out", rig), stage.Config())
    assert e.value.field == "cameras[1].landmarks"
    m = stage.run(stage_context(tmp_path / "out2", rig), stage.Config(skip_missing=True))
    assert m["n_views"] == 2


def test_check_stops_bad_files_before_any_stage_runs(tmp_path):
    _, rig = _rig(tmp_path)
    stage.check(stage_context(tmp_path / "out", rig), stage.Config())
    (rig.root / "landmarks" / "left.json").write_text('{"12": [1, NaN]}')
    with pytest.raises(InputError) as e:
        stage.check(stage_context(tmp_path / "out", rig), stage.Config())
    assert e.value.field == "12" and e.value.source.endswith("left.json")
