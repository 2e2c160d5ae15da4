"""fit: the generic head fitted to the triangulated landmarks (similarity, then RBF, Eq. 2-5).

Reads the triangulate stage's ``points3d.json`` and the generic model card; writes the fitted
model (``model.yaml`` card + mesh, a valid card with the generic topology: every part moved by
the same warp), ``fit.json`` (the similarity, the RBF settings, condition numbers, per-landmark
residuals) and, when the rig has a ground-truth surface, the accuracy figures and an error heat
map (``error_heatmap.ply`` with per-vertex colours, ``error_heatmap.png`` rendered).

metrics.json keys (``fit.``): ``n_landmarks``, ``kernel``, ``epsilon``, ``cond``, ``cond_saddle``,
``ill_conditioned``, ``solver``, ``landmark_residual_mm.{rbf,similarity}.{median,p95,max}``,
``similarity_scale``; with ground truth: ``surface_err_mm.{median,p95,max}`` (inner face, RBF),
``surface_err_mm_head`` (whole head, RBF), ``similarity_surface_err_mm`` and
``similarity_surface_err_mm_head`` (similarity alone), ``inner_face_vertices``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
from pydantic import Field

from workbench.errors import InputError
from workbench.fit.model_fit import LandmarkFit, fit_model
from workbench.fit.rbf import KERNELS
from workbench.fit.surface_error import error_colors, error_report, near_landmarks, summarize
from workbench.pipeline import StageConfig, StageContext, write_json

NAME = "fit"
NEEDS = ("triangulate",)

MODEL_CARD = "model.yaml"
FIT_JSON = "fit.json"
HEATMAP_PLY = "error_heatmap.ply"
HEATMAP_PNG = "error_heatmap.png"
POINTS_FILE = "points3d.json"

INTERIOR_REGIONS = ("eyeballs", "mouth_cavity", "teeth", "eye_sockets")
"""Card regions without a counterpart on a true skin surface: excluded from the error sets."""

FACE_LANDMARKS = tuple(str(i) for i in range(68))
"""Landmarks that define the inner face (iBUG-68), whatever subset the fit used."""

Kernel = Literal[tuple(KERNELS)]  # type: ignore[valid-type]

PRESETS = {
    "sparse20": ["0", "4", "8", "12", "16", "19", "24", "27", "30", "31", "33", "35",
                 "36", "39", "42", "45", "48", "51", "54", "57"],
}
"""Named landmark subsets. ``sparse20``: 20 iBUG points spread over jaw, brows, eyes, nose and
mouth, no ears: a deliberately loose fit whose outline misses the head's silhouette (the
texture stage's silhouette warp is tested on it)."""


class Config(StageConfig):
    kernel: Kernel = Field("linear", description="RBF kernel phi (linear = -r, biharmonic in 3D)")
    epsilon: float | None = Field(None, gt=0, description="kernel shape parameter, 1/mm (default: 1 for linear/cubic/thin_plate, 1/mean landmark spacing otherwise)")
    smoothing: Annotated[float, Field(ge=0)] | Literal["auto"] = Field(
        0.0, description="smoothing lambda added to the kernel diagonal (0 = exact interpolation; auto = leave-one-out choice)")
    use_weights: bool = Field(False, description="weight landmarks by 1/sigma^2 from triangulation (similarity and smoothing)")
    landmarks: list[str] | Literal[tuple(PRESETS)] | None = Field(  # type: ignore[valid-type]
        None, description="landmark names to fit, or a preset name (sparse20); default: every name in both the model and the data")
    inner_radius_mm: float = Field(25.0, gt=0, description="inner face = generic vertices within this distance of a face landmark, mm")
    heatmap_vmax_mm: float = Field(5.0, gt=0, description="error mapped to the top of the heat-map colour scale, mm")


