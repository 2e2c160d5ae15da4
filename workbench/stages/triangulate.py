"""Stage ``triangulate``: 3D landmarks with per-point uncertainty, checked against pycolmap.

Input: the landmarks stage (observed + undistorted points and the cameras they belong to).
Algorithm: :func:`workbench.reconstruct.triangulate.triangulate` (normalized DLT, LM refinement
of the distorted-pixel reprojection error, leave-one-view-out outlier removal, covariance from
the Jacobian). Cross-check (``colmap_check``): pycolmap triangulates the same observations,
pycolmap bundle adjustment refines them with every camera held fixed, and the largest distance
to our points is ``colmap_max_diff_mm`` (same objective: they agree to rounding).

Outputs:
- ``points3d.json``: ``{"sigma_px", "points": {name: {"xyz", "sigma_mm", "sigma_xyz_mm",
  "cov_mm2", "angle_deg", "views", "dropped_views", "inconsistent",
  "residuals_px": {camera: [dx, dy]}}}, "skipped": [...]}``
- ``points3d.ply``: the points (binary PLY, no faces).
- ``overlays/<camera>.png``: marked landmarks, reprojections, residuals magnified.

Metrics: ``outlier_px`` (the gate used, None = no test: ``auto`` leaves detected landmarks to the
landmarks stage's check), ``n_points``, ``n_skipped``, ``n_dropped_views``, ``n_inconsistent``, ``reproj_rms_px``,
``reproj_max_px``, ``sigma_px``, ``min_angle_deg``, ``sigma_pred_mm`` (RMS over points of the
predicted 1-sigma ``sqrt(trace cov)``), ``per_view_rms_px`` {camera: px}, ``sigma_mm`` (per
point, list); with ground truth ``rmse_mm``, ``max_err_mm``, ``sigma_pred_over_rmse`` (predicted
1-sigma of the same points over the measured RMSE: ~1 when the pixel noise is the only error),
``nees_mean`` (mean of ``e^T cov^-1 e``: 3 when the covariance is right, +-sqrt(6/N)),
``err_mm`` (list); with the check ``colmap_max_diff_mm`` and ``colmap_tri_max_diff_mm``
(pycolmap's own triangulation before BA, which minimises an angular error: differs with noise).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field, field_validator

from workbench.core.errors import FieldError
from workbench.errors import InputError
from workbench.io.images import read_image, write_png
from workbench.io.jsonfile import read_json, write_json
from workbench.io.mesh import write_ply
from workbench.landmarks.io import read_points3d
from workbench.landmarks.overlay import draw_residuals
from workbench.pipeline import StageConfig, StageContext
from workbench.reconstruct.colmap import build_reconstruction, colmap_bundle_adjust, colmap_triangulate, points_of
from workbench.reconstruct.triangulate import Triangulation, triangulate

NAME = "triangulate"
AUTO_OUTLIER_PX = 4.0
"""Outlier gate for marked landmarks (``outlier_px: auto``), px."""
NEEDS = ("landmarks",)
USES = ("calibrate",)  # only to name the file the cameras came from
FILE = "points3d.json"


class Config(StageConfig):
    pixel_sigma_px: float | None = Field(
        None, gt=0, description="landmark pixel noise for the covariance; null = estimate from the residuals"
    )
    outlier_px: float | Literal["auto"] | None = Field(
        "auto", description="residual (px) above which a view of a >=3-view landmark is tested and dropped; null = off; "
        "auto = 4 px for landmark files (hand-marked or ground truth), off for detected landmarks (the landmarks "
        "stage already tested every view with the detector's gate and moved the kept ones with the convention offsets)"
    )
    colmap_check: bool = Field(True, description="re-triangulate and bundle-adjust with pycolmap and report the difference")
    overlays: bool = Field(True, description="write overlays/<camera>.png")
    overlay_magnify: float = Field(20.0, gt=0, description="residual vector magnification in the overlays")

    @field_validator("outlier_px")
    @classmethod
    def _positive(cls, v):
        if isinstance(v, (int, float)) and v <= 0:
            raise ValueError("must be > 0, 'auto' or null")
        return v


@dataclass
class Points3D:
    """The triangulated landmarks: ``names`` (N,), ``X`` (N, 3) mm, ``sigma_mm`` (N,), ``cov`` (N, 3, 3) mm^2."""

    names: list[str]
    X: np.ndarray
    sigma_mm: np.ndarray
    cov: np.ndarray


def check(ctx: StageContext, cfg: Config) -> None:
    """Up-front validation: with overlays on, every capture camera's image decodes at the rig's size."""
    if not cfg.overlays:
        return
    for i, entry in enumerate(ctx.rig.doc.cameras):
        if entry.role == "capture" and entry.image is not None:
            read_image(ctx.rig.resolve(entry.image), (entry.width, entry.height), f"cameras[{i}].image")


def _camera_source(ctx: StageContext, name: str) -> tuple[str, str]:
    """(file, field) holding camera ``name``'s calibration: the calibrate stage's rig or the rig file."""
    path = ctx.inputs["calibrate"] / "rig.yaml" if "calibrate" in ctx.inputs else ctx.rig.path
    i = next((i for i, c in enumerate(ctx.rig.doc.cameras) if c.name == name), None)
    return str(path), f"cameras[{i}]" if i is not None else "cameras"


def outlier_gate(outlier_px: float | str | None, detected: bool) -> float | None:
    """The outlier test's residual (px) or None (off): ``"auto"`` is 4 px for marked landmarks and off
    for detected ones, which the landmarks stage tested once already (one test per chain, with the
    detector's own gate: a second test would drop views the convention offsets were applied with,
    so the fit would get other points than the ones those offsets were derived for)."""
    if outlier_px == "auto":
        return None if detected else AUTO_OUTLIER_PX
    return outlier_px


def run(ctx: StageContext, cfg: Config) -> dict:
    lv = ctx.input("landmarks")
    sources = [str(ctx.rig.resolve(s)) for s in lv.sources]
    gate = outlier_gate(cfg.outlier_px, lv.detected)
    try:
        tri = triangulate(
            lv.cameras,
            lv.observed,
            lv.undistorted,
            pixel_sigma=cfg.pixel_sigma_px,
            outlier_px=gate,
            names=lv.names,
            sources=sources,
            camera_sources=[_camera_source(ctx, c.name) for c in lv.cameras],
        )
    except FieldError as e:  # a point behind a camera: the landmark file or camera it names
        raise InputError(e.where or ctx.inputs["landmarks"], e.field, e.message) from None
    cams = [c.name for c in lv.cameras]
    for n, v, r in tri.dropped:
        ctx.log.warning("landmark %s: view %s dropped as an outlier (residual %.1f px)", lv.names[n], cams[v], r)
    bad = [lv.names[n] for n in np.flatnonzero(tri.inconsistent)]
    if bad:
        ctx.log.warning("views disagree by more than %g px and no single view explains it (kept all views): %s",
                        gate, ", ".join(bad))
    skipped = [lv.names[n] for n in np.flatnonzero(~tri.valid)]
    if skipped:
        ctx.log.warning("not triangulated (fewer than 2 views): %s", ", ".join(skipped))
    _write_points(ctx.out, lv.names, cams, tri, skipped)
    metrics = _metrics(tri, cams) | {"outlier_px": gate}
    if cfg.colmap_check:
        metrics |= _colmap_metrics(lv, tri)
    if cfg.overlays:
        _write_overlays(ctx, lv, tri, cfg.overlay_magnify)
    return metrics


def evaluate(ctx: StageContext, cfg: Config) -> dict:
    """Errors of the written points against the rig's true landmarks (``ground_truth/landmarks.json``):
    ``n_truth``, ``rmse_mm``, ``max_err_mm``, ``err_mm``, ``sigma_pred_over_rmse`` (predicted sigma
    over the measured RMSE, 1 = honest) and ``nees_mean`` (mean normalised estimation error
    squared, 3 = honest covariances). Nothing when the rig has no true landmarks."""
    if ctx.rig.doc.ground_truth is None:
        return {}
    path = ctx.rig.resolve(ctx.rig.doc.ground_truth) / "landmarks.json"
    return _truth_metrics(load(ctx.out), read_points3d(path)) if path.is_file() else {}


def load(stage_dir: Path) -> Points3D:
    """Read ``points3d.json`` of a finished triangulate stage."""
    doc = read_json(Path(stage_dir) / FILE)
    pts = doc["points"]
    names = list(pts)
    return Points3D(
        names=names,
        X=_array([pts[n]["xyz"] for n in names]).reshape(-1, 3),
        sigma_mm=_array([pts[n]["sigma_mm"] for n in names]),
        cov=_array([pts[n]["cov_mm2"] for n in names]).reshape(-1, 3, 3),
    )


def _array(nested) -> np.ndarray:
    """float64 array from JSON lists, ``null`` -> NaN."""
    return np.array(nested, dtype=object).astype(np.float64) if nested else np.zeros(0)


def _write_points(out: Path, names: list[str], cams: list[str], tri: Triangulation, skipped: list[str]) -> None:
    dropped = {(n, v) for n, v, _ in tri.dropped}
    points = {}
    for n in np.flatnonzero(tri.valid):
        observed = np.flatnonzero(np.isfinite(tri.residuals[:, n, 0]))
        points[names[n]] = {
            "xyz": _nums(tri.X[n]),
            "sigma_mm": _num(tri.sigma_mm[n]),
            "sigma_xyz_mm": _nums(np.sqrt(np.diag(tri.cov[n]))),
            "cov_mm2": [_nums(row) for row in tri.cov[n]],
            "angle_deg": _num(tri.angle_deg[n]),
            "views": [cams[v] for v in np.flatnonzero(tri.used[:, n])],
            "dropped_views": [cams[v] for v in observed if (n, v) in dropped],
            "inconsistent": bool(tri.inconsistent[n]),
            "residuals_px": {cams[v]: _nums(tri.residuals[v, n]) for v in observed},
        }
    write_json(out / FILE, {"sigma_px": _num(tri.sigma_px), "points": points, "skipped": skipped})
    write_ply(out / "points3d.ply", tri.X[tri.valid], np.zeros((0, 3), np.int32))


def _num(x: float) -> float | None:
    """JSON number, ``null`` for NaN/inf (an undetermined covariance)."""
    x = float(x)
    return x if np.isfinite(x) else None


def _nums(a: np.ndarray) -> list[float | None]:
    return [_num(x) for x in a]


def _metrics(tri: Triangulation, cams: list[str]) -> dict:
    r = tri.residual_norms[tri.used]
    v = tri.valid
    per_view = {c: float(np.sqrt(np.mean(tri.residual_norms[k][tri.used[k]] ** 2))) if tri.used[k].any() else None
                for k, c in enumerate(cams)}
    return {
        "n_points": int(v.sum()),
        "n_skipped": int((~v).sum()),
        "n_dropped_views": len(tri.dropped),
        "n_inconsistent": int(tri.inconsistent.sum()),
        "reproj_rms_px": tri.reproj_rms_px(),
        "reproj_max_px": float(r.max()) if r.size else float("nan"),
        "sigma_px": float(tri.sigma_px),
        "min_angle_deg": float(tri.angle_deg[v].min()) if v.any() else float("nan"),
        "sigma_pred_mm": float(np.sqrt(np.mean(tri.sigma_mm[v] ** 2))) if v.any() else float("nan"),
        "per_view_rms_px": per_view,
        "sigma_mm": [float(x) for x in tri.sigma_mm[v]],
    }


def _truth_metrics(pts: Points3D, gt: dict[str, np.ndarray]) -> dict:
    idx = [n for n, name in enumerate(pts.names) if name in gt]
    if not idx:
        return {}
    E = pts.X[idx] - np.array([gt[pts.names[n]] for n in idx])
    err = np.linalg.norm(E, axis=1)
    cov = pts.cov[idx]
    ok = np.all(np.isfinite(cov), axis=(1, 2))
    nees = np.einsum("ni,ni->n", E[ok], np.linalg.solve(cov[ok], E[ok][:, :, None])[:, :, 0])
    rmse = float(np.sqrt(np.mean(err**2)))
    pred = float(np.sqrt(np.mean(pts.sigma_mm[idx] ** 2)))
    return {"n_truth": len(idx), "rmse_mm": rmse, "max_err_mm": float(err.max()),
            "sigma_pred_over_rmse": pred / rmse if rmse > 0 else None,
            "nees_mean": float(nees.mean()) if nees.size else None, "err_mm": [float(e) for e in err]}


def _colmap_metrics(lv, tri: Triangulation) -> dict:
    Xc = colmap_triangulate(lv.cameras, lv.observed, tri.used)
    rec, ids = build_reconstruction(lv.cameras, lv.observed, tri.used, Xc)
    colmap_bundle_adjust(rec)
    Xb = points_of(rec, ids)
    ok = tri.valid & (ids >= 0)
    return {
        "colmap_tri_max_diff_mm": float(np.linalg.norm(Xc[ok] - tri.X[ok], axis=1).max()),
        "colmap_max_diff_mm": float(np.linalg.norm(Xb[ok] - tri.X[ok], axis=1).max()),
        "colmap_missing": int((tri.valid & (ids < 0)).sum()),
    }


def _write_overlays(ctx: StageContext, lv, tri: Triangulation, magnify: float) -> None:
    folder = ctx.out / "overlays"
    folder.mkdir()
    index = {c.name: i for i, c in enumerate(ctx.rig.doc.cameras)}
    for v, cam in enumerate(lv.cameras):
        entry = ctx.rig.entry(cam.name)
        if entry.image is not None:
            img = read_image(ctx.rig.resolve(entry.image), (cam.width, cam.height), f"cameras[{index[cam.name]}].image")
        else:
            img = np.full((cam.height, cam.width, 3), 64, np.uint8)
        reproj = np.full((len(lv.names), 2), np.nan)
        reproj[tri.valid] = cam.project(tri.X[tri.valid])[0]
        write_png(folder / f"{cam.name}.png", draw_residuals(img, lv.observed[v], reproj, tri.used[v], magnify, lv.names))
