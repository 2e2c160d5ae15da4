"""Landmarks of a whole rig from its images: detect in every view, check across views, report.

The glue between the per-view detector (:mod:`workbench.landmarks.detect`) and the multi-view
check (:mod:`workbench.landmarks.consistency`), as pure functions over images, cameras and
arrays; the landmarks stage (``source: detect``) calls :func:`detect_views` and writes what
:func:`kept_points` and :func:`figures` return.

Figures (``metrics.json`` under ``landmarks``):

- ``detected``: observations the detector returned, summed over views (68 per found face);
- ``rejected``: observations the consistency check dropped (per-view outliers plus every view of
  points no two views agree on); ``kept`` = detected - rejected;
- ``faces_found``: views in which a face was found; ``points_rejected``: landmarks rejected in
  every view;
- ``per_view``: ``{camera: {"detected", "rejected", "residual_px": {"median", "p95", "max"},
  "threshold_px", "score"}}``, residuals of the kept observations against the consistent point;
- ``confidence``: ``{"median", "min"}`` over the points kept.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.core.camera import Camera
from workbench.core.errors import FieldError
from workbench.core.figures import round_figure, summary
from workbench.core.similarity import umeyama
from workbench.errors import InputError
from workbench.landmarks.consistency import ViewCheck, check_views, view_thresholds
from workbench.landmarks.detect import Detection, detect
from workbench.landmarks.scheme import GROUPS, IBUG68


@dataclass
class DetectedViews:
    """Detections of V views over the N = 68 iBUG names, and their multi-view check.

    Attributes
    ----------
    names : N landmark names (iBUG-68 order).
    detections : V detections (None where no face was found).
    obs : (V, N, 2) detected pixels, NaN where absent (no face, or outside the image).
    check : the :class:`~workbench.landmarks.consistency.ViewCheck` of ``obs``.
    """

    names: list[str]
    detections: list[Detection | None]
    obs: np.ndarray
    check: ViewCheck


def detect_views(
    images: list[np.ndarray],
    cameras: list[Camera],
    backend: str = "dlib",
    detect_px: int = 640,
    outlier_frac: float = 0.03,
    outlier_min_px: float = 3.0,
    reference: np.ndarray | None = None,
    prior_mm: float = 20.0,
) -> DetectedViews:
    """Detect the face in every view and keep the observations the views agree on.

    Parameters
    ----------
    images : V RGB uint8 images, ``images[v]`` taken by ``cameras[v]`` (same size).
    cameras : V calibrated cameras.
    backend, detect_px : see :func:`workbench.landmarks.detect.detect`.
    outlier_frac, outlier_min_px : the inlier gate ``max(outlier_min_px, outlier_frac * box)``
        per view, ``box`` the face-box side (px) (:func:`~workbench.landmarks.consistency.view_thresholds`).
    reference : optional (N, 3) where the detector's points lie on a reference head (mm, its own
        frame; e.g. the card's landmarks minus the convention offsets:
        :func:`workbench.landmarks.convention.detector_reference`). Given, the check runs twice:
        the reference is aligned (Umeyama similarity) to the points every view agrees on (all
        views inliers; all kept points when fewer than 6), and the second check uses it as the
        shape prior (:func:`~workbench.landmarks.consistency.check_views`, ``prior_mm``).
    """
    names = list(IBUG68)
    V = len(cameras)
    obs = np.full((V, len(names), 2), np.nan)
    dets: list[Detection | None] = []
    boxes = np.full(V, np.nan)
    for v, (img, cam) in enumerate(zip(images, cameras)):
        if img.shape[:2] != (cam.height, cam.width):
            raise ValueError(f"view {cam.name}: image {img.shape[1]}x{img.shape[0]} but camera {cam.width}x{cam.height}")
        d = detect(img, backend, detect_px)
        dets.append(d)
        if d is None:
            continue
        inside = cam.in_image(d.points)
        obs[v, inside] = d.points[inside]
        boxes[v] = np.sqrt((d.box[2] - d.box[0]) * (d.box[3] - d.box[1]))
    thr = view_thresholds(boxes, outlier_frac, outlier_min_px)
    chk = check_views(cameras, obs, thr)
    if reference is not None:
        prior = shape_prior(chk, reference)
        if prior is not None:
            chk = check_views(cameras, obs, thr, prior=prior, prior_mm=prior_mm)
    return DetectedViews(names, dets, obs, chk)


def shape_prior(chk: ViewCheck, reference: np.ndarray) -> np.ndarray | None:
    """(N, 3) the reference landmarks moved onto the reliably triangulated points, or None (fewer than 6)."""

    ref = np.asarray(reference, dtype=np.float64)
    ok = np.all(np.isfinite(ref), axis=1) & chk.valid
    every = ok & (chk.inlier.sum(axis=0) == chk.observed.sum(axis=0)) & (chk.observed.sum(axis=0) >= 3)
    use = every if every.sum() >= 6 else ok
    if use.sum() < 6:
        return None
    try:
        S = umeyama(ref[use], chk.X[use], chk.confidence[use])
    except FieldError as e:
        raise InputError("landmarks", e.field, e.message) from None
    return S(ref)


def mapped_observations(dv: DetectedViews, cameras: list[Camera], X_mapped: np.ndarray) -> np.ndarray:
    """(V, N, 2) observations moved with their point: ``obs + P_v(X_mapped) - P_v(X)``, px.

    A view's detection keeps its residual against the consistent point ``X`` while the point
    moves to ``X_mapped`` (e.g. :func:`workbench.landmarks.convention.to_scheme`), so triangulating
    the moved observations gives ``X_mapped`` back with the same per-view residuals.
    """
    out = dv.obs.copy()
    X = np.nan_to_num(dv.check.X)
    Xm = np.where(np.isfinite(X_mapped), X_mapped, X)
    for v, cam in enumerate(cameras):
        out[v] += cam.project(Xm)[0] - cam.project(X)[0]
    return out


def kept_points(dv: DetectedViews, v: int, obs: np.ndarray | None = None, keep: np.ndarray | None = None) -> dict[str, tuple[float, float]]:
    """View ``v``'s observations that passed the check, ``{name: (x, y)}`` px.

    ``obs``: (V, N, 2) observations to report instead of the detections (:func:`mapped_observations`);
    ``keep``: (N,) bool, further restricts the landmarks (e.g. a confidence floor).
    """
    keep_v = dv.check.inlier[v] & (True if keep is None else keep)
    pts = dv.obs[v] if obs is None else obs[v]
    return {n: (float(x), float(y)) for n, (x, y), k in zip(dv.names, pts, keep_v) if k}


def figures(dv: DetectedViews, camera_names: list[str]) -> dict:
    """The metrics.json figures of a detection (see the module docstring)."""
    c = dv.check
    per_view = {}
    for v, name in enumerate(camera_names):
        r = c.residuals[v][c.inlier[v]]
        d = dv.detections[v]
        per_view[name] = {
            "detected": int(c.observed[v].sum()),
            "rejected": int(c.rejected[v].sum()),
            "residual_px": summary(r, 6),
            "threshold_px": float(c.threshold[v]),
            "score": None if d is None else float(d.score),
        }
    conf = c.confidence[c.valid]
    return {
        "source": "detect",
        "backend": next((d.backend for d in dv.detections if d is not None), None),
        "faces_found": int(sum(d is not None for d in dv.detections)),
        "detected": int(c.observed.sum()),
        "rejected": int(c.rejected.sum()),
        "kept": int(c.inlier.sum()),
        "points_rejected": int((c.observed.any(axis=0) & ~c.valid).sum()),
        "confidence": {"median": round_figure(np.median(conf), 6) if conf.size else None, "min": round_figure(conf.min(), 6) if conf.size else None},
        "per_view": per_view,
    }


def detections_doc(dv: DetectedViews, camera_names: list[str]) -> dict:
    """The ``detections.json`` document: raw detections, per-observation residual and verdict, confidences.

    ``{"names": [...], "confidence": {name: c}, "views": {camera: {"box": [l, t, r, b] | null,
    "score": s | null, "points": {name: {"xy": [x, y], "residual_px": r | null, "kept": bool}}}}}``
    """
    c = dv.check
    views = {}
    for v, cam in enumerate(camera_names):
        d = dv.detections[v]
        pts = {}
        for j, n in enumerate(dv.names):
            if not c.observed[v, j]:
                continue
            r = c.residuals[v, j]
            pts[n] = {"xy": [float(dv.obs[v, j, 0]), float(dv.obs[v, j, 1])],
                      "residual_px": round_figure(r, 6) if np.isfinite(r) else None, "kept": bool(c.inlier[v, j])}
        views[cam] = {"box": None if d is None else [float(b) for b in d.box], "score": None if d is None else float(d.score),
                      "points": pts}
    return {"names": dv.names, "confidence": {n: round_figure(x, 6) for n, x in zip(dv.names, c.confidence)}, "views": views}


def grouped_stats(e: np.ndarray, names: list[str]) -> dict:
    """``{"median", "p95", "max", "groups": {group: {"median", "p95", "max"}}}`` of per-landmark errors (N,).

    Groups: :data:`workbench.landmarks.scheme.GROUPS` (jaw, brows, nose, eyes, lips) that have a name in ``names``.
    """
    e = np.asarray(e, dtype=np.float64)
    groups = {}
    for g, members in GROUPS.items():
        sel = np.isin(np.asarray(names), members)
        if sel.any():
            groups[g] = summary(e[sel], 6)
    return summary(e, 6) | {"groups": groups}


