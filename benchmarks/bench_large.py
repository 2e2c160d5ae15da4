"""Benchmark: large inputs — a 500k-vertex generic model (and a 4096x4096 texture atlas when the
texture stage exists) through the pipeline within 4 GB of memory.

The model is the shipped generic head subdivided twice (midpoint, 1 -> 4 triangles, UV atlas
subdivided the same way) with a centroid split of the first faces until it has
``TARGET_VERTICES`` vertices; per-vertex parts follow (jaw weights averaged, a new vertex joins a
region when all its parents are in it, landmark vertices keep their indices, muscles unchanged).
The rig is a small toy synthetic rig (``workbench synth --toy``) with its true calibration as
the prior, so the figures are about the model's size, not the images.

Each stage runs in its own ``python -m workbench run`` process (earlier stages come from the
cache), so the peak RSS of that process (``os.wait4``) is the stage's peak; time is the stage's
``wall_s`` from metrics.json.

    python -m benchmarks.bench_large [--vertices N]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

REPO = Path(__file__).resolve().parents[1]

TARGET_VERTICES = 500_000
ATLAS_PX = 4096
MEMORY_LIMIT_MB = 4096


# ---------------------------------------------------------------------------- the large model
def _midpoint(F: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """One 1 -> 4 midpoint subdivision of the triangles ``F`` over ``n`` vertices.

    Returns the new faces and the (#new, 2) parent vertex pairs of the new vertices n, n+1, ...
    """
    E = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    edges, inv = np.unique(E, axis=0, return_inverse=True)
    m = n + inv.reshape(3, -1).T  # midpoint of edge (0,1), (1,2), (2,0) per face
    a, b, c = F.T
    ab, bc, ca = m.T
    F2 = np.concatenate([np.stack(t, 1) for t in ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))])
    return F2.astype(np.int64), edges


def _centroids(F: np.ndarray, n: int, k: int) -> tuple[np.ndarray, np.ndarray]:
    """1 -> 3 split of the first ``k`` faces at their centroids; (faces, (k, 3) parent triples)."""
    c = n + np.arange(k)
    a, b, d = F[:k].T
    F2 = np.concatenate([np.stack((a, b, c), 1), np.stack((b, d, c), 1), np.stack((d, a, c), 1), F[k:]])
    return F2, F[:k]


def large_model(target: int = TARGET_VERTICES):
    """The shipped generic head refined to ``target`` vertices (see the module doc)."""
    from workbench.generic.model import GenericModel, default_card_path, load_model

    g = load_model(default_card_path())
    V, F, UV, FUV = g.V, g.F.astype(np.int64), g.UV, g.FUV.astype(np.int64)
    w = g.jaw_weights
    member = {k: np.isin(np.arange(len(V)), r) for k, r in g.regions.items()}

    def grow(parents: np.ndarray) -> None:
        nonlocal V, w
        V = np.concatenate([V, V[parents].mean(axis=1)])
        w = np.concatenate([w, w[parents].mean(axis=1)])
        for k in member:
            member[k] = np.concatenate([member[k], member[k][parents].all(axis=1)])

    while len(V) * 4 <= target * 1.2 or len(V) < target // 4:
        F2, par = _midpoint(F, len(V))
        FUV2, tpar = _midpoint(FUV, len(UV))
        grow(par)
        UV = np.concatenate([UV, UV[tpar].mean(axis=1)])
        F, FUV = F2, FUV2
        if len(V) >= target:
            break
    k = min(target - len(V), len(F))
    if k > 0:
        F2, par = _centroids(F, len(V), k)
        FUV2, tpar = _centroids(FUV, len(UV), k)
        grow(par)
        UV = np.concatenate([UV, UV[tpar].mean(axis=1)])
        F, FUV = F2, FUV2
    regions = {k: np.flatnonzero(m) for k, m in member.items()}
    return GenericModel(V=V, F=F.astype(np.int32), UV=UV, FUV=FUV.astype(np.int32), landmarks=dict(g.landmarks),
                        jaw_weights=np.clip(w, 0, 1), jaw_axis=g.jaw_axis, regions=regions, muscles=list(g.muscles))


# ---------------------------------------------------------------------------- the run
def _env() -> dict:
    e = dict(os.environ)
    e["PYTHONPATH"] = str(REPO) + (os.pathsep + e["PYTHONPATH"] if e.get("PYTHONPATH") else "")
    return e


def _toy_rig(dst: Path) -> Path:
    subprocess.run([sys.executable, "-m", "workbench", "synth", str(dst), "--toy", "--board-poses", "2",
                    "--supersample", "1", "--image-size", "384", "-q"], check=True, env=_env(), capture_output=True)
    doc = yaml.safe_load((dst / "rig.yaml").read_text())
    gt = {c["name"]: c for c in yaml.safe_load((dst / "ground_truth" / "rig.yaml").read_text())["cameras"]}
    for cam in doc["cameras"]:
        cam.update({k: gt[cam["name"]][k] for k in ("K", "dist", "R", "t")})
    (dst / "rig_prior.yaml").write_text(yaml.safe_dump(doc, sort_keys=False, default_flow_style=None))
    return dst / "rig_prior.yaml"


def _stages(only: list[str] | None = None) -> list[str]:
    """The measured stages that exist (``only``: a subset; their upstream stages run as well)."""
    from workbench.stages import STAGES

    names = [m.NAME for m in STAGES]
    keep = [s for s in ("landmarks", "triangulate", "fit", "texture", "expressions") if s in names]
    return [s for s in keep if only is None or s in only or s in ("landmarks", "triangulate", "fit")]


def _run_stage(pipeline: Path, out: Path, stages: list[str]) -> tuple[float, float]:
    """Run the pipeline up to ``stages[-1]`` in a fresh process: (peak RSS MB, wall s of that stage)."""
    cmd = [sys.executable, "-m", "workbench", "-q", "run", str(pipeline), "--out", str(out),
           "--set", f"stages=[{', '.join(stages)}]"]
    proc = subprocess.Popen(cmd, env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    err = proc.stderr.read().decode() if proc.stderr else ""
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        raise RuntimeError(f"{stages[-1]} failed ({proc.returncode}): {err.strip()[-500:]}")
    metrics = json.loads((out / "metrics.json").read_text())
    rss_mb = usage.ru_maxrss / 1024.0  # Linux: kilobytes
    return rss_mb, float(metrics[stages[-1]]["wall_s"])


def run(vertices: int = TARGET_VERTICES, only: list[str] | None = None) -> list[dict]:
    """Rows ``{figure, unit, ours, peer, peer_name, target}`` (see CONTRACT.md)."""
    from workbench.generic.model import save_model

    rows = []
    work = Path(tempfile.mkdtemp(prefix="wb-bench-large-"))
    try:
        rig = _toy_rig(work / "rig")
        t0 = time.perf_counter()
        model = large_model(vertices)
        save_model(model, work / "large" / "large_head.yaml")
        rows.append({"figure": f"large model: {len(model.V)} vertices, {len(model.F)} faces, built+saved",
                     "unit": "s", "ours": time.perf_counter() - t0, "peer": None, "peer_name": None, "target": None})
        stages = _stages(only)
        doc = {"name": "large", "rig": str(rig), "generic": str(work / "large" / "large_head.yaml"), "stages": stages,
               "triangulate": {"colmap_check": False, "overlays": False},
               "fit": {"heatmap_png": False},
               "texture": {"bake": {"resolution": ATLAS_PX},  # with the demo's experiments: warp comparison and misfit bakes
                           "evaluate": {"compare_warp": True, "misfit_scale": 1.05}},
               "expressions": {"presets": ["neutral", "smile", "jaw_open"], "sheet": False}}
        doc = {k: v for k, v in doc.items() if k in ("name", "rig", "generic", "stages") or k in stages}
        pipeline = work / "large.yaml"
        pipeline.write_text(yaml.safe_dump(doc, sort_keys=False))
        for i, stage in enumerate(stages):
            rss, wall = _run_stage(pipeline, work / "run", stages[: i + 1])
            what = f" ({ATLAS_PX}x{ATLAS_PX} atlas)" if stage == "texture" else ""
            rows.append({"figure": f"large: {stage}{what} peak RSS ({len(model.V) // 1000}k vertices)", "unit": "MB",
                         "ours": rss, "peer": None, "peer_name": None, "target": f"<= {MEMORY_LIMIT_MB} MB"})
            rows.append({"figure": f"large: {stage}{what} time", "unit": "s", "ours": wall, "peer": None,
                         "peer_name": None, "target": None})
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--vertices", type=int, default=TARGET_VERTICES)
    ap.add_argument("--stages", help="comma-separated subset of texture,expressions (landmarks..fit always run)")
    args = ap.parse_args()
    rows = run(args.vertices, args.stages.split(",") if args.stages else None)
    from benchmarks.run import table

    print(table([{"bench": "large", **r} for r in rows]))


if __name__ == "__main__":
    main()
