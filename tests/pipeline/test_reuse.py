"""A stage taken from another run folder (``run_pipeline(reuse=...)``): only when its cache key is
this run's, checked against its manifest, its paths rewritten, byte-identical to running it here;
the calibrate stage's key covers the rig's calibration, not its faces."""

from __future__ import annotations

import json
import types
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from workbench.cli import _calibration_source
from workbench.config import StageConfig, load_pipeline
from workbench.errors import InputError
from workbench.io.images import write_png
from workbench.pipeline import file_digest, run_pipeline, stage_keys
from workbench.rig.rigfile import Rig, RigFile
from workbench.stages import calibrate

CALLS: list[str] = []


def _stage(name: str, needs: tuple[str, ...], run) -> types.ModuleType:
    """A stage module named ``name`` without options, running ``run(ctx, cfg)``."""
    mod = types.ModuleType(f"stage_{name}")

    class Config(StageConfig):
        pass

    mod.NAME, mod.NEEDS, mod.Config, mod.run = name, needs, Config, run
    return mod


def _calib() -> types.ModuleType:
    """A stage that reads only the rig's calib.txt and writes where its folder is (a path to relocate)."""

    def run(ctx, cfg):
        CALLS.append("calib")
        (ctx.out / "value.txt").write_text((ctx.rig.root / "calib.txt").read_text())
        relocate(ctx)
        return {"n": len((ctx.out / "value.txt").read_text())}

    def relocate(ctx):
        (ctx.out / "where.txt").write_text(ctx.out.parent.name)

    mod = _stage("calib", (), run)
    mod.relocate = relocate
    mod.rig_digest = lambda rig: file_digest(rig.root / "calib.txt")
    return mod


def _face() -> types.ModuleType:
    """A stage that copies the rig's face image (it reads the whole rig)."""

    def run(ctx, cfg):
        CALLS.append("face")
        (ctx.out / "face.png").write_bytes((ctx.rig.root / "face.png").read_bytes())
        return {}

    return _stage("face", ("calib",), run)


REG = (_calib(), _face())


@pytest.fixture
def project(tmp_path):
    for k in range(2):
        rig = tmp_path / f"rig{k}"
        rig.mkdir()
        (rig / "rig.yaml").write_text("cameras:\n  - {name: c0, width: 64, height: 48, image: face.png}\n")
        (rig / "calib.txt").write_text("the rig's calibration\n")
        write_png(rig / "face.png", np.full((48, 64, 3), 40 * (k + 1), np.uint8))  # a real image: runs check them up front
    (tmp_path / "card.yaml").write_text("mesh: none\n")
    (tmp_path / "p.yaml").write_text("name: t\nrig: rig0/rig.yaml\ngeneric: card.yaml\nstages: [calib, face]\n")
    CALLS.clear()
    return tmp_path


def _pipe(project: Path, k: int):
    return load_pipeline(project / "p.yaml", REG, [f"rig=rig{k}/rig.yaml"])


def _files(run: Path) -> dict[str, bytes]:
    return {str(p.relative_to(run)): p.read_bytes() for p in sorted(run.rglob("*")) if p.is_file() and p.name != "metrics.json"}


def test_a_stage_of_the_same_key_is_taken_and_identical_to_running_it(project):
    k0, k1 = stage_keys(_pipe(project, 0), REG), stage_keys(_pipe(project, 1), REG)
    assert k0["calib"] == k1["calib"] and k0["face"] != k1["face"]  # calib reads calib.txt only
    run_pipeline(_pipe(project, 0), REG, project / "runs" / "a")
    run_pipeline(_pipe(project, 1), REG, project / "alone" / "b")
    CALLS.clear()
    m = run_pipeline(_pipe(project, 1), REG, project / "runs" / "b", reuse={"calib": project / "runs" / "a"})
    assert CALLS == ["face"] and m["calib"]["skipped"] is True and m["calib"]["n"] == 22
    assert (project / "runs" / "b" / "calib" / "where.txt").read_text() == "b"  # relocated
    assert _files(project / "runs" / "b") == _files(project / "alone" / "b")
    CALLS.clear()
    m = run_pipeline(_pipe(project, 1), REG, project / "runs" / "c", force=True, reuse={"calib": project / "runs" / "a"})
    assert CALLS == ["face"] and m["face"]["skipped"] is False  # --force redoes all but the stage taken


