"""glTF 2.0 export: the Khronos validator passes it, and its contents read back."""

from __future__ import annotations

import json
import os
import shutil
import struct
import subprocess
from pathlib import Path

import cv2
import numpy as np
import pytest

from workbench.io.gltf import GlbMesh, read_glb_json, split_seams, write_glb

REPO = Path(__file__).resolve().parents[2]
VALIDATOR = REPO / ".venv" / "npm" / "node_modules" / "gltf-validator"


def cube():
    V = np.array([[x, y, z] for x in (0, 10) for y in (0, 10) for z in (0, 10)], float)
    F = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                  [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]], np.int32)
    UV = np.random.default_rng(0).uniform(size=(36, 2))
    FUV = np.arange(36).reshape(12, 3)  # every corner its own UV: maximal seams
    return V, F, UV, FUV


def validate(path: Path) -> dict:
    node = shutil.which("node")
    if node is None:
        pytest.skip("node is not installed (make test installs the glTF validator with npm)")
    if not VALIDATOR.is_dir():
        pytest.skip(f"gltf-validator is not installed in {VALIDATOR.parent} (make test installs it)")
    env = dict(os.environ, NODE_PATH=str(VALIDATOR.parent))
    r = subprocess.run([node, str(REPO / "tests" / "tools" / "validate_gltf.js"), str(path)], capture_output=True, text=True, env=env, timeout=60)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def test_split_seams_keeps_geometry():
    V, F, UV, FUV = cube()
    vi, ti, G = split_seams(F, FUV)
    assert len(vi) == 36 and np.array_equal(V[vi][G], V[F]) and np.array_equal(UV[ti][G], UV[FUV])
    vi2, _, G2 = split_seams(F, F)  # no seams: no split
    assert len(vi2) == 8 and np.array_equal(vi2[G2], F)


def test_glb_validates_and_reads_back(tmp_path):
    V, F, UV, FUV = cube()
    ok, png = cv2.imencode(".png", np.full((8, 8, 3), 128, np.uint8))
    smile = V + np.array([0, 0, 1.0])
    jaw = V * np.array([1, 1.2, 1])
    times = np.array([0.0, 0.5, 1.0])
    weights = np.array([[0, 0], [1, 0.5], [0, 1.0]])
    out = tmp_path / "head.glb"
    write_glb(out, GlbMesh(V, F, UV, FUV, png.tobytes(), {"smile": smile, "jaw_open": jaw}, (times, weights)))
    doc = read_glb_json(out)
    assert doc["meshes"][0]["extras"]["targetNames"] == ["smile", "jaw_open"]
    assert doc["accessors"][doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"]]["count"] == 36
    # the binary chunk holds the smile deltas: +1 mm in z for every vertex
    data = out.read_bytes()
    jlen = struct.unpack_from("<I", data, 12)[0]
    binary = data[20 + jlen + 8:]
    acc = doc["accessors"][doc["meshes"][0]["primitives"][0]["targets"][0]["POSITION"]]
    view = doc["bufferViews"][acc["bufferView"]]
    deltas = np.frombuffer(binary, "<f4", acc["count"] * 3, view["byteOffset"]).reshape(-1, 3)
    assert np.allclose(deltas, [0, 0, 1])
    report = validate(out)
    assert report["issues"]["numErrors"] == 0, report["issues"]["messages"]
    assert report["issues"]["numWarnings"] == 0, report["issues"]["messages"]
    assert report["info"]["animationCount"] == 1 and report["info"]["hasMorphTargets"] and report["info"]["hasTextures"]


def test_validator_catches_a_broken_file(tmp_path):
    V, F, UV, FUV = cube()
    out = tmp_path / "bad.glb"
    write_glb(out, GlbMesh(V, F))
    data = bytearray(out.read_bytes())
    data[-8:] = struct.pack("<ff", np.nan, np.nan)  # corrupt the last index bytes
    out.write_bytes(bytes(data))
    assert validate(out)["issues"]["numErrors"] > 0


def test_deterministic(tmp_path):
    V, F, UV, FUV = cube()
    write_glb(tmp_path / "a.glb", GlbMesh(V, F, UV, FUV))
    write_glb(tmp_path / "b.glb", GlbMesh(V, F, UV, FUV))
    assert (tmp_path / "a.glb").read_bytes() == (tmp_path / "b.glb").read_bytes()
