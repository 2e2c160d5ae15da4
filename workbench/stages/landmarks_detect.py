"""The ``source: detect`` branch of stage ``landmarks``: landmarks found in the capture images.

Not a stage of its own (the registry does not list it): :mod:`workbench.stages.landmarks`
hands over to :func:`check` and :func:`run` when its config says ``source: detect``, and the
output is the landmarks stage's own ``landmarks.json`` (same schema: per view the camera, the
``source`` (here the image path as the rig names it), ``observed`` and ``undistorted`` points),
holding only the observations the multi-view check kept, so the triangulate stage needs no
change. Algorithms: :mod:`workbench.landmarks.autodetect` (detector + consistency check).

Extra output ``detections.json`` (:func:`workbench.landmarks.autodetect.detections_doc`): every raw
detection with its residual against the consistent point, whether it was kept, and a confidence
in [0, 1] per landmark (raw pixels, before the convention offsets), and with the convention a
``sigma_mm`` per kept landmark (:func:`workbench.landmarks.convention.landmark_sigma`: weights
``1 / sigma^2`` for the fit); ``overlays/<camera>.png``: every detection (green kept, magenta
dropped) and its reprojection from the consistent 3D point (residuals x5). Figures: see :mod:`workbench.landmarks.autodetect`; with ground truth
(a synthetic rig's ``ground_truth/rig.yaml`` + ``landmarks.json``) also ``gt_err_px``
(detected vs true projected landmark, kept observations, per view and overall, per group) and
``gt_err_mm`` (the 3D point handed to triangulate vs the true one; ``gt_err_mm_raw``: before the
convention offsets), each ``{median, p95, max, groups: {jaw, brows, nose, eyes, lips}}``.

Convention (``convention: true``, the default): the consistent 3D points are moved to the card's
landmark convention by per-landmark offsets (:mod:`workbench.landmarks.convention`), and every
kept observation moves with its point (:func:`~workbench.landmarks.autodetect.mapped_observations`),
so ``landmarks.json`` holds points in the project's scheme that triangulate back to the mapped
points; the multi-view check uses the card's landmarks (aligned to the points every view agrees
on) as a shape prior (``shape_prior_mm``). ``min_confidence`` drops landmarks the views agree on poorly (``landmarks.low_confidence``).
"""

from __future__ import annotations

import numpy as np

from workbench.core.figures import round_figure
from workbench.errors import InputError
from workbench.io.images import read_image, write_png
from workbench.io.jsonfile import read_json, write_json
from workbench.landmarks import autodetect, convention
from workbench.landmarks.detect import DetectorUnavailable, available
from workbench.landmarks.io import read_points3d
from workbench.landmarks.overlay import draw_residuals
from workbench.pipeline import StageContext
from workbench.rig.rigfile import load_rig

DETECTIONS = "detections.json"


def check(ctx: StageContext, cfg) -> None:
    """Every capture camera names an image, and the detector's packages are installed."""
    for i, entry in enumerate(ctx.rig.doc.cameras):
        if entry.role == "capture" and entry.image is None:
            raise InputError(ctx.rig.path, f"cameras[{i}].image", f"camera {entry.name!r} names no image to detect landmarks in")
    if not available(cfg.detector):
        raise InputError("pipeline", "landmarks.source", f"detector {cfg.detector!r} is not installed: pip install '.[detect]'")


