"""``workbench card`` on ICT-FaceKit's neutral head (cm, quads, an open neck, lashes and lid shells):
the card it makes against the hand-made one of tests/generic/test_ict_card.py, the anthropometric
figure through the card, and the whole sample pipeline with the card as its generic head."""

from __future__ import annotations

import json

import numpy as np
import pytest
from tests.support.paths import ASSETS, REPO

from workbench.cli import main
from workbench.generic.anthropometry import ICT_FACEKIT_IBUG68, eye_proportions, eyeball_centres, inner_face_distances
from workbench.generic.card_maker import CardRequest, make_card
from workbench.generic.model import LinearMuscle, load_model
from workbench.io.mesh import read_obj
from workbench.landmarks.scheme import IBUG68

ICT = ASSETS / "ict_facekit"
MESH = ICT / "generic_neutral_mesh.obj"
pytestmark = pytest.mark.skipif(not MESH.is_file(),
                                reason=f"third-party asset {ICT} is absent (../shared/assets is not beside this clone)")
SKIN = 14062  # ICT's one skin shell: vertices 0..14061
HAND = {"face": np.arange(0, 9409), "skull": np.arange(9409, 11248), "mouth_cavity": np.arange(11248, 13294),
        "eye_sockets": np.arange(13294, 14062), "eyeballs": np.arange(21451, 24591)}
"""The hand-made card's regions (ICT's own vertex ranges, tests/generic/test_ict_card.py)."""


@pytest.fixture(scope="module")
def ict_made(tmp_path_factory):
    """(card path, report) of ``workbench card`` on ICT's neutral head with its iBUG-68 vertex indices."""
    tmp = tmp_path_factory.mktemp("ict_made")
    lm = tmp / "landmarks.json"
    lm.write_text(json.dumps({str(i): k for i, k in enumerate(ICT_FACEKIT_IBUG68)}))
    report = make_card(CardRequest(MESH, lm, tmp / "card"))
    return tmp / "card" / "model.yaml", report


def _share_in(a, b) -> float:
    return float(np.isin(a, b).mean())


def test_ict_card_by_the_command_is_sane(ict_made):
    card, report = ict_made
    m = load_model(card)
    assert len(m.V) == 24591 and np.ptp(m.V[:SKIN, 0]) == pytest.approx(248.3, abs=0.1)  # cm -> mm; lashes etc. left out
    assert any("left out 18 part(s)" in w for w in report.warnings) and any("1 boundary loop" in w for w in report.warnings)
    assert m.landmarks == {str(i): k for i, k in enumerate(ICT_FACEKIT_IBUG68)}  # the kept vertices keep their numbers
    assert m.UV.min() >= 0 and m.UV.max() <= 1 and m.FUV.shape == m.F.shape  # ICT's multi-tile UVs, in the unit square
    w, L = m.jaw_weights, m.landmarks
    assert w[L["8"]] == 1.0 and w[L["30"]] == 0.0 and w[L["57"]] == 1.0 and w[L["51"]] == 0.0  # as the hand-made card's
    assert np.all(w[HAND["eyeballs"]] == 0.0)
    np.testing.assert_array_equal(m.regions["eyeballs"], HAND["eyeballs"])
    assert np.array_equal(m.regions["teeth"], np.arange(14062, 21451))  # gums, tongue, teeth: every mouth part
    # the regions against ICT's own ranges: the face is the front of ICT's face area, the inner skin its sockets
    assert _share_in(m.regions["face"], HAND["face"]) > 0.9 and _share_in(HAND["skull"], m.regions["skull"]) == 1.0
    inner = np.setdiff1d(np.union1d(m.regions["mouth_cavity"], m.regions["mouth_slit"]), m.regions["teeth"])
    assert _share_in(HAND["mouth_cavity"], inner) == 1.0  # ICT's mouth socket, and the inner lips of its face area
    assert _share_in(inner, np.union1d(HAND["mouth_cavity"], HAND["face"])) == 1.0 and _share_in(inner, HAND["mouth_cavity"]) > 0.75
    assert _share_in(HAND["eye_sockets"], m.regions["eye_sockets"]) == 1.0 and _share_in(m.regions["eye_sockets"], HAND["eye_sockets"]) > 0.8
    names = [x.name for x in m.muscles]
    assert len(names) == 29 and "platysma_r" in names and "procerus_l" in names
    zl = m.muscle("zygomatic_major_l")
    assert isinstance(zl, LinearMuscle) and zl.insertion[0] > 0 and zl.attachment[1] > zl.insertion[1]


