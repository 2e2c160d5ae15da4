"""A real client: Blender (bpy, in its own venv) imports the animated .glb of a Live Link take and renders a frame."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

from tests.support.sample_run import sample_run
from workbench.cli import main as cli_main
from workbench.expression.arkit import NAMES
from workbench.io.images import read_image

ROOT = Path(__file__).resolve().parents[2]
BLENDER_PY = ROOT / ".venv-blender" / "bin" / "python"
TAKE = ROOT / "examples" / "takes" / "smile_blink_turn.csv"


@pytest.mark.slow  # Blender imports 28k vertices with 52 shape keys and renders (~15 s)
def test_blender_imports_the_shapes_the_action_and_the_texture(tmp_path):
    if not BLENDER_PY.is_file():
        pytest.skip("bpy is not installed in .venv-blender (make test installs it where Python 3.11 and the network allow)")
    glb, png = tmp_path / "take.glb", tmp_path / "frame.png"
    assert cli_main(["-q", "animate", str(sample_run()), str(TAKE), "--out", str(glb)]) == 0
    r = subprocess.run([str(BLENDER_PY), str(ROOT / "tests" / "tools" / "blender_check.py"), str(glb), str(png), "40"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    report = json.loads(next(ln for ln in r.stdout.splitlines() if ln.startswith("REPORT "))[7:])
    [mesh] = report["meshes"]
    assert mesh["shape_keys"] == ["Basis", *NAMES]  # ARKit's names, in Apple's order
    assert mesh["animated_keys"] == sorted(NAMES) and mesh["key_frames"] == 120  # one curve per shape, every frame
    assert mesh["rotation_animated"] and len(report["images"]) == 1  # the head turn and the texture
    img = read_image(png)
    head = np.any(np.abs(img.astype(int) - img[0, 0].astype(int)) > 30, axis=-1)  # differs from the background
    assert img.shape[:2] == (256, 256) and 0.05 < head.mean() < 0.9  # the head is in the picture
