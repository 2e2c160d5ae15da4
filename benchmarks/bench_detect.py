"""Automatic landmarks and head masks: speed and accuracy on rendered heads with ground truth.

Heads, each rendered as ``workbench synth`` renders them (procedural skin, the synthetic rig's
three capture cameras at 1024 x 1024, supersample 2; :func:`workbench.synth.convention.render_subject`):

- the four ICT-FaceKit identities in ``../shared/assets`` (third party), loaded by the same code
  as ``workbench synth --subject-mesh ict_identity_seedN.obj --subject-landmarks <ICT's iBUG-68
  vertex list> --subject-scale 10 --subject-keep-vertices 0-14061,21451-24590``;
- built subject 1 with the sample rig's cameras (``workbench synth --subject-seed 1``, the sample rig).

None of them was used to derive the convention offsets (generic head + built subjects 2-9:
:mod:`workbench.landmarks.convention`): all are held out.

Figures (dlib 68-point predictor): detection time per view; landmark error in px per view
(detected vs true projection, visible points) and in mm after the multi-view check and
triangulation, before ("raw") and after the convention offsets ("mapped"), median and p95, per
head and per group (jaw, brows, nose, eyes, lips); the effect of the confidences (item 3): the
generic model fitted (similarity + RBF, :func:`workbench.fit.model_fit.fit_model`) to the mapped
points, interpolating every point vs weighted by ``1 / sigma^2`` with ``sigma`` from the convention spread and
the multi-view confidence (:func:`workbench.landmarks.convention.landmark_sigma`) and smoothing
``auto``, or with the unreliable points (sigma > 3x median) dropped, inner-face surface error
against the true head; head-mask IoU (GrabCut).

Peer (same renders, same multi-view check, no convention offsets): MediaPipe 0.10.14's legacy
face mesh, run in its own interpreter (it replaces our headless OpenCV; ``make peer-mediapipe``
builds ``.venv-mediapipe``, or set ``WORKBENCH_MEDIAPIPE_PYTHON``). Its 478 points are mapped to
iBUG-68 by the nearest point to each true landmark in the generic head's frontal view (the
project's own head, so every measured head is held out). Without the interpreter: no peer column.

    python -m benchmarks.bench_detect [--ict 1 2 3 4] [--no-sample]
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

ASSETS = Path(os.environ.get("WORKBENCH_ASSETS", ROOT.parent / "shared" / "assets"))
ICT = ASSETS / "ict_facekit"
ICT_KEEP = "0-14061,21451-24590"  # skin shell + eyeballs
TARGET_MM = 3.0


def write_ict_landmarks(path: Path) -> Path:
    """Write ICT-FaceKit's iBUG-68 vertex list as a ``--subject-landmarks`` file (a JSON list); returns ``path``."""
    from workbench.generic.anthropometry import ICT_FACEKIT_IBUG68

    path.write_text("[" + ", ".join(str(int(i)) for i in ICT_FACEKIT_IBUG68) + "]\n")
    return path


def ict_subject(seed: int):
    """ICT identity ``seed`` through :func:`workbench.synth.subject.mesh_subject` (what ``--subject-mesh`` runs)."""
    from workbench.synth.subject import mesh_subject

    with tempfile.TemporaryDirectory() as d:
        lm = write_ict_landmarks(Path(d) / "ict_ibug68.json")
        return mesh_subject(ICT / "identities" / f"ict_identity_seed{seed}.obj", lm, scale=10.0, keep_vertices=ICT_KEEP, seed=seed)


