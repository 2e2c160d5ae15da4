"""Presets file, side-name matching, keyframed animation; the expressions stage end to end."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

from workbench.errors import InputError
from workbench.expression.presets import Expression, activations_for, animate, base_name, blend, load_presets
from workbench.generic.model import default_card_path, load_model, save_model
from workbench.stages import expressions as stage

REQUIRED = ["neutral", "smile", "broad_smile", "surprise", "anger", "sadness", "disgust", "fear", "pucker",
            "jaw_open", "blink", "brow_raise"]


def test_shipped_presets_are_complete_and_valid():
    lib = load_presets()
    assert all(n in lib.presets for n in REQUIRED)
    assert lib["neutral"].muscles == {} and lib["neutral"].jaw_deg == 0
    assert lib["jaw_open"].jaw_deg == 20.0
    assert lib.gains.linear_waters_mm > 0
    with pytest.raises(InputError, match="no such preset"):
        lib["grin"]


def test_bad_presets_file_names_the_field(tmp_path):
    p = tmp_path / "p.yaml"
    p.write_text("gains: {linear_waters_mm: 5, linear_paper: 0.2, sphincter: 0.5}\n"
                 "presets: {smile: {muscles: {zygomatic_major: 1.5}}}\n", encoding="utf-8")
    with pytest.raises(InputError, match=r"presets\.smile\.muscles\.zygomatic_major"):
        load_presets(p)
    p.write_text("gains: {linear_waters_mm: 5, linear_paper: 0.2, sphincter: 0.5}\npresets: {smile: {jaws: 3}}\n")
    with pytest.raises(InputError, match="jaws"):
        load_presets(p)


def test_side_names():
    assert base_name("zygomatic_major_l") == "zygomatic_major" == base_name("zygomatic_major_Right")
    assert base_name("orbicularis_oris") == "orbicularis_oris"
    e = Expression("x", {"zygomatic_major": 0.5, "zygomatic_major_l": 0.9, "nasalis": 0.3})
    acts, missing = activations_for(e, ["zygomatic_major_l", "zygomatic_major_r", "corrugator_l"])
    assert acts == {"zygomatic_major_l": 0.9, "zygomatic_major_r": 0.5}
    assert missing == ["nasalis"]


def test_animation_hits_keys_and_eases_between():
    lib = load_presets()
    frames = animate([(0.0, "neutral"), (1.0, "smile"), (2.0, "jaw_open")], fps=10, library=lib)
    assert len(frames) == 21
    times = [t for t, _ in frames]
    assert times[0] == 0.0 and times[-1] == 2.0 and np.all(np.diff(times) > 0)
    assert frames[10][1].muscles == pytest.approx(dict(lib["smile"].muscles))
    assert frames[20][1].jaw_deg == 20.0 and frames[20][1].muscles == {}
    mid = frames[15][1]
    assert mid.jaw_deg == pytest.approx(10.0)  # smoothstep(1/2) = 1/2
    z = [f.muscles.get("zygomatic_major", 0.0) for _, f in frames[:11]]
    assert np.all(np.diff(z) >= 0) and z[1] < 0.1 * z[10]  # eased in: slow start
    assert blend(lib["smile"], lib["smile"], 0.3).muscles == pytest.approx(dict(lib["smile"].muscles))
    with pytest.raises(ValueError):
        animate([(1.0, "neutral"), (1.0, "smile")])


def _digest(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


@pytest.mark.slow
def test_expressions_stage_writes_meshes_sheet_and_figures(tmp_path):
    from tests.support.stage_context import stage_context
    from workbench.io.mesh import read_obj

    model = load_model(default_card_path())
    fit = tmp_path / "fit"
    fit.mkdir()
    save_model(model, fit / "model.yaml")
    cfg = stage.Config(presets=["neutral", "smile", "jaw_open"], sheet_px=96, timeline=[(0, "neutral"), (0.4, "smile")], fps=5)
    digests = []
    for k in range(2):
        out = tmp_path / f"out{k}"
        out.mkdir()
        ctx = stage_context(out, None, {"fit": fit})
        fig = stage.run(ctx, cfg)
        digests.append({p.name: _digest(p) for p in sorted(out.rglob("*")) if p.is_file()})
    assert digests[0] == digests[1]  # deterministic, byte for byte
    V, F, UV, FUV = read_obj(out / "meshes" / "jaw_open.obj")
    assert UV is not None and len(V) == len(model.V) and np.array_equal(F, model.F)
    assert np.abs(V - model.V).max() > 5.0
    assert (out / "meshes" / "smile.ply").is_file() and (out / "contact_sheet.png").is_file()
    s = fig["lip_corner_strain"]
    assert s["springs"]["p95"] <= 0.5 * s["no_springs"]["p95"] and s["p95_cut"] >= 0.5
    assert fig["inverted_triangles"]["neutral"] == 0 and fig["relaxation"]["all_converged"]
    json.dumps(fig)
    info = stage.load(out)
    assert set(info["presets"]) == {"neutral", "smile", "jaw_open"} and len(info["animation"]["times"]) == 3
    assert info["animation"]["weights"]["smile"][-1] == 1.0


def test_stage_check_rejects_bad_config_up_front():
    from tests.support.stage_context import stage_context

    ctx = stage_context(Path("."))
    stage.check(ctx, stage.Config())
    with pytest.raises(InputError, match=r"expressions\.presets"):
        stage.check(ctx, stage.Config(presets=["smile", "smirk"]))
    with pytest.raises(InputError, match=r"expressions\.timeline"):
        stage.check(ctx, stage.Config(timeline=[(0, "neutral"), (1, "grin")]))
    with pytest.raises(InputError, match=r"expressions\.rig\.springs\.pinned_regions"):
        stage.check(ctx, stage.Config(rig={"springs": {"pinned_regions": ["skull", "tail"]}}))
    with pytest.raises(InputError, match=r"expressions\.rig\.springs\.dt.*stability bound"):
        stage.check(ctx, stage.Config(rig={"springs": {"dt": 0.05}}))
