"""``workbench card`` on the shipped generic head written as PLY (no UVs) and as GLB (UVs, metres,
vertices split at seams), and the card's checks on bad input: exit 2, one line, nothing written."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from workbench.cli import main
from workbench.generic.card_maker import CardRequest, make_card
from workbench.generic.model import default_card_path, load_model
from workbench.io.gltf import GlbMesh, write_glb
from workbench.io.mesh import write_obj

PLY = default_card_path().with_suffix(".ply")


def _jaccard(a, b) -> float:
    a, b = set(np.asarray(a).tolist()), set(np.asarray(b).tolist())
    return len(a & b) / max(len(a | b), 1)


def _landmark_file(path: Path, landmarks: dict) -> Path:
    path.write_text(json.dumps({k: (v if isinstance(v, int) else [float(x) for x in v]) for k, v in landmarks.items()}))
    return path


@pytest.mark.slow  # xatlas on 24k vertices: ~10 s
def test_card_of_the_shipped_head_as_ply_matches_its_card(tmp_path, capsys, generic_model):
    g = generic_model
    lm = _landmark_file(tmp_path / "lm.json", g.landmarks)
    assert main(["card", str(PLY), "--landmarks", str(lm), "--out", str(tmp_path / "card")]) == 0
    out = capsys.readouterr().out
    m = load_model(tmp_path / "card" / "model.yaml")
    assert np.array_equal(m.V, g.V) and np.array_equal(m.F, g.F) and m.landmarks == g.landmarks
    assert "made the xatlas atlas" in out and m.UV.min() >= 0 and m.UV.max() <= 1
    assert "warning" not in out and f"generic: {tmp_path / 'card' / 'model.yaml'}" in out  # closed, nothing left out
    # regions derived from landmarks and connectivity agree with the ones read off the sculpture
    for name, least in (("eyeballs", 1.0), ("face", 0.9), ("skull", 0.9), ("mouth_cavity", 0.85), ("eye_sockets", 0.85),
                        ("neck", 0.95), ("ears", 0.75), ("lips", 0.65)):
        assert _jaccard(m.regions[name], g.regions[name]) >= least, name
    assert np.abs(m.jaw_weights - g.jaw_weights).max() < 0.05
    assert np.abs(m.jaw_axis - g.jaw_axis).max() < 3.0  # estimated from the jaw line vs the sculpture's joints
    assert [x.name for x in m.muscles] == [x.name for x in g.muscles]


@pytest.mark.slow  # ~8 s: the card's ray tests, fold repair and muscle placement on 24k vertices
def test_card_from_glb_points_in_metres_keeps_the_uvs(tmp_path, generic_model):
    g = generic_model
    glb = tmp_path / "head.glb"
    write_glb(glb, GlbMesh(V=g.V, F=g.F, UV=g.UV, FUV=g.FUV))  # metres, one vertex per seam corner
    names, P = g.landmark_positions()
    lm = _landmark_file(tmp_path / "lm.json", dict(zip(names, P / 1000.0)))
    report = make_card(CardRequest(glb, lm, tmp_path / "card"))
    m = load_model(tmp_path / "card" / "model.yaml")
    assert len(m.V) == len(g.V) and len(m.F) == len(g.F)  # seams merged again
    np.testing.assert_allclose(m.V[[m.landmarks[n] for n in names]], P, atol=1e-3)  # snapped onto the same vertices
    assert any("largest 0.000 mm" in line for line in report.lines)
    # the file's UVs, per corner (glTF's v flipped back): the same UV at every corner of every triangle
    from scipy.spatial import cKDTree

    near = cKDTree(m.V).query(g.V)[1]
    corner_uv = {}
    for f, t in zip(m.F.tolist(), m.FUV.tolist()):
        for v, k in zip(f, t):
            corner_uv[(frozenset(f), v)] = m.UV[k]
    pick = np.arange(0, len(g.F), 97)
    ours = [corner_uv[(frozenset(near[g.F[i]].tolist()), int(near[g.F[i, c]]))] for i in pick for c in range(3)]
    np.testing.assert_allclose(ours, g.UV[g.FUV[pick].ravel()], atol=1e-6)


# ---------------------------------------------------------------------------------- bad input
@pytest.fixture(scope="module")
def head():
    from workbench.generic.model import load_model

    g = load_model(default_card_path())
    return g.V.copy(), g.F.copy(), dict(g.landmarks)


def _run(tmp_path, capsys, V, F, landmarks, units="auto", out=None):
    mesh = tmp_path / "head.obj"
    write_obj(mesh, V, F)
    lm = _landmark_file(tmp_path / "lm.json", landmarks)
    out = out or tmp_path / "card"
    code = main(["card", str(mesh), "--landmarks", str(lm), "--out", str(out), "--units", units])
    err = capsys.readouterr().err.strip()
    return code, err, out


def _nearest(V, p) -> int:
    return int(np.argmin(np.linalg.norm(V[:-724] - p, axis=1)))  # a skin vertex (the eyeballs come last)


def _flip_half(F):
    F = F.copy()
    F[: len(F) // 2] = F[: len(F) // 2, ::-1]
    return F


CASES = {
    "nan vertex": (lambda V, F, L: (np.vstack([V, [[np.nan, 0, 0]]]), F, L), "NaN"),
    "no faces": (lambda V, F, L: (V, F[:0], L), "faces"),
    "empty mesh": (lambda V, F, L: (V[:0], F[:0], L), "vertices"),
    "unknown landmark name": (lambda V, F, L: (V, F, L | {"nose_tip": 5}), "unknown landmark name"),
    "missing landmark": (lambda V, F, L: (V, F, {k: v for k, v in L.items() if k != "30"}), "30: missing"),
    "index out of range": (lambda V, F, L: (V, F, L | {"8": len(V) + 5}), "out of range"),
    "two on one vertex": (lambda V, F, L: (V, F, L | {"9": L["8"]}), "two landmarks need two vertices"),
    "left and right swapped": (lambda V, F, L: (V * [-1, 1, 1], F[:, ::-1], L), "+x must point to the subject's left"),
    "upside down": (lambda V, F, L: (V * [1, -1, 1], F[:, ::-1], L), "+y must point up"),
    "facing backwards": (lambda V, F, L: (V * [1, 1, -1], F[:, ::-1], L), "+z must point out of the face"),
    "asymmetric": (lambda V, F, L: (V, F, L | {"45": _nearest(V, V[L["45"]] + [0, 20, 0])}), "differ by"),
    "point off the surface": (lambda V, F, L: (V, F, L | {"30": (V[L["30"]] + [0, 0, 10]).tolist()}), "from the skin"),
    "inside out": (lambda V, F, L: (V, F[:, ::-1], L), "inside out"),
    "inconsistent winding": (lambda V, F, L: (V, _flip_half(F), L), "wind inconsistently"),
    "wrong units": (lambda V, F, L: (V, F, L), "give --units"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_bad_input_is_one_line_and_writes_nothing(tmp_path, capsys, head, case):
    change, needle = CASES[case]
    V, F, L = change(*head)
    code, err, out = _run(tmp_path, capsys, V, F, L, units="cm" if case == "wrong units" else "auto")
    assert code == 2, err
    assert len(err.splitlines()) == 1 and err.startswith("error: ") and needle in err, err
    assert not out.exists() and not list(tmp_path.glob(".card.tmp-*"))


def test_unreadable_files_are_one_line(tmp_path, capsys, head):
    V, F, L = head
    lm = _landmark_file(tmp_path / "lm.json", L)
    (tmp_path / "bad.ply").write_bytes(b"ply\nformat ascii 1.0\nelement vertex 3\nend_header\n1 2\n")
    (tmp_path / "head.stl").write_text("solid x\n")
    (tmp_path / "bad.json").write_text("{not json")
    write_obj(tmp_path / "head.obj", V, F)
    for mesh, marks, needle in (("bad.ply", lm, "not a readable triangle mesh"), ("head.stl", lm, "unsupported mesh format"),
                                ("missing.obj", lm, "not found"), ("head.obj", tmp_path / "bad.json", "not valid JSON")):
        code = main(["card", str(tmp_path / mesh), "--landmarks", str(marks), "--out", str(tmp_path / "card")])
        err = capsys.readouterr().err.strip()
        assert code == 2 and len(err.splitlines()) == 1 and needle in err, err
    assert not (tmp_path / "card").exists()


def test_a_non_empty_out_folder_is_refused(tmp_path, capsys, head):
    out = tmp_path / "card"
    out.mkdir()
    (out / "mine.txt").write_text("keep")
    code, err, _ = _run(tmp_path, capsys, *head, out=out)
    assert code == 2 and "not an empty folder" in err and [p.name for p in out.iterdir()] == ["mine.txt"]
