"""The texture stage on a small rig on disk: outputs, load(), held-out figures, the warp's effect."""

import json
from types import SimpleNamespace

import numpy as np
import pytest

from tests.support.stage_context import stage_context
from tests.support.texture_scenes import photograph, scene_camera, sphere_with_atlas
from tests.support.pictures import assert_colour_bar, assert_legend_swatches
from workbench.io.images import read_image, write_png
from workbench.render.legend import TITLE_H
from workbench.io.yamlfile import write_yaml
from workbench.pipeline import produce
from workbench.rig.rigfile import load_rig

EYES = {"front": (0, 0, 600), "left": (480, 60, 360), "right": (-480, -40, 360), "held": (250, -150, 520)}


def _rig(tmp_path, V, F):
    """A sphere 'head' photographed by three capture cameras and a held-out one."""
    root = tmp_path / "rig"
    for d in ("images", "masks", "ground_truth"):
        (root / d).mkdir(parents=True)
    entries, truth = [], []
    for name, eye in EYES.items():
        cam = scene_camera(name, eye, f=700, size=(320, 320))
        img, mask = photograph(V, F, cam)
        write_png(root / f"images/{name}.png", img)
        write_png(root / f"masks/{name}.png", mask)
        d = cam.to_dict()
        paths = {"image": f"images/{name}.png", "mask": f"masks/{name}.png"}
        if name == "held":
            entries.append({k: d[k] for k in ("name", "width", "height", "model")} | {"role": "heldout"} | paths)
        else:
            entries.append(d | paths)
        truth.append(d)
    write_yaml(root / "rig.yaml", {"units": "mm", "cameras": entries, "ground_truth": "ground_truth"})
    write_yaml(root / "ground_truth/rig.yaml", {"units": "mm", "cameras": truth})
    return load_rig(root / "rig.yaml")


def config(**flat):
    """A texture stage Config from flat keys: bake options go to ``bake``, scoring ones to ``evaluate``."""
    from workbench.stages import texture
    from workbench.texture.bake import BakeOptions

    bake = {k: v for k, v in flat.items() if k in BakeOptions.model_fields}
    ev = {k: v for k, v in flat.items() if k in texture.Evaluation.model_fields}
    rest = {k: v for k, v in flat.items() if k not in bake and k not in ev}
    return texture.Config(bake=bake, evaluate=ev, **rest)


@pytest.fixture
def stage(tmp_path, monkeypatch):
    from workbench.stages import texture

    V, F, UV, FUV = sphere_with_atlas()
    rig = _rig(tmp_path, V, F)
    fitted = {"V": V}
    fake_fit = lambda d: SimpleNamespace(V=fitted["V"], F=F, UV=UV, FUV=FUV, regions={"neck": np.zeros(0, dtype=int)})  # noqa: E731

    def run(name, V_fit=V, progress=None, **cfg):
        fitted["V"] = V_fit
        out = tmp_path / name
        out.mkdir()
        ctx = stage_context(out, rig, {"fit": tmp_path / "fit"}, generic_card=tmp_path / "card.yaml", readers={"fit": fake_fit})
        ctx.progress = progress or ctx.progress
        return produce(texture, ctx, config(**cfg), has_ground_truth=True), out

    return run


