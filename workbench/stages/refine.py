"""Stage ``refine``: the fitted card's skin moved until the capture views agree (dense refinement).

Reads the fit stage's card, the capture cameras (the calibrate stage's when the run has one) and
images, and the head masks when there are any (the masks stage's, else the rig's files); runs
:func:`workbench.refine.card.refine_model` (docs/method.md#dense-refinement: one offset per skin
vertex along its fitted normal from patch NCC between the views, coarse to fine, a bilaplacian
prior, the landmark vertices as soft anchors, the other card parts moved by the smooth extension
of the skin's displacement, no triangle flipped). With ``silhouette_weight > 0`` the fit's
silhouette targets (:func:`workbench.fit.silhouette_fit.silhouette_targets`, the one
implementation) join the data term every round.

Outputs: ``model.yaml`` (+ mesh, arrays: a valid card with the fit's topology; the later stages
use it in place of the fit's), ``refine.json`` (per round: level, range, vertices seen and
matched, median NCC, energies; the per-round times go to the log, the stage's to ``wall_s``, so
the files of two runs are byte-identical), ``confidence.npz`` (per vertex ``confidence``,
``ncc``, ``views``, ``offset_mm``) and ``confidence.png`` (the confidence as a heat map, front
and both sides). With ground truth (:func:`evaluate`): ``surface_err_mm`` (inner face, the fit's
definition), ``surface_err_mm_head`` (skin), ``surface_err_mm_seen`` (skin seen by at least 2
capture cameras), each beside the fit's figure for the same vertices (``fit_*``), and the
displacement heat map ``error_heatmap.png``.

Metrics (``refine.``): ``rounds``, ``seen_vertices``, ``matched_vertices``, ``median_ncc``,
``max_offset_mm``, ``flipped`` (0); with ground truth the figures above.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
from pydantic import Field

from workbench.core.errors import FieldError
from workbench.core.figures import json_figures
from workbench.core.rayscene import RayScene
from workbench.errors import InputError
from workbench.fit.heatmap import heatmap_views
from workbench.fit.silhouette_fit import silhouette_candidates, silhouette_targets
from workbench.fit.surface_error import error_report, error_scale
from workbench.generic.model import GenericModel, load_model, save_model
from workbench.generic.skin import inner_face, skin_mask
from workbench.io.images import read_image, write_png
from workbench.io.jsonfile import write_json
from workbench.io.mesh import read_mesh
from workbench.render.legend import ColourScale
from workbench.pipeline import StageConfig, StageContext
from workbench.stages import fit
from workbench.refine.card import refine_model
from workbench.refine.surface import OffsetTargets, RefineOptions, search_directions, targets_along_normals
from workbench.refine.views import make_views

NAME = "refine"
NEEDS = ("fit",)
USES = ("calibrate", "masks")  # the calibrated cameras; the head masks (else the rig's mask files)

MODEL_CARD = "model.yaml"
REFINE_JSON = "refine.json"
CONFIDENCE_NPZ = "confidence.npz"
CONFIDENCE_PNG = "confidence.png"
CONFIDENCE_SCALE = ColourScale("match confidence", 1.0, cmap="RdYlGn", note="0: no match, 1: every view agrees")
"""The colour scale of ``confidence.png``."""
HEATMAP_PNG = "error_heatmap.png"
SIGNIFICANT = 9
"""Significant digits of the figures (as the fit stage's)."""


class Config(StageConfig):
    options: RefineOptions = Field(default_factory=RefineOptions, description="the refinement (workbench.refine.surface.RefineOptions)")
    levels: int = Field(3, ge=1, le=6, description="image pyramid levels (the schedule's coarsest level must be below this)")
    use_masks: bool = Field(True, description="match only inside the head masks when the run has them")
    silhouette_weight: float = Field(0.0, ge=0, description="weight of the fit's silhouette targets in each round's data term (0 = off)")
    inner_radius_mm: float = Field(25.0, gt=0, description="inner face = generic vertices within this distance of a face landmark, mm (as fit's)")
    heatmap_vmax_mm: float | None = Field(None, gt=0, description="error at the top of the heat map's colour scale, mm (default: the 95th percentile of the errors)")


def head(ctx: StageContext) -> GenericModel:
    """The head the later stages use: the refined card when the run has a refine stage, else the fitted one."""
    refined = ctx.input(NAME)
    return refined if refined is not None else ctx.input("fit")


def check(ctx: StageContext, cfg: Config) -> None:
    """Up-front validation: two or more capture cameras with images, a schedule the pyramid holds."""
    entries = [(i, e) for i, e in enumerate(ctx.rig.doc.cameras) if e.role == "capture"]
    missing = [(i, e) for i, e in entries if e.image is None]
    if missing:
        i, e = missing[0]
        raise InputError(ctx.rig.path, f"cameras[{i}].image", f"camera {e.name!r} names no image: the refinement matches the capture images")
    if len(entries) < 2:
        raise InputError(ctx.rig.path, "cameras", f"the refinement needs at least 2 capture cameras with images, found {len(entries)}")
    deepest = max(s.level for s in cfg.options.schedule)
    if deepest >= cfg.levels:
        source = getattr(ctx.pipeline, "source", "pipeline")
        raise InputError(source, "refine.levels", f"the schedule searches at pyramid level {deepest}; levels must be at least {deepest + 1}")


def _views(ctx: StageContext, cfg: Config):
    cams = ctx.cameras()
    index = {e.name: i for i, e in enumerate(ctx.rig.doc.cameras)}
    images = [read_image(ctx.rig.resolve(ctx.rig.entry(c.name).image), (c.width, c.height), f"cameras[{index[c.name]}].image") for c in cams]
    masks = None
    if cfg.use_masks:
        by_name = ctx.masks()
        masks = [by_name.get(c.name) for c in cams]
        masks = None if all(m is None for m in masks) else masks
    try:
        return cams, make_views(cams, images, masks, cfg.levels), masks
    except FieldError as e:  # images[k] / masks[k] name the k-th camera: its rig entry's image / mask
        m = re.fullmatch(r"(image|mask)s\[(\d+)\]", e.field)
        field = f"cameras[{index[cams[int(m[2])].name]}].{m[1]}" if m else "cameras"
        raise InputError(ctx.rig.path, field, e.message) from None


def _silhouettes(model: GenericModel, cams, masks, weight: float):
    """Per round, the fit's silhouette targets as offset targets along the fitted normals (or None)."""
    if weight <= 0 or masks is None or any(m is None for m in masks):
        return None
    allowed = silhouette_candidates(model)
    N0 = search_directions(model.V, model.F, skin_mask(model))

    def extra(X: np.ndarray) -> OffsetTargets:
        st = silhouette_targets(X, model.F, allowed, cams, masks)
        return targets_along_normals(model.V, N0, st.vertices, st.targets, weight)

    return extra


def run(ctx: StageContext, cfg: Config) -> dict:
    model = ctx.input("fit")
    cams, views, masks = _views(ctx, cfg)
    try:
        moved, r = refine_model(model, views, cfg.options, _silhouettes(model, cams, masks, cfg.silhouette_weight), ctx.progress)
    except FieldError as e:
        raise InputError(ctx.rig.path, "cameras", f"{e.field}: {e.message}") from None
    save_model(moved, ctx.out / MODEL_CARD)
    write_json(ctx.out / REFINE_JSON, json_figures(_without_times(r.info), SIGNIFICANT))
    for k, row in enumerate(r.info["rounds"]):
        ctx.log.debug("refine: round %d (level %d): %s", k + 1, row.get("level", -1),
                     ", ".join(f"{name} {t:.2f} s" for name, t in row.get("seconds", {}).items()))
    np.savez(ctx.out / CONFIDENCE_NPZ, confidence=r.confidence.astype(np.float32), ncc=r.ncc.astype(np.float32),
             views=r.views.astype(np.int8), offset_mm=r.offset.astype(np.float32))
    write_png(ctx.out / CONFIDENCE_PNG, heatmap_views(moved.V, moved.F, r.confidence, CONFIDENCE_SCALE))
    last = r.info["rounds"][-1]
    ctx.log.info("refine: %d of %d skin vertices seen by 2+ cameras, %d matched, %.1f s",
                 last["seen_2plus"], r.info["skin"], last["matched"], r.info["seconds"])
    return json_figures({
        "rounds": len(r.info["rounds"]), "seen_vertices": last["seen_2plus"], "matched_vertices": last["matched"],
        "median_ncc": last["median_ncc"], "max_offset_mm": float(np.abs(r.offset).max()), "flipped": r.info["flipped"],
    }, SIGNIFICANT)


def _without_times(x):
    """``x`` without its ``seconds`` entries: files stay byte-identical between runs (the times go to the log and ``wall_s``)."""
    if isinstance(x, dict):
        return {k: _without_times(v) for k, v in x.items() if k != "seconds"}
    if isinstance(x, list):
        return [_without_times(v) for v in x]
    return x


def evaluate(ctx: StageContext, cfg: Config) -> dict:
    """Surface errors of the refined card (``ctx.out``) and of the fit's, against the true surface."""
    true_mesh = fit.ground_truth_mesh(ctx)
    if true_mesh is None:
        return {}
    generic, refined, fitted = load_model(ctx.generic_card), load(ctx.out), ctx.input("fit")
    seen = np.load(ctx.out / CONFIDENCE_NPZ)["views"] >= 2
    skin = skin_mask(generic)
    sets = {"inner": inner_face(generic, cfg.inner_radius_mm), "head": skin, "seen": skin & seen}
    scene = RayScene(*read_mesh(true_mesh))
    d, ours = error_report(refined.V, scene, sets)
    _, theirs = error_report(fitted.V, scene, sets)
    write_png(ctx.out / HEATMAP_PNG, heatmap_views(refined.V, refined.F, d, error_scale(d, cfg.heatmap_vmax_mm)))
    return json_figures({
        "surface_err_mm": ours["inner"], "surface_err_mm_head": ours["head"], "surface_err_mm_seen": ours["seen"],
        "fit_surface_err_mm": theirs["inner"], "fit_surface_err_mm_head": theirs["head"], "fit_surface_err_mm_seen": theirs["seen"],
        "seen_vertices": int(sets["seen"].sum()),
    }, SIGNIFICANT)


def load(stage_dir: Path) -> GenericModel:
    """The refined :class:`~workbench.generic.model.GenericModel` of a finished refine stage."""
    return load_model(Path(stage_dir) / MODEL_CARD)