def read_points(path: Path) -> tuple[dict[str, np.ndarray], dict[str, float]]:
    """Read ``points3d.json``: ``{name: {"xyz": [x, y, z], "sigma_mm": s, ...}}`` (mm).

    Returns
    -------
    points : name -> (3,) float64, sigma : name -> float (names without a sigma are left out).
    """
    try:
        doc = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError) as e:
        raise InputError(path, "", f"cannot read the triangulated landmarks: {e}") from None
    if isinstance(doc, dict) and isinstance(doc.get("points"), dict):
        doc = doc["points"]
    if not isinstance(doc, dict):
        raise InputError(path, "", "expected a JSON object {name: {xyz, sigma_mm}}")
    points, sigma = {}, {}
    for name, rec in doc.items():
        xyz = rec.get("xyz") if isinstance(rec, dict) else rec
        try:
            p = np.asarray(xyz, dtype=np.float64).reshape(3)
        except (TypeError, ValueError):
            raise InputError(path, name, "expected xyz as three numbers") from None
        if not np.all(np.isfinite(p)):
            continue  # an untriangulated point is absent
        points[name] = p
        if isinstance(rec, dict) and rec.get("sigma_mm") is not None:
            sigma[name] = float(rec["sigma_mm"])
    return points, sigma


def _load_points(stage_dir: Path) -> tuple[dict[str, np.ndarray], dict[str, float]]:
    """The triangulate stage's landmarks through its own reader (``triangulate.load``)."""
    try:
        from workbench.stages import triangulate
    except ImportError:  # until the triangulate stage is merged: read its documented file format
        return read_points(Path(stage_dir) / POINTS_FILE)
    pts = triangulate.load(stage_dir)
    ok = np.all(np.isfinite(pts.X), axis=1)
    points = {n: x for n, x, k in zip(pts.names, pts.X, ok) if k}
    sigma = {n: float(s) for n, s, k in zip(pts.names, pts.sigma_mm, ok) if k and np.isfinite(s)}
    return points, sigma


def _skin_mask(model) -> np.ndarray:
    keep = np.ones(len(model.V), dtype=bool)
    for name in INTERIOR_REGIONS:
        idx = model.regions.get(name) if getattr(model, "regions", None) else None
        if idx is not None:
            keep[np.asarray(idx, dtype=np.int64)] = False
    return keep


def _ground_truth_mesh(ctx: StageContext) -> Path | None:
    gt = ctx.rig.doc.ground_truth
    if gt is None:
        return None
    path = ctx.rig.resolve(gt) / "subject.ply"
    return path if path.is_file() else None


