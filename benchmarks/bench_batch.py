"""Benchmark: ``workbench batch`` of 4 subjects on a 2-worker LocalCluster against the same 4 runs in series.

The subjects are the shipped sample rig under four names (folders of symbolic links: the same
capture, four run folders) and ``pipelines/sample.yaml``. Serial: the four runs one after the
other in one process (imports paid once). Batch: :func:`workbench.commands.batch.run_batch` with
``--workers 2`` from a cold start (cluster, worker processes and their imports included). The
speed-up is serial wall over batch wall; the per-subject overhead is the batch's worker time not
spent inside the subjects' runs, ``(workers x batch wall - sum of the subjects' own wall) /
subjects``. Peer: the serial runs (there is no other batch engine in the project). Targets are
issue 24's.

    python -m benchmarks.bench_batch
"""

from __future__ import annotations

import logging
import tempfile
import time
from pathlib import Path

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


def run() -> list[dict]:
    from workbench.commands.batch import BatchOptions, expand_rigs, run_batch, run_subject

    logging.getLogger("workbench").setLevel(logging.ERROR)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        rigs = _subjects(tmp)
        serial = expand_rigs([str(r) for r in rigs], tmp / "serial")
        t = time.perf_counter()
        for s in serial:
            row = run_subject(str(PIPELINE), s, (), True)
            assert row["status"] == "ok", row
        serial_s = time.perf_counter() - t
        subjects = expand_rigs([str(r) for r in rigs], tmp / "batch")
        t = time.perf_counter()
        rows = run_batch(PIPELINE, subjects, tmp / "batch", BatchOptions(force=True, workers=WORKERS), say=lambda s: None)
        batch_s = time.perf_counter() - t
        assert all(r["status"] == "ok" for r in rows), rows
    overhead = (WORKERS * batch_s - sum(r["wall_s"] for r in rows)) / SUBJECTS
    return [
        {"figure": f"{SUBJECTS} sample-rig subjects, wall", "unit": "s", "ours": round(batch_s, 1), "peer": round(serial_s, 1),
         "peer_name": "serial runs, one process", "target": None},
        {"figure": f"speed-up, {WORKERS} workers vs serial", "unit": "x", "ours": round(serial_s / batch_s, 2), "peer": None,
         "peer_name": None, "target": ">= 1.7"},
        {"figure": "batch overhead per subject (cluster, imports, scheduling)", "unit": "s", "ours": round(overhead, 2),
         "peer": None, "peer_name": None, "target": "<= 1"},
    ]


if __name__ == "__main__":
    from benchmarks.run import table

    print(table([{"bench": "batch", **r} for r in run()]))
