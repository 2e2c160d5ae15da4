"""Runs are deterministic and resumable: two runs of the same pipeline (separate processes, different
hash seeds) give byte-identical outputs, and a run killed with SIGKILL while a stage is running,
then started again with the same command, completes with outputs identical to an uninterrupted run.
The demo's own figures meet the README's targets.

Every output file is compared by SHA-256 (metrics.json without its ``wall_s``/``skipped`` entries,
the only values documented to differ between runs).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from tests.reliability.project import env, make_project, output_hashes, run_cli

ALL_STAGES = {"name": "all", "rig": "rig/rig.yaml", "generic": "generic/generic_head.yaml",
              "stages": ["calibrate", "landmarks", "triangulate", "masks", "fit", "texture", "expressions", "report"],
              "calibrate": {"allow_weak": True},  # the toy rig's calibration is weak (tests/reliability/project.py)
              "texture": {"bake": {"resolution": 256}},
              "expressions": {"presets": ["neutral", "smile", "jaw_open"], "sheet_px": 128}}


@pytest.fixture(scope="module")
def project(tmp_path_factory):
    work = make_project(tmp_path_factory.mktemp("resume") / "project")
    (work / "all.yaml").write_text(yaml.safe_dump(ALL_STAGES, sort_keys=False))
    return work


def _cmd(project: Path, out: str) -> list[str]:
    return ["-q", "run", str(project / "all.yaml"), "--out", str(project / "runs" / out)]


@pytest.fixture(scope="module")
def reference(project):
    """An uninterrupted run (hash seed 1)."""
    e = env() | {"PYTHONHASHSEED": "1"}
    proc = subprocess.run([sys.executable, "-m", "workbench", *_cmd(project, "ref")], env=e, capture_output=True,
                          text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr
    return output_hashes(project / "runs" / "ref")


@pytest.mark.slow  # ~40 s: three full runs of an 8-stage pipeline in subprocesses
def test_two_runs_are_byte_identical(project, reference):
    e = env() | {"PYTHONHASHSEED": "2"}
    proc = subprocess.run([sys.executable, "-m", "workbench", *_cmd(project, "again")], env=e, capture_output=True,
                          text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr
    again = output_hashes(project / "runs" / "again")
    assert set(again) == set(reference)
    assert len(reference) > 20 and "report.html" in reference and "fit/model.npz" in reference
    differ = sorted(k for k in reference if reference[k] != again[k])
    assert not differ, f"files differ between two runs: {differ}"


def _kill_during(project: Path, out: str, stage: str) -> None:
    """Start the run, SIGKILL it as soon as ``stage``'s temporary folder appears."""
    run = project / "runs" / out
    proc = subprocess.Popen([sys.executable, "-m", "workbench", *_cmd(project, out)], env=env(),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 600
        while not (run.is_dir() and any(run.glob(f".tmp-{stage}-*"))):
            assert proc.poll() is None, f"the run ended before stage {stage} started"
            assert time.monotonic() < deadline
            time.sleep(0.002)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=60)
    assert proc.returncode == -signal.SIGKILL
    assert any(run.glob(f".tmp-{stage}-*")) and not (run / stage).exists(), "not killed while the stage ran"


@pytest.mark.parametrize("stage", [
    pytest.param("fit", marks=pytest.mark.slow),
    pytest.param("calibrate", marks=pytest.mark.slow),
    pytest.param("triangulate", marks=pytest.mark.slow),
    pytest.param("texture", marks=pytest.mark.slow),
    pytest.param("expressions", marks=pytest.mark.slow),
])
def test_killed_run_resumes_to_identical_outputs(project, reference, stage):
    out = f"killed-{stage}"
    _kill_during(project, out, stage)
    proc = run_cli(_cmd(project, out))
    assert proc.returncode == 0, proc.stderr
    resumed = output_hashes(project / "runs" / out)
    assert resumed == reference, sorted(k for k in set(resumed) | set(reference) if resumed.get(k) != reference.get(k))


SAMPLE = Path(__file__).resolve().parents[2] / "pipelines" / "sample.yaml"


@pytest.fixture(scope="module")
def sample_runs(tmp_path_factory):
    """The demo (the shipped sample pipeline on the shipped rig), twice, in two processes."""
    outs = []
    for seed in ("1", "2"):
        out = tmp_path_factory.mktemp("sample") / f"run{seed}"
        proc = subprocess.run([sys.executable, "-m", "workbench", "-q", "run", str(SAMPLE), "--out", str(out)],
                              env=env() | {"PYTHONHASHSEED": seed}, capture_output=True, text=True, timeout=3600)
        assert proc.returncode == 0, proc.stderr
        outs.append(out)
    return outs


@pytest.mark.slow
def test_sample_pipeline_twice_is_byte_identical(sample_runs):
    hashes = [output_hashes(out) for out in sample_runs]
    differ = sorted(k for k in set(hashes[0]) | set(hashes[1]) if hashes[0].get(k) != hashes[1].get(k))
    assert not differ, f"files differ between two runs of the sample pipeline: {differ}"


@pytest.mark.slow
def test_the_demo_meets_its_targets(sample_runs):
    """The README's targets measured on the demo itself: the fit, the texture, the expressions
    (the blink closes on the fitted head, not only on the card; nothing inverts)."""
    import json

    m = json.loads((sample_runs[0] / "metrics.json").read_text())
    fit, tex, ex = m["fit"]["surface_err_mm"], m["texture"], m["expressions"]
    assert fit["median"] <= 0.5 and fit["p95"] <= 2.0, fit
    assert tex["heldout_psnr_db"] >= 30.0 and tex["misfit"]["leak_cut"] >= 0.5, tex
    assert ex["lid_gap_mm"]["blink"] < 0.5 and ex["lid_gap_mm"]["neutral"] > 6.0, ex["lid_gap_mm"]
    assert ex["lip_corner_strain"]["p95_cut"] >= 0.5, ex["lip_corner_strain"]
    assert ex["lip_protrusion_mm"]["pucker"] > 2.0
    assert not any(ex["inverted_triangles"].values()), ex["inverted_triangles"]
