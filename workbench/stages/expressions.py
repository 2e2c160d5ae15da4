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
degrees (a check on the model card's jaw weights, before any muscle or spring) and
``jaw_weights_evened``, how many of those weights the rig evened out to pose without them
(``pose.fold_free_jaw``).

Fold-free by construction (``pose.py``): the muscle field is guarded on the jaw-turned skin (the
combined shape; the jaw rotation itself is never scaled), every relaxation step is kept
fold-free (``fold_free_steps``) and the corner-tapered relaxation is guarded once more;
``inverted_triangles`` checks the result.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from pydantic import Field

from workbench.config import StageConfig, path_field
from workbench.core.figures import round_figure
from workbench.errors import InputError
from workbench.expression.measure import lid_gaps, lip_protrusion
from workbench.expression.pose import ExpressionRig, RigOptions, inverted_triangles
from workbench.expression.presets import Expression, activations_for, animate, contractions, load_presets, smoothstep
from workbench.generic.jaw import jaw_fold_counts
from workbench.generic.model import load_model
from workbench.io.images import write_png
from workbench.io.jsonfile import write_json
from workbench.io.mesh import read_obj, write_mtl, write_obj, write_ply
from workbench.pipeline import StageContext
from workbench.stages import refine
from workbench.render import contact_sheet, render
from workbench.render.views import look_at_camera

NAME = "expressions"
NEEDS = ("fit",)
USES = ("texture", "refine")
MESHES, SHEET, INFO, ANIMATION, MTL = "meshes", "contact_sheet.png", "expressions.json", "animation.json", "expression.mtl"


class Config(StageConfig):
    presets_file: str | None = path_field("presets YAML replacing the shipped ones (workbench/expression/presets.yaml)")
    presets: list[str] | None = Field(None, description="presets to pose and write (default: all in the file)")
    rig: RigOptions = Field(default_factory=RigOptions, description="how the rig poses the model: muscles, springs, lids (workbench.expression.pose.RigOptions)")
    strain_jaw_deg: float = Field(20.0, gt=0, le=40, description="jaw opening of the lip-corner strain metric, degrees")
    sheet: bool = Field(True, description="render the contact sheet")
    sheet_px: int = Field(256, ge=64, le=2048, description="rendered width of one preset, px (height 7/6 of it); 256: four across fill the report's 1024 px images")
    timeline: list[tuple[float, str]] | None = Field(None, description="keyframes [[t_s, preset], ...] for animation.json")
    fps: float = Field(25.0, gt=0, description="animation frame rate")


def front_camera(V: np.ndarray, landmarks: dict, width: int):
    """A pinhole camera in front of the face (+z) framing the landmarks (the face), or the whole mesh."""
    height = int(round(width * 7 / 6))
    pts = np.array([V[i] for i in landmarks.values()]) if landmarks else V
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre = 0.5 * (lo + hi)
    extent = max(hi[0] - lo[0], (hi[1] - lo[1]) * 6 / 7) * 1.25  # visible width at the face, mm
    dist = 6.0 * extent
    f = width * dist / extent
    front = np.array([centre[0], centre[1], V[:, 2].max()])
    return look_at_camera(front + [0.0, 0.0, dist], front, width, height, f, name="front")


def texture_of(ctx: StageContext, model):
    """(texture image, UV, FUV, texture path) from an earlier texture stage, or Nones."""
    tex = ctx.input("texture")
    if tex is None:
        return None, None, None, None
    _, F, UV, FUV = read_obj(tex.obj)
    if UV is None or F.shape != np.asarray(model.F).shape:
        return None, None, None, None
    return tex.texture, UV, FUV, tex.obj.parent / "texture.png"


def check(ctx: StageContext, cfg: Config) -> None:
    """Up-front validation: the presets file loads, every requested and keyframed preset exists,
    the generic card has the regions this stage pins and excludes, and a configured dt is stable."""
    source = getattr(ctx.pipeline, "source", "pipeline")
    library = load_presets(cfg.presets_file)
    for field, names in (("presets", cfg.presets or []), ("timeline", [p for _, p in cfg.timeline or []])):
        unknown = [n for n in names if n not in library.presets]
        if unknown:
            raise InputError(source, f"expressions.{field}", f"unknown presets {unknown} (known: {', '.join(library.presets)})")
    if cfg.timeline and any(t1 <= t0 for (t0, _), (t1, _) in zip(cfg.timeline, cfg.timeline[1:])):
        raise InputError(source, "expressions.timeline", "keyframe times must increase strictly")
    generic = load_model(ctx.generic_card)
    springs = cfg.rig.springs
    for field, regions in (("rig.excluded_regions", cfg.rig.excluded_regions), ("rig.springs.pinned_regions", springs.pinned_regions),
                            ("rig.springs.unwatched_regions", springs.unwatched_regions)):
        missing = [r for r in regions if r not in generic.regions]
        if missing:
            raise InputError(source, f"expressions.{field}", f"regions {missing} are not in the generic model {ctx.generic_card}")
    if springs.enabled and springs.dt is not None and springs.on_unstable == "error":
        from workbench.core.mesh import edges
        from workbench.expression.springs import max_stable_dt

        bound = max_stable_dt(edges(generic.F), len(generic.V), springs.stiffness, springs.mass, springs.damping)
        if springs.dt >= bound:
            raise InputError(source, "expressions.rig.springs.dt", f"{springs.dt:g} s is beyond the explicit Euler stability bound "
                             f"{bound:.4g} s for stiffness {springs.stiffness:g}, mass {springs.mass:g}, damping {springs.damping:g}")


def run(ctx: StageContext, cfg: Config) -> dict:
    model = refine.head(ctx)
    library = load_presets(cfg.presets_file)
    names = cfg.presets or list(library.presets)
    expressions = [library[n] for n in names]
    try:
        rig = ExpressionRig(model, library.gains, cfg.rig)
    except KeyError as e:
        raise InputError(ctx.inputs["fit"], "regions", str(e.args[0])) from None
    if rig.corner_edges.size == 0:
        ctx.log.warning("the model has no mouth-corner landmarks 48/54: no lip-corner strain")
    texture, UV, FUV, tex_path = texture_of(ctx, model)
    if UV is None and getattr(model, "UV", None) is not None:
        UV, FUV = model.UV, model.FUV

    (ctx.out / MESHES).mkdir()
    mtllib = None
    if tex_path is not None:
        write_mtl(ctx.out / MESHES / MTL, "expression", Path("..", "..", tex_path.parent.name, tex_path.name).as_posix())
        mtllib = MTL
    info, inverted, relaxation, images, missing = {}, {}, {}, [], set()
    lid_gap, protrusion = {}, {}
    cam = front_camera(rig.V, model.landmarks, cfg.sheet_px) if cfg.sheet else None
    cache: dict = {}
    strain_pose = [_strain_pose(cfg)] if rig.corner_edges.size and cfg.rig.springs.enabled else []
    _pose_all(rig, expressions + strain_pose, cache)  # every relaxation in one batched solve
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
            lid_gap[expr.name] = round_figure(max(gaps.values()), 6) if gaps else None
        protrusion[expr.name] = lip_protrusion(rig.V, X, model.landmarks)
        acts, _ = _activations(rig, expr)
        info[expr.name] = {
            "jaw_deg": expr.jaw_deg, "activations": acts,
            "contractions": {k: round_figure(v, 9) for k, v in rig_contractions(rig, expr).items()},
            "inverted_triangles": inverted[expr.name], **relaxation[expr.name],
            "lip_corner_strain_p95": round_figure(np.percentile(strain, 95), 6) if strain.size else None,
            "files": [f"{MESHES}/{expr.name}.obj", f"{MESHES}/{expr.name}.ply"],
        }
        if cam is not None:
            images.append(render_pose(X, rig.F, cam, texture, UV, FUV))
    if missing:
        ctx.log.warning("presets name muscles the model lacks: %s", ", ".join(sorted(missing)))
    if images:
        write_png(ctx.out / SHEET, contact_sheet(images, names, cols=min(4, len(images)), tile=cfg.sheet_px))

    figures = {"form": cfg.rig.form, "presets": len(names), "textured": texture is not None,
               "lip_corner_strain": corner,
               "inverted_triangles": inverted, "inverted_triangles_max": max(inverted.values()),
               "relaxation": {"all_converged": all(v["converged"] for v in relaxation.values()),
                              "steps_max": max(v["steps"] for v in relaxation.values()), "per_preset": relaxation},
               "jaw_folds_by_deg": jaw_fold_counts(rig.V, rig.F, model.jaw_weights, model.jaw_axis),
               "jaw_weights_evened": int(np.count_nonzero(rig.model.jaw_weights != model.jaw_weights)),
               "missing_muscles": sorted(missing),
               "lid_gap_mm": lid_gap, "lip_protrusion_mm": protrusion}
    springs = cfg.rig.springs
    if springs.enabled:
        from workbench.expression.springs import max_stable_dt

        bound = max_stable_dt(rig.E, len(rig.V), springs.stiffness, springs.mass, springs.damping)
        figures["dt_bound_s"] = round_figure(bound, 6)
    write_json(ctx.out / INFO, {"form": cfg.rig.form, "gains": vars(library.gains) | {"muscle": dict(library.gains.muscle), "bulge": dict(library.gains.bulge)},
                                "presets": info})
    if cfg.timeline:
        write_json(ctx.out / ANIMATION, _animation(cfg, library, names))
    return figures


def _activations(rig: ExpressionRig, expr: Expression):
    return activations_for(expr, [m.name for m in rig.model.muscles])


def rig_contractions(rig: ExpressionRig, expr: Expression) -> dict[str, float]:
    acts, _ = _activations(rig, expr)
    return contractions(acts, rig.model.muscles, rig.gains, rig.form)


def _pose_key(expr: Expression) -> tuple:
    """What makes two expressions the same pose: the jaw angle and the non-zero activations."""
    return (float(expr.jaw_deg), tuple(sorted((k, float(v)) for k, v in expr.muscles.items() if v)))


def _pose_all(rig: ExpressionRig, expressions: list[Expression], cache: dict) -> None:
    """Pose every expression not in ``cache`` yet, identical poses once, their relaxations in one
    batched solve (:meth:`ExpressionRig.pose_many`), into ``cache`` by :func:`_pose_key`."""
    todo: dict = {}
    for e in expressions:
        key = _pose_key(e)
        if key not in cache:
            todo.setdefault(key, e)
    if not todo:
        return
    try:
        posed = rig.pose_many(list(todo.values()))
    except ValueError as e:  # a configured dt beyond the stability bound
        raise InputError("<pipeline>", "expressions.rig.springs.dt", str(e)) from None
    cache.update(zip(todo, posed))


def _pose(rig: ExpressionRig, expr: Expression, cfg: Config, cache: dict):
    """Pose an expression, reusing an identical pose (same activations and jaw) posed before."""
    _pose_all(rig, [expr], cache)
    return cache[_pose_key(expr)]


def _strain_pose(cfg: Config) -> Expression:
    """The lip-corner strain metric's pose: the jaw opened by ``strain_jaw_deg``, no muscle."""
    return Expression(f"jaw_{cfg.strain_jaw_deg:g}", {}, cfg.strain_jaw_deg)


def _corner_strain(rig: ExpressionRig, cfg: Config, cache: dict) -> dict:
    if rig.corner_edges.size == 0:
        return {}
    jaw = _strain_pose(cfg)
    without = rig.lip_corner_strain(rig.pose(jaw, springs=False).X)
    out = {"jaw_deg": cfg.strain_jaw_deg, "edges": int(rig.corner_edges.size),
           "no_springs": {"max": round_figure(without.max(), 6), "p95": round_figure(np.percentile(without, 95), 6)}}
    if cfg.rig.springs.enabled:
        posed = _pose(rig, jaw, cfg, cache)
        with_ = rig.lip_corner_strain(posed.X)
        p95 = np.percentile(with_, 95)
        out["springs"] = {"max": round_figure(with_.max(), 6), "p95": round_figure(p95, 6)}
        base = np.percentile(without, 95)
        out["p95_cut"] = round_figure(1.0 - p95 / base, 6) if base > 0 else 0.0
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
            weights[n].append(round_figure(w.get(n, 0.0), 6))
    return {"fps": cfg.fps, "times": [round_figure(t, 6) for t, _ in frames], "weights": weights,
            "note": "weights of the posed meshes/<preset> relative to neutral; muscle activations blend linearly"}


def render_pose(X, F, cam, texture, UV, FUV) -> np.ndarray:
    if texture is not None:
        return render(X, F, cam, texture=texture, UV=UV, FUV=FUV, supersample=1).rgb
    return render(X, F, cam, color=(0.80, 0.64, 0.54), supersample=1).rgb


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
