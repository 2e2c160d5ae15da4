"""Config validation, --set, the stage runner's caching and atomicity, metrics.json, the CLI."""

from __future__ import annotations

import json
import subprocess
import sys
import types
from pathlib import Path
from typing import Literal

import numpy as np
import pytest
from pydantic import Field

from workbench import cli
from workbench.config import StageConfig, load_pipeline, parse_overrides
from workbench.errors import InputError
from workbench.io.images import write_png
from workbench.pipeline import run_pipeline

CALLS: list[str] = []


def make_stage(name, needs=(), fail=False):
    mod = types.ModuleType(f"stage_{name}")
    mod.__doc__ = f"The {name} test stage."

    class Config(StageConfig):
        gain: float = Field(1.0, description="a gain")
        mode: Literal["a", "b"] = Field("a", description="a mode")

    def run(ctx, cfg):
        CALLS.append(name)
        for up in needs:  # read the upstream's output, as real stages do
            assert (ctx.inputs[up] / "value.txt").is_file()
        (ctx.out / "value.txt").write_text(f"{cfg.gain}\n")
        if fail:
            raise InputError("stage", name, "synthetic failure")
        return {"gain": cfg.gain, "nested": {"x": [1, 2]}}

    mod.NAME, mod.NEEDS, mod.Config, mod.run = name, tuple(needs), Config, run
    return mod


A, B = make_stage("alpha"), make_stage("beta", needs=("alpha",))
REG = (A, B)


@pytest.fixture
def project(tmp_path):
    (tmp_path / "rig").mkdir()
    (tmp_path / "rig" / "rig.yaml").write_text("cameras:\n  - {name: c0, width: 64, height: 48}\n")
    (tmp_path / "card.yaml").write_text("mesh: none\n")
    (tmp_path / "p.yaml").write_text("name: t\nrig: rig/rig.yaml\ngeneric: card.yaml\nstages: [alpha, beta]\nbeta: {gain: 2.5}\n")
    CALLS.clear()
    return tmp_path


def write(p: Path, text: str) -> Path:
    p.write_text(text)
    return p


def err(fn, *a):
    with pytest.raises(InputError) as e:
        fn(*a)
    return str(e.value)


def test_defaults_overrides_and_paths(project):
    pipe = load_pipeline(project / "p.yaml", REG, ["alpha.gain=3", "beta.mode=b"])
    assert pipe.section("alpha").gain == 3.0 and pipe.section("beta").gain == 2.5 and pipe.section("beta").mode == "b"
    assert pipe.rig == (project / "rig" / "rig.yaml").resolve()
    resolved = pipe.resolved()
    assert resolved["alpha"] == {"gain": 3.0, "mode": "a"} and Path(resolved["rig"]).is_absolute()


@pytest.mark.parametrize(
    "text, needle",
    [
        ("name: t\nrig: rig/rig.yaml\ngeneric: card.yaml\nstages: [alpha]\nalpha: {gian: 2}\n", "p.yaml: alpha.gian: unknown key"),
        ("name: t\nrig: rig/rig.yaml\ngeneric: card.yaml\nstages: [alpha]\nalpha: {gain: fast}\n", "p.yaml: alpha.gain: Input should be a valid number"),
        ("name: t\nrig: rig/rig.yaml\ngeneric: card.yaml\nstages: [alpha]\nalpha: {mode: c}\n", "p.yaml: alpha.mode:"),
        ("name: t\nrig: nope.yaml\ngeneric: card.yaml\nstages: [alpha]\n", "p.yaml: rig: file not found"),
        ("name: t\nrig: rig/rig.yaml\ngeneric: card.yaml\nstages: [gamma]\n", "p.yaml: stages[0]: unknown stage 'gamma'"),
        ("name: t\nrig: rig/rig.yaml\ngeneric: card.yaml\nstages: [beta, alpha]\n", "p.yaml: stages: 'alpha' must come before 'beta'"),
        ("name: t\nrig: rig/rig.yaml\ngeneric: card.yaml\nstages: [beta]\n", "p.yaml: stages: stage 'beta' needs stage 'alpha'"),
        ("name: t\nrig: rig/rig.yaml\ngeneric: card.yaml\nstages: [alpha]\ncolour: red\n", "p.yaml: colour: unknown key"),
        ("rig: rig/rig.yaml\ngeneric: card.yaml\nstages: [alpha]\n", "p.yaml: name: required key is missing"),
        ("- just\n- a list\n", "p.yaml: expected a mapping"),
    ],
)
def test_bad_pipelines_name_file_and_key(project, text, needle):
    msg = err(load_pipeline, write(project / "p.yaml", text), REG)
    assert needle in msg and "\n" not in msg


def test_set_parsing():
    assert parse_overrides(["fit.kernel=thin_plate", "a.b.c=3", "x.y=[1, 2]", "x.z=true"]) == [
        (["fit", "kernel"], "thin_plate"), (["a", "b", "c"], 3), (["x", "y"], [1, 2]), (["x", "z"], True)]
    for bad in ("fit.kernel", "=3", "fit..k=1"):
        assert "expected stage.key=value" in err(parse_overrides, [bad])


def test_set_unknown_key_is_rejected(project):
    assert "alpha.nope: unknown key" in err(load_pipeline, project / "p.yaml", REG, ["alpha.nope=1"])