def measure(label: str, subject, conv, generic, camera_seed: int = 0) -> dict:
    """Every figure of one head (see the module docstring)."""
    from workbench.landmarks.autodetect import detect_views, grouped_stats
    from workbench.landmarks.convention import alignment_weights, detector_reference, landmark_sigma, to_scheme
    from workbench.landmarks.detect import detect
    from workbench.landmarks.headmask import MaskParams, below_neck, head_mask, iou
    from workbench.landmarks.scheme import IBUG68
    from workbench.render.raycast import Scene
    from workbench.synth.convention import render_subject

    names = list(IBUG68)
    cams, renders = render_subject(subject, camera_seed)
    L = np.array([subject.landmarks[n] for n in names])
    rays = Scene([subject.surface()]).rays
    t_det, px, px_names, ious = [], [], [], []
    for cam, r in zip(cams, renders):
        t = time.perf_counter()
        d = detect(r.rgb)
        t_det.append(time.perf_counter() - t)
        uv, _ = cam.project(L)
        dirs = L - cam.center
        dist = np.linalg.norm(dirs, axis=1)
        hidden = rays.occluded(np.broadcast_to(cam.center, dirs.shape), dirs / dist[:, None], tfar=dist - 1.0)
        e = np.linalg.norm(d.points - uv, axis=1)
        px.append(e[~hidden])
        px_names += [n for n, h in zip(names, hidden) if not h]
        m = head_mask(r.rgb, d.points)
        ious.append(iou(m, r.mask & ~below_neck(m.shape, d.points, MaskParams().neck)))
    dv0 = detect_views([r.rgb for r in renders], cams)  # no shape prior: the check as it was
    dv = detect_views([r.rgb for r in renders], cams, reference=detector_reference(conv, conv.reference))
    X, conf = dv.check.X, dv.check.confidence
    Xm = to_scheme(X, conv, alignment_weights(conf))
    raw, mapped = np.linalg.norm(dv0.check.X - L, axis=1), np.linalg.norm(Xm - L, axis=1)
    prior_only = np.linalg.norm(X - L, axis=1)
    out = {"label": label, "det_s": t_det, "iou": ious, "px": grouped_stats(np.concatenate(px), px_names),
           "raw": grouped_stats(raw, names), "mapped": grouped_stats(mapped, names),
           "prior": grouped_stats(prior_only, names), "errors_prior": prior_only,
           "rejected": int(dv.check.rejected.sum()), "errors_mapped": mapped, "errors_raw": raw}
    out["fit"] = _fit_effect(generic, subject, names, Xm, landmark_sigma(conv.spread, conf))
    out["views"] = {"cameras": cams, "images": [r.rgb for r in renders], "L": L}
    return out


# ------------------------------------------------------------------------------ peer: MediaPipe
PEER = "mediapipe 0.10.14 face mesh"


def mediapipe_python() -> str | None:
    """Interpreter with mediapipe: ``WORKBENCH_MEDIAPIPE_PYTHON``, else ``.venv-mediapipe`` (``make peer-mediapipe``)."""
    py = os.environ.get("WORKBENCH_MEDIAPIPE_PYTHON") or str(ROOT / ".venv-mediapipe" / "bin" / "python")
    return py if Path(py).exists() else None


def mediapipe_points(images: list[np.ndarray]) -> dict | None:
    """MediaPipe's 478 points per image (None: no face), seconds per image and model load, via _mediapipe_peer.py."""
    import subprocess

    from workbench.io.images import write_png

    py = mediapipe_python()
    if py is None:
        return None
    with tempfile.TemporaryDirectory() as d:
        paths = [Path(d) / f"view_{k:03d}.png" for k in range(len(images))]
        for p, im in zip(paths, images):
            write_png(p, im)
        res = subprocess.run([py, str(ROOT / "benchmarks" / "_mediapipe_peer.py"), *map(str, paths)],
                             capture_output=True, text=True, timeout=1800)
    if res.returncode != 0:
        print(f"bench_detect: the MediaPipe peer failed: {res.stderr[-1000:]}", file=sys.stderr)
        return None
    doc = json.loads(res.stdout.strip().splitlines()[-1])
    doc["points"] = [None if v["points"] is None else np.array(v["points"], dtype=np.float64) for v in doc["views"]]
    return doc


