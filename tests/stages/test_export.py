"""The export stage on a real run: the .glb passes the Khronos validator and reads back; OBJ/MTL/PNG and PLY match the fitted mesh."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from tests.io.test_gltf import validate
from tests.support.sample_run import PRESETS, sample_run

from workbench.io.gltf import read_glb_json
from workbench.io.images import read_image
from workbench.io.mesh import read_mesh, read_obj
from tests.support.pictures import assert_legend_swatches
from workbench.render.layers import COLORS
from workbench.render.legend import PANEL_W
from workbench.render.snapshot import BACKGROUND
from workbench.stages import export, fit, texture


@pytest.fixture(scope="module")
def run():
    return sample_run()


def test_glb_is_valid_with_texture_morph_targets_and_animation(run):
    files = export.load(run / "export")
    assert sorted(files) == ["glb", "mtl", "obj", "ply", "png"]
    report = validate(files["glb"])
    assert report["issues"]["numErrors"] == 0, report["issues"]["messages"]
    assert report["issues"]["numWarnings"] == 0, report["issues"]["messages"]
    info = report["info"]
    assert info["hasTextures"] and info["hasMorphTargets"] and info["animationCount"] == 1
    assert info["totalTriangleCount"] == len(fit.load(run / "fit").F)
    doc = read_glb_json(files["glb"])
    assert doc["meshes"][0]["extras"]["targetNames"] == list(PRESETS)
    sampler = doc["animations"][0]["samplers"][0]
    times = doc["accessors"][sampler["input"]]
    assert times["min"] == [0.0] and times["max"] == [2.0] and times["count"] == 5  # 2 fps over 2 s
    # the jaw_open target holds the posed preset's displacements (mm, before the node's 0.001 scale)
    model = fit.load(run / "fit")
    posed = read_mesh(run / "expressions" / "meshes" / "jaw_open.ply")[0]
    acc = doc["accessors"][doc["meshes"][0]["primitives"][0]["targets"][list(PRESETS).index("jaw_open")]["POSITION"]]
    delta = (posed.astype(np.float32) - model.V.astype(np.float32))
    assert np.allclose(acc["max"], delta.max(axis=0), atol=1e-3) and np.allclose(acc["min"], delta.min(axis=0), atol=1e-3)
    assert np.max(acc["max"]) > 3.0  # the jaw really opens


def test_export_is_deterministic(run, tmp_path):
    from workbench.io.yamlfile import read_yaml
    from tests.support.stage_context import stage_context
    from workbench.rig.rigfile import load_rig

    config = read_yaml(run / "config.yaml")
    outs = []
    for k in range(2):
        out = tmp_path / str(k)
        out.mkdir()
        ctx = stage_context(out, load_rig(config["rig"]), {s: run / s for s in ("landmarks", "triangulate", "fit", "texture", "expressions")},
                            generic_card=Path(config["generic"]))
        export.run(ctx, export.Config(obj=False, ply=False, preview=k == 0))
        outs.append((out / export.GLB).read_bytes())
    assert outs[0] == outs[1] == (run / "export" / export.GLB).read_bytes()
    assert (tmp_path / "0" / export.PREVIEW).read_bytes() == (run / "export" / export.PREVIEW).read_bytes()


def test_preview_shows_three_views_and_the_layers_legend(run):
    img = read_image(run / "export" / export.PREVIEW)
    px = export.Config().preview_px
    assert img.shape[1] == 3 * px + PANEL_W
    for k in range(3):  # every view has content besides the background
        tile = img[:px, k * px:(k + 1) * px]
        assert (np.abs(tile.astype(int) - BACKGROUND).sum(axis=2) > 30).mean() > 0.05
    rgb = lambda name: tuple(round(255 * c) for c in COLORS[name])  # noqa: E731
    assert_legend_swatches(img, [rgb(n) for n in ("landmarks", "linear_muscle", "sphincter", "jaw_axis", "cameras", "rays")])


def test_glb_loads_with_trimesh(run):
    import trimesh  # a dev dependency: make test installs it

    scene = trimesh.load(export.load(run / "export")["glb"])
    model = fit.load(run / "fit")
    assert np.allclose(scene.bounds, 0.001 * np.array([model.V.min(axis=0), model.V.max(axis=0)]), atol=1e-6)  # metres
    geom = next(iter(scene.geometry.values()))
    tex = texture.load(run / "texture").texture
    assert geom.visual.material.baseColorTexture.size == (tex.shape[1], tex.shape[0])


def test_obj_mtl_png_and_ply_match_the_fitted_mesh(run):
    files = export.load(run / "export")
    model = fit.load(run / "fit")
    V, F, UV, FUV = read_obj(files["obj"])
    assert np.allclose(V, model.V, atol=1e-6) and np.array_equal(F, model.F) and UV is not None and FUV.shape == F.shape
    assert "map_Kd head.png" in files["mtl"].read_text() and "mtllib head.mtl" in files["obj"].read_text()[:200]
    assert np.array_equal(read_image(files["png"]), texture.load(run / "texture").texture)
    Vp, Fp = read_mesh(files["ply"])
    assert np.allclose(Vp, model.V, atol=1e-3) and np.array_equal(Fp, model.F)


def test_animation_arrays_follow_target_order():
    anim = {"times": [0.0, 0.5, 1.0], "weights": {"a": [1.0, 0.5, 0.0], "b": [0.0, 0.5, 1.0]}}
    t, W = export.animation_arrays(anim, ["b", "a", "c"])
    assert np.array_equal(t, [0, 0.5, 1]) and np.array_equal(W, [[0, 1, 0], [0.5, 0.5, 0], [1, 0, 0]])
