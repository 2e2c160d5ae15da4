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
``similarity_surface_err_mm_head`` (similarity alone), ``inner_face_vertices``; with
``silhouette_rounds > 0`` ``silhouette_targets`` (targets per round); with ``use_weights`` or
``robust`` (also in ``fit.json``) ``sigma_detection`` (the landmarks stage's detection sigmas
were added to the triangulation sigmas), ``weights`` {name: final weight, 0 = dropped} and,
with ``robust``, ``robust.{dropped, z, loo_mm, residual_mm}`` (:mod:`workbench.fit.robust`).

Choices: the similarity (Umeyama) is fitted first and reported as the baseline; the RBF kernel
defaults to ``phi(r) = -r``; ``smoothing: auto`` picks lambda by leave-one-out; ``use_weights``
turns the landmark sigmas into weights ``(median sigma / sigma_i)^2``, the sigma being the
triangulation's, combined with the landmarks stage's detection sigma when the landmarks were
detected (``sqrt(sigma_tri^2 + sigma_det^2)``, read in :func:`_load_points` only); ``robust``
drops landmarks that fail a leave-one-out test (:mod:`workbench.fit.robust`); the inner face is
the skin vertices of the generic model within ``inner_radius_mm`` of an iBUG-68 landmark;
interior card regions (:data:`workbench.generic.skin.INTERIOR_REGIONS`) are never measured.  ``silhouette_rounds``
(off by default: the paper fits landmarks only) adds targets from the head masks
(:mod:`workbench.fit.silhouette_fit`): the masks stage's when the run has one, else the rig's.

``contour_landmarks: exclude`` leaves the jaw line (iBUG 0-16, :data:`CONTOUR_LANDMARKS`) out of
the fitted set.  A detector puts those points on the face's occluding contour, the outline as
seen from that camera: each view marks a different surface point, so their triangulation is no
3D correspondence (it lands several times farther from the true surface than the other
groups).  Hand-marked or ground-truth jaw points are real surface points: the default
``keep`` fits them.  With the contour excluded, ``silhouette_rounds`` constrains the outline;
excluding without silhouette rounds leaves the lower face unconstrained, so exclude the contour
only together with silhouette rounds (as pipelines/detect.yaml does).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Literal

import numpy as np
import open3d as o3d
from pydantic import Field

from workbench.core.errors import FieldError
from workbench.core.figures import json_figures, summary
from workbench.core.rayscene import RayScene
from workbench.core.similarity import Similarity
from workbench.errors import InputError
from workbench.fit.heatmap import heatmap_views
from workbench.fit.model_fit import LandmarkFit, RBFOptions, combined_sigma, fit_model
from workbench.fit.robust import RobustOptions
from workbench.fit.silhouette_fit import SilhouetteRounds, refine_with_silhouettes
from workbench.fit.surface_error import error_report, error_scale
from workbench.generic.model import load_model, save_model
from workbench.generic.skin import inner_face, skin_mask
from workbench.io.images import write_png
from workbench.io.jsonfile import write_json
from workbench.io.mesh import read_mesh, write_ply
from workbench.landmarks.scheme import GROUPS
from workbench.pipeline import StageConfig, StageContext

NAME = "fit"
NEEDS = ("triangulate",)
USES = ("landmarks", "calibrate", "masks")  # detection sigmas; cameras and masks for the silhouette rounds

MODEL_CARD = "model.yaml"
FIT_JSON = "fit.json"
HEATMAP_PLY = "error_heatmap.ply"
HEATMAP_PNG = "error_heatmap.png"

CONTOUR_LANDMARKS = GROUPS["jaw"]
"""iBUG 0-16: on the occluding contour when detected (view-dependent); ``contour_landmarks: exclude``."""

PRESETS = {
    "sparse20": ["0", "4", "8", "12", "16", "19", "24", "27", "30", "31", "33", "35",
                 "36", "39", "42", "45", "48", "51", "54", "57"],
}
"""Named landmark subsets. ``sparse20``: 20 iBUG points spread over jaw, brows, eyes, nose and
mouth, no ears: a deliberately loose fit whose outline misses the head's silhouette (the
texture stage's silhouette warp is tested on it)."""


