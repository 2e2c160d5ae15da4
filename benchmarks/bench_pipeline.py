"""Benchmark: the whole sample pipeline, every stage's time and the sum, cold and warm, best of 3.

``pipelines/sample.yaml`` on the shipped sample rig, every stage forced. Cold: a fresh
``python -m workbench run`` process (imports, BVH builds and every cache from nothing; its
wall time is the command's); warm: the same run again inside one process after a first run (the
imports done, the per-process caches of ray grids and atlas rasterisations filled), timed by
:func:`workbench.pipeline.run_pipeline`'s own stage clocks (``wall_s`` in ``metrics.json``). The
import time of the stages is measured apart (a process that imports :mod:`workbench.stages` and
exits, minus one that starts Python and exits). Each figure is the best of ``REPEATS`` runs: the
least disturbed by other load. There is no peer library for a whole pipeline; the targets are
issue 20's (quiet 2-core machine).

    python -m benchmarks.bench_pipeline [REPEATS]
"""

from __future__ import annotations

import json
import logging
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PIPELINE = ROOT / "pipelines" / "sample.yaml"
REPEATS = 3
TARGETS = {"sum": "<= 10 s", "cold": "<= 15 s", "texture": "<= 3 s", "expressions": "<= 3 s"}
ENV = {**os.environ, "OPENBLAS_NUM_THREADS": "1"}


def _process_s(args: list[str], cwd: Path = ROOT) -> float:
    """Wall time of one child process, s (it must succeed)."""
    t = time.perf_counter()
    subprocess.run(args, cwd=cwd, env=ENV, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    return time.perf_counter() - t


def cold_runs(repeat: int) -> tuple[list[float], list[dict]]:
    """(command wall times, s; each run's stage ``wall_s``) of ``repeat`` fresh-process runs."""
    walls, stages = [], []
    for _ in range(repeat):
        with tempfile.TemporaryDirectory() as tmp:
            walls.append(_process_s([sys.executable, "-m", "workbench", "run", str(PIPELINE), "--out", tmp, "--force", "-q"]))
            metrics = json.loads((Path(tmp) / "metrics.json").read_text(encoding="utf-8"))
            stages.append({k: v["wall_s"] for k, v in metrics.items() if isinstance(v, dict) and "wall_s" in v})
    return walls, stages


def warm_runs(repeat: int) -> list[dict]:
    """Each warm run's stage ``wall_s`` (one process; a first run fills the caches and is not counted)."""
    from workbench.config import load_pipeline
    from workbench.pipeline import run_pipeline
    from workbench.stages import STAGES

    pipe = load_pipeline(PIPELINE, STAGES)
    logging.getLogger("workbench").setLevel(logging.ERROR)  # the sample's expected warnings, once per run
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(repeat + 1):
            metrics = run_pipeline(pipe, STAGES, Path(tmp), force=True)
            if k:
                out.append({n: v["wall_s"] for n, v in metrics.items() if isinstance(v, dict) and "wall_s" in v})
    return out


def import_s(repeat: int) -> float:
    """Best time to import the stages (every algorithm package), minus bare interpreter start, s."""
    bare = min(_process_s([sys.executable, "-c", "pass"]) for _ in range(repeat))
    full = min(_process_s([sys.executable, "-c", "import workbench.stages"]) for _ in range(repeat))
    return full - bare


def _best(runs: list[dict]) -> dict[str, float]:
    return {name: min(r[name] for r in runs) for name in runs[0]}


def run(repeat: int = REPEATS) -> list[dict]:
    walls, cold = cold_runs(repeat)
    warm = warm_runs(repeat)
    rows = [{"figure": "cold run, command wall (imports included)", "unit": "s", "ours": round(min(walls), 2),
             "peer": None, "peer_name": None, "target": TARGETS["cold"]},
            {"figure": "import workbench.stages", "unit": "s", "ours": round(import_s(repeat), 2),
             "peer": None, "peer_name": None, "target": None}]
    for label, runs in (("cold", cold), ("warm", warm)):
        best = _best(runs)
        rows.append({"figure": f"{label}: sum of stage wall_s", "unit": "s", "ours": round(min(sum(r.values()) for r in runs), 2),
                     "peer": None, "peer_name": None, "target": TARGETS["sum"]})
        rows += [{"figure": f"{label}: {name}", "unit": "s", "ours": round(t, 3), "peer": None, "peer_name": None,
                  "target": TARGETS.get(name)} for name, t in best.items()]
    return rows


if __name__ == "__main__":
    from benchmarks.run import table

    print(table([{"bench": "pipeline", **r} for r in run(int(sys.argv[1]) if len(sys.argv) > 1 else REPEATS)]))