def mediapipe_ibug_map(points: np.ndarray, truth_px: np.ndarray) -> np.ndarray:
    """(68,) index of the MediaPipe point nearest to each true iBUG landmark (px) in one view.

    Derived, like our detector convention, on the project's own generic head (its frontal view),
    so every measured head is held out.
    """
    return np.argmin(np.linalg.norm(points[None, :, :] - truth_px[:, None, :], axis=2), axis=1)


def peer_figures(heads: list[dict]) -> dict | None:
    """MediaPipe on the same renders: {"det_s", "load_s", label: {"px": median px per view, "mm": (N,) errors}}."""
    from workbench.landmarks.consistency import check_views, view_thresholds
    from workbench.landmarks.scheme import IBUG68
    from workbench.synth.convention import render_subject
    from workbench.synth.subject import generic_subject

    if mediapipe_python() is None:
        print("bench_detect: no MediaPipe interpreter (make peer-mediapipe or WORKBENCH_MEDIAPIPE_PYTHON): no peer", file=sys.stderr)
        return None
    ref = generic_subject(0)
    ref_cams, ref_renders = render_subject(ref, 0)
    front = next(k for k, c in enumerate(ref_cams) if c.name == "center")
    images = [ref_renders[front].rgb] + [im for h in heads for im in h["views"]["images"]]
    mp = mediapipe_points(images)
    if mp is None or mp["points"][0] is None:
        return None
    L_ref = np.array([ref.landmarks[n] for n in IBUG68])
    mapping = mediapipe_ibug_map(mp["points"][0], ref_cams[front].project(L_ref)[0])
    out = {"det_s": float(np.median([v["seconds"] for v in mp["views"][1:]])), "load_s": float(mp["load_s"])}
    k = 1
    for h in heads:
        cams, L = h["views"]["cameras"], h["views"]["L"]
        pts = mp["points"][k:k + len(cams)]
        k += len(cams)
        obs = np.stack([np.full((68, 2), np.nan) if p is None else p[mapping] for p in pts])
        px = [np.linalg.norm(o - c.project(L)[0], axis=1) for o, c in zip(obs, cams)]
        boxes = np.array([np.nan if p is None else np.sqrt(np.prod(np.ptp(p, axis=0))) for p in pts])
        chk = check_views(cams, obs, view_thresholds(boxes, 0.03, 3.0))
        out[h["label"]] = {"px": float(np.nanmedian(np.concatenate(px))), "mm": np.linalg.norm(chk.X - L, axis=1)}
    return out


def _with_peer(rows: list[dict], heads: list[dict], peer: dict) -> None:
    """Put the MediaPipe figures beside ours (same renders, same multi-view check, no convention offsets)."""
    by = {r["figure"]: r for r in rows}
    by["detection time per 1024x1024 view (dlib HOG + 68-point predictor)"].update(peer=peer["det_s"], peer_name=PEER)
    by["detector model load (once per process)"].update(peer=peer["load_s"], peer_name=PEER)
    for group, hs in (("ICT heads", [h for h in heads if h["label"].startswith("ICT")]),
                      ("sample", [h for h in heads if not h["label"].startswith("ICT")])):
        if not hs:
            continue
        e = np.concatenate([peer[h["label"]]["mm"] for h in hs])
        e = e[np.isfinite(e)]
        for stat, val in (("median", np.median(e)), ("p95", np.percentile(e, 95))):
            by[f"{group}: landmark error after triangulation, detected, {stat}"].update(
                peer=float(val), peer_name=PEER + " (nearest-point iBUG map derived on the generic head)")
    by["landmark error per view, median (all heads)"].update(peer=float(np.median([peer[h["label"]]["px"] for h in heads])), peer_name=PEER)


