"""``workbench batch`` over subjects of one rig: the calibration is made once and shared, the run
folders stay byte-identical to serial runs, and a worker killed mid-batch changes nothing."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import cv2
import pytest

from tests.support.batch_rigs import write_capture, write_subject
from workbench.config import load_pipeline
from workbench.pipeline import run_pipeline
from workbench.stages import STAGES

ROOT = Path(__file__).resolve().parents[2]
# The toy rigs calibrate loosely (principal point to ~18 px): the bounds are raised so that no
# weak-calibration warning stops a stage being shared (a stage whose run warned is not taken).
PIPELINE = ("name: b\nrig: rigs/s0/rig.yaml\nstages: [calibrate, landmarks, triangulate, fit]\n"
            "calibrate: {use_board: false, max_sigma_pp_px: 50, max_sigma_center_mm: 20}\ntriangulate: {colmap_check: false}\nfit: {silhouette_rounds: 0}\n")


@pytest.fixture(scope="module")
def project(tmp_path_factory) -> Path:
    """s0 and s1: two faces captured with one rig; s2: a third face whose rig's board image differs
    by one pixel (another calibration). Serial ``workbench run``s of each into serial/<subject>."""
    root = tmp_path_factory.mktemp("shared")
    capture = write_capture(root / "capture")
    for k in range(3):
        write_subject(root / "rigs" / f"s{k}", capture, seed=20 + k)
    board = root / "rigs" / "s2" / "calib" / "board_cam1_00.png"
    img = cv2.imread(str(board), cv2.IMREAD_UNCHANGED)
    img[0, 0] = 255 - img[0, 0]
    cv2.imwrite(str(board), img)
    (root / "p.yaml").write_text(PIPELINE)
    for k in range(3):  # what `workbench run p.yaml --set rig=... --out serial/sK` does
        pipe = load_pipeline(root / "p.yaml", STAGES, [f"rig={root / 'rigs' / f's{k}' / 'rig.yaml'}"])
        run_pipeline(pipe, STAGES, root / "serial" / f"s{k}")
    return root


def _batch(root: Path, out: str) -> list[str]:
    return [sys.executable, "-m", "workbench", "-q", "batch", str(root / "p.yaml"), str(root / "rigs" / "s*"),
            "--out", str(root / out), "--workers", "2"]


def _files(run: Path) -> dict[str, bytes]:
    return {str(p.relative_to(run)): p.read_bytes() for p in sorted(run.rglob("*")) if p.is_file() and p.name != "metrics.json"}


def _figures(run: Path) -> dict:
    m = json.loads((run / "metrics.json").read_text())
    return {k: ({kk: vv for kk, vv in v.items() if kk not in ("wall_s", "skipped")} if isinstance(v, dict) else v) for k, v in m.items()}


def _same_as_serial(root: Path, out: str) -> None:
    for k in range(3):
        batch, serial = root / out / f"s{k}", root / "serial" / f"s{k}"
        assert _files(batch) == _files(serial), f"s{k}"
        assert _figures(batch) == _figures(serial), f"s{k}"


@pytest.mark.slow
def test_subjects_of_one_rig_calibrate_once(project):
    r = subprocess.run(_batch(project, "batch"), cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    doc = json.loads((project / "batch" / "batch.json").read_text())
    rows = {s["subject"]: s for s in doc["subjects"]}
    assert [s["status"] for s in rows.values()] == ["ok"] * 3
    [shared] = doc["shared"]  # one calibration for s0 and s1; s2's board image differs: its own
    assert shared["subjects"] == ["s0", "s1"] and shared["status"] == "ok"
    made = json.loads((Path(shared["run"]) / "metrics.json").read_text())
    assert made["stages"] == ["calibrate"] and made["calibrate"]["skipped"] is False
    for k in (0, 1):  # taken from the shared run, not calibrated again
        assert rows[f"s{k}"]["calibration_from"] == shared["run"] and "calibrate" in rows[f"s{k}"]["skipped"]
    assert "calibration_from" not in rows["s2"] and rows["s2"]["skipped"] == []
    table = {r["subject"]: r for r in csv.DictReader((project / "batch" / "batch.csv").open())}
    assert table["s0"]["calibration_from"] == shared["run"] and table["s2"]["calibration_from"] == ""
    page = (project / "batch" / "index.html").read_text()
    assert page.count(f"<td>shared: {Path(shared['run']).name}</td>") == 2 and page.count("<td>own</td>") == 1
    _same_as_serial(project, "batch")
    again = subprocess.run(_batch(project, "batch"), cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr  # a second batch resumes: every stage of every subject unchanged
    doc = json.loads((project / "batch" / "batch.json").read_text())
    assert all(s["skipped"] == ["calibrate", "landmarks", "triangulate", "fit"] for s in doc["subjects"])
    _same_as_serial(project, "batch")


def _kill_first_running_stage(out: Path, proc: subprocess.Popen) -> int | None:
    """SIGKILL the worker process of the first stage seen running under ``out`` (its
    ``.tmp-<stage>-<pid>`` folder); its pid, or None when the batch ended first."""
    while proc.poll() is None:
        for tmp in sorted(out.glob("**/.tmp-*-*")):
            pid = int(tmp.name.rpartition("-")[2])
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:  # that stage was finished a moment ago
                continue
            return pid
        time.sleep(0.002)
    return None


@pytest.mark.slow
def test_a_worker_killed_mid_batch_changes_nothing(project):
    out = project / "killed"
    proc = subprocess.Popen(_batch(project, "killed"), cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    killed = _kill_first_running_stage(out, proc)
    _, err = proc.communicate(timeout=600)
    assert killed is not None, "the batch ended before a worker could be killed"
    assert proc.returncode == 0, err
    doc = json.loads((out / "batch.json").read_text())
    assert [s["status"] for s in doc["subjects"]] == ["ok"] * 3 and doc["shared"][0]["status"] == "ok"
    _same_as_serial(project, "killed")
    assert not list(out.glob("**/.tmp-*")) and not list(out.glob("**/.workbench-lock"))


def test_groups_are_the_keys_shared_by_two_or_more():
    from workbench.commands.batch import calibration_groups

    assert calibration_groups(["a", "b", "a", None, "c", "b", "a"]) == [[0, 2, 6], [1, 5]]
    assert calibration_groups([None, None]) == [] and calibration_groups(["a"]) == []


def test_the_shared_calibration_can_be_turned_off():
    import argparse

    from workbench.commands import batch

    sub = argparse.ArgumentParser().add_subparsers()
    p = batch.add_parser(sub)
    assert p.parse_args(["p.yaml", "r"]).share_calibration is True
    assert p.parse_args(["p.yaml", "r", "--no-shared-calibration"]).share_calibration is False
