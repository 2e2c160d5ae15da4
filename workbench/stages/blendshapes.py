"""blendshapes: ARKit's 52 blendshapes of the fitted head, made by its muscle rig (docs/method.md#arkit-blendshapes).

Reads the fitted (or refined) head and poses every shape of the table (``workbench/expression/
arkit.yaml``, or ``table_file``) with the rig of the expressions stage (its ``rig`` options when
the pipeline has that stage, the defaults otherwise): muscles, jaw, lids and the mass-spring
relaxation, plus each shape's documented corrective. Writes::

    arkit.npz          names (52,), base (#V, 3) the head's positions and deltas (52, #V, 3),
                       float64 mm at weight 1 from base
    blendshapes.json   per shape: FACS units, largest displacement, moved vertices, inverted triangles
    contact_sheet.png  every shape at weight 1 from the front, titled (textured when a texture exists)

Figures (``metrics.json["blendshapes"]``): ``shapes``, ``inverted_triangles_max`` (each shape at
weight 1) and ``random_combinations_inverted`` (``combinations`` random mixes of up to 5 shapes,
weights in [0, 1], seeded), ``blink_lid_gap_mm`` (eyeBlinkLeft / Right), ``mirror_err_mm`` (per
Left / Right pair, the 95th percentile over the vertices of the difference between the Left shape
and the Right one mirrored; their max) and ``mirror_err_mm_worst_vertex`` (the largest such
difference anywhere: the generic head's triangulation is not mirror-symmetric, so a muscle's
zone edge falls between different vertices on the two sides),
``other_side_share`` (per one-sided shape: the other side's largest displacement over the
shape's), ``jaw_open_deg`` (the chin's turn about the jaw axis in jawOpen) and
``mouth_close_gap_mm`` (the inner lips' gap, 62-66, in jawOpen + mouthClose).
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
from pydantic import Field

from workbench.config import StageConfig, path_field
from workbench.core.figures import round_figure
from workbench.errors import InputError
from workbench.expression import arkit
from workbench.expression.measure import lid_gaps, mirror_samples, sample_at
from workbench.expression.pose import ExpressionRig, RigOptions, inverted_triangles
from workbench.expression.presets import load_presets
from workbench.generic.model import load_model
from workbench.io.images import write_png
from workbench.io.jsonfile import write_json
from workbench.pipeline import StageContext
from workbench.progress import Steps
from workbench.render import contact_sheet
from workbench.stages import expressions, refine

NAME = "blendshapes"
NEEDS = ("fit",)
USES = ("refine", "texture", "expressions")
NPZ, INFO, SHEET = "arkit.npz", "blendshapes.json", "contact_sheet.png"


class Config(StageConfig):
    table_file: str | None = path_field("blendshape table replacing the shipped one (workbench/expression/arkit.yaml)")
    combinations: int = Field(200, ge=0, le=10000, description="random mixes of up to 5 shapes checked for inverted triangles")
    sheet: bool = Field(True, description="render the contact sheet of the 52 shapes")
    sheet_px: int = Field(160, ge=64, le=1024, description="rendered width of one shape in the contact sheet, px")


def check(ctx: StageContext, cfg: Config) -> None:
    """Up-front: the table loads and names ARKit's 52 shapes in Apple's order."""
    arkit.load_table(cfg.table_file)


def _rig(ctx: StageContext, model) -> ExpressionRig:
    """The expressions stage's rig (its options when the pipeline has it) on ``model``."""
    sec = ctx.pipeline.section("expressions") if "expressions" in ctx.pipeline.stages else None
    library = load_presets(sec.presets_file if sec is not None else None)
    try:
        return ExpressionRig(model, library.gains, sec.rig if sec is not None else RigOptions())
    except KeyError as e:
        raise InputError(ctx.inputs["fit"], "regions", str(e.args[0])) from None


def run(ctx: StageContext, cfg: Config) -> dict:
    step = Steps(ctx.progress, "blendshapes", ["pose 52 shapes", "checks"] + ["contact sheet"] * cfg.sheet)
    step("pose 52 shapes")
    model = refine.head(ctx)
    rig = _rig(ctx, model)
    table = arkit.load_table(cfg.table_file)
    try:
        bs = arkit.bake(rig, table)
    except KeyError as e:
        raise InputError(ctx.generic_card, "landmarks", str(e.args[0])) from None
    buf = io.BytesIO()
    np.savez_compressed(buf, names=np.array(bs.names), base=bs.V, deltas=bs.D)
    (ctx.out / NPZ).write_bytes(buf.getvalue())
    step("checks")
    inverted = {n: inverted_triangles(bs.V, bs.V + d, rig.F) for n, d in zip(bs.names, bs.D)}
    moved = dict(zip(bs.names, np.linalg.norm(bs.D, axis=2)))  # (#V,) mm per shape
    write_json(ctx.out / INFO, {"shapes": {n: {"facs": table[n].facs, "max_mm": round_figure(float(m.max()), 4),
                                               "moved_vertices": int((m > 0.1).sum()), "inverted_triangles": inverted[n]}
                                           for n, m in moved.items()}})
    figures = {"shapes": len(bs.names), "inverted_triangles_max": max(inverted.values()),
               "random_combinations_inverted": _random_inverted(bs, rig.F, cfg.combinations)}
    figures |= shape_figures(bs, model, load_model(ctx.generic_card), rig.F)
    if cfg.sheet:
        step("contact sheet")
        texture, UV, FUV, _ = expressions.texture_of(ctx, model)
        cam = expressions.front_camera(bs.V, model.landmarks, cfg.sheet_px)
        images = [expressions.render_pose(bs.V + d, rig.F, cam, texture, UV, FUV) for d in bs.D]
        write_png(ctx.out / SHEET, contact_sheet(images, list(bs.names), cols=8, tile=cfg.sheet_px))
    step.done()
    return figures