class Config(StageConfig):
    rbf: RBFOptions = Field(default_factory=RBFOptions, description="the RBF of the landmark fit (workbench.fit.model_fit.RBFOptions)")
    use_weights: bool = Field(False, description="weight landmarks by 1/sigma^2, sigma = triangulation (+ detection, when detected) uncertainty (similarity and smoothing)")
    robust: bool = Field(False, description="drop landmarks the others contradict (leave-one-out test, workbench.fit.robust); dropped names and final weights go to metrics")
    robust_test: RobustOptions = Field(default_factory=RobustOptions, description="robust: the gates of the leave-one-out test (workbench.fit.robust.RobustOptions)")
    landmarks: list[str] | Literal[tuple(PRESETS)] | None = Field(  # type: ignore[valid-type]
        None, description="landmark names to fit, or a preset name (sparse20); default: every name in both the model and the data")
    contour_landmarks: Literal["keep", "exclude"] = Field(
        "keep", description="exclude = leave the jaw line (iBUG 0-16) out of the fit: detected, those points are view-dependent occluding-contour points, not 3D correspondences")
    inner_radius_mm: float = Field(25.0, gt=0, description="inner face = generic vertices within this distance of a face landmark, mm")
    heatmap_vmax_mm: float | None = Field(None, gt=0, description="error at the top of the heat map's colour scale, mm (default: the 95th percentile of the errors)")
    heatmap_png: bool = Field(True, description="also render the heat map (front and both sides) as error_heatmap.png")
    silhouette_rounds: int = Field(0, ge=0, le=10, description="rounds of silhouette targets from the head masks added to the landmarks (0 = landmarks only, the paper's fit)")
    silhouette_smoothing: float = Field(10.0, gt=0, description="smoothing lambda of the silhouette targets (landmarks stay interpolated)")
    silhouette_max_px: float = Field(40.0, gt=0, description="largest distance from a rim vertex's projection to the mask outline that is used, px")


def _load_points(ctx: StageContext) -> tuple[dict[str, np.ndarray], dict[str, float], bool]:
    """The landmarks to fit, through the upstream stages' readers.

    Returns name -> (3,) mm (triangulate), name -> total sigma mm
    (:func:`~workbench.fit.model_fit.combined_sigma` of the triangulation sigma and, when the
    landmarks stage detected them, its detection sigma), and whether detection sigmas were used.
    """
    pts = ctx.input("triangulate")
    s_det = None
    lv = ctx.input("landmarks")
    if lv is not None:
        if lv.sigma_mm is not None:
            by_name = dict(zip(lv.names, lv.sigma_mm))
            s_det = np.array([by_name.get(n, np.nan) for n in pts.names])
    s_tot = combined_sigma(pts.sigma_mm, s_det)
    ok = np.all(np.isfinite(pts.X), axis=1)
    points = {n: x for n, x, k in zip(pts.names, pts.X, ok) if k}
    sigma = {n: float(s) for n, s, k in zip(pts.names, s_tot, ok) if k and np.isfinite(s)}
    return points, sigma, s_det is not None


def ground_truth_mesh(ctx: StageContext) -> Path | None:
    """The rig's true surface (``ground_truth/subject.ply``), or None."""
    gt = ctx.rig.doc.ground_truth
    if gt is None:
        return None
    path = ctx.rig.resolve(gt) / "subject.ply"
    return path if path.is_file() else None


SIGNIFICANT = 9
"""Significant digits of the numbers the stage writes: last-bit BLAS differences (thread count)
do not reach the files, so outputs stay byte-identical across machines of the same build."""