def test_ict_anthropometric_figure_is_the_same_through_the_card(ict_made, generic_model):
    """The README's anthropometric row (shipped head fitted to ICT's neutral head by its 68 landmarks)
    from the card's landmarks and skin equals the one from ICT's raw vertex ranges."""
    m = load_model(ict_made[0])
    V, F, _, _ = read_obj(MESH)
    raw = inner_face_distances(generic_model, V * 10.0, F[np.all(F < SKIN, axis=1)], V[list(ICT_FACEKIT_IBUG68)] * 10.0)
    shell = np.ones(len(m.V), bool)  # the card's skin shell: every vertex off the eyeballs and the mouth parts
    shell[np.concatenate([m.regions["eyeballs"], m.regions["teeth"]])] = False
    card_skin_F = m.F[shell[m.F].all(axis=1)]
    ours = inner_face_distances(generic_model, m.V, card_skin_F, m.landmark_positions(list(IBUG68))[1])
    print(f"ICT neutral, inner face median / p95: raw {np.median(raw):.3f} / {np.percentile(raw, 95):.3f} mm, "
          f"card {np.median(ours):.3f} / {np.percentile(ours, 95):.3f} mm")
    assert len(ours) == len(raw)
    assert abs(np.median(ours) - np.median(raw)) < 0.01 and abs(np.percentile(ours, 95) - np.percentile(raw, 95)) < 0.01


def test_ict_eye_figures_are_the_same_through_the_card(ict_made):
    """The anthropometric benchmark's eye proportions of an ICT head (eyeball centres from ICT's
    eyeball range) from the card's eyeballs region and landmarks."""
    m = load_model(ict_made[0])
    V = read_obj(MESH)[0] * 10.0
    raw = eye_proportions(V[list(ICT_FACEKIT_IBUG68)], eyeball_centres(V, HAND["eyeballs"]))
    ours = eye_proportions(m.landmark_positions(list(IBUG68))[1], eyeball_centres(m.V, m.regions["eyeballs"]))
    assert ours == pytest.approx(raw, abs=1e-3)  # the card only moved x by the landmarks' midline offset


def test_the_hand_made_ict_heads_expression_checks_hold_on_the_card(ict_made):
    """tests/expression/test_ict_head_expressions.py's figures, on the card instead of the hand-rigged head."""
    from workbench.expression.pose import ExpressionRig, RigOptions, SpringSettings, inverted_triangles
    from workbench.expression.presets import Expression

    m = load_model(ict_made[0])
    rig = ExpressionRig(m, options=RigOptions(springs=SpringSettings(fold_guard=False, ke_tol=1e-4)))
    jaw = Expression("jaw20", {}, 20.0)
    without = np.percentile(rig.lip_corner_strain(rig.pose(jaw, springs=False).X), 95)
    posed = rig.pose(jaw)
    cut = 1.0 - np.percentile(rig.lip_corner_strain(posed.X), 95) / without
    print(f"ICT card: lip-corner p95 strain at 20 deg {without:.2f} without springs, cut {cut:.0%} by them")
    assert posed.relaxation.converged and without > 1.0 and cut >= 0.5
    rig = ExpressionRig(m)
    for acts in ({"zygomatic_major": 0.8}, {"frontalis_inner": 1.0, "frontalis_outer": 1.0},
                 {"depressor_anguli_oris": 1.0}, {"orbicularis_oris": 0.9}):
        p = rig.pose(Expression("e", acts))
        assert np.abs(p.X - rig.V).max() > 2.0
        assert inverted_triangles(rig.V, p.X, rig.F) == 0, acts


@pytest.mark.slow  # the whole sample pipeline (texture at 512^2, no extra bakes): ~2 min
def test_sample_pipeline_runs_with_the_ict_card(ict_made, tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["-q", "run", str(REPO / "pipelines" / "sample.yaml"), "--set", f"generic={ict_made[0]}",
                 "--set", "texture.bake.resolution=512", "--set", "texture.evaluate.compare_warp=false",
                 "--set", "texture.evaluate.misfit_scale=0", "--out", str(out)])
    assert code == 0, capsys.readouterr().err
    metrics = json.loads((out / "metrics.json").read_text())
    e, b = metrics["expressions"], metrics["blendshapes"]
    print("fit", metrics["fit"]["surface_err_mm"], "refine", metrics["refine"]["surface_err_mm"],
          "inverted", e["inverted_triangles"], "strain cut", e["lip_corner_strain"]["p95_cut"],
          "blendshapes", b["inverted_triangles_max"], "lid gap", e["lid_gap_mm"]["blink"])
    assert set(metrics["stages"]) == {"calibrate", "landmarks", "triangulate", "fit", "refine", "texture", "expressions",
                                      "blendshapes", "export", "report"}
    # the fit onto the sample subject squeezes ICT's mouth-corner crease (slivers) until the jaw's turn
    # alone folds a few of them; the rig evens those weights out (pose.fold_free_jaw), so no preset folds
    assert e["inverted_triangles_max"] == 0, e["inverted_triangles"]
    assert sum(e["jaw_folds_by_deg"].values()) == 0 or e["jaw_weights_evened"] > 0
    assert b["inverted_triangles_max"] == 0
    assert metrics["fit"]["surface_err_mm"]["median"] < 1.5  # the ICT card fitted to the sample subject
    assert e["lip_corner_strain"]["p95_cut"] >= 0.5  # the springs' target, as on the shipped head
