"""A small valid project on disk (toy synthetic rig, prior-calibrated rig file, generic card copy,
pipelines) and folder hashing, shared by the reliability tests (bad inputs, kill -9, determinism).

The toy rig is rendered once per test process (``workbench synth --toy``, 384 px, 2 board poses)
into a temporary folder; every test copies what it corrupts.
"""

from __future__ import annotations

import atexit
import functools
import hashlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import yaml

from workbench.report.html import without_run_record

REPO = Path(__file__).resolve().parents[2]
GENERIC = REPO / "workbench" / "data" / "generic_head"

PIPELINES = {
    # calibrate from the rig's calibration images, then the whole landmark chain; the toy rig's
    # 2 board poses at 384 px determine its cameras only to ~10 px / ~5 mm: allow_weak
    "cal": {"rig": "rig/rig.yaml",
            "stages": ["calibrate", "landmarks", "triangulate", "fit"],
            "calibrate": {"allow_weak": True},
            "triangulate": {"colmap_check": False, "overlays": False},
            "fit": {"heatmap_png": False}},
    # the rig file's prior calibration (no calibrate stage): the fastest full chain
    "fast": {"rig": "rig/rig_prior.yaml",
             "stages": ["landmarks", "triangulate", "fit"],
             "triangulate": {"colmap_check": False, "overlays": False},
             "fit": {"heatmap_png": False}},
    # the fast chain plus the masks and expressions stages (two presets, no contact sheet)
    "expr": {"rig": "rig/rig_prior.yaml",
             "stages": ["landmarks", "triangulate", "masks", "fit", "expressions"],
             "triangulate": {"colmap_check": False, "overlays": False},
             "fit": {"heatmap_png": False},
             "expressions": {"presets": ["neutral", "smile"], "sheet": False}},
    # the fast chain plus a small texture bake
    "tex": {"rig": "rig/rig_prior.yaml",
            "stages": ["landmarks", "triangulate", "fit", "texture"],
            "triangulate": {"colmap_check": False, "overlays": False},
            "fit": {"heatmap_png": False},
            "texture": {"bake": {"resolution": 128}}},
}
PRESETS = REPO / "workbench" / "expression" / "presets.yaml"


def env() -> dict:
    """Environment for ``python -m workbench`` subprocesses run from any folder."""
    e = dict(os.environ)
    e["PYTHONPATH"] = str(REPO) + (os.pathsep + e["PYTHONPATH"] if e.get("PYTHONPATH") else "")
    return e


def _tmpdir(prefix: str) -> Path:
    d = Path(tempfile.mkdtemp(prefix=prefix))
    atexit.register(shutil.rmtree, d, True)
    return d


@functools.cache
def toy_rig() -> Path:
    """The toy synthetic rig (rendered once per process)."""
    out = _tmpdir("wb-rel-rig-") / "rig"
    cmd = [sys.executable, "-m", "workbench", "synth", str(out), "--toy", "--board-poses", "2",
           "--supersample", "1", "--image-size", "384", "--cameras", "3", "-q"]
    subprocess.run(cmd, check=True, env=env(), capture_output=True, timeout=600)
    _write_prior_rig(out)
    return out


def _write_prior_rig(rig: Path) -> None:
    """``rig_prior.yaml``: the rig with every camera's true calibration as its prior (no calibrate stage needed)."""
    doc = yaml.safe_load((rig / "rig.yaml").read_text())
    gt = {c["name"]: c for c in yaml.safe_load((rig / "ground_truth" / "rig.yaml").read_text())["cameras"]}
    for cam in doc["cameras"]:
        cam.update({k: gt[cam["name"]][k] for k in ("K", "dist", "R", "t")})
    (rig / "rig_prior.yaml").write_text(yaml.safe_dump(doc, sort_keys=False, default_flow_style=None))


def make_project(dst: Path) -> Path:
    """A project folder: ``rig/`` (the toy rig), ``generic/`` (a copy of the shipped card) and
    ``<name>.yaml`` pipelines (:data:`PIPELINES`) whose run name is ``<name>``, and
    ``presets.yaml`` (a copy of the shipped expression presets)."""
    dst = Path(dst)
    shutil.copytree(toy_rig(), dst / "rig")
    shutil.copytree(GENERIC, dst / "generic")
    if PRESETS.is_file():
        shutil.copyfile(PRESETS, dst / "presets.yaml")
    for name, body in PIPELINES.items():
        doc = {"name": name, **body, "generic": "generic/generic_head.yaml"}
        (dst / f"{name}.yaml").write_text(yaml.safe_dump(doc, sort_keys=False))
    return dst


def run_cli(args: list[str], cwd: Path | None = None, timeout: float = 600) -> subprocess.CompletedProcess:
    """``python -m workbench ARGS`` in a subprocess (text output captured)."""
    return subprocess.run([sys.executable, "-m", "workbench", *args], cwd=cwd, env=env(), capture_output=True,
                          text=True, timeout=timeout)


def tree_hashes(root: Path) -> dict[str, str]:
    """{relative path: sha256} of every file below ``root`` (folders as ``path/``); {} when absent."""
    root = Path(root)
    if not root.exists():
        return {}
    out = {}
    for p in sorted(root.rglob("*")):
        rel = p.relative_to(root).as_posix()
        out[rel + "/" if p.is_dir() else rel] = "" if p.is_dir() else hashlib.sha256(p.read_bytes()).hexdigest()
    return out


VOLATILE = ("wall_s", "skipped")
"""metrics.json entries that differ between runs with the same inputs (documented in pipeline.py)."""


def output_hashes(run: Path) -> dict[str, str]:
    """Hashes of every output file of a run folder, metrics.json with its volatile entries removed
    and the report without its run record (the report's manifest without the page's digest)."""
    h = tree_hashes(run)
    for rel in [r for r in h if r.endswith("report.html")]:
        h[rel] = hashlib.sha256(without_run_record((Path(run) / rel).read_text(encoding="utf-8")).encode()).hexdigest()
    rep = Path(run) / "report" / "manifest.json"
    if rep.is_file():
        doc = json.loads(rep.read_text())
        doc["files"].pop("report.html", None)
        h["report/manifest.json"] = hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()
    m = Path(run) / "metrics.json"
    if m.is_file():
        doc = json.loads(m.read_text())
        for v in doc.values():
            if isinstance(v, dict):
                for k in VOLATILE:
                    v.pop(k, None)
        h["metrics.json"] = hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()
    return h
