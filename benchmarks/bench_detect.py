"""Automatic landmarks and head masks: speed and accuracy on rendered heads with ground truth.

Subjects: the four ICT-FaceKit identities in ``../shared/assets`` (scaled to mm, painted brows,
lips and irises: tests/_detect_scene.py), each rendered by 3 cameras (yaw -30, 0, +30 deg, 600 mm,
f = 2000 px) at 1024 x 1024. Ground truth: ICT-FaceKit's iBUG-68 vertex list projected through
the same cameras, and the rendered silhouettes (cut at the same neck line as our masks).

Figures (ours = dlib 68-point predictor via :mod:`workbench.landmarks.detect`):
- detection time per 1024 x 1024 view (median over views, model already loaded), and model load;
- landmark error in px per view (median, p95 over visible points) and, after the multi-view
  check and triangulation, in mm (median, p95, also without the jaw contour 0-16);
- head mask IoU (GrabCut, :mod:`workbench.landmarks.headmask`) and its time per view.

Peer: MediaPipe 0.10.14 face mesh, only when ``WORKBENCH_MEDIAPIPE_PYTHON`` names an interpreter
with it installed (it cannot share our environment; see benchmarks/_mediapipe_peer.py). Its 478
points are mapped to iBUG-68 by the nearest point to each true landmark on the reference view
(identity 1, frontal camera), and scored on the other identities. Without it, no peer.

    python benchmarks/bench_detect.py [--seeds 1 2 3 4] [--size 1024]
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

SEEDS = (1, 2, 3, 4)
SIZE = 1024


def _render(seeds, size):
    import _detect_scene as scene

    out = []
    for s in seeds:
        head, cams, views = scene.rendered(seed=s, size=size)
        out.append((s, head, cams, views))
    return out


def _convention(size):
    """Detector-convention landmark vertices on the ICT neutral mesh (the identities' mean), 5 views."""
    import _detect_scene as scene

    from workbench.landmarks.convention import convention_vertices

    head = scene.load_head(seed=None)
    cams = scene.cameras(size, yaws=(-30.0, -15.0, 0.0, 15.0, 30.0))
    views = scene.render_views(head, cams, supersample=1)
    return convention_vertices(head.V, head.F, cams, [v[0] for v in views])[0]


def _mediapipe(images: list[Path]) -> dict | None:
    py = os.environ.get("WORKBENCH_MEDIAPIPE_PYTHON")
    if not py or not Path(py).exists():
        return None
    res = subprocess.run([py, str(ROOT / "benchmarks" / "_mediapipe_peer.py"), *map(str, images)],
                         capture_output=True, text=True, timeout=600)
    if res.returncode != 0:
        print(res.stderr[-2000:], file=sys.stderr)
        return None
    return json.loads(res.stdout.strip().splitlines()[-1])


def run(seeds=SEEDS, size=SIZE) -> list[dict]:
    import _detect_scene as scene

    if not scene.available():
        print(f"bench_detect: {scene.ICT} is absent: nothing to measure", file=sys.stderr)
        return []
    from workbench.io.images import write_png
    from workbench.landmarks import detect_dlib
    from workbench.landmarks.consistency import check_views, view_thresholds
    from workbench.landmarks.detect import detect
    from workbench.landmarks.headmask import MaskParams, below_neck, head_mask, iou
    from workbench.reconstruct.triangulate import triangulate

    t = time.perf_counter()
    detect_dlib._models()
    load_s = time.perf_counter() - t
    conv = _convention(size)
    subjects = _render(seeds, size)
    det_s, px_err, mm_err, mm_err_inner, ious, mask_s, rejected, vec, mm_conv = [], [], [], [], [], [], 0, [], []
    images = []
    tmp = Path(tempfile.mkdtemp(prefix="bench_detect_"))
    for s, head, cams, views in subjects:
        obs, boxes = [], []
        for cam, (rgb, truth_mask, truth) in zip(cams, views):
            best = np.inf
            for _ in range(3):
                t = time.perf_counter()
                d = detect(rgb)
                best = min(best, time.perf_counter() - t)
            det_s.append(best)
            obs.append(d.points)
            boxes.append(np.sqrt((d.box[2] - d.box[0]) * (d.box[3] - d.box[1])))
            e = np.linalg.norm(d.points - truth, axis=1)
            px_err.append(e[np.isfinite(e)])
            t = time.perf_counter()
            m = head_mask(rgb, d.points)
            mask_s.append(time.perf_counter() - t)
            ious.append(iou(m, truth_mask & ~below_neck(m.shape, d.points, MaskParams().neck)))
            p = tmp / f"s{s}_{cam.name}.png"
            write_png(p, rgb)
            images.append((s, cam, p, truth))
        obs = np.stack(obs)
        chk = check_views(cams, obs, view_thresholds(np.array(boxes)))
        rejected += int(chk.rejected.sum())
        tri = triangulate(cams, np.where(chk.inlier[:, :, None], obs, np.nan))
        e3 = np.linalg.norm(tri.X - head.landmarks, axis=1)
        mm_err.append(e3[np.isfinite(e3)])
        vec.append(tri.X - head.landmarks)
        mm_err_inner.append(e3[17:][np.isfinite(e3[17:])])
        names = [n for n in conv if int(n) >= 0]
        ec = np.linalg.norm(tri.X[[int(n) for n in names]] - head.V[[conv[n] for n in names]], axis=1)
        mm_conv.append(ec[np.isfinite(ec)])
    px, mm, mmi = np.concatenate(px_err), np.concatenate(mm_err), np.concatenate(mm_err_inner)
    # How much of the 3D error is a per-landmark offset common to all heads (the detector's
    # annotation convention vs ICT's vertex choice)? Remove the mean offset of the OTHER heads.
    vec = np.array(vec)  # (heads, 68, 3)
    loo = []
    for k in range(len(vec)):
        if len(vec) > 1:
            off = np.nanmean(np.delete(vec, k, axis=0), axis=0)
            e = np.linalg.norm(vec[k] - off, axis=1)
            loo.append(e[np.isfinite(e)])
    n_views = len(det_s)
    rows = [
        {"figure": f"detection time per {size}x{size} view (dlib HOG + 68-point predictor)", "unit": "s",
         "ours": float(np.median(det_s)), "target": "<= 1 s on 2 cores"},
        {"figure": "detector model load (once per process)", "unit": "s", "ours": load_s},
        {"figure": f"landmark error per view, median ({n_views} views, {len(seeds)} ICT heads)", "unit": "px",
         "ours": float(np.median(px))},
        {"figure": "landmark error per view, p95", "unit": "px", "ours": float(np.percentile(px, 95))},
        {"figure": "landmark error after multi-view check + triangulation, median", "unit": "mm",
         "ours": float(np.median(mm)), "target": "<= 3 mm"},
        {"figure": "landmark error after triangulation, p95", "unit": "mm", "ours": float(np.percentile(mm, 95))},
        {"figure": "landmark error after triangulation without the jaw contour (17-67), median", "unit": "mm",
         "ours": float(np.median(mmi))},
        {"figure": "  ... after removing the per-landmark convention offset (leave-one-head-out), median", "unit": "mm",
         "ours": float(np.median(np.concatenate(loo))) if loo else None},
        {"figure": "  ... vs the detector-convention vertices derived on the ICT neutral head, median", "unit": "mm",
         "ours": float(np.median(np.concatenate(mm_conv))), "target": "<= 3 mm"},
        {"figure": "  ... vs the detector-convention vertices, p95", "unit": "mm", "ours": float(np.percentile(np.concatenate(mm_conv), 95))},
        {"figure": "observations rejected by the multi-view check", "unit": "count", "ours": float(rejected)},
        {"figure": "head mask IoU (GrabCut seeded by the landmarks), median", "unit": "IoU", "ours": float(np.median(ious)),
         "target": ">= 0.95"},
        {"figure": "head mask IoU, min", "unit": "IoU", "ours": float(np.min(ious))},
        {"figure": f"head mask time per {size}x{size} view", "unit": "s", "ours": float(np.median(mask_s))},
    ]
    for r in rows:
        r.setdefault("target", None)
        r.update(peer=None, peer_name=None)
    mp = _mediapipe([p for _, _, p, _ in images])
    if mp is not None:
        _peer_rows(rows, mp, images, {s: head for s, head, _, _ in subjects})
    return rows


def _peer_rows(rows, mp, images, heads):
    from workbench.landmarks.consistency import check_views, view_thresholds
    from workbench.reconstruct.triangulate import triangulate

    name = "mediapipe 0.10.14 face mesh"
    pts = [None if v["points"] is None else np.array(v["points"]) for v in mp["views"]]
    ref = next(k for k, (s, cam, _, _) in enumerate(images) if cam.name == "front")
    truth_ref = images[ref][3]
    mapping = [int(np.argmin(np.linalg.norm(pts[ref] - t, axis=1))) if np.all(np.isfinite(t)) else 0 for t in truth_ref]
    errs = []
    ref_seed = images[ref][0]
    for (s, _, _, truth), p in zip(images, pts):
        if s == ref_seed or p is None:
            continue
        e = np.linalg.norm(p[mapping] - truth, axis=1)
        errs.append(e[np.isfinite(e)])
    rows[0]["peer"], rows[0]["peer_name"] = float(np.median([v["seconds"] for v in mp["views"]])), name
    rows[1]["peer"], rows[1]["peer_name"] = float(mp["load_s"]), name
    mm = []
    for seed in sorted({s for s, _, _, _ in images} - {ref_seed}):
        idx = [k for k, im in enumerate(images) if im[0] == seed and pts[k] is not None]
        if len(idx) < 2:
            continue
        cams = [images[k][1] for k in idx]
        obs = np.stack([pts[k][mapping] for k in idx])
        boxes = np.array([np.sqrt(np.prod(np.ptp(pts[k], axis=0))) for k in idx])
        chk = check_views(cams, obs, view_thresholds(boxes))
        tri = triangulate(cams, np.where(chk.inlier[:, :, None], obs, np.nan))
        e3 = np.linalg.norm(tri.X - heads[seed].landmarks, axis=1)
        mm.append(e3[np.isfinite(e3)])
    if mm:
        e = np.concatenate(mm)
        rows[4]["peer"], rows[4]["peer_name"] = float(np.median(e)), name
        rows[5]["peer"], rows[5]["peer_name"] = float(np.percentile(e, 95)), name
    if errs:
        e = np.concatenate(errs)
        rows[2]["peer"], rows[2]["peer_name"] = float(np.median(e)), name + " (nearest-point iBUG map, held-out heads)"
        rows[3]["peer"], rows[3]["peer_name"] = float(np.percentile(e, 95)), name


if __name__ == "__main__":
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=list(SEEDS))
    ap.add_argument("--size", type=int, default=SIZE)
    a = ap.parse_args()
    for r in run(tuple(a.seeds), a.size):
        peer = "-" if r["peer"] is None else f"{r['peer']:.4g} ({r['peer_name']})"
        print(f"{r['figure']:<85} {r['ours']:>9.4g} {r['unit']:<6} peer {peer}  target {r['target'] or '-'}")