def _fit_effect(generic, subject, names, X, sigma) -> dict:
    """Inner-face surface error {median, p95} mm of the generic model fitted to X three ways.

    ``interpolate``: every point, smoothing 0 (the fit stage's default; weights cannot change an
    interpolant with an affine term); ``weighted``: smoothing ``auto`` with per-landmark weights
    ``1 / sigma^2``; ``drop``: the points with sigma above 3x the median left out, smoothing 0;
    ``robust``: weighted + ``auto`` + the leave-one-out test of :mod:`workbench.fit.robust`
    (pipelines/detect.yaml); ``robust_plain``: the test on the interpolant, no weights.
    """
    from workbench.fit.model_fit import RBFOptions, fit_model
    from workbench.fit.robust import RobustOptions
    from workbench.io.mesh import write_ply
    from workbench.stages.fit import surface_errors

    ok = np.all(np.isfinite(X), axis=1)
    pts = {n: x for n, x, k in zip(names, X, ok) if k}
    sig = {n: float(s) for n, s, k in zip(names, sigma, ok) if k}
    keep = [n for n in pts if sig[n] <= 3.0 * np.median(list(sig.values()))]
    res = {}
    with tempfile.TemporaryDirectory() as d:
        mesh = Path(d) / "truth.ply"
        write_ply(mesh, subject.V, subject.F)
        for key, subset, s, smoothing, robust in (("interpolate", None, None, 0.0, False), ("weighted", None, sig, "auto", False),
                                                   ("drop", keep, None, 0.0, False), ("robust", None, sig, "auto", True),
                                                   ("robust_plain", None, None, 0.0, True)):
            fitted, fit = fit_model(generic, pts, subset, s, RBFOptions(smoothing=smoothing), RobustOptions() if robust else None)
            e = surface_errors(generic, fitted, fit, mesh, 25.0)[1]["surface_err_mm"]
            res[key] = {"median": float(e["median"]), "p95": float(e["p95"])}
            if robust:
                res[key]["dropped"] = list(fit.robust.dropped)
    res["dropped"] = len(pts) - len(keep)
    return res


def run(ict_seeds=(1, 2, 3, 4), sample: bool = True) -> list[dict]:
    """The benchmark rows (benchmarks/run.py)."""
    return measure_all(ict_seeds, sample)[0]


def measure_all(ict_seeds=(1, 2, 3, 4), sample: bool = True) -> tuple[list[dict], list[dict]]:
    """(benchmark rows, per-head results)."""
    try:
        from workbench.landmarks import detect_dlib

        t = time.perf_counter()
        detect_dlib._models()
        load_s = time.perf_counter() - t
    except ImportError:
        print("bench_detect: the detect extra is not installed", file=sys.stderr)
        return [], []
    from workbench.generic.model import default_card_path, load_model
    from workbench.landmarks.convention import load

    conv = load("dlib")
    generic = load_model(default_card_path())
    heads = []
    if (ICT / "identities").is_dir():
        heads += [measure(f"ICT {s}", ict_subject(s), conv, generic) for s in ict_seeds]
    else:
        print(f"bench_detect: {ICT} is absent: ICT heads skipped", file=sys.stderr)
    if sample:
        from workbench.synth.subject import built_subject

        heads.append(measure("sample (built subject 1)", built_subject(1), conv, generic))
    rows = [{"figure": "detection time per 1024x1024 view (dlib HOG + 68-point predictor)", "unit": "s",
             "ours": float(np.median([t for h in heads for t in h["det_s"]])), "target": "<= 1 s on 2 cores"},
            {"figure": "detector model load (once per process)", "unit": "s", "ours": load_s}]
    ict = [h for h in heads if h["label"].startswith("ICT")]
    for group, hs in (("ICT heads", ict), ("sample", [h for h in heads if not h["label"].startswith("ICT")])):
        if not hs:
            continue
        for kind in ("raw", "mapped"):
            e = np.concatenate([h[f"errors_{kind}"] for h in hs])
            e = e[np.isfinite(e)]
            what = "detected" if kind == "raw" else "mapped to the card's convention"
            rows.append({"figure": f"{group}: landmark error after triangulation, {what}, median", "unit": "mm",
                         "ours": float(np.median(e)), "target": f"<= {TARGET_MM:g} mm"})
            rows.append({"figure": f"{group}: landmark error after triangulation, {what}, p95", "unit": "mm",
                         "ours": float(np.percentile(e, 95))})
    rows.append({"figure": "landmark error per view, median (all heads)", "unit": "px",
                 "ours": float(np.median([h["px"]["median"] for h in heads]))})
    for h in heads:
        for key, what in (("weighted", "weighted 1/sigma^2, smoothing auto"), ("drop", "unreliable points dropped"),
                          ("robust", "weighted, auto, leave-one-out test"), ("robust_plain", "interpolated, leave-one-out test")):
            for stat in ("median", "p95"):
                rows.append({"figure": f"{h['label']}: inner-face error of the fit to mapped points, {what}, {stat}",
                             "unit": "mm", "ours": h["fit"][key][stat], "peer": h["fit"]["interpolate"][stat],
                             "peer_name": "all points, interpolated"})
    all_iou = [i for h in heads for i in h["iou"]]
    rows += [{"figure": "head mask IoU (GrabCut seeded by the landmarks), median", "unit": "IoU",
              "ours": float(np.median(all_iou)), "target": ">= 0.95"},
             {"figure": "head mask IoU, min", "unit": "IoU", "ours": float(np.min(all_iou))},
             {"figure": "observations rejected by the multi-view check", "unit": "count", "ours": float(sum(h["rejected"] for h in heads))}]
    for r in rows:
        r.setdefault("target", None)
        r.setdefault("peer", None)
        r.setdefault("peer_name", None)
    peer = peer_figures(heads) if heads else None
    if peer is not None:
        _with_peer(rows, heads, peer)
    return rows, heads