def _finite(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def _landmark_residuals(fit: LandmarkFit, lm_fit: LandmarkFit) -> np.ndarray:
    """(n,) |f(p_i) - q_i| over the landmarks (not the silhouette targets), mm."""
    return np.linalg.norm(fit(lm_fit.source) - lm_fit.target, axis=1)


def _masks(ctx: StageContext):
    """The calibrated capture cameras and their head masks (every capture camera needs one): the
    masks stage's when the run has one (``masks: {source: detect}``), else the rig's files."""
    cams, by_name = ctx.cameras(), ctx.masks()
    masks = []
    for i, cam in enumerate(cams):
        mask = by_name.get(cam.name)
        if mask is None:
            raise InputError(ctx.rig.path, f"cameras[{i}].mask", "silhouette_rounds > 0 needs a head mask for every capture camera")
        masks.append(mask)
    return cams, masks


def _fit_json(fit: LandmarkFit, lm_fit: LandmarkFit, weights_used: bool, silhouette: dict | None) -> dict:
    r, rs = _landmark_residuals(fit, lm_fit), lm_fit.similarity_residuals()
    return {
        "similarity": {"scale": lm_fit.similarity.scale, "R": lm_fit.similarity.R, "t": lm_fit.similarity.t},
        "rbf": {"kernel": fit.rbf.kernel, "epsilon": fit.rbf.epsilon, "smoothing": fit.rbf.smoothing,
                "weights": weights_used, "solver": fit.rbf.solver, "cond": _finite(fit.rbf.cond),
                "cond_saddle": _finite(fit.rbf.cond_saddle)},
        "landmarks": {k: {"target": lm_fit.target[i], "residual_mm": float(r[i]),
                          "similarity_residual_mm": float(rs[i])} for i, k in enumerate(lm_fit.names)},
        "silhouette": silhouette,
    }


def _robust_figures(lm_fit: LandmarkFit, detected: bool, generic, points: dict[str, np.ndarray]) -> dict:
    """``weights`` {name: final weight, 0 = dropped}, ``sigma_detection`` (detection sigmas used),
    ``robust`` {dropped, z, loo_mm, residual_mm (of each dropped landmark to the final fit)}."""
    w = lm_fit.weights if lm_fit.weights is not None else np.ones(len(lm_fit.names))
    weights = dict(zip(lm_fit.names, (float(x) for x in w)))
    out = {"sigma_detection": detected}
    rep = lm_fit.robust
    if rep is not None:
        weights |= {n: 0.0 for n in rep.dropped}
        p = generic.V[[generic.landmarks[n] for n in rep.dropped]].reshape(-1, 3)
        q = np.array([points[n] for n in rep.dropped]).reshape(-1, 3)
        out["robust"] = {"dropped": list(rep.dropped), "z": list(rep.z), "loo_mm": list(rep.loo_mm),
                         "residual_mm": np.linalg.norm(lm_fit(p) - q, axis=1).tolist()}
    out["weights"] = weights
    return out


def surface_errors(generic, V: np.ndarray, similarity: Similarity, true_mesh: Path, radius_mm: float) -> tuple[np.ndarray, dict]:
    """Surface errors of the fitted vertices ``V`` (#V, 3) mm and of the similarity alone against the true mesh.

    Returns (per-vertex error of ``V``, mm, NaN outside the sets; figures for metrics.json).
    """
    Vt, Ft = read_mesh(true_mesh)
    scene = RayScene(Vt, Ft)
    skin = skin_mask(generic)
    inner = inner_face(generic, radius_mm)  # on the generic model: the same set whatever the fit
    masks = {"inner": inner, "head": skin}
    d_rbf, rbf = error_report(V, scene, masks)
    _, sim = error_report(similarity(generic.V), scene, masks)
    return d_rbf, {
        "surface_err_mm": rbf["inner"], "surface_err_mm_head": rbf["head"],
        "similarity_surface_err_mm": sim["inner"], "similarity_surface_err_mm_head": sim["head"],
        "inner_face_vertices": int(inner.sum()),
    }


def _subset(cfg: Config, available: list[str] | None = None) -> list[str] | None:
    """The landmark names to fit: ``cfg.landmarks`` (a preset or a list; None = ``available``,
    every name in both the model and the data), without :data:`CONTOUR_LANDMARKS` under
    ``contour_landmarks: exclude``.  None = every shared name."""
    subset = PRESETS[cfg.landmarks] if isinstance(cfg.landmarks, str) else cfg.landmarks
    if cfg.contour_landmarks == "exclude":
        subset = subset if subset is not None else available
        if subset is not None:
            subset = [k for k in subset if k not in CONTOUR_LANDMARKS]
    return subset


def check(ctx: StageContext, cfg: Config) -> None:
    """Up-front validation: the generic card loads and knows every requested landmark."""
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
    points, sigma, detected = _load_points(ctx)
    generic = load_model(ctx.generic_card)
    subset = _subset(cfg, [k for k in generic.landmarks if k in points])
    if cfg.use_weights:
        names = subset or [k for k in generic.landmarks if k in points]
        missing = [k for k in names if k in points and k not in sigma]
        if missing:
            raise InputError(ctx.inputs["triangulate"] / "points3d.json", missing[0], "use_weights needs sigma_mm for every landmark")
    try:
        fitted, fit = fit_model(generic, points, subset, sigma if cfg.use_weights else None,
                                cfg.rbf, cfg.robust_test if cfg.robust else None)
    except (ValueError, InputError) as e:  # degenerate correspondences: name the file the user can change
        # FieldError (correspondences, RBF) names its parameter; the similarity (umeyama) raises
        # a plain ValueError, or an InputError naming no file of ours: both are about the points.
        field, message = (e.field, e.message) if isinstance(e, (FieldError, InputError)) else ("points", str(e))
        if subset is not None:
            source = getattr(getattr(ctx, "pipeline", None), "source", "pipeline")
            raise InputError(source, "fit.landmarks", f"{field}: {message}") from None
        raise InputError(ctx.inputs["triangulate"] / "points3d.json", field, message) from None
    lm_fit, silhouette = fit, None
    if cfg.silhouette_rounds:
        cams, masks = _masks(ctx)
        rounds = SilhouetteRounds(cfg.silhouette_rounds, cfg.silhouette_smoothing, cfg.silhouette_max_px)
        fitted, fit, silhouette = refine_with_silhouettes(generic, lm_fit, cams, masks, rounds, ctx.progress)
    if fit.rbf.ill_conditioned:
        ctx.log.warning("fit: ill-conditioned RBF system (cond %.3g, saddle %.3g); consider smoothing > 0",
                        fit.rbf.cond, fit.rbf.cond_saddle)
    save_model(fitted, ctx.out / MODEL_CARD)
    doc = _fit_json(fit, lm_fit, cfg.use_weights, silhouette)
    if cfg.use_weights or cfg.robust:
        doc |= _robust_figures(lm_fit, detected and cfg.use_weights, generic, points)
    write_json(ctx.out / FIT_JSON, json_figures(doc, SIGNIFICANT))
    figures = {
        "n_landmarks": len(lm_fit.names), "kernel": fit.rbf.kernel, "epsilon": fit.rbf.epsilon,
        "smoothing": lm_fit.rbf.smoothing, "solver": fit.rbf.solver, "cond": fit.rbf.cond,
        "cond_saddle": fit.rbf.cond_saddle, "ill_conditioned": fit.rbf.ill_conditioned,
        "similarity_scale": lm_fit.similarity.scale,
        "landmark_residual_mm": {"rbf": summary(_landmark_residuals(fit, lm_fit)),
                                 "similarity": summary(lm_fit.similarity_residuals())},
    }
    if cfg.use_weights or cfg.robust:
        figures |= _robust_figures(lm_fit, detected and cfg.use_weights, generic, points)
    if silhouette is not None:
        figures["silhouette_targets"] = [r["targets"] for r in silhouette["rounds"]]
    return json_figures(figures, SIGNIFICANT)


def evaluate(ctx: StageContext, cfg: Config) -> dict:
    """Scores of the fit in ``ctx.out`` against the rig's true surface: the inner-face and whole-head
    surface errors of the written card and of the similarity alone (``fit.json``), and the error
    heat map (``error_heatmap.ply``, ``error_heatmap.png``). Nothing when the rig has no true surface.

    The written card is what the later stages use, so its float32 positions are what is scored.
    """
    true_mesh = ground_truth_mesh(ctx)
    if true_mesh is None:
        ctx.log.info("fit: the rig has no ground-truth surface; surface errors not measured")
        return {}
    generic, fitted = load_model(ctx.generic_card), load(ctx.out)
    sim = load_fit(ctx.out)["similarity"]
    similarity = Similarity(float(sim["scale"]), np.asarray(sim["R"], dtype=np.float64), np.asarray(sim["t"], dtype=np.float64))
    d, figures = surface_errors(generic, fitted.V, similarity, true_mesh, cfg.inner_radius_mm)
    scale = error_scale(d, cfg.heatmap_vmax_mm)
    write_ply(ctx.out / HEATMAP_PLY, fitted.V, fitted.F, scale.colours(d))
    if cfg.heatmap_png:
        write_png(ctx.out / HEATMAP_PNG, heatmap_views(fitted.V, fitted.F, d, scale))
    return json_figures(figures, SIGNIFICANT)


def load(stage_dir: Path):
    """The fitted :class:`~workbench.generic.model.GenericModel` of a finished fit stage."""
    return load_model(Path(stage_dir) / MODEL_CARD)


def load_fit(stage_dir: Path) -> dict:
    """The ``fit.json`` record (similarity, RBF settings, per-landmark residuals)."""
    return json.loads((Path(stage_dir) / FIT_JSON).read_text(encoding="utf-8"))


def load_heatmap(stage_dir: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """The error heat map ``(V (#V, 3) mm, F (#F, 3), colors (#V, 3) uint8)``, or None when the
    rig had no ground truth (no ``error_heatmap.ply``)."""
    path = Path(stage_dir) / HEATMAP_PLY
    if not path.is_file():
        return None

    m = o3d.io.read_triangle_mesh(str(path))
    colors = np.clip(np.rint(np.asarray(m.vertex_colors) * 255.0), 0, 255).astype(np.uint8)
    return np.asarray(m.vertices, dtype=np.float64), np.asarray(m.triangles, dtype=np.int32), colors