def test_stage_writes_its_outputs_and_scores_the_heldout_view(stage):
    from workbench.stages import texture

    figs, out = stage("true", resolution=256, compare_warp=True, misfit_scale=1.05, misfit_resolution=128)
    for f in ("texture.png", "head.obj", "head.mtl", "maps.npz", "confidence.png", "source_view.png", "texture.json", "heldout.png"):
        assert (out / f).is_file(), f
    assert figs["heldout_psnr_db"] >= 30.0  # the geometry is the true mesh
    assert figs["heldout_ssim"] > 0.9
    assert figs["warp_on"]["heldout_psnr_db"] >= 30.0 and figs["warp_off"]["heldout_psnr_db"] >= 30.0
    assert figs["misfit"]["leak_cut"] >= 0.5
    json.dumps(figs, allow_nan=False)
    got = texture.load(out)
    assert got.texture.shape == (256, 256, 3) and got.views == ["front", "left", "right"]
    assert set(np.unique(got.source_view)) == {-1, 0, 1, 2}
    assert np.all(got.confidence[got.source_view < 0] == 0)
    assert "map_Kd texture.png" in (out / "head.mtl").read_text()
    assert_colour_bar(read_image(out / "confidence.png"), texture.CONFIDENCE_SCALE)
    assert_legend_swatches(read_image(out / "source_view.png"), [texture.view_colour(k) for k in range(3)] + [(0, 0, 0)])
    assert read_image(out / "heldout.png").shape[:2] == (320 + TITLE_H, 3 * 320)  # three panels, each titled


def test_stage_announces_each_phase_off_a_terminal(stage, caplog):
    from workbench.progress import progress_for

    with caplog.at_level("INFO", logger="workbench"):
        stage("phases", resolution=128, compare_warp=True, misfit_scale=0, progress=progress_for(False))
    lines = [r.getMessage() for r in caplog.records]
    expected = ["texture: read photos", "texture: bake 128^2", "texture: write", "texture: evaluate: read photos",
                "texture: evaluate: bake without the warp", "texture: evaluate: held-out render"]
    assert [ln for ln in lines if ln in expected] == expected, lines


def test_stage_is_deterministic(stage):
    _, a = stage("a", resolution=128, compare_warp=False, misfit_scale=0)
    _, b = stage("b", resolution=128, compare_warp=False, misfit_scale=0)
    for f in ("texture.png", "head.obj", "maps.npz", "confidence.png", "source_view.png", "texture.json", "heldout.png"):
        assert (a / f).read_bytes() == (b / f).read_bytes(), f


def test_warp_cuts_leakage_on_a_misfit_fit(stage):
    V, _, _, _ = sphere_with_atlas()
    figs, _ = stage("fat", V_fit=V * 1.05, resolution=256, compare_warp=True)
    off, on = figs["warp_off"], figs["warp_on"]
    assert on["bg_leak_fraction"] <= 0.5 * off["bg_leak_fraction"]
    assert on["heldout_psnr_db"] > off["heldout_psnr_db"]


def test_stage_on_the_shipped_generic_head(tmp_path):
    """The real model card through the fit stage's reader: held-out PSNR >= 30 dB on true geometry."""
    from workbench.generic.model import default_card_path, load_model, save_model
    from workbench.stages import texture

    model = load_model(default_card_path())
    rig = _rig(tmp_path, model.V, model.F)
    (tmp_path / "fit").mkdir()
    save_model(model, tmp_path / "fit" / "model.yaml")
    out = tmp_path / "texture"
    out.mkdir()
    ctx = stage_context(out, rig, {"fit": tmp_path / "fit"})
    figs = produce(texture, ctx, config(resolution=512, misfit_scale=1.05, misfit_resolution=256, heldout_supersample=1), True)
    assert figs["heldout_psnr_db"] >= 30.0
    assert figs["misfit"]["leak_cut"] >= 0.5


def test_check_refuses_a_capture_camera_without_an_image(tmp_path):
    from workbench.errors import InputError
    from workbench.io.yamlfile import read_yaml
    from workbench.stages import texture

    V, F, _, _ = sphere_with_atlas()
    rig = _rig(tmp_path, V, F)
    doc = read_yaml(rig.path)
    del doc["cameras"][1]["image"]
    write_yaml(rig.path, doc)
    ctx = stage_context(tmp_path, load_rig(rig.path), generic_card=tmp_path)
    with pytest.raises(InputError, match=r"cameras\[1\]\.image"):
        texture.check(ctx, texture.Config())