def _finite(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def _fit_json(fit: LandmarkFit, weights_used: bool) -> dict:
    r, rs = fit.residuals(), fit.similarity_residuals()
    return {
        "similarity": {"scale": fit.similarity.scale, "R": fit.similarity.R, "t": fit.similarity.t},
        "rbf": {"kernel": fit.rbf.kernel, "epsilon": fit.rbf.epsilon, "smoothing": fit.rbf.smoothing,
                "weights": weights_used, "solver": fit.rbf.solver, "cond": _finite(fit.rbf.cond),
                "cond_saddle": _finite(fit.rbf.cond_saddle)},
        "landmarks": {n: {"target": fit.target[i], "residual_mm": float(r[i]),
                          "similarity_residual_mm": float(rs[i])} for i, n in enumerate(fit.names)},
    }


def evaluate(generic, fitted, fit: LandmarkFit, true_mesh: Path, radius_mm: float) -> tuple[np.ndarray, dict]:
    """Surface errors of the similarity-only and the RBF fit against the true mesh.

    Returns (per-vertex RBF error, mm, NaN outside the sets; figures for metrics.json).
    """
    from workbench.io.mesh import read_mesh
    from workbench.render.scene import RayScene

    Vt, Ft = read_mesh(true_mesh)
    scene = RayScene(Vt, Ft)
    skin = _skin_mask(generic)
    V_sim = fit.similarity(generic.V)
    face = [generic.landmarks[k] for k in FACE_LANDMARKS if k in generic.landmarks]
    # Inner face on the generic model itself: the same vertex set whatever the fit settings.
    inner = skin & near_landmarks(generic.V, generic.V[face], radius_mm) if face else np.zeros_like(skin)
    masks = {"inner": inner, "head": skin}
    d_rbf, rbf = error_report(fitted.V, scene, masks)
    _, sim = error_report(V_sim, scene, masks)
    return d_rbf, {
        "surface_err_mm": rbf["inner"], "surface_err_mm_head": rbf["head"],
        "similarity_surface_err_mm": sim["inner"], "similarity_surface_err_mm_head": sim["head"],
        "inner_face_vertices": int(inner.sum()),
    }


def render_heatmap(V: np.ndarray, F: np.ndarray, colors: np.ndarray, out: Path, vmax_mm: float) -> bool:
    """Render the heat-map mesh from the front and both sides into one PNG; False without a renderer."""
    try:
        from workbench.fit.heatmap import heatmap_views
    except ImportError:
        return False
    from workbench.io.images import write_png

    write_png(out, heatmap_views(V, F, colors, caption=f"| error 0-{vmax_mm:g} mm (inferno)"))
    return True


def _subset(cfg: Config) -> list[str] | None:
    return PRESETS[cfg.landmarks] if isinstance(cfg.landmarks, str) else cfg.landmarks


def check(ctx: StageContext, cfg: Config) -> None:
    """Up-front validation: the generic card loads and knows every requested landmark."""
    from workbench.generic.model import load_model

    generic = load_model(ctx.generic_card)
    subset = _subset(cfg)
    if subset is not None:
        unknown = [k for k in subset if k not in generic.landmarks]
        source = getattr(ctx.pipeline, "source", "pipeline")
        if unknown:
            raise InputError(source, "fit.landmarks", f"not landmarks of the generic model {ctx.generic_card}: {unknown[:10]}")
        if len(set(subset)) < 4:
            raise InputError(source, "fit.landmarks", "at least 4 distinct landmarks are needed for the affine term")


def run(ctx: StageContext, cfg: Config) -> dict:
    from workbench.generic.model import load_model, save_model
    from workbench.io.mesh import write_ply

    points, sigma = _load_points(ctx.inputs["triangulate"])
    generic = load_model(ctx.generic_card)
    subset = _subset(cfg)
    if cfg.use_weights:
        names = subset or [k for k in generic.landmarks if k in points]
        missing = [k for k in names if k in points and k not in sigma]
        if missing:
            raise InputError(ctx.inputs["triangulate"] / POINTS_FILE, missing[0], "use_weights needs sigma_mm for every landmark")
    fitted, fit = fit_model(generic, points, subset, sigma if cfg.use_weights else None,
                            cfg.kernel, cfg.epsilon, cfg.smoothing, origin="fit")
    if fit.rbf.ill_conditioned:
        ctx.log.warning("fit: ill-conditioned RBF system (cond %.3g, saddle %.3g); consider smoothing > 0",
                        fit.rbf.cond, fit.rbf.cond_saddle)
    save_model(fitted, ctx.out / MODEL_CARD)
    write_json(ctx.out / FIT_JSON, _fit_json(fit, cfg.use_weights))
    figures = {
        "n_landmarks": len(fit.names), "kernel": fit.rbf.kernel, "epsilon": fit.rbf.epsilon,
        "smoothing": fit.rbf.smoothing, "solver": fit.rbf.solver, "cond": fit.rbf.cond,
        "cond_saddle": fit.rbf.cond_saddle, "ill_conditioned": fit.rbf.ill_conditioned,
        "similarity_scale": fit.similarity.scale,
        "landmark_residual_mm": {"rbf": summarize(fit.residuals()), "similarity": summarize(fit.similarity_residuals())},
    }
    true_mesh = _ground_truth_mesh(ctx)
    if true_mesh is None:
        ctx.log.info("fit: the rig has no ground-truth surface; surface errors not measured")
        return figures
    d, err = evaluate(generic, fitted, fit, true_mesh, cfg.inner_radius_mm)
    figures.update(err)
    colors = error_colors(d, cfg.heatmap_vmax_mm)
    write_ply(ctx.out / HEATMAP_PLY, fitted.V, fitted.F, colors)
    if not render_heatmap(fitted.V, fitted.F, colors, ctx.out / HEATMAP_PNG, cfg.heatmap_vmax_mm):
        ctx.log.info("fit: no renderer available; wrote only %s", HEATMAP_PLY)
    return figures


def load(stage_dir: Path):
    """The fitted :class:`~workbench.generic.model.GenericModel` of a finished fit stage."""
    from workbench.generic.model import load_model

    return load_model(Path(stage_dir) / MODEL_CARD)


def load_fit(stage_dir: Path) -> dict:
    """The ``fit.json`` record (similarity, RBF settings, per-landmark residuals)."""
    return json.loads((Path(stage_dir) / FIT_JSON).read_text(encoding="utf-8"))
