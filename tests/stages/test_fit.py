"""The fit stage end to end on a folder: generic card + points3d.json + ground truth -> fitted card, figures."""

from __future__ import annotations

import json

import numpy as np
import pytest

from workbench.errors import InputError
from workbench.generic.skin import INTERIOR_REGIONS
from workbench.io.mesh import write_ply
from tests.support.pictures import assert_colour_bar
from tests.support.stage_context import stage_context
from workbench.io.images import read_image
from workbench.render.legend import ColourScale
from workbench.rig.rigfile import load_rig

from workbench.pipeline import produce
from workbench.stages import fit as stage  # noqa: E402


def _produce(ctx, cfg):
    """The stage's run + evaluate, as the runner calls them on a rig with ground truth."""
    return produce(stage, ctx, cfg, has_ground_truth=True)


def _bend(X: np.ndarray) -> np.ndarray:
    """A smooth non-affine 'individual' deformation of the generic head (mm)."""
    c = X.mean(axis=0)
    d = X - c
    return c + 1.04 * d + np.stack([2.0 * np.sin(d[:, 1] / 40.0), 1.5 * np.cos(d[:, 0] / 50.0), 0.002 * d[:, 0] ** 2], axis=1)


def _write_points(folder, points):
    folder.mkdir(parents=True)
    doc = {"sigma_px": 0.5, "points": {n: {"xyz": list(map(float, p)), "sigma_mm": 0.3 + 0.01 * i,
                                           "cov_mm2": (np.eye(3) * 0.03).tolist()} for i, (n, p) in enumerate(points.items())},
           "skipped": []}
    (folder / "points3d.json").write_text(json.dumps(doc))


@pytest.fixture
def context(tmp_path, generic_model):
    truth = generic_model.warp(_bend)
    (tmp_path / "rig" / "ground_truth").mkdir(parents=True)
    skin = np.ones(len(generic_model.V), bool)
    for r in INTERIOR_REGIONS:
        if r in generic_model.regions:
            skin[np.asarray(generic_model.regions[r])] = False
    F = generic_model.F[np.all(skin[generic_model.F], axis=1)]
    write_ply(tmp_path / "rig" / "ground_truth" / "subject.ply", truth.V, F)
    (tmp_path / "rig" / "rig.yaml").write_text("cameras:\n  - {name: c0, width: 64, height: 48}\nground_truth: ground_truth\n")
    _write_points(tmp_path / "triangulate", {n: truth.V[i] for n, i in generic_model.landmarks.items()})

    def make(out="fit"):
        (tmp_path / out).mkdir()
        return stage_context(tmp_path / out, load_rig(tmp_path / "rig" / "rig.yaml"), {"triangulate": tmp_path / "triangulate"})
    return make


def test_stage_fits_and_measures(context, generic_model):
    ctx = context()
    figs = _produce(ctx, stage.Config())
    fitted = stage.load(ctx.out)
    assert fitted.V.shape == generic_model.V.shape and np.array_equal(fitted.F, generic_model.F)
    assert figs["n_landmarks"] == len(generic_model.landmarks)
    assert figs["landmark_residual_mm"]["rbf"]["max"] < 1e-6
    rbf, sim = figs["surface_err_mm"], figs["similarity_surface_err_mm"]
    assert rbf["median"] < 0.5 * sim["median"] and rbf["median"] < 1.0
    assert figs["surface_err_mm_head"]["median"] < figs["similarity_surface_err_mm_head"]["median"]
    assert (ctx.out / stage.HEATMAP_PLY).is_file()
    assert_colour_bar(read_image(ctx.out / stage.HEATMAP_PNG), ColourScale("surface error", 1.0, unit="mm"))
    rec = stage.load_fit(ctx.out)
    assert set(rec["landmarks"]) == set(generic_model.landmarks) and rec["rbf"]["solver"] == "cholesky"
    json.dumps(figs, allow_nan=False)


def test_stage_is_deterministic_and_takes_a_subset(context):
    a, b = context("a"), context("b")
    cfg = stage.Config(landmarks="sparse20", rbf={"kernel": "thin_plate"})
    fa, fb = _produce(a, cfg), _produce(b, cfg)
    assert fa == fb and fa["n_landmarks"] == 20
    full = _produce(context("c"), stage.Config(heatmap_png=False))
    assert full["inner_face_vertices"] == fa["inner_face_vertices"]  # same evaluation set whatever the fit
    for name in (stage.FIT_JSON, stage.HEATMAP_PLY, stage.HEATMAP_PNG, stage.MODEL_CARD):
        assert (a.out / name).read_bytes() == (b.out / name).read_bytes()


