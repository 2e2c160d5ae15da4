"""Benchmark: ``workbench batch`` of 4 subjects on a 2-worker LocalCluster against the same 4 runs in series.

The subjects are the shipped sample rig under four names (folders of symbolic links: the same
capture, four run folders) and ``pipelines/sample.yaml`` (``--stages`` runs a prefix of its
stages instead, for a quick check). Serial: the four runs one after the other in one process
(imports paid once), each calibrating on its own, as four ``workbench run``s would. Batch:
:func:`workbench.commands.batch.run_batch` with 2 workers from a cold start (cluster, worker
processes and their imports included), twice: with the calibration shared by the four subjects
(one rig: one calibration run, what ``workbench batch`` does) and without (every subject
calibrates, the parallel machinery alone). Speed-up = serial wall / batch wall. Per-subject
overhead of the batch machinery, from the run without sharing: the worker time the batch spends
beyond the serial runs' work, ``(workers x batch wall - serial wall) / subjects`` (cluster start,
each worker's imports, scheduling, idle tail, and any slowdown of a run inside a worker), and
the part of it outside the subjects' runs, ``(workers x batch wall - sum of the subjects' own
wall) / subjects``. Peer: the serial runs (the project has no other
batch engine). Targets are issue 24's. The machine must be otherwise idle for the figures to mean
anything: on 2 shared cores the speed-up measures the neighbours too; and a virtual machine's
speed drifts (the same run took 15 s and 31 s within ten minutes here), so the three
measurements are taken in turn ``--rounds`` times and each figure uses its best round.

    python -m benchmarks.bench_batch [--stages calibrate,landmarks,triangulate] [--rounds 2]
"""

from __future__ import annotations

import argparse
import logging
import os
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as the CLI pins it: one BLAS thread a process, workers included

ROOT = Path(__file__).resolve().parents[1]
PIPELINE = ROOT / "pipelines" / "sample.yaml"
RIG = ROOT / "sample_rigs" / "synthetic_3cam"
SUBJECTS = 4
WORKERS = 2


def _subjects(tmp: Path) -> list[Path]:
    """``SUBJECTS`` rig folders whose entries link to the sample rig's."""
    out = []
    for k in range(SUBJECTS):
        d = tmp / "rigs" / f"subject{k}"
        d.mkdir(parents=True)
        for entry in RIG.iterdir():
            (d / entry.name).symlink_to(entry)
        out.append(d)
    return out


def _serial(rigs: list[Path], out: Path, overrides: tuple[str, ...]) -> float:
    """Wall seconds of the subjects' runs one after the other in this process."""
    from workbench.commands.batch import expand_rigs, run_subject

    t = time.perf_counter()
    for s in expand_rigs([str(r) for r in rigs], out):
        row = run_subject(str(PIPELINE), s, overrides, True)
        assert row["status"] == "ok", row
    return time.perf_counter() - t


def _batch(rigs: list[Path], out: Path, overrides: tuple[str, ...], share: bool) -> tuple[float, list[dict]]:
    """Wall seconds of one cold batch of the subjects on ``WORKERS`` local workers, and its rows."""
    from workbench.commands.batch import BatchOptions, expand_rigs, run_batch

    subjects = expand_rigs([str(r) for r in rigs], out)
    options = BatchOptions(overrides=overrides, force=True, workers=WORKERS, share_calibration=share)
    t = time.perf_counter()
    rows = run_batch(PIPELINE, subjects, out, options, say=lambda s: None)
    wall = time.perf_counter() - t
    assert all(r["status"] == "ok" for r in rows), rows
    return wall, rows


def run(stages: list[str] | None = None, rounds: int = 2) -> list[dict]:
    logging.getLogger("workbench").setLevel(logging.ERROR)
    overrides = (f"stages=[{', '.join(stages)}]",) if stages else ()
    scope = f"{SUBJECTS} sample-rig subjects" + (f" ({', '.join(stages)})" if stages else "")
    serial_s = shared_s = alone_s = float("inf")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        rigs = _subjects(tmp)
        for _ in range(rounds):  # in turn, so that a slow spell of the machine cannot favour one
            serial_s = min(serial_s, _serial(rigs, tmp / "serial", overrides))
            shared_s = min(shared_s, _batch(rigs, tmp / "shared", overrides, share=True)[0])
            wall, these = _batch(rigs, tmp / "alone", overrides, share=False)
            if wall < alone_s:
                alone_s, rows = wall, these
    overhead = (WORKERS * alone_s - serial_s) / SUBJECTS
    outside = (WORKERS * alone_s - sum(r["wall_s"] for r in rows)) / SUBJECTS
    serial = {"peer": round(serial_s, 1), "peer_name": "serial runs, one process"}
    return [
        {"figure": f"{scope}, wall, calibration shared", "unit": "s", "ours": round(shared_s, 1), **serial, "target": None},
        {"figure": f"speed-up, {WORKERS} workers + shared calibration vs serial", "unit": "x",
         "ours": round(serial_s / shared_s, 2), "peer": None, "peer_name": None, "target": None},
        {"figure": f"{scope}, wall, each subject calibrating", "unit": "s", "ours": round(alone_s, 1), **serial, "target": None},
        {"figure": f"speed-up, {WORKERS} workers vs serial (same work)", "unit": "x", "ours": round(serial_s / alone_s, 2),
         "peer": None, "peer_name": None, "target": ">= 1.7"},
        {"figure": "batch overhead per subject (worker time beyond the serial work)", "unit": "s", "ours": round(overhead, 2),
         "peer": None, "peer_name": None, "target": "<= 1"},
        {"figure": "  of which outside the subjects' runs (cluster, imports, scheduling)", "unit": "s", "ours": round(outside, 2),
         "peer": None, "peer_name": None, "target": None},
    ]


if __name__ == "__main__":
    from benchmarks.run import table

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stages", help="comma-separated prefix of the sample pipeline's stages (default: all)")
    ap.add_argument("--rounds", type=int, default=2, help="measurements of each kind, taken in turn; the best counts")
    args = ap.parse_args()
    print(table([{"bench": "batch", **r} for r in run(args.stages.split(",") if args.stages else None, args.rounds)]))
