"""Declared stage inputs (NEEDS / USES), the order derived from them, ctx.input, and the cache
key's import closure."""

from __future__ import annotations

import types
from pathlib import Path

import pytest
from pydantic import Field

import workbench
from workbench.config import EVERY_STAGE, StageConfig, load_pipeline, order_problem, stage_order
from workbench.errors import InputError
from workbench.import_closure import closure_digest, import_closure
from workbench.pipeline import run_pipeline

SEEN: dict[str, dict] = {}


def make_stage(name, needs=(), uses=()):
    mod = types.ModuleType(f"stage_{name}")
    mod.__doc__ = f"The {name} test stage."

    class Config(StageConfig):
        gain: float = Field(1.0, description="a gain")

    def run(ctx, cfg):
        SEEN[name] = {s: ctx.input(s) for s in (*needs, *uses)} | {"inputs": list(ctx.inputs)}
        (ctx.out / "value.txt").write_text(f"{name} {cfg.gain}\n")
        return {"gain": cfg.gain}

    def load(folder):
        return (Path(folder) / "value.txt").read_text().strip()

    mod.NAME, mod.NEEDS, mod.USES, mod.Config, mod.run, mod.load = name, tuple(needs), uses, Config, run, load
    return mod


SRC = make_stage("src")
OPT = make_stage("opt")
SINK = make_stage("sink", needs=("src",), uses=("opt",))
ALL = make_stage("all", uses=EVERY_STAGE)
REG = (SINK, ALL, OPT, SRC)  # registry order is not data-flow order


@pytest.fixture
def project(tmp_path):
    (tmp_path / "rig").mkdir()
    (tmp_path / "rig" / "rig.yaml").write_text("cameras:\n  - {name: c0, width: 64, height: 48}\n")
    (tmp_path / "card.yaml").write_text("mesh: none\n")
    SEEN.clear()
    return tmp_path


def pipeline(project: Path, stages: str, extra: str = "") -> Path:
    p = project / "p.yaml"
    p.write_text(f"name: t\nrig: rig/rig.yaml\ngeneric: card.yaml\nstages: [{stages}]\n{extra}")
    return p


def test_stage_order_is_a_stable_topological_order_of_the_declarations():
    assert [m.NAME for m in stage_order(REG)] == ["opt", "src", "sink", "all"]
    from workbench.stages import STAGES

    names = [m.NAME for m in STAGES]
    assert names[0] == "calibrate" and names[-1] == "report"
    assert names.index("landmarks") < names.index("triangulate") < names.index("fit") < names.index("texture")


def test_a_cycle_in_the_declarations_is_one_line():
    a, b = make_stage("a", needs=("b",)), make_stage("b", uses=("a",))
    with pytest.raises(ValueError, match="cycle among: a, b"):
        stage_order((a, b))


@pytest.mark.parametrize("listed, problem", [
    (["src", "sink"], None),
    (["sink", "src"], "'src' must come before 'sink' ('sink' needs 'src')"),
    (["src", "sink", "opt"], "'opt' must come before 'sink' ('sink' uses 'opt')"),
    (["sink"], "stage 'sink' needs stage 'src'"),
    (["src", "all", "opt"], "'opt' must come before 'all' ('all' uses 'opt')"),
])
def test_order_problems(listed, problem):
    assert order_problem(listed, {m.NAME: m for m in REG}) == problem


def test_pipeline_listing_against_its_needs_is_one_clear_line(project):
    with pytest.raises(InputError) as e:
        load_pipeline(pipeline(project, "sink, src"), REG)
    assert str(e.value).endswith("p.yaml: stages: 'src' must come before 'sink' ('sink' needs 'src')")


def test_context_hands_a_stage_only_its_declared_inputs_through_their_readers(project):
    run = project / "run"
    run_pipeline(load_pipeline(pipeline(project, "src, sink, all"), REG), REG, run)
    assert SEEN["sink"] == {"src": "src 1.0", "opt": None, "inputs": ["src"]}  # opt: absent USES
    assert SEEN["all"]["inputs"] == ["src", "sink"]
    SEEN.clear()
    run_pipeline(load_pipeline(pipeline(project, "opt, src, sink, all"), REG), REG, run)
    assert SEEN["sink"] == {"src": "src 1.0", "opt": "opt 1.0", "inputs": ["opt", "src"]}


def test_cache_key_follows_the_declared_inputs_only(project):
    run = project / "run"
    run_pipeline(load_pipeline(pipeline(project, "opt, src, sink"), REG), REG, run)
    SEEN.clear()
    # src changes: sink (needs it) reruns, opt does not
    m = run_pipeline(load_pipeline(pipeline(project, "opt, src, sink"), REG, ["src.gain=2"]), REG, run)
    assert set(SEEN) == {"src", "sink"} and m["opt"]["skipped"]


# ---------------------------------------------------------------------------- import closure
def _package(root: Path) -> Path:
    pkg = root / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text('"""The package."""\n')
    (pkg / "sub" / "__init__.py").write_text("from pkg.sub.helper import twice  # re-export\n")
    (pkg / "sub" / "helper.py").write_text('"""Helper."""\nTABLE = "table.yaml"\n\ndef twice(x):\n    return 2 * x\n')
    (pkg / "sub" / "table.yaml").write_text("a: 1\n")
    (pkg / "sub" / "other.yaml").write_text("b: 2\n")
    (pkg / "stage.py").write_text('"""A stage."""\n\ndef run():\n    from pkg.sub import helper  # a lazy import counts\n'
                                  '    return helper.twice(1)\n')
    (pkg / "unrelated.py").write_text('"""Unrelated."""\nimport pkg.stage\n')
    return pkg


def test_closure_holds_the_imports_and_the_data_files_they_name(tmp_path):
    pkg = _package(tmp_path)
    got = {p.relative_to(pkg).as_posix() for p in import_closure("pkg.stage", pkg, "pkg")}
    assert got == {"stage.py", "sub/helper.py", "sub/table.yaml"}  # not sub/__init__ (passed through only)


def test_an_edit_outside_the_closure_keeps_the_key_and_one_inside_changes_it(tmp_path):
    pkg = _package(tmp_path)
    before = closure_digest("pkg.stage", pkg, "pkg", cache=False)
    (pkg / "unrelated.py").write_text('"""Unrelated, reworded."""\nimport pkg.stage\n')
    (pkg / "extra.py").write_text('"""A module nobody imports."""\n')
    (pkg / "sub" / "other.yaml").write_text("b: 3\n")
    assert closure_digest("pkg.stage", pkg, "pkg", cache=False) == before
    (pkg / "sub" / "table.yaml").write_text("a: 2\n")
    changed_data = closure_digest("pkg.stage", pkg, "pkg", cache=False)
    assert changed_data != before
    (pkg / "sub" / "helper.py").write_text('"""Helper, reworded."""\nTABLE = "table.yaml"\n\ndef twice(x):\n    return 2 * x\n')
    assert closure_digest("pkg.stage", pkg, "pkg", cache=False) != changed_data


def test_the_real_stages_closures_are_their_own():
    root = Path(workbench.__file__).parent
    rel = lambda m: {p.relative_to(root).as_posix() for p in import_closure(m, root)}  # noqa: E731
    cal = rel("workbench.stages.calibrate")
    assert "calib/dlt.py" in cal and "stages/calibrate.py" in cal
    assert not any(p.startswith("stages/") and p != "stages/calibrate.py" for p in cal)
    assert "expression/presets.yaml" in rel("workbench.stages.expressions")
    assert "expression/presets.yaml" not in cal and "texture/bake.py" not in cal