def test_stage_rejects_unknown_landmarks(context):
    cfg = stage.Config(landmarks=["no_such_landmark", "0", "1", "2"], heatmap_png=False)
    with pytest.raises(InputError) as err:
        stage.check(context(), cfg)
    assert err.value.field == "fit.landmarks"
    with pytest.raises(InputError):
        stage.run(context("again"), cfg)
    with pytest.raises(InputError):
        stage.check(context("few"), stage.Config(landmarks=["0", "1", "1"]))


def test_stage_auto_smoothing_with_weights(context):
    figs = _produce(context(), stage.Config(rbf={"smoothing": "auto"}, use_weights=True, heatmap_png=False))
    assert figs["smoothing"] >= 0 and figs["surface_err_mm"]["median"] < 1.0


def test_contour_landmarks_exclude_drops_the_view_dependent_jaw(tmp_path, context, generic_model):
    """Jaw points triangulated from occluding contours land off the true jaw (here: 8 mm in
    varying directions, as outlines seen from different cameras do); excluding them fits the
    inner face better (the whole head is not asserted: without the jaw the bend's lower head is
    extrapolated, which the silhouette rounds constrain in a real run)."""
    ctx = context()
    truth = generic_model.warp(_bend)
    rng = np.random.default_rng(3)
    points = {n: truth.V[i] for n, i in generic_model.landmarks.items()}
    for n in stage.CONTOUR_LANDMARKS:
        u = rng.normal(size=3)
        points[n] = points[n] + 8.0 * u / np.linalg.norm(u)
    (tmp_path / "triangulate" / "points3d.json").unlink()
    (tmp_path / "triangulate").rmdir()
    _write_points(tmp_path / "triangulate", points)
    keep = _produce(ctx, stage.Config(heatmap_png=False))
    excl = _produce(context("excl"), stage.Config(contour_landmarks="exclude", heatmap_png=False))
    assert keep["n_landmarks"] == len(generic_model.landmarks)
    assert excl["n_landmarks"] == len(generic_model.landmarks) - len(stage.CONTOUR_LANDMARKS)
    assert set(stage.load_fit(tmp_path / "excl")["landmarks"]).isdisjoint(stage.CONTOUR_LANDMARKS)
    assert excl["surface_err_mm"]["p95"] < 0.7 * keep["surface_err_mm"]["p95"]
    assert excl["surface_err_mm"]["median"] < keep["surface_err_mm"]["median"]
    # with an explicit subset the jaw names go too; too few left -> the user's config is named
    sub = stage.Config(landmarks=["0", "1", "2", "3", "30"], contour_landmarks="exclude")
    with pytest.raises(InputError) as err:
        stage.check(context("few"), sub)
    assert err.value.field == "fit.landmarks"
    assert stage.Config.model_validate({"contour_landmarks": "exclude"}).contour_landmarks == "exclude"
    with pytest.raises(ValueError):
        stage.Config.model_validate({"contour_landmarks": "drop"})


def test_silhouette_masks_come_from_the_masks_stage_when_the_run_has_one(tmp_path):
    """``masks: {source: detect}`` must feed the silhouette rounds, not the rig's mask files."""
    from workbench.io.images import write_png

    rig = tmp_path / "rig"
    rig.mkdir()
    write_png(rig / "c0_mask.png", np.zeros((48, 64), np.uint8))
    (rig / "rig.yaml").write_text("cameras:\n  - {name: c0, width: 64, height: 48, mask: c0_mask.png,\n     K: [[50, 0, 32], [0, 50, 24], [0, 0, 1]], R: [[1, 0, 0], [0, 1, 0], [0, 0, 1]], t: [0, 0, 500]}\n")
    detected = np.zeros((48, 64), np.uint8)
    detected[10:30, 20:40] = 255
    (tmp_path / "masks" / "masks").mkdir(parents=True)
    write_png(tmp_path / "masks" / "masks" / "c0.png", detected)
    (tmp_path / "masks" / "masks.json").write_text(json.dumps({"c0": "masks/c0.png"}))

    def ctx(inputs):
        return stage_context(tmp_path, load_rig(rig / "rig.yaml"), inputs)
    _, (from_stage,) = stage._masks(ctx({"masks": tmp_path / "masks"}))
    _, (from_rig,) = stage._masks(ctx({}))
    assert from_stage.sum() == 20 * 20 and not from_rig.any()
