"""``workbench animate``: a Live Link Face take on the sample head, a valid animated .glb."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tests.io.test_gltf import validate
from tests.support.sample_run import sample_run
from workbench.cli import main as cli_main
from workbench.expression.arkit import NAMES
from workbench.io.gltf import read_glb_json

TAKE = Path(__file__).resolve().parents[2] / "examples" / "takes" / "smile_blink_turn.csv"


@pytest.fixture(scope="module")
def run():
    return sample_run()


def test_take_becomes_an_animated_glb(run, tmp_path, capsys):
    out = tmp_path / "anim.glb"
    assert cli_main(["animate", str(run), str(TAKE), "--out", str(out)]) == 0
    assert capsys.readouterr().out.strip() == f"wrote {out} (120 frames at 60 fps, 1.98 s; 52 morph targets; head rotation)"
    doc = read_glb_json(out)
    assert doc["meshes"][0]["extras"]["targetNames"] == list(NAMES)
    anim = doc["animations"][0]
    paths = [c["target"]["path"] for c in anim["channels"]]
    assert paths == ["weights", "rotation"]
    times = doc["accessors"][anim["samplers"][0]["input"]]
    assert times["count"] == 120 and times["min"] == [0.0] and times["max"][0] == pytest.approx(119 / 60, abs=1e-6)
    assert doc["accessors"][anim["samplers"][0]["output"]]["count"] == 120 * 52
    report = validate(out)
    assert report["issues"]["numErrors"] == 0 and report["issues"]["numWarnings"] == 0, report["issues"]["messages"]


def test_bad_take_is_one_line_and_writes_nothing(run, tmp_path, capfd):
    bad = tmp_path / "bad.csv"
    bad.write_text(TAKE.read_text().replace(",JawOpen,", ",Jaw,", 1))
    out = tmp_path / "x.glb"
    assert cli_main(["-q", "animate", str(run), str(bad), "--out", str(out)]) == 2
    err = capfd.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"error: {bad}: columns: missing 1 column(s): jawopen"), err
    assert not out.exists() and not list(tmp_path.glob(".*tmp"))


def test_a_run_without_blendshapes_is_refused(tmp_path, capfd):
    (tmp_path / "r").mkdir()
    assert cli_main(["-q", "animate", str(tmp_path / "r"), str(TAKE)]) == 2
    assert "blendshapes" in capfd.readouterr().err
