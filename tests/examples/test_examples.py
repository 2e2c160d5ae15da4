"""The scripts in ``examples/`` run as documented (``python examples/<name>.py OUT_DIR``) and
their output has the property each one demonstrates."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.support.paths import REPO
from workbench.generic.model import default_card_path, load_model
from workbench.io.images import read_image, read_mask
from workbench.io.mesh import read_mesh
from workbench.rig.rigfile import load_rig

pytestmark = pytest.mark.slow  # each starts a Python process and imports the workbench


def run_example(name: str, out: Path, *args: str) -> str:
    """Run ``examples/<name>.py out args`` from another folder; its stdout (fails on a non-zero exit)."""
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    env["PYTHONPATH"] = str(REPO) + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    p = subprocess.run([sys.executable, str(REPO / "examples" / f"{name}.py"), str(out), *args], cwd=out.parent,
                       env=env, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-2000:]
    return p.stdout


def test_examples_are_short_and_documented():
    for script in sorted((REPO / "examples").glob("*.py")):
        text = script.read_text()
        assert len(text.splitlines()) < 60, script.name
        assert text.startswith('"""') and f"python examples/{script.name}" in text, script.name


def test_calibrate_rig_recovers_the_true_cameras(tmp_path):
    run_example("calibrate_rig", tmp_path / "out")
    got = {c.name: c for c in load_rig(tmp_path / "out" / "rig.yaml").cameras("capture")}
    truth = load_rig(REPO / "sample_rigs" / "synthetic_3cam" / "ground_truth" / "rig.yaml").cameras("capture")
    assert sorted(got) == sorted(c.name for c in truth)
    for t in truth:
        assert abs(got[t.name].K[0, 0] / t.K[0, 0] - 1) < 0.02
        assert np.linalg.norm(got[t.name].center - t.center) < 20.0  # mm, at 1 m


def test_fit_head_to_points_puts_every_landmark_on_its_target(tmp_path):
    run_example("fit_head_to_points", tmp_path / "out")
    V, F = read_mesh(tmp_path / "out" / "fitted.ply")
    generic = load_model(default_card_path())
    targets = json.loads((tmp_path / "out" / "targets.json").read_text())
    assert V.shape == generic.V.shape and np.array_equal(F, generic.F)
    for name, x in targets.items():
        assert np.linalg.norm(V[generic.landmarks[name]] - x) < 1e-3  # float32 PLY
    assert np.ptp(V[:, 0]) > 1.1 * np.ptp(generic.V[:, 0])  # scaled and widened


def test_bake_texture_reproduces_the_true_colours(tmp_path):
    run_example("bake_texture", tmp_path / "out")
    tex, truth = read_image(tmp_path / "out" / "texture.png"), read_image(tmp_path / "out" / "truth.png")
    seen = read_mask(tmp_path / "out" / "sampled.png")
    assert seen.mean() > 0.3
    err = tex[seen].astype(float) - truth[seen]
    assert 10 * np.log10(255.0**2 / np.mean(err**2)) > 25.0  # dB


def test_pose_muscle_moves_one_mouth_corner(tmp_path):
    run_example("pose_muscle", tmp_path / "out", "8")
    V0, F0 = read_mesh(tmp_path / "out" / "neutral.ply")
    V1, F1 = read_mesh(tmp_path / "out" / "posed.ply")
    lm = load_model(default_card_path()).landmarks
    moved = np.linalg.norm(V1 - V0, axis=1)
    assert np.array_equal(F0, F1)
    assert 4.0 < moved[lm["54"]] <= 8.0 + 1e-3 and moved[lm["48"]] == 0.0  # the left corner, not the right
    assert np.count_nonzero(moved) < 0.1 * len(moved)  # local: the muscle's zone only