def print_heads(heads: list[dict]) -> None:
    """Per head and per group: median / p95 mm before and after the convention offsets."""
    groups = ("jaw", "brows", "nose", "eyes", "lips")
    print(f"{'head':<26} {'raw med/p95':>12} {'+prior':>12} {'mapped med/p95':>15}  " + "  ".join(f"{g:>11}" for g in groups) + "   (group: raw -> mapped median mm)")
    for h in heads:
        r, m, q = h["raw"], h["mapped"], h["prior"]
        g = "  ".join(f"{r['groups'][k]['median']:>5.1f}>{m['groups'][k]['median']:<5.1f}" for k in groups)
        print(f"{h['label']:<26} {r['median']:>5.2f}/{r['p95']:<6.2f} {q['median']:>5.2f}/{q['p95']:<6.2f} {m['median']:>6.2f}/{m['p95']:<7.2f}  {g}")
        print(f"{'':<26} px per view median {h['px']['median']:.2f} p95 {h['px']['p95']:.2f}; "
              "fit inner-face median/p95 mm: all points " + "/".join(f"{h['fit']['interpolate'][k]:.2f}" for k in ("median", "p95"))
              + ", weighted " + "/".join(f"{h['fit']['weighted'][k]:.2f}" for k in ("median", "p95"))
              + f", {h['fit']['dropped']} dropped " + "/".join(f"{h['fit']['drop'][k]:.2f}" for k in ("median", "p95"))
              + "".join(f", {key} " + "/".join(f"{h['fit'][key][k]:.2f}" for k in ("median", "p95")) + f" (drops {h['fit'][key]['dropped']})"
                        for key in ("robust", "robust_plain")))


if __name__ == "__main__":
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ict", type=int, nargs="*", default=[1, 2, 3, 4])
    ap.add_argument("--no-sample", action="store_true")
    a = ap.parse_args()
    rows, heads = measure_all(tuple(a.ict), not a.no_sample)
    print_heads(heads)
    for r in rows:
        peer = "-" if r["peer"] is None else f"{r['peer']:.4g} ({r['peer_name']})"
        print(f"{r['figure']:<100} {r['ours']:>9.4g} {r['unit']:<6} peer {peer}  target {r['target'] or '-'}")
