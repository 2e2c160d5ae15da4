"""The annotation page's server, through Flask's test client: state, save, re-triangulation, epipolar curves,
pre-fill sources, and the command's one-line errors.

The rig is a copy of the sample rig's capture cameras in tmp_path (the sample rig is never
written); the run holds the TRUE cameras and 3D landmarks, so the true marks re-triangulate
with ~0 error and lie exactly on each other's epipolar curves.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.support.annotate_rig import annotate_rig, annotate_run, true_cameras, true_points
from tests.support.cli import one_line_error
from workbench.cli import main
from workbench.commands.annotate.server import create_app
from workbench.commands.annotate.session import open_session
from workbench.landmarks.io import dumps_landmarks, read_landmarks
from workbench.landmarks.scheme import NAMES


@pytest.fixture
def client(tmp_path):
    rig, run = annotate_rig(tmp_path), annotate_run(tmp_path)
    return create_app(open_session(rig, run, detect=False)).test_client(), rig


def true_marks() -> dict[str, dict[str, list[float]]]:
    """camera -> {name: [x, y]} of the true 3D landmarks projected by the true cameras (inside the image)."""
    names, X = true_points()
    out = {}
    for cam in true_cameras():
        uv, z = cam.project(X)
        ok = (z > 0) & cam.in_image(uv)
        out[cam.name] = {n: uv[i].tolist() for i, n in enumerate(names) if ok[i]}
    return out


def test_state_lists_the_views_their_sources_and_the_scheme(client):
    c, rig = client
    st = c.get("/api/state").get_json()
    assert st["names"] == list(NAMES) and st["calibrated"] is True
    assert [v["name"] for v in st["views"]] == ["right", "center", "left"]
    for v in st["views"]:
        assert v["source"] == f"file {v['name']}.json" and v["declared"]
        assert v["points"] == {n: p.tolist() for n, p in read_landmarks(rig / "landmarks" / f"{v['name']}.json").items()}
        assert c.get(f"/{v['image']}").status_code == 200
    page = c.get("/").get_data(as_text=True)
    assert "static/annotate.js" in page and "http" not in page.replace("http-equiv", "")  # nothing from the network
    assert c.get("/static/annotate.js").status_code == 200 and c.get("/static/annotate.css").status_code == 200
    svg = c.get("/chart.svg").get_data(as_text=True)
    assert all(f'class="lm" data-name="{n}"' in svg for n in NAMES)


def test_save_writes_the_readers_format_byte_for_byte(client):
    c, rig = client
    marks = {v["name"]: v["points"] for v in c.get("/api/state").get_json()["views"]}
    marks["left"]["30"] = [400.25, 512.125000001]
    marks["left"]["31"] = None  # marked unseen: absent from the file
    center = rig / "landmarks" / "center.json"
    center.write_text(json.dumps(json.loads(center.read_text())))  # a hand-written layout, same points
    before_center = center.read_bytes()
    r = c.post("/api/save", json={"marks": marks})
    assert r.status_code == 200, r.get_json()
    doc = r.get_json()
    assert doc["written"] == [str(rig / "landmarks" / "left.json")] and doc["notes"] == []
    text = (rig / "landmarks" / "left.json").read_text(encoding="utf-8")
    got = read_landmarks(rig / "landmarks" / "left.json", 1024, 1024)
    assert text == dumps_landmarks(got)
    assert got["30"].tolist() == [400.25, 512.125000001] and "31" not in got
    assert (rig / "landmarks" / "center.json").read_bytes() == before_center  # unchanged views are not rewritten
    assert not list((rig / "landmarks").glob(".*"))  # no temporary file left


@pytest.mark.parametrize("bad, says", [
    ({"30": [1024.0, 10.0]}, "30: point [1024.00, 10.00] lies outside the 1024x1024 image"),
    ({"nose": [10.0, 10.0]}, "nose: unknown landmark name"),
    ({"30": ["10", 10]}, "30: expected [x, y]"),
])
def test_save_refuses_a_bad_point_and_writes_nothing(client, bad, says):
    c, rig = client
    marks = {v["name"]: v["points"] for v in c.get("/api/state").get_json()["views"]}
    marks["center"]["30"] = [500.0, 500.0]  # a valid change in another view: not written either
    marks["left"] |= bad
    before = {p.name: p.read_bytes() for p in (rig / "landmarks").iterdir()}
    r = c.post("/api/save", json={"marks": marks})
    assert r.status_code == 400
    error = r.get_json()["error"]
    assert error.startswith(str(rig / "landmarks" / "left.json")) and says in error and "\n" not in error
    assert {p.name: p.read_bytes() for p in (rig / "landmarks").iterdir()} == before


def test_save_refuses_a_camera_the_rig_does_not_have(client):
    c, _ = client
    r = c.post("/api/save", json={"marks": {"side": {"30": [1.0, 2.0]}}})
    assert r.status_code == 400 and "no capture camera named 'side'" in r.get_json()["error"]
    assert c.post("/api/save", data="[1, 2]", content_type="application/json").status_code == 400


def test_posts_from_another_site_are_refused(client):
    c, rig = client
    before = (rig / "landmarks" / "left.json").read_bytes()
    r = c.post("/api/save", json={"marks": {"left": {}}}, headers={"Origin": "http://evil.example"})
    assert r.status_code == 403 and (rig / "landmarks" / "left.json").read_bytes() == before
    assert c.post("/api/save", data='{"marks": {}}', content_type="text/plain").status_code == 400  # JSON only


def test_retriangulation_errors_are_zero_for_true_marks_and_grow_when_one_moves(client):
    c, _ = client
    marks = true_marks()
    errors = c.post("/api/triangulate", json={"marks": marks}).get_json()["errors"]
    assert max(e for view in errors.values() for e in view.values()) < 1e-6
    assert set(errors["center"]) == set(marks["center"])
    marks["left"]["30"] = [marks["left"]["30"][0], marks["left"]["30"][1] + 12.0]  # across the epipolar lines
    moved = c.post("/api/triangulate", json={"marks": marks}).get_json()["errors"]
    assert moved["left"]["30"] > 5 and moved["center"]["30"] > 1 and moved["right"]["30"] > 1
    assert moved["left"]["8"] < 1e-6  # the other points are untouched


def test_epipolar_curve_passes_through_the_true_match(client):
    c, _ = client
    marks = true_marks()
    for name in ("30", "36", "8"):
        src = {cam: marks[cam][name] for cam in ("left", "right") if name in marks[cam]}
        curves = c.post("/api/epipolar", json={"target": "center", "marks": src}).get_json()["curves"]
        assert set(curves) == set(src)
        for cam, pts in curves.items():
            assert distance_to_polyline(np.array(marks["center"][name]), np.array(pts)) < 0.05, (name, cam)


def distance_to_polyline(p: np.ndarray, line: np.ndarray) -> float:
    a, b = line[:-1], line[1:]
    t = np.clip(np.sum((p - a) * (b - a), axis=1) / np.sum((b - a) ** 2, axis=1), 0, 1)
    return float(np.min(np.linalg.norm(a + t[:, None] * (b - a) - p, axis=1)))


def test_prefill_from_the_runs_points_and_save_where_rig_yaml_names_no_file(tmp_path):
    rig, run = annotate_rig(tmp_path, declare_landmarks=False), annotate_run(tmp_path)
    session = open_session(rig, run, detect=False)
    want = true_marks()
    for v in session.views:
        assert v.source.startswith("the run's triangulated points projected") and not v.declared
        assert set(v.points) == set(want[v.name])
        assert np.allclose([v.points[n] for n in want[v.name]], [want[v.name][n] for n in want[v.name]], atol=1e-9)
    c = create_app(session).test_client()
    doc = c.post("/api/save", json={"marks": {"center": session.view("center").points}}).get_json()
    assert doc["written"] == [str(rig / "landmarks" / "center.json")]
    assert doc["notes"] == ["rig.yaml names no landmark file for camera 'center': add `landmarks: landmarks/center.json` to its "
                            "entry (and landmarks.source: files in the pipeline) so the pipeline reads it"]
    again = open_session(rig, run, detect=False).view("center")  # the next session starts from the file
    assert again.source == "file center.json (rig.yaml does not name it)"


def test_without_a_run_nothing_is_calibrated_and_no_file_means_no_points(tmp_path):
    rig = annotate_rig(tmp_path, declare_landmarks=False)
    session = open_session(rig, detect=False)
    assert not session.calibrated and all(v.points == {} and v.source.startswith("none") for v in session.views)
    c = create_app(session).test_client()
    assert c.post("/api/triangulate", json={"marks": true_marks()}).get_json()["errors"] == {}
    assert c.post("/api/epipolar", json={"target": "center", "marks": {}}).get_json() == {"curves": {}}


def test_prefill_by_detection_when_the_extra_is_installed(tmp_path):
    try:
        import dlib  # noqa: F401
        import face_recognition_models  # noqa: F401
    except ImportError:
        pytest.skip("the 'detect' extra is not installed")
    from workbench.io.yamlfile import read_yaml, write_yaml

    rig = annotate_rig(tmp_path)
    doc = read_yaml(rig / "rig.yaml")
    del doc["cameras"][1]["landmarks"]  # center: no file, no run -> detection (the others keep their files)
    write_yaml(rig / "rig.yaml", doc)
    (rig / "landmarks" / "center.json").unlink()
    session = open_session(rig)
    assert [v.source.split(" (")[0] for v in session.views] == ["file right.json", "detection", "file left.json"]
    view = session.view("center")
    assert view.source.startswith("detection (dlib") and len(view.points) >= 60
    truth = true_marks()["center"]
    err = [np.hypot(*np.subtract(view.points[n], truth[n])) for n in view.points if n in truth]
    assert np.median(err) < 15  # detection lands on the face (the page's user corrects the rest)


def test_bad_input_is_one_line_naming_the_file(tmp_path, capsys):
    assert "rig folder not found" in one_line_error(capsys, ["annotate", str(tmp_path / "nope"), "--no-browser"])
    (tmp_path / "empty").mkdir()
    assert f"{tmp_path / 'empty' / 'rig.yaml'}" in one_line_error(capsys, ["annotate", str(tmp_path / "empty"), "--no-browser"])
    (tmp_path / "broken").mkdir()
    (tmp_path / "broken" / "rig.yaml").write_text("cameras: [{name: a}]\n")
    err = one_line_error(capsys, ["annotate", str(tmp_path / "broken"), "--no-browser"])
    assert "rig.yaml: cameras[0]" in err
    rig = annotate_rig(tmp_path)
    run = annotate_run(tmp_path, with_points=False)
    (run / "calibrate" / "manifest.json").unlink()
    err = one_line_error(capsys, ["annotate", str(rig), "--run", str(run), "--no-browser"])
    assert f"{run / 'calibrate'}: rig.yaml: this run has no cameras" in err
    err = one_line_error(capsys, ["annotate", str(rig), "--run", str(tmp_path / "norun"), "--no-browser"])
    assert "--run: run folder not found" in err
    assert "--port" in one_line_error(capsys, ["annotate", str(rig), "--port", "70000", "--no-browser"])


def test_the_landmark_files_are_written_atomically(client, monkeypatch):
    """A failing write leaves the old file whole and no temporary file behind."""
    c, rig = client
    marks = {v["name"]: v["points"] for v in c.get("/api/state").get_json()["views"]}
    marks["left"]["30"] = [300.0, 300.0]
    before = (rig / "landmarks" / "left.json").read_bytes()

    def fail(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr("os.replace", fail)
    r = c.post("/api/save", json={"marks": marks})
    assert r.status_code == 500 and r.get_json()["error"] == f"{rig / 'landmarks' / 'left.json'}: cannot write (disk full)"
    assert (rig / "landmarks" / "left.json").read_bytes() == before
    assert sorted(p.name for p in (rig / "landmarks").iterdir()) == ["center.json", "left.json", "right.json"]


def test_the_command_serves_the_page_until_interrupted(tmp_path):
    """``workbench annotate RIG --port 0 --no-browser`` in a subprocess: it prints each view's source and the
    URL, answers there, and Ctrl+C (SIGINT) ends it with code 0."""
    import os
    import re
    import signal
    import subprocess
    import sys
    import urllib.request

    from tests.support.paths import REPO

    rig = annotate_rig(tmp_path)
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen([sys.executable, "-m", "workbench", "annotate", str(rig), "--port", "0", "--no-browser"],
                            cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        lines = []
        while not lines or "serving" not in lines[-1]:
            line = proc.stdout.readline()
            assert line, proc.stderr.read()
            lines.append(line.strip())
        assert lines[:3] == ["annotate: right: 60 points from file right.json", "annotate: center: 69 points from file center.json",
                             "annotate: left: 60 points from file left.json"]
        url = re.search(r"http://127\.0\.0\.1:\d+/", lines[-1]).group(0)
        with urllib.request.urlopen(url + "api/state", timeout=30) as r:
            assert [v["name"] for v in json.load(r)["views"]] == ["right", "center", "left"]
    finally:
        proc.send_signal(signal.SIGINT)
        code = proc.wait(timeout=30)
    assert code == 0