def _random_inverted(bs: arkit.Blendshapes, F: np.ndarray, n: int, seed: int = 0) -> int:
    """Inverted triangles summed over ``n`` seeded random mixes of 1-5 shapes, weights in [0, 1]."""
    rng = np.random.default_rng(seed)
    total = 0
    for _ in range(n):
        w = np.zeros(len(bs.names))
        picks = rng.choice(len(bs.names), size=int(rng.integers(1, 6)), replace=False)
        w[picks] = rng.random(len(picks))
        total += inverted_triangles(bs.V, bs.evaluate(w), F)
    return total


def shape_figures(bs: arkit.Blendshapes, model, generic, F: np.ndarray) -> dict:
    """The per-shape checks of the module docstring on the baked shapes."""
    D = dict(zip(bs.names, bs.D))
    H = arkit.head_frame(model)
    out: dict = {}
    if "eyeballs" in model.regions:
        gaps = [lid_gaps(bs.V + D[f"eyeBlink{s}"], F, model.regions["eyeballs"], model.landmarks, V_ref=bs.V) for s in ("Left", "Right")]
        out["blink_lid_gap_mm"] = {"left": round_figure(gaps[0].get("l", np.nan), 4), "right": round_figure(gaps[1].get("r", np.nan), 4)}
    tri, bary, dist = mirror_samples(generic.V, generic.F)
    on = dist < 1.0  # vertices whose mirror image lies on the surface (all but a few at the seams)
    x = H[:, 0]
    pairs = [n[:-4] for n in bs.names if n.endswith("Left")]
    err, worst = {}, 0.0
    for base in pairs:
        L, R = D[f"{base}Left"], sample_at(D[f"{base}Right"], F, tri, bary)
        Rm = R - 2.0 * np.outer(R @ x, x)  # the right shape at each vertex's mirror image, reflected
        e = np.linalg.norm(L - Rm, axis=1)[on]
        err[base] = round_figure(float(np.percentile(e, 95)), 4)
        worst = max(worst, float(e.max()))
    out["mirror_err_mm"] = err | {"max": max(err.values())}
    out["mirror_err_mm_worst_vertex"] = round_figure(worst, 4)
    side = arkit.midline_x(model)
    share = {}
    for base in pairs:
        if arkit.side_of(base + "Left") == 0:  # mouthLeft / jawLeft move the whole mouth or jaw sideways
            continue
        for suffix, other in (("Left", side < -5.0), ("Right", side > 5.0)):
            m = np.linalg.norm(D[base + suffix], axis=1)
            share[base + suffix] = round_figure(float(m[other].max() / m.max()) if m.max() > 0 else 0.0, 4)
    out["other_side_share"] = share | {"max": max(share.values())}
    out |= _jaw_figures(bs, model)
    return out


def _jaw_figures(bs: arkit.Blendshapes, model) -> dict:
    """``jaw_open_deg``: the chin's (landmark 8) turn about the jaw axis in jawOpen;
    ``mouth_close_gap_mm``: the inner lips' gap (62 to 66) in jawOpen + mouthClose, and at rest."""
    k = {n: i for i, n in enumerate(bs.names)}
    a, b = np.asarray(model.jaw_axis, dtype=np.float64)
    axis = (b - a) / np.linalg.norm(b - a)
    chin = model.landmarks["8"]

    def radial(p):
        r = p - a
        return r - (r @ axis) * axis

    r0, r1 = radial(bs.V[chin]), radial(bs.V[chin] + bs.D[k["jawOpen"]][chin])
    angle = np.degrees(np.arccos(np.clip(r0 @ r1 / (np.linalg.norm(r0) * np.linalg.norm(r1)), -1, 1)))
    w = np.zeros(len(bs.names))
    w[k["jawOpen"]] = w[k["mouthClose"]] = 1.0
    X = bs.evaluate(w)
    up, low = model.landmarks["62"], model.landmarks["66"]
    return {"jaw_open_deg": round_figure(float(angle), 4),
            "mouth_close_gap_mm": round_figure(float(np.linalg.norm(X[up] - X[low])), 4),
            "rest_lip_gap_mm": round_figure(float(np.linalg.norm(bs.V[up] - bs.V[low])), 4)}


def load(stage_dir: Path) -> arkit.Blendshapes:
    """The baked shapes: names, the head's positions and the deltas."""
    with np.load(Path(stage_dir) / NPZ) as z:
        return arkit.Blendshapes(tuple(str(n) for n in z["names"]), z["base"], z["deltas"])