def run(ctx: StageContext, cfg) -> dict:
    from workbench.stages.landmarks import FILE  # stages.landmarks dispatches to this module: circular at module level

    check(ctx, cfg)
    rig = ctx.rig
    cams = {c.name: c for c in ctx.cameras()}
    entries = [(i, e) for i, e in enumerate(rig.doc.cameras) if e.role == "capture"]
    cameras, images = [], []
    for i, e in ctx.progress(entries, total=len(entries), description="landmarks: detect"):
        if e.name not in cams:
            raise InputError(rig.path, f"cameras[{i}]", f"no calibrated camera named {e.name!r}")
        cameras.append(cams[e.name])
        images.append(read_image(rig.resolve(e.image), (e.width, e.height), f"cameras[{i}].image"))
    if len(cameras) < 2:
        raise InputError(rig.path, "cameras", f"need at least 2 capture cameras with images, found {len(cameras)}")
    conv = convention.load(cfg.detector) if cfg.convention else None
    ref = None if conv is None or cfg.shape_prior_mm is None else convention.detector_reference(conv, conv.reference)
    try:
        dv = autodetect.detect_views(images, cameras, cfg.detector, cfg.detect_px, cfg.outlier_frac, cfg.outlier_min_px,
                                     ref, cfg.shape_prior_mm or 20.0)
    except DetectorUnavailable as e:
        raise InputError("pipeline", "landmarks.source", str(e)) from None
    names_cam = [c.name for c in cameras]
    X_out, obs_out, conv = _mapped(dv, cameras, conv)
    keep = dv.check.confidence >= cfg.min_confidence
    views = []
    for v, (cam, (i, e)) in enumerate(zip(cameras, entries)):
        pts = autodetect.kept_points(dv, v, obs_out, keep)
        names = list(pts)
        xy = np.array([pts[n] for n in names], dtype=np.float64).reshape(-1, 2)
        und = cam.undistort_pixels(xy) if len(xy) else xy
        views.append({
            "camera": cam.to_dict(),
            "source": e.image,
            "observed": {n: [float(a), float(b)] for n, (a, b) in zip(names, xy)},
            "undistorted": {n: [float(a), float(b)] for n, (a, b) in zip(names, und)},
        })
        ctx.log.info("%s: %d landmarks detected, %d kept", cam.name, int(dv.check.observed[v].sum()), len(names))
    (ctx.out / "overlays").mkdir()
    for v, cam in enumerate(cameras):
        reproj = cam.project(np.nan_to_num(dv.check.X))[0]
        reproj[~dv.check.valid] = np.nan
        write_png(ctx.out / "overlays" / f"{cam.name}.png",
                  draw_residuals(images[v], dv.obs[v], reproj, dv.check.inlier[v], magnify=5.0))
    kept = [n for n, ok in zip(dv.names, dv.check.valid & keep) if ok]
    write_json(ctx.out / FILE, {"names": kept, "views": views})
    doc = autodetect.detections_doc(dv, names_cam)
    if conv is not None:  # per-landmark uncertainty for the fit's weights (convention spread, confidence)
        sig = convention.landmark_sigma(conv.spread, dv.check.confidence)
        doc["sigma_mm"] = {n: round_figure(x, 6) for n, x, ok in zip(dv.names, sig, dv.check.valid & keep) if ok}
    doc["points_mm"] = {n: {"consistent": _xyz(a), "mapped": _xyz(b)} for n, a, b in zip(dv.names, dv.check.X, X_out)}
    write_json(ctx.out / DETECTIONS, doc)
    figures = autodetect.figures(dv, names_cam)
    figures |= {"n_views": len(views), "n_names": len(kept), "n_triangulable": len(kept),
                "per_view_count": {v["camera"]["name"]: len(v["observed"]) for v in views},
                "convention": None if conv is None else {"derived_on": conv.meta.get("derived_on"), "detector": conv.meta.get("detector")},
                "low_confidence": int((dv.check.valid & ~keep).sum())}
    return figures


def _xyz(x: np.ndarray) -> list[float] | None:
    """A 3D point for JSON at full precision (None when the check found none)."""
    return [float(c) for c in x] if np.all(np.isfinite(x)) else None


def _mapped(dv, cameras, conv):
    """(N, 3) points in the card's convention, (V, N, 2) observations moved with them (None: unmoved), the convention used."""
    if conv is None or conv.names != dv.names or dv.check.valid.sum() < 4:
        return dv.check.X, None, None
    c = dv.check.confidence
    X = convention.to_scheme(dv.check.X, conv, convention.alignment_weights(c))
    return X, autodetect.mapped_observations(dv, cameras, X), conv


def evaluate(ctx: StageContext, cfg) -> dict:
    """Errors of the detection in ``ctx.out`` (``detections.json``) against a synthetic rig's ground
    truth (``ground_truth/rig.yaml`` + ``landmarks.json``): ``gt_err_px`` (kept raw detections vs the
    true cameras' projections of the true points, overall and per view), ``gt_err_mm`` (the point
    handed to triangulate) and ``gt_err_mm_raw`` (the consistent point before the convention
    offsets), each :func:`~workbench.landmarks.autodetect.grouped_stats`. Nothing without them."""
    if ctx.rig.doc.ground_truth is None:
        return {}
    root = ctx.rig.resolve(ctx.rig.doc.ground_truth)
    if not (root / "landmarks.json").is_file() or not (root / "rig.yaml").is_file():
        return {}
    truth = read_points3d(root / "landmarks.json")
    true_rig = load_rig(root / "rig.yaml")
    det = read_json(ctx.out / DETECTIONS)
    names = [n for n in det["names"] if n in truth]
    if not names:
        return {}
    X = np.array([truth[n] for n in names])
    per_view, allv, alln = {}, [], []
    for cam, view in det["views"].items():
        kept = [n for n in names if n in view["points"] and view["points"][n]["kept"]]
        uv, _ = true_rig.camera(cam).project(np.array([truth[n] for n in kept]).reshape(-1, 3))
        e = np.linalg.norm(np.array([view["points"][n]["xy"] for n in kept]).reshape(-1, 2) - uv, axis=1)
        per_view[cam] = autodetect.grouped_stats(e, kept)
        allv.append(e)
        alln += kept
    pts = det["points_mm"]

    def err(kind: str) -> np.ndarray:
        return np.array([np.linalg.norm(np.array(pts[n][kind]) - x) if pts[n][kind] is not None else np.nan
                         for n, x in zip(names, X)])

    return {"gt_err_px": {"all": autodetect.grouped_stats(np.concatenate(allv), alln), "per_view": per_view},
            "gt_err_mm": autodetect.grouped_stats(err("mapped"), names), "gt_err_mm_raw": autodetect.grouped_stats(err("consistent"), names)}
