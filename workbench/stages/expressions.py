"""expressions: pose the fitted head with Waters muscles, the jaw and the mass-spring skin (paper Sec. 3; docs/method.md#linear-muscle).

Reads the fit stage's model card (``fit/model.yaml``: the fitted mesh with the card's muscles,
jaw and regions moved by the fit) and, when the pipeline ran a texture stage before this one,
its texture. Writes::

    meshes/<preset>.obj   the posed mesh with the model's UVs (``expression.mtl`` -> the texture)
    meshes/<preset>.ply   the same, binary PLY
    contact_sheet.png     every preset rendered from the front (textured when a texture exists)
    expressions.json      per preset: jaw angle, activations and contraction K per muscle,
                          relaxation steps / convergence, inverted triangles, lip-corner strain
    animation.json        only with ``timeline``: frame times and per-preset blend weights

Figures (metrics.json ``expressions.*``): ``lip_corner_strain`` (max and p95 of the edge strain
around the mouth corners at ``strain_jaw_deg`` of jaw opening, with and without the springs, and
the fraction of p95 the springs remove), ``inverted_triangles`` per preset and their max,
``relaxation`` (converged and steps per preset, all converged), the time step bound, and
``jaw_folds_by_deg``: the triangles the model's jaw rotation alone turns over at 5/10/15/20
degrees (a check on the model card's jaw weights, before any muscle or spring).

Fold-free by construction (``pose.py``): the muscle field is guarded on the jaw-turned skin (the
combined shape; the jaw rotation itself is never scaled), every relaxation step is kept
fold-free (``fold_free_steps``) and the corner-tapered relaxation is guarded once more;
``inverted_triangles`` checks the result.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field

from workbench.config import StageConfig, path_field
from workbench.errors import InputError
from workbench.expression.jaw import jaw_fold_counts
from workbench.expression.measure import lid_gaps, lip_protrusion
from workbench.expression.pose import ExpressionRig, SpringSettings, inverted_triangles
from workbench.expression.presets import Expression, animate, load_presets
from workbench.io.images import write_png
from workbench.io.mesh import read_obj, write_mtl, write_obj, write_ply
from workbench.io.jsonfile import write_json
from workbench.pipeline import StageContext

NAME = "expressions"
NEEDS = ("fit",)
MESHES, SHEET, INFO, ANIMATION, MTL = "meshes", "contact_sheet.png", "expressions.json", "animation.json", "expression.mtl"


class Config(StageConfig):
    presets_file: str | None = path_field("presets YAML replacing the shipped ones (workbench/expression/presets.yaml)")
    presets: list[str] | None = Field(None, description="presets to pose and write (default: all in the file)")
    form: Literal["waters", "paper"] = Field("waters", description="linear muscle: Waters' unit direction (K in mm) or the paper's unnormalised V1 - P")
    sphincter_depth_mm: float | None = Field(None, gt=0, description="how far off its plane a sphincter reaches, mm (default: its smaller semi-axis)")
    excluded_regions: list[str] = Field(["eyeballs"], description="model regions the muscles never move")
    springs: bool = Field(True, description="relax the skin with the mass-spring network after muscles and jaw")
    stiffness: float = Field(10.0, gt=0, description="spring stiffness c, N/m")
    mass: float = Field(1e-3, gt=0, description="mass per vertex m, kg")
    damping: float = Field(0.02, ge=0, description="damping gamma, kg/s")
    dt: float | None = Field(None, gt=0, description="Euler time step, s (default: dt_safety x the stability bound)")
    dt_safety: float = Field(0.9, gt=0, le=1, description="fraction of the stability bound used")
    on_unstable_dt: Literal["error", "clamp"] = Field("error", description="a dt beyond the stability bound is an error, or clamped with a warning")
    ke_tol: float = Field(2e-6, gt=0, description="stop when the mean kinetic energy per free vertex is below this, kg mm^2/s^2")
    max_steps: int = Field(4000, ge=1, description="step limit of one relaxation")
    tension_only: bool = Field(True, description="compressed springs are slack (no crumpling); false = Eq. (13) as printed")
    fold_guard: bool = Field(True, description="scale the muscle field and the relaxation down locally where they would turn a triangle over")
    pinned_regions: list[str] = Field(["skull", "eyeballs"], description="regions held in the relaxation")
    pin_jaw_weight: float = Field(1.0, ge=0, le=1, description="vertices with a jaw weight >= this are held (carried rigidly by the jaw)")
    pin_muscle_driven: bool = Field(True, description="hold the vertices a muscle moved")
    free_radius_mm: float = Field(25.0, gt=0, description="only vertices within this of an over-stretched spring relax, mm")
    free_strain: float = Field(0.02, ge=0, description="a spring stretched by more than this fraction loads the relaxation")
    corner_reach_mm: tuple[float, float] | None = Field((10.0, 25.0), description="the relaxation acts in full within r0 mm of the mouth corners, tapering to 0 at r1 mm (null: everywhere)")
    reach_margin_mm: float = Field(10.0, ge=0, description="vertices farther than r1 + this from both mouth corners are held in the relaxation, mm")
    fold_free_steps: bool = Field(True, description="keep every relaxation step fold-free (false: relax freely, then guard the result)")
    unwatched_regions: list[str] = Field(["mouth_cavity"], description="regions whose triangles the fold-free steps leave free to fold (the final fold guard mends them)")
    corner_radius_mm: float = Field(8.0, gt=0, description="lip-corner strain metric: edges within this of landmarks 48/54, mm")
    strain_jaw_deg: float = Field(20.0, gt=0, le=40, description="jaw opening of the lip-corner strain metric, degrees")
    sheet: bool = Field(True, description="render the contact sheet")
    sheet_px: int = Field(400, ge=64, le=2048, description="rendered width of one preset, px (height 7/6 of it)")
    timeline: list[tuple[float, str]] | None = Field(None, description="keyframes [[t_s, preset], ...] for animation.json")
    fps: float = Field(25.0, gt=0, description="animation frame rate")


def _settings(cfg: Config) -> SpringSettings:
    return SpringSettings(
        enabled=cfg.springs, stiffness=cfg.stiffness, mass=cfg.mass, damping=cfg.damping, dt=cfg.dt,
        safety=cfg.dt_safety, ke_tol=cfg.ke_tol, max_steps=cfg.max_steps, on_unstable=cfg.on_unstable_dt,
        pinned_regions=tuple(cfg.pinned_regions), pin_jaw_weight=cfg.pin_jaw_weight,
        pin_muscle_driven=cfg.pin_muscle_driven, free_radius_mm=cfg.free_radius_mm, free_strain=cfg.free_strain,
        tension_only=cfg.tension_only, fold_guard=cfg.fold_guard,
        corner_reach_mm=None if cfg.corner_reach_mm is None else tuple(cfg.corner_reach_mm),
        reach_margin_mm=cfg.reach_margin_mm, fold_free_steps=cfg.fold_free_steps,
        unwatched_regions=tuple(cfg.unwatched_regions),
    )


def _front_camera(V: np.ndarray, landmarks: dict, width: int):
    """A pinhole camera in front of the face (+z) framing the landmarks (the face), or the whole mesh."""
    from workbench.render.views import look_at_camera

    height = int(round(width * 7 / 6))
    pts = np.array([V[i] for i in landmarks.values()]) if landmarks else V
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre = 0.5 * (lo + hi)
    extent = max(hi[0] - lo[0], (hi[1] - lo[1]) * 6 / 7) * 1.25  # visible width at the face, mm
    dist = 6.0 * extent
    f = width * dist / extent
    front = np.array([centre[0], centre[1], V[:, 2].max()])
    return look_at_camera(front + [0.0, 0.0, dist], front, width, height, f, name="front")


def _texture(ctx: StageContext, model):
    """(texture image, UV, FUV, texture path) from an earlier texture stage, or Nones."""
    folder = ctx.inputs.get("texture")
    if folder is None or not Path(folder).is_dir():
        return None, None, None, None
    try:
        from workbench.stages import texture as texture_stage
    except ImportError:  # a texture folder without its stage module: render untextured
        ctx.log.warning("texture stage module not available: the contact sheet is untextured")
        return None, None, None, None
    tex = texture_stage.load(folder)
    _, F, UV, FUV = read_obj(tex.obj)
    if UV is None or F.shape != np.asarray(model.F).shape:
        return None, None, None, None
    return tex.texture, UV, FUV, Path(folder) / "texture.png"


def check(ctx: StageContext, cfg: Config) -> None:
    """Up-front validation: the presets file loads, every requested and keyframed preset exists,
    the generic card has the regions this stage pins and excludes, and a configured dt is stable."""
    from workbench.generic.model import load_model

    source = getattr(ctx.pipeline, "source", "pipeline")
    library = load_presets(cfg.presets_file)
    for field, names in (("presets", cfg.presets or []), ("timeline", [p for _, p in cfg.timeline or []])):
        unknown = [n for n in names if n not in library.presets]
        if unknown:
            raise InputError(source, f"expressions.{field}", f"unknown presets {unknown} (known: {', '.join(library.presets)})")
    if cfg.timeline and any(t1 <= t0 for (t0, _), (t1, _) in zip(cfg.timeline, cfg.timeline[1:])):
        raise InputError(source, "expressions.timeline", "keyframe times must increase strictly")
    generic = load_model(ctx.generic_card)
    for field, regions in (("excluded_regions", cfg.excluded_regions), ("pinned_regions", cfg.pinned_regions),
                            ("unwatched_regions", cfg.unwatched_regions)):
        missing = [r for r in regions if r not in generic.regions]
        if missing:
            raise InputError(source, f"expressions.{field}", f"regions {missing} are not in the generic model {ctx.generic_card}")
    if cfg.springs and cfg.dt is not None and cfg.on_unstable_dt == "error":
        from workbench.expression.springs import max_stable_dt, spring_edges

        bound = max_stable_dt(spring_edges(generic.F), len(generic.V), cfg.stiffness, cfg.mass, cfg.damping)
        if cfg.dt >= bound:
            raise InputError(source, "expressions.dt", f"{cfg.dt:g} s is beyond the explicit Euler stability bound "
                             f"{bound:.4g} s for stiffness {cfg.stiffness:g}, mass {cfg.mass:g}, damping {cfg.damping:g}")


def run(ctx: StageContext, cfg: Config) -> dict:
    from workbench.stages import fit as fit_stage

    model = fit_stage.load(ctx.inputs["fit"])
    library = load_presets(cfg.presets_file)
    names = cfg.presets or list(library.presets)
    expressions = [library[n] for n in names]
    try:
        rig = ExpressionRig(model, library.gains, cfg.form, tuple(cfg.excluded_regions), cfg.sphincter_depth_mm,
                            _settings(cfg), cfg.corner_radius_mm)
    except KeyError as e:
        raise InputError(ctx.inputs["fit"], "regions", str(e.args[0])) from None
    if rig.corner_edges.size == 0:
        ctx.log.warning("the model has no mouth-corner landmarks 48/54: no lip-corner strain")
    texture, UV, FUV, tex_path = _texture(ctx, model)
    if UV is None and getattr(model, "UV", None) is not None:
        UV, FUV = model.UV, model.FUV

    (ctx.out / MESHES).mkdir()
    mtllib = None
    if tex_path is not None:
        write_mtl(ctx.out / MESHES / MTL, "expression", Path("..", "..", tex_path.parent.name, tex_path.name).as_posix())
        mtllib = MTL
    info, inverted, relaxation, images, missing = {}, {}, {}, [], set()
    lid_gap, protrusion = {}, {}
    cam = _front_camera(rig.V, model.landmarks, cfg.sheet_px) if cfg.sheet else None
    cache: dict = {}
    corner = _corner_strain(rig, cfg, cache)
    for expr in ctx.progress(expressions, total=len(expressions), description="expressions"):
        posed = _pose(rig, expr, cfg, cache)
        missing.update(posed.missing)
        X = posed.X
        write_obj(ctx.out / MESHES / f"{expr.name}.obj", X, rig.F, UV, FUV,
                  material="expression" if mtllib else None, mtllib=mtllib)
        write_ply(ctx.out / MESHES / f"{expr.name}.ply", X, rig.F)
        inverted[expr.name] = inverted_triangles(rig.V, X, rig.F)
        r = posed.relaxation
        relaxation[expr.name] = {"converged": True if r is None else bool(r.converged), "steps": 0 if r is None else r.steps}
        strain = rig.lip_corner_strain(X)
        if "eyeballs" in model.regions:
            gaps = lid_gaps(X, rig.F, model.regions["eyeballs"], model.landmarks, V_ref=rig.V)
            lid_gap[expr.name] = _round(max(gaps.values())) if gaps else None
        protrusion[expr.name] = lip_protrusion(rig.V, X, model.landmarks)
        acts, _ = _activations(rig, expr)
        info[expr.name] = {
            "jaw_deg": expr.jaw_deg, "activations": acts,
            "contractions": {k: round(v, 9) for k, v in rig_contractions(rig, expr).items()},
            "inverted_triangles": inverted[expr.name], **relaxation[expr.name],
            "lip_corner_strain_p95": _round(np.percentile(strain, 95)) if strain.size else None,
            "files": [f"{MESHES}/{expr.name}.obj", f"{MESHES}/{expr.name}.ply"],
        }
        if cam is not None:
            images.append(_render(X, rig.F, cam, texture, UV, FUV))
    if missing:
        ctx.log.warning("presets name muscles the model lacks: %s", ", ".join(sorted(missing)))
    if images:
        from workbench.render import contact_sheet

        write_png(ctx.out / SHEET, contact_sheet(images, names, cols=min(4, len(images)), tile=cfg.sheet_px))

    figures = {"form": cfg.form, "presets": len(names), "textured": texture is not None,
               "lip_corner_strain": corner,
               "inverted_triangles": inverted, "inverted_triangles_max": max(inverted.values()),
               "relaxation": {"all_converged": all(v["converged"] for v in relaxation.values()),
                              "steps_max": max(v["steps"] for v in relaxation.values()), "per_preset": relaxation},
               "jaw_folds_by_deg": jaw_fold_counts(rig.V, rig.F, model.jaw_weights, model.jaw_axis),
               "missing_muscles": sorted(missing),
               "lid_gap_mm": lid_gap, "lip_protrusion_mm": protrusion}
    if cfg.springs:
        from workbench.expression.springs import max_stable_dt

        bound = max_stable_dt(rig.E, len(rig.V), cfg.stiffness, cfg.mass, cfg.damping)
        figures["dt_bound_s"] = _round(bound)
    write_json(ctx.out / INFO, {"form": cfg.form, "gains": vars(library.gains) | {"muscle": dict(library.gains.muscle), "bulge": dict(library.gains.bulge)},
                                "presets": info})
    if cfg.timeline:
        write_json(ctx.out / ANIMATION, _animation(cfg, library, names))
    return figures


def _activations(rig: ExpressionRig, expr: Expression):
    from workbench.expression.presets import activations_for

    return activations_for(expr, [m.name for m in rig.model.muscles])


def rig_contractions(rig: ExpressionRig, expr: Expression) -> dict[str, float]:
    from workbench.expression.presets import contractions

    acts, _ = _activations(rig, expr)
    return contractions(acts, rig.model.muscles, rig.gains, rig.form)


def _pose(rig: ExpressionRig, expr: Expression, cfg: Config, cache: dict):
    """Pose an expression, reusing an identical pose (same activations and jaw) posed before."""
    key = (float(expr.jaw_deg), tuple(sorted((k, float(v)) for k, v in expr.muscles.items() if v)))
    if key not in cache:
        try:
            cache[key] = rig.pose(expr)
        except ValueError as e:  # a configured dt beyond the stability bound
            raise InputError("<pipeline>", "expressions.dt", str(e)) from None
    return cache[key]


def _corner_strain(rig: ExpressionRig, cfg: Config, cache: dict) -> dict:
    if rig.corner_edges.size == 0:
        return {}
    jaw = Expression(f"jaw_{cfg.strain_jaw_deg:g}", {}, cfg.strain_jaw_deg)
    without = rig.lip_corner_strain(rig.pose(jaw, springs=False).X)
    out = {"jaw_deg": cfg.strain_jaw_deg, "edges": int(rig.corner_edges.size),
           "no_springs": {"max": _round(without.max()), "p95": _round(np.percentile(without, 95))}}
    if cfg.springs:
        posed = _pose(rig, jaw, cfg, cache)
        with_ = rig.lip_corner_strain(posed.X)
        p95 = np.percentile(with_, 95)
        out["springs"] = {"max": _round(with_.max()), "p95": _round(p95)}
        base = np.percentile(without, 95)
        out["p95_cut"] = _round(1.0 - p95 / base) if base > 0 else 0.0
        r = posed.relaxation
        out["relaxation"] = {"converged": True if r is None else bool(r.converged), "steps": 0 if r is None else r.steps}
    return out


def _animation(cfg: Config, library, names: list[str]) -> dict:
    """Frame times and per-preset blend weights (what glTF morph-target weights are)."""
    for _, p in cfg.timeline:
        library[p]  # unknown preset -> InputError
    frames = animate([(t, p) for t, p in cfg.timeline], cfg.fps, library)
    weights: dict[str, list[float]] = {n: [] for n in names}
    key_t = [t for t, _ in cfg.timeline]
    key_p = [p for _, p in cfg.timeline]
    from workbench.expression.presets import smoothstep

    for t, _ in frames:
        w = dict.fromkeys(names, 0.0)
        seg = max(0, min(len(key_t) - 2, int(np.searchsorted(key_t, t, side="right")) - 1))
        if len(key_t) == 1:
            w[key_p[0]] = 1.0
        else:
            u = smoothstep((t - key_t[seg]) / (key_t[seg + 1] - key_t[seg]))
            w[key_p[seg]] = w.get(key_p[seg], 0.0) + (1 - u)
            w[key_p[seg + 1]] = w.get(key_p[seg + 1], 0.0) + u
        for n in names:
            weights[n].append(round(w.get(n, 0.0), 6))
    return {"fps": cfg.fps, "times": [round(t, 6) for t, _ in frames], "weights": weights,
            "note": "weights of the posed meshes/<preset> relative to neutral; muscle activations blend linearly"}


def _render(X, F, cam, texture, UV, FUV) -> np.ndarray:
    from workbench.render import render

    if texture is not None:
        return render(X, F, cam, texture=texture, UV=UV, FUV=FUV, supersample=1).rgb
    return render(X, F, cam, color=(0.80, 0.64, 0.54), supersample=1).rgb


def _round(x: float) -> float:
    return float(np.round(float(x), 6))


def load(stage_dir: Path) -> dict:
    """The stage's ``expressions.json`` (per preset: activations, K, figures, files) with absolute mesh paths."""
    stage_dir = Path(stage_dir)
    info = json.loads((stage_dir / INFO).read_text(encoding="utf-8"))
    for p in info["presets"].values():
        p["files"] = [str(stage_dir / f) for f in p["files"]]
    anim = stage_dir / ANIMATION
    if anim.is_file():
        info["animation"] = json.loads(anim.read_text(encoding="utf-8"))
    return info
