"""The shipped sample rig regenerates from the command recorded in it.

On the machine that made it the regeneration is byte-identical; on any machine it matches within
the tolerances of tests/support/regen.py (ground-truth numbers to 1e-5, images to one grey level in at
most 0.1 % of the pixels), which is what this test checks so that it holds on every CPU.
"""

import argparse
import shlex
from pathlib import Path

import pytest
from tests.support.regen import compare_trees, files

from workbench.io.yamlfile import read_yaml
from workbench.rig.rigfile import load_rig
from workbench.synth.cli import add_arguments, main

SAMPLE = Path(__file__).resolve().parents[2] / "sample_rigs" / "synthetic_3cam"


def test_sample_rig_is_complete_and_small():
    rig = load_rig(SAMPLE / "rig.yaml")
    assert len(rig.entries("capture")) == 3 and len(rig.entries("heldout")) == 1
    assert all(c.K is None for c in rig.doc.cameras)
    assert len(rig.doc.calibration.board.images["center"]) >= 10
    gt = load_rig(SAMPLE / "ground_truth" / "rig.yaml")
    assert len(gt.cameras("capture")) == 3 and len(gt.cameras("heldout")) == 1
    assert sum(p.stat().st_size for p in SAMPLE.rglob("*") if p.is_file()) < 10e6


@pytest.mark.slow
def test_sample_rig_regenerates_within_the_cross_machine_tolerances(tmp_path):
    command = read_yaml(SAMPLE / "ground_truth" / "synth.yaml")["command"]
    argv = shlex.split(command)[2:]  # drop "workbench synth"
    out = tmp_path / "rig"
    argv[argv.index("RIG_DIR")] = str(out)
    p = argparse.ArgumentParser()
    add_arguments(p)
    assert main(p.parse_args(argv)) == 0
    assert files(out) == files(SAMPLE)
    problems = compare_trees(out, SAMPLE)
    assert not problems, "\n".join(problems[:20])