def test_skip_unchanged_and_force(project):
    out = project / "runs" / "t"
    pipe = load_pipeline(project / "p.yaml", REG)
    m1 = run_pipeline(pipe, REG, out)
    assert CALLS == ["alpha", "beta"] and not m1["alpha"]["skipped"]
    m2 = run_pipeline(pipe, REG, out)
    assert CALLS == ["alpha", "beta"] and m2["alpha"]["skipped"] and m2["beta"]["gain"] == 2.5
    # a changed config redoes that stage and everything downstream of it only
    run_pipeline(load_pipeline(project / "p.yaml", REG, ["beta.gain=4"]), REG, out)
    assert CALLS == ["alpha", "beta", "beta"]
    run_pipeline(load_pipeline(project / "p.yaml", REG, ["beta.gain=4", "alpha.gain=2"]), REG, out)
    assert CALLS == ["alpha", "beta", "beta", "alpha", "beta"]
    # a changed rig file redoes everything
    (project / "rig" / "rig.yaml").write_text("cameras:\n  - {name: c0, width: 64, height: 48, image: im.png}\n")
    write_png(project / "rig" / "im.png", np.full((48, 64), 1, np.uint8))  # the run checks the images a rig names
    run_pipeline(load_pipeline(project / "p.yaml", REG, ["beta.gain=4", "alpha.gain=2"]), REG, out)
    assert len(CALLS) == 7
    write_png(project / "rig" / "im.png", np.full((48, 64), 2, np.uint8))  # a file the rig names changed
    run_pipeline(load_pipeline(project / "p.yaml", REG, ["beta.gain=4", "alpha.gain=2"]), REG, out)
    assert CALLS[-2:] == ["alpha", "beta"] and len(CALLS) == 9
    (project / "rig" / "unrelated.txt").write_text("x")  # a file the rig does not name: no effect
    run_pipeline(load_pipeline(project / "p.yaml", REG, ["beta.gain=4", "alpha.gain=2"]), REG, out)
    assert len(CALLS) == 9
    run_pipeline(pipe, REG, out, force=True)
    assert len(CALLS) == 11


def test_failing_stage_leaves_no_folder_and_keeps_previous(project):
    out = project / "runs" / "t"
    pipe = load_pipeline(project / "p.yaml", REG)
    run_pipeline(pipe, REG, out)
    before = (out / "beta" / "value.txt").read_text()
    broken = (A, make_stage("beta", needs=("alpha",), fail=True))
    with pytest.raises(InputError):
        run_pipeline(load_pipeline(project / "p.yaml", broken, ["beta.gain=9"]), broken, out)
    assert (out / "beta" / "value.txt").read_text() == before
    assert [p.name for p in out.iterdir() if p.name.startswith(".")] == [".workbench-run"]  # the marker, no leftovers
    fresh = project / "runs" / "fresh"
    with pytest.raises(InputError):
        run_pipeline(load_pipeline(project / "p.yaml", broken), broken, fresh)
    assert not fresh.exists()  # a failed run leaves the run folder as it was: here, absent


def test_metrics_json(project):
    out = project / "runs" / "t"
    run_pipeline(load_pipeline(project / "p.yaml", REG), REG, out)
    m = json.loads((out / "metrics.json").read_text())
    assert m["run"] == "t" and m["stages"] == ["alpha", "beta"]
    assert m["beta"]["gain"] == 2.5 and m["beta"]["nested"] == {"x": [1, 2]}
    assert m["alpha"]["wall_s"] >= 0 and m["alpha"]["skipped"] is False
    man = json.loads((out / "beta" / "manifest.json").read_text())
    assert list(man["files"]) == ["value.txt"] and man["figures"]["gain"] == 2.5
    assert (out / "config.yaml").read_text().startswith("name: t\n")


def test_interrupted_leftovers_are_cleaned(project):
    out = project / "runs" / "t"
    (out / ".tmp-alpha-999").mkdir(parents=True)
    (out / ".tmp-alpha-999" / "half.txt").write_text("x")
    run_pipeline(load_pipeline(project / "p.yaml", REG), REG, out)
    assert not (out / ".tmp-alpha-999").exists() and (out / "alpha" / "value.txt").is_file()


def test_cli_run_config_and_errors(project, monkeypatch, capsys):
    monkeypatch.setattr(cli, "registry", lambda: REG)
    out = project / "runs" / "cli"
    assert cli.main(["run", str(project / "p.yaml"), "--out", str(out), "-q"]) == 0
    assert (out / "beta" / "value.txt").read_text() == "2.5\n"
    assert cli.main(["config", str(project / "p.yaml"), "--set", "alpha.mode=b"]) == 0
    assert "mode: b" in capsys.readouterr().out
    assert cli.main(["config", "--doc"]) == 0
    assert "gain: 1.0   # a gain" in capsys.readouterr().out
    code = cli.main(["run", str(project / "p.yaml"), "--set", "alpha.gain=x", "--out", str(project / "runs" / "bad")])
    lines = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and lines[0].startswith("error: ") and "alpha.gain" in lines[0]
    assert not (project / "runs" / "bad").exists()


def test_cli_process_exit_code_and_no_traceback(tmp_path):
    (tmp_path / "p.yaml").write_text("name: x\nrig: missing.yaml\nstages: []\n")
    r = subprocess.run([sys.executable, "-m", "workbench", "run", str(tmp_path / "p.yaml")], capture_output=True, text=True)
    assert r.returncode == 2
    assert r.stderr.strip() == f"error: {tmp_path / 'p.yaml'}: rig: file not found: {tmp_path / 'missing.yaml'}"