def test_another_key_or_a_changed_source_runs_the_stage_here(project, caplog):
    run_pipeline(_pipe(project, 0), REG, project / "runs" / "a")
    (project / "rig1" / "calib.txt").write_text("another calibration\n")
    CALLS.clear()
    run_pipeline(_pipe(project, 1), REG, project / "runs" / "b", reuse={"calib": project / "runs" / "a"})
    assert CALLS == ["calib", "face"] and "another cache key" in caplog.text
    (project / "rig1" / "calib.txt").write_text("the rig's calibration\n")
    (project / "runs" / "a" / "calib" / "value.txt").write_text("edited\n")
    CALLS.clear()
    m = run_pipeline(_pipe(project, 1), REG, project / "runs" / "c", reuse={"calib": project / "runs" / "a"})
    assert CALLS == ["calib", "face"] and m["calib"]["skipped"] is False and "value.txt changed" in caplog.text
    assert not list((project / "runs" / "c").glob(".tmp-*"))
    CALLS.clear()
    run_pipeline(_pipe(project, 1), REG, project / "runs" / "d", reuse={"calib": project / "nowhere"})
    assert CALLS == ["calib", "face"] and "holds no finished calib stage" in caplog.text
    assert json.loads((project / "runs" / "d" / "metrics.json").read_text())["calib"]["skipped"] is False


def _rig(tmp_path: Path, face: bytes, board: bytes, image: str = "images/c0.png") -> Rig:
    for rel, data in (("images/c0.png", face), ("calib/board_c0.png", board), ("calib/object_c0.png", b"object")):
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_bytes(data)
    doc = RigFile.model_validate({"cameras": [{"name": "c0", "width": 64, "height": 48, "image": image}], "calibration": {
        "object": {"planes": [], "images": {"c0": "calib/object_c0.png"}},
        "board": {"squares": [5, 4], "square_mm": 10.0, "images": {"c0": ["calib/board_c0.png"]}}}})
    return Rig(tmp_path / "rig.yaml", doc)


def test_the_calibrate_key_covers_the_calibration_not_the_faces(tmp_path):
    base = calibrate.rig_digest(_rig(tmp_path, b"face A", b"board"))
    assert calibrate.rig_digest(_rig(tmp_path, b"face B", b"board")) == base  # another subject, same rig
    assert calibrate.rig_digest(_rig(tmp_path, b"face A", b"board, another")) != base
    assert calibrate.rig_digest(_rig(tmp_path, b"face A", b"board", image="images/other.png")) != base  # rig.yaml names it
    (tmp_path / "calib" / "board_c0.png").unlink()
    assert calibrate.rig_digest(Rig(tmp_path / "rig.yaml", _rig(tmp_path, b"face A", b"board").doc)) == base


def test_calibration_from_needs_a_calibrate_stage_on_both_sides(tmp_path):
    assert _calibration_source(None, SimpleNamespace(stages=["landmarks"])) == {}
    with pytest.raises(InputError, match="no calibrate stage to take"):
        _calibration_source(tmp_path, SimpleNamespace(stages=["landmarks"]))
    with pytest.raises(InputError, match="no finished calibrate stage here"):
        _calibration_source(tmp_path, SimpleNamespace(stages=["calibrate", "landmarks"]))
    (tmp_path / "calibrate").mkdir()
    (tmp_path / "calibrate" / "manifest.json").write_text("{}")
    assert _calibration_source(tmp_path, SimpleNamespace(stages=["calibrate"])) == {"calibrate": tmp_path}
