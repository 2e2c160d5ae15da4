"""The detect chain end to end: how well the fitted head matches the true one when landmarks and
masks come from the images, against the same fit from the rig's ground-truth files.

What a change to the detector convention, the card or the fit must not make worse. The landmark
median of ``bench_detect.py`` is an intermediate figure (it counts the jaw contour, which the
detect fit leaves out); this is the figure a user of ``pipelines/detect.yaml`` gets.

Per head, ``workbench synth`` renders a rig into a temporary folder (ICT-FaceKit identities from
``../shared/assets`` with ``--subject-mesh``, as :mod:`bench_detect` loads them; the shipped sample
rig is used as it is), then ``workbench run`` runs two pipelines on it:

- ``detect``: calibrate (the 3D object), landmarks and masks ``source: detect`` and the
  settings of ``pipelines/detect.yaml`` (fit: weights, smoothing auto, robust, jaw contour
  excluded, silhouette rounds; triangulate's default ``outlier_px: auto`` leaves the outlier test
  to the landmarks stage);
- ``truth`` (the peer column): the rig's ground-truth landmark and mask files, the default fit
  with the same silhouette rounds.

Figures from each run's ``metrics.json``: ``landmarks.gt_err_mm`` (detect only) and
``fit.surface_err_mm`` / ``surface_err_mm_head`` (median, p95; inner face = generic vertices
within 25 mm of a landmark).

    python -m benchmarks.bench_detect_chain [--ict 1 2] [--no-sample]   # ~3 min per head on 2 cores
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
from benchmarks.bench_detect import ICT, ICT_KEEP, write_ict_landmarks  # the same heads, loaded the same way

STAGES = ["calibrate", "landmarks", "triangulate", "masks", "fit"]


def _workbench(*args: str) -> None:
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    subprocess.run([sys.executable, "-m", "workbench", *args, "-q"], check=True, cwd=ROOT, env=env)


def ict_rig(seed: int, folder: Path) -> Path:
    """Render ICT identity ``seed`` as a synthetic rig in ``folder`` (3D calibration object, 2 board poses)."""
    lm = write_ict_landmarks(folder / "ict_ibug68.json")
    rig = folder / f"ict{seed}"
    _workbench("synth", str(rig), "--subject-mesh", str(ICT / "identities" / f"ict_identity_seed{seed}.obj"),
               "--subject-landmarks", str(lm), "--subject-scale", "10", "--subject-keep-vertices", ICT_KEEP,
               "--seed", str(seed), "--board-poses", "2")
    return rig / "rig.yaml"


def run_pair(rig_yaml: Path, folder: Path, use_board: bool) -> dict:
    """metrics.json of the ``detect`` and ``truth`` pipelines on one rig."""
    detect_cfg = yaml.safe_load((ROOT / "pipelines" / "detect.yaml").read_text())
    out = {}
    for kind in ("detect", "truth"):
        cfg = {"name": kind, "rig": str(rig_yaml), "stages": STAGES, "calibrate": {"use_board": use_board},
               "fit": {"silhouette_rounds": detect_cfg["fit"].get("silhouette_rounds", 0)}}
        if kind == "detect":
            cfg |= {k: detect_cfg[k] for k in ("landmarks", "masks", "triangulate", "fit") if k in detect_cfg}
        p = folder / f"{rig_yaml.parent.name}_{kind}.yaml"
        p.write_text(yaml.safe_dump(cfg, sort_keys=False))
        run = folder / f"run_{rig_yaml.parent.name}_{kind}"
        _workbench("run", str(p), "--out", str(run))
        out[kind] = json.loads((run / "metrics.json").read_text())
    return out


def rows_of(label: str, m: dict) -> list[dict]:
    det, tru = m["detect"], m["truth"]
    g = det["landmarks"]["gt_err_mm"]
    rows = [{"figure": f"{label}: detected landmarks after triangulation, {stat}", "unit": "mm", "ours": g[stat]}
            for stat in ("median", "p95")]
    for key, what in (("surface_err_mm", "inner face"), ("surface_err_mm_head", "whole head")):
        d, t = det["fit"][key], tru["fit"][key]
        for stat in ("median", "p95"):
            rows.append({"figure": f"{label}: fitted {what} vs true surface, {stat}", "unit": "mm",
                         "ours": d[stat], "peer": t[stat], "peer_name": "ground-truth landmarks and masks"})
    return rows


def run(ict_seeds=(1, 2), sample: bool = True) -> list[dict]:
    """The benchmark rows (benchmarks/run.py)."""
    try:
        import dlib  # noqa: F401
    except ImportError:
        print("bench_detect_chain: the detect extra is not installed", file=sys.stderr)
        return []
    rows = []
    with tempfile.TemporaryDirectory() as d:
        folder = Path(d)
        if (ICT / "identities").is_dir():
            for s in ict_seeds:
                rows += rows_of(f"ICT {s}", run_pair(ict_rig(s, folder), folder, use_board=False))
        else:
            print(f"bench_detect_chain: {ICT} is absent: ICT heads skipped", file=sys.stderr)
        if sample:
            rows += rows_of("sample rig", run_pair(ROOT / "sample_rigs" / "synthetic_3cam" / "rig.yaml", folder, use_board=True))
    for r in rows:
        for k in ("peer", "peer_name", "target"):
            r.setdefault(k, None)
    return rows


if __name__ == "__main__":
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ict", type=int, nargs="*", default=[1, 2])
    ap.add_argument("--no-sample", action="store_true")
    a = ap.parse_args()
    for r in run(tuple(a.ict), not a.no_sample):
        peer = "-" if r["peer"] is None else f"{r['peer']:.3g} ({r['peer_name']})"
        print(f"{r['figure']:<64} {r['ours']:>7.3g} {r['unit']:<3} peer {peer}")
