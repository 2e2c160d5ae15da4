"""Subjects from mesh files (any head with landmarks), the toy head, and albedo baking."""

import json
import re

import numpy as np
import pytest
from tests.support.paths import ASSETS

from workbench.core.rayscene import RayScene
from workbench.errors import InputError
from workbench.synth.capture import bake_albedo
from workbench.synth.subject import mesh_subject, read_landmarks, toy_subject

ICT = ASSETS / "ict_facekit"


def _ict_indices() -> list[int]:
    text = (ICT / "SOURCE.md").read_text()
    m = re.search(r"\((1225,.*?)\)", text, re.S)
    return [int(x) for x in m.group(1).replace("\n", " ").split(",")]


@pytest.mark.skipif(not (ICT / "identities").is_dir(), reason=f"third-party asset {ICT / 'identities'} is absent (../shared/assets is not beside this clone)")
def test_ict_identity_as_subject(tmp_path):
    idx = _ict_indices()
    lm = tmp_path / "ict_landmarks.json"
    lm.write_text(json.dumps(idx))
    s = mesh_subject(ICT / "identities" / "ict_identity_seed2.obj", lm, scale=10.0, keep_vertices="0-14061,21451-24590")
    assert len(s.landmarks) == 68
    # the landmarks are the scaled vertices of the ORIGINAL indexing, though the mesh was compacted
    raw = np.array([[float(x) for x in line.split()[1:4]] for line in (ICT / "identities" / "ict_identity_seed2.obj").read_text().splitlines() if line.startswith("v ")])
    assert np.allclose(s.landmarks["30"], 10 * raw[idx[30]])
    assert s.V.max() < 200 and s.V.min() > -250  # mm now
    assert len(s.V) == 14062 + 3140 and s.F.max() == len(s.V) - 1
    d = RayScene(s.V, s.F).distance(np.array(list(s.landmarks.values())))
    assert d.max() < 1e-3  # the landmarks lie on the kept surface


def test_landmark_file_forms(tmp_path):
    V = np.arange(30, dtype=float).reshape(10, 3)
    f = tmp_path / "l.json"
    f.write_text(json.dumps({"30": 4, "ear_l_tragus": [1, 2, 3]}))
    L = read_landmarks(f, V, scale=10)
    assert np.array_equal(L["30"], V[4]) and np.array_equal(L["ear_l_tragus"], [10, 20, 30])
    f.write_text(json.dumps([0, 9]))
    assert list(read_landmarks(f, V)) == ["0", "1"]
    for bad in ({"0": 10}, {"0": "x"}, {}, {"0": [1, 2]}):
        f.write_text(json.dumps(bad))
        with pytest.raises(InputError):
            read_landmarks(f, V)


def test_bake_albedo_matches_solid_texture():
    V = np.array([[0, 0, 0], [100, 0, 0], [100, 100, 0], [0, 100, 0]], float)
    F = np.array([[0, 1, 2], [0, 2, 3]])
    UV = V[:, :2] / 100 * 0.8 + 0.1  # a chart inside the unit square
    alb = lambda P: np.column_stack([P[:, 0] / 100, P[:, 1] / 100, np.full(len(P), 0.5)])
    tex = bake_albedo(alb, V, F, UV, F, size=64, pad_px=2)
    # texel (row j, col i) centre -> uv -> world = (uv - 0.1) / 0.8 * 100
    i, j = 40, 20
    u, v = (i + 0.5) / 64, 1 - (j + 0.5) / 64
    X = np.array([[(u - 0.1) / 0.8 * 100, (v - 0.1) / 0.8 * 100, 0]])
    assert np.abs(tex[j, i].astype(float) - 255 * alb(X)[0]).max() <= 1
    assert tex[5, 32].sum() > 0 and tex[2, 32].sum() == 0  # padded seam ring (2 texels), then nothing


def test_toy_head_landmarks_on_surface():
    s = toy_subject(0)
    d = RayScene(s.V, s.F).distance(np.array(list(s.landmarks.values())))
    assert len(s.landmarks) == 68 and d.max() < 1e-3
    assert s.landmarks["36"][0] < s.landmarks["39"][0] < 0 < s.landmarks["42"][0] < s.landmarks["45"][0]


def test_textured_mesh_subject_rig_writes_obj_and_albedo(tmp_path):
    import argparse

    from workbench.io.images import read_image, write_png
    from workbench.io.mesh import read_obj, write_obj
    from workbench.io.yamlfile import read_yaml
    from workbench.synth.cli import add_arguments, main

    s = toy_subject(0)
    UV = np.column_stack([np.arctan2(s.V[:, 0], s.V[:, 2]) / (2 * np.pi) + 0.5, (s.V[:, 1] + 110) / 220])
    write_obj(tmp_path / "head.obj", s.V / 10, s.F, UV, s.F)  # in cm
    tex = np.zeros((64, 64, 3), np.uint8)
    tex[:, :32] = (200, 120, 90)
    tex[:, 32:] = (90, 160, 200)
    write_png(tmp_path / "tex.png", tex)
    (tmp_path / "lm.json").write_text(json.dumps({k: [float(c) / 10 for c in v] for k, v in s.landmarks.items()}))
    p = argparse.ArgumentParser()
    add_arguments(p)
    out = tmp_path / "rig"
    args = p.parse_args([str(out), "--subject-mesh", str(tmp_path / "head.obj"), "--subject-landmarks", str(tmp_path / "lm.json"),
                         "--subject-texture", str(tmp_path / "tex.png"), "--subject-scale", "10", "--image-size", "128",
                         "--board-poses", "1", "--supersample", "1"])
    assert main(args) == 0
    gt = out / "ground_truth"
    V, F, UV2, FUV2 = read_obj(gt / "subject.obj")
    assert np.allclose(V, s.V, atol=1e-4) and UV2 is not None
    assert np.array_equal(read_image(gt / "subject_albedo.png"), tex)
    assert "--subject-scale 10.0" in read_yaml(gt / "synth.yaml")["command"]
    img = read_image(out / "images" / "center.png").astype(int)
    assert (np.abs(img - [90, 160, 200]).sum(axis=2) < 120).any() and (np.abs(img - [200, 120, 90]).sum(axis=2) < 120).any()
