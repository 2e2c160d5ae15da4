"""The refine stage: on the shipped sample rig it brings the fitted skin closer to the truth than
the fit, keeps a valid card, and the later stages take its head; bad inputs get one line."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.support.sample_run import calibrated_rig
from tests.support.stage_context import stage_context
from workbench.core.camera import Camera
from workbench.errors import InputError
from tests.support.pictures import assert_colour_bar
from workbench.io.images import read_image, write_png
from workbench.render.legend import ColourScale
from workbench.pipeline import produce
from workbench.rig.rigfile import camera_entry, load_rig, write_rig
from workbench.stages import fit, landmarks, refine, triangulate
from workbench.synth.three_views import three_cameras


@pytest.mark.slow
def test_refine_beats_the_fit_on_the_sample_rig(tmp_path):
    rig = load_rig(calibrated_rig(tmp_path))
    run = tmp_path / "run"
    landmarks.run(stage_context(run / "landmarks", rig), landmarks.Config())
    triangulate.run(stage_context(run / "triangulate", rig, {"landmarks": run / "landmarks"}), triangulate.Config(colmap_check=False, overlays=False))
    fit.run(stage_context(run / "fit", rig, {"triangulate": run / "triangulate"}), fit.Config(heatmap_png=False))
    ctx = stage_context(run / "refine", rig, {"fit": run / "fit"})
    cfg = refine.Config()
    refine.check(ctx, cfg)
    m = produce(refine, ctx, cfg, has_ground_truth=True)
    json.dumps(m, allow_nan=False)
    assert m["flipped"] == 0 and m["seen_vertices"] > 5000
    for key in ("surface_err_mm", "surface_err_mm_seen"):
        ours, theirs = m[key], m[f"fit_{key}"]
        assert ours["median"] < 0.6 * theirs["median"], (key, ours, theirs)
        assert ours["p95"] < theirs["p95"], (key, ours, theirs)
    assert m["surface_err_mm_seen"]["p95"] <= 0.6  # issue 19's target for the sample rig
    fitted, refined = fit.load(run / "fit"), refine.load(run / "refine")
    assert np.array_equal(refined.F, fitted.F) and refined.landmarks == fitted.landmarks and refined.UV is not None
    moved = np.linalg.norm(refined.V - fitted.V, axis=1)
    eyeballs = np.asarray(fitted.regions["eyeballs"])
    assert moved.max() < 5.0 and np.ptp(moved[eyeballs]) < 1.0  # card parts move with the skin, smoothly
    arrays = np.load(run / "refine" / refine.CONFIDENCE_NPZ)
    assert arrays["confidence"].shape == (len(fitted.V),) and arrays["views"].max() == 3
    for name in (refine.CONFIDENCE_PNG, refine.HEATMAP_PNG, refine.REFINE_JSON):
        assert (run / "refine" / name).is_file()
    assert_colour_bar(read_image(run / "refine" / refine.CONFIDENCE_PNG), refine.CONFIDENCE_SCALE)
    assert_colour_bar(read_image(run / "refine" / refine.HEATMAP_PNG), ColourScale("surface error", 1.0, unit="mm"))
    # The later stages take the refined head.
    later = stage_context(tmp_path / "later", rig, {"fit": run / "fit", "refine": run / "refine"})
    assert np.array_equal(refine.head(later).V, refined.V)
    assert np.array_equal(refine.head(stage_context(tmp_path / "later2", rig, {"fit": run / "fit"})).V, fitted.V)


def _tiny_rig(tmp_path, images: dict[str, np.ndarray]):
    """A rig of the named cameras of three_cameras() at the images' size, each with its image."""
    cams = {c.name: c for c in three_cameras()}
    entries = []
    for name, img in images.items():
        c = cams[name]
        c = Camera(c.name, img.shape[1], img.shape[0], c.K, c.R, c.t, c.dist, c.model)
        write_png(tmp_path / f"{name}.png", img)
        entries.append(camera_entry(c, image=f"{name}.png"))
    write_rig(tmp_path / "rig.yaml", {"units": "mm", "cameras": entries})
    return load_rig(tmp_path / "rig.yaml")


def test_one_camera_and_a_constant_image_get_one_line(tmp_path):
    rng = np.random.default_rng(0)
    texture = lambda: rng.integers(0, 255, (48, 64, 3), dtype=np.uint8)  # noqa: E731
    (tmp_path / "one").mkdir()
    one = _tiny_rig(tmp_path / "one", {"front": texture()})
    with pytest.raises(InputError, match="at least 2 capture cameras"):
        refine.check(stage_context(tmp_path / "o1", one), refine.Config())
    (tmp_path / "flat").mkdir()
    flat = _tiny_rig(tmp_path / "flat", {"front": texture(), "left": np.full((48, 64, 3), 128, np.uint8)})
    with pytest.raises(InputError) as e:
        refine._views(stage_context(tmp_path / "o2", flat), refine.Config())
    assert e.value.field == "cameras[1].image" and "constant" in e.value.message
    with pytest.raises(InputError, match="refine.levels"):
        refine.check(stage_context(tmp_path / "o3", flat), refine.Config(levels=2))
