"""``workbench annotate --mesh``: the shipped generic head (its PLY) as a rig of virtual cameras.

The true landmark vertices projected into the virtual views are the marks: saving must give
back the vertices (one-view marks by the ray hit, several by triangulation snapped to the
surface), in a file ``workbench card`` takes as it is; a saved file pre-fills the next session;
bad input is one line, exit 2.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.support.cli import one_line_error
from workbench.cli import main
from workbench.commands.annotate.mesh_views import VIEWS, MeshRequest, open_mesh_session, visible
from workbench.commands.annotate.server import create_app, state_document
from workbench.generic import card_landmarks as cl
from workbench.generic.model import default_card_path

PLY = default_card_path().with_suffix(".ply")
SMALL = {"size": 400, "supersample": 1}
"""Small views (the geometry does not depend on the image size): a session opens in about a second."""


def mesh_session(tmp_path, out_name="head_landmarks.json", **kw):
    return open_mesh_session(MeshRequest(PLY, tmp_path / out_name, **(SMALL | kw)))


def truth(generic_model):
    names = list(generic_model.landmarks)
    return names, generic_model.V[[generic_model.landmarks[n] for n in names]]


def projected_marks(session, names, X, views=None) -> dict:
    """camera -> {name: [x, y]}: each point in every view (of ``views``) that sees it, and a point no
    view sees in every view it projects into (as the page's pre-fill does)."""
    scene = session.mesh.scene
    seen = np.array([visible(scene, v.camera, X) for v in session.views])
    marks = {}
    for k, v in enumerate(session.views):
        if views is not None and v.name not in views:
            continue
        uv, z = v.camera.project(X)
        use = seen[k] | (~seen.any(axis=0) & (z > 0) & v.camera.in_image(uv))
        marks[v.name] = {n: uv[i].tolist() for i, n in enumerate(names) if use[i]}
    return marks


def saved(client, marks):
    r = client.post("/api/save", json={"marks": marks})
    assert r.status_code == 200, r.get_json()
    return r.get_json()


def test_the_views_are_a_calibrated_rig_facing_the_head_frame(tmp_path):
    s = mesh_session(tmp_path)
    st = state_document(s)
    assert [v["name"] for v in st["views"]] == [n for n, _ in VIEWS] and st["calibrated"] is True
    assert all(v["points"] == {} for v in st["views"]) and "front (+z" in s.notes[0] and "head frame" in s.notes[0]
    front = s.views[0].camera
    assert np.allclose(front.R[2], [0, 0, -1]) and np.allclose(front.R[1], [0, -1, 0])  # looks along -z, +y up
    lo, hi = s.mesh.V.min(axis=0), s.mesh.V.max(axis=0)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    for v in s.views:  # the whole bounding box is in every view
        uv, z = v.camera.project(corners)
        assert np.all(z > 0) and np.all(v.camera.in_image(uv))
    c = create_app(s).test_client()
    png = c.get(f"/{st['views'][0]['image']}")
    assert png.status_code == 200 and png.mimetype == "image/png" and png.data[:4] == b"\x89PNG"


def test_saved_points_are_the_true_vertices_and_card_takes_them(tmp_path, generic_model):
    s = mesh_session(tmp_path)
    names, X = truth(generic_model)
    doc = saved(create_app(s).test_client(), projected_marks(s, names, X))
    out = tmp_path / "head_landmarks.json"
    assert doc["written"] == [str(out)] and doc["notes"] == []
    got = json.loads(out.read_text())
    assert list(got) == names  # scheme order, every point
    err = np.linalg.norm(np.array([got[n] for n in names]) - X, axis=1)
    assert err.max() < 0.5, dict(zip(names, err.round(3)))
    # workbench card's own reading: units mm, every point snapped onto its true vertex
    entries = cl.read_landmark_file(out)
    P = cl.file_positions(entries, generic_model.V, np.arange(len(generic_model.V)), out)
    assert cl.mm_per_unit(P, "auto", out) == 1.0
    skin_F = generic_model.F  # the shipped head's landmarks are all on its skin
    idx, _ = cl.snap_to_skin(np.array([P[n] for n in names]), generic_model.V, skin_F)
    assert idx.tolist() == [generic_model.landmarks[n] for n in names]


def test_a_one_view_mark_is_the_ray_hit(tmp_path, generic_model):
    s = mesh_session(tmp_path)
    names, X = truth(generic_model)
    seen = visible(s.mesh.scene, s.views[0].camera, X)
    marks = projected_marks(s, [n for n, k in zip(names, seen) if k], X[seen], views={"front"})
    saved(create_app(s).test_client(), marks)
    got = json.loads((tmp_path / "head_landmarks.json").read_text())
    assert sorted(got) == sorted(marks["front"]) and len(got) > 50
    err = np.linalg.norm(np.array([got[n] for n in names if n in got]) - X[seen], axis=1)
    assert err.max() < 0.1


def test_a_saved_file_prefills_one_view_per_point_and_resaves_unchanged(tmp_path, generic_model):
    names, X = truth(generic_model)
    out = tmp_path / "head_landmarks.json"
    out.write_text(json.dumps(generic_model.landmarks))  # vertex indices, as workbench card also reads them
    s = mesh_session(tmp_path)
    per_view = [v.points for v in s.views]
    assert all(v.source.startswith("file head_landmarks.json") for v in s.views)
    assert sorted(n for p in per_view for n in p) == sorted(names + ["60", "63", "64"] * 4)  # seen nowhere: in every view but one
    assert "no view sees 60, 63, 64" in s.notes[-1]
    assert saved(create_app(s).test_client(), {v.name: v.points for v in s.views})["unchanged"] == [str(out)]
    marks = {v.name: v.points for v in s.views}
    view = next(v for v, p in marks.items() if "30" in p)
    marks[view]["30"] = [marks[view]["30"][0] + 3.0, marks[view]["30"][1]]  # 3 px: the nose tip moves, nothing else
    saved(create_app(s).test_client(), marks)
    got = json.loads(out.read_text())
    assert {n: v for n, v in got.items() if n != "30"} == {n: v for n, v in generic_model.landmarks.items() if n != "30"}
    assert 1.0 < np.linalg.norm(np.array(got["30"]) - X[names.index("30")]) < 5.0


def test_a_mark_on_the_background_saves_nothing(tmp_path, generic_model):
    s = mesh_session(tmp_path)
    names, X = truth(generic_model)
    marks = projected_marks(s, names, X)
    for view in marks.values():
        view.pop("30", None)
    marks["front"]["30"] = [2.0, 2.0]  # the image corner, in one view: the background
    r = create_app(s).test_client().post("/api/save", json={"marks": marks})
    assert r.status_code == 400
    assert "not saved: 1 mark(s) show no part of the mesh: 30 (front)" in r.get_json()["error"]
    assert not (tmp_path / "head_landmarks.json").exists()


def test_partial_marks_save_with_what_card_would_refuse(tmp_path, generic_model):
    s = mesh_session(tmp_path)
    names, X = truth(generic_model)
    marks = projected_marks(s, names[:40], X[:40])
    doc = saved(create_app(s).test_client(), marks)
    assert doc["notes"] == ["28 of the 68 iBUG points are not marked yet (40, 41, 42, 43, 44, 45, 46, 47 ...): "
                            "workbench card needs every one"]
    assert len(json.loads((tmp_path / "head_landmarks.json").read_text())) == 40
    assert all(len(v.points) for v in mesh_session(tmp_path).views[:3])  # an unfinished file pre-fills too


def test_a_mesh_in_metres_is_marked_in_mm_and_saved_in_metres(tmp_path, generic_model):
    from workbench.commands.annotate.server import epipolar_document
    from workbench.io.mesh import write_ply

    write_ply(tmp_path / "head_m.ply", generic_model.V / 1000.0, generic_model.F)
    s = open_mesh_session(MeshRequest(tmp_path / "head_m.ply", tmp_path / "lm.json", **SMALL))
    assert s.mesh.scale == 1000.0 and s.notes[-1].startswith("units: m (auto, from the mesh's size")
    names, X = truth(generic_model)
    marks = projected_marks(s, names, X)
    assert epipolar_document(s, "left45", {"front": marks["front"]["30"]})["curves"]["front"]  # the page's frame is mm
    doc = saved(create_app(s).test_client(), marks)
    assert doc["notes"] == []  # workbench card's units rule: ex-ex plausible in m
    got = json.loads((tmp_path / "lm.json").read_text())
    assert np.linalg.norm(np.array([got[n] for n in names]) * 1000.0 - X, axis=1).max() < 0.5


def test_bad_input_is_one_line(tmp_path, capsys):
    out = str(tmp_path / "lm.json")
    assert "give a rig folder or --mesh MESH" in one_line_error(capsys, ["annotate", "--no-browser"])
    assert "(one of the two)" in one_line_error(capsys, ["annotate", str(tmp_path), "--mesh", str(PLY), "--out", out, "--no-browser"])
    err = one_line_error(capsys, ["annotate", "--mesh", str(tmp_path / "nope.ply"), "--out", out, "--no-browser"])
    assert f"{tmp_path / 'nope.ply'}: mesh file not found" in err
    err = one_line_error(capsys, ["annotate", "--mesh", str(PLY), "--out", str(tmp_path / "no" / "lm.json"), "--no-browser"])
    assert f"--out: folder not found: {tmp_path / 'no'}" in err
    assert "--out LANDMARKS.json" in one_line_error(capsys, ["annotate", "--mesh", str(PLY), "--no-browser"])
    assert "goes with --mesh" in one_line_error(capsys, ["annotate", str(tmp_path), "--out", out, "--no-browser"])
    (tmp_path / "lm.json").write_text('{"0": "nose"}')
    err = one_line_error(capsys, ["annotate", "--mesh", str(PLY), "--out", out, "--no-browser"])
    assert f"{out}: 0: expected a vertex index or a finite point" in err


@pytest.mark.slow  # xatlas on 24k vertices: ~10 s
def test_workbench_card_takes_the_saved_file(tmp_path, generic_model):
    s = mesh_session(tmp_path)
    names, X = truth(generic_model)
    saved(create_app(s).test_client(), projected_marks(s, names, X))
    argv = ["card", str(PLY), "--landmarks", str(tmp_path / "head_landmarks.json"), "--out", str(tmp_path / "card")]
    assert main(argv) == 0
    from workbench.generic.model import load_model

    assert load_model(tmp_path / "card" / "model.yaml").landmarks == generic_model.landmarks


@pytest.mark.slow  # Chromium: ~5 s
def test_drag_a_point_on_the_mesh_and_save_in_chromium(tmp_path, generic_model):
    from tests.commands.test_annotate_browser import drag_and_save, page_at, serving_session

    out = tmp_path / "head_landmarks.json"
    out.write_text(json.dumps(generic_model.landmarks))
    s = mesh_session(tmp_path)
    with serving_session(s) as url, page_at(url) as (page, errors):
        view = next(name for name, p in page.evaluate("annotate.marks()").items() if "30" in p)
        assert "front (+z" in page.locator("#notes").text_content()  # which way is front, said in the page
        want = drag_and_save(page, view, "30", by=(30, -20))
        assert not errors, errors
    got = json.loads(out.read_text())
    assert {n: v for n, v in got.items() if n != "30"} == {n: v for n, v in generic_model.landmarks.items() if n != "30"}
    cam = s.view(view).camera
    uv, _ = cam.project(np.array([got["30"]]))
    assert np.hypot(*(uv[0] - want)) < 0.5, (uv, want)  # the surface point under the dropped mark
    assert s.mesh.scene.distance(np.array([got["30"]]))[0] < 1e-3


def test_ict_facekit_round_trip(tmp_path):
    """ICT-FaceKit's neutral head (cm, lashes and lid shells before the lid margins): its iBUG-68
    vertex indices pre-fill the page and a save that moves nothing keeps the file as it is."""
    from tests.support.paths import asset
    from workbench.generic.anthropometry import ICT_FACEKIT_IBUG68

    mesh = asset("ict_facekit", "generic_neutral_mesh.obj")
    out = tmp_path / "lm.json"
    out.write_text(json.dumps({str(i): k for i, k in enumerate(ICT_FACEKIT_IBUG68)}))
    s = open_mesh_session(MeshRequest(mesh, out, **SMALL))
    assert "units: cm (auto, from lm.json's outer eye corners)" in s.notes
    assert saved(create_app(s).test_client(), {v.name: v.points for v in s.views})["unchanged"] == [str(out)]
