"""``workbench batch`` on a real Dask LocalCluster: the same run folders as serial runs, a broken
subject reported and not fatal, the summary files."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

from tests.support.landmark_rig import write_rig_folder
from workbench.commands.batch import expand_rigs
from workbench.errors import InputError
from workbench.landmarks.scheme import NAMES
from workbench.report.batch import outliers
from workbench.synth.three_views import head_points, three_cameras

ROOT = Path(__file__).resolve().parents[2]


def _rigs(tmp_path: Path) -> list[Path]:
    rigs = []
    for k in range(3):
        rigs.append(write_rig_folder(tmp_path / "rigs" / f"s{k}", three_cameras(), head_points(len(NAMES), seed=10 + k),
                                     list(NAMES), noise_px=0.3, seed=k))
    (rigs[2].parent / "landmarks" / "left.json").write_text("{not json")  # the broken subject
    (tmp_path / "card.yaml").write_text("{}\n")
    (tmp_path / "p.yaml").write_text("name: b\nrig: rigs/s0/rig.yaml\ngeneric: card.yaml\nstages: [landmarks, triangulate]\n"
                                     "triangulate: {colmap_check: false}\n")
    return rigs


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "workbench", *args], cwd=ROOT, capture_output=True, text=True, timeout=600)


def _files(run: Path) -> dict[str, bytes]:
    return {str(p.relative_to(run)): p.read_bytes() for p in sorted(run.rglob("*")) if p.is_file() and p.name != "metrics.json"}


def _figures(run: Path) -> dict:
    m = json.loads((run / "metrics.json").read_text())
    return {k: ({kk: vv for kk, vv in v.items() if kk != "wall_s"} if isinstance(v, dict) else v) for k, v in m.items()}


@pytest.mark.slow
def test_batch_on_a_local_cluster_matches_serial_runs(tmp_path):
    rigs = _rigs(tmp_path)
    r = _cli("-q", "batch", str(tmp_path / "p.yaml"), str(tmp_path / "rigs" / "s*"), "--out", str(tmp_path / "batch"), "--workers", "2")
    assert r.returncode == 2, r.stderr  # one subject failed: reported, the others done
    assert "s2" in r.stderr and "left.json" in r.stderr and "internal error" not in r.stderr
    doc = json.loads((tmp_path / "batch" / "batch.json").read_text())
    status = {s["subject"]: s["status"] for s in doc["subjects"]}
    assert status == {"s0": "ok", "s1": "ok", "s2": "bad input"}
    for k in (0, 1):
        serial = tmp_path / "serial" / f"s{k}"
        assert _cli("-q", "run", str(tmp_path / "p.yaml"), "--set", f"rig={rigs[k]}", "--out", str(serial)).returncode == 0
        batch = tmp_path / "batch" / f"s{k}"
        assert _files(batch) == _files(serial)
        assert _figures(batch) == _figures(serial)
    rows = list(csv.DictReader((tmp_path / "batch" / "batch.csv").open()))
    assert [row["subject"] for row in rows] == ["s0", "s1", "s2"] and rows[0]["triangulate.rmse_mm"]
    page = (tmp_path / "batch" / "index.html").read_text()
    assert "2 of 3 subjects" in page and "left.json" in page


def test_rigs_from_folders_globs_and_lists(tmp_path):
    rigs = _rigs(tmp_path)
    (tmp_path / "list.txt").write_text("# subjects\nrigs/s1\nrigs/s0/rig.yaml\n")
    subjects = expand_rigs([f"@{tmp_path / 'list.txt'}", str(tmp_path / "rigs" / "s2")], tmp_path / "out")
    assert [s.name for s in subjects] == ["s1", "s0", "s2"] and subjects[2].rig == rigs[2].absolute()
    assert subjects[0].out == (tmp_path / "out" / "s1").absolute()
    with pytest.raises(InputError, match="also"):
        expand_rigs([str(rigs[0]), str(rigs[0].parent)], tmp_path / "out")
    with pytest.raises(InputError, match="no rig matches"):
        expand_rigs([str(tmp_path / "nothing*")], tmp_path / "out")
    with pytest.raises(InputError, match="no rig file"):
        expand_rigs([str(tmp_path)], tmp_path / "out")


def test_outliers_by_robust_z():
    med, spread, out = outliers({"a": 1.0, "b": 1.1, "c": 0.9, "d": 1.05, "e": 9.0})
    assert med == 1.05 and out == {"e"} and spread > 0
    assert outliers({"a": 1.0, "b": 5.0})[2] == set()  # too few to judge
