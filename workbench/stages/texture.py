"""texture: bake the photographs onto the fitted head's UV atlas (paper Sec. 2.3; docs/method.md#texture-atlas).

Reads the fitted model (the fit stage's card: the generic model's topology and its xatlas atlas
``UV``/``FUV``), the calibrated capture cameras (``ctx.cameras()``), their images and head masks;
writes the texture, an OBJ + MTL of the textured head, the confidence and source-view maps and,
when the rig has a held-out camera with ground truth, a render of the textured head from that
camera beside the true image.

Outputs (``runs/<run>/texture/``)::

    texture.png        R x R RGB atlas texture (row 0 = v = 1), seams padded
    head.obj, head.mtl the fitted mesh with the atlas, material ``head`` -> texture.png
    maps.npz           the atlas's per-texel data: ``confidence`` (R, R) uint8 = 255 * largest view
                       weight (0 = no view saw the texel), ``source`` (R, R) int16 view index (-1 = none)
    confidence.png     picture of the confidence (at most PICTURE_PX a side) with its colour bar
    source_view.png    picture of the source view, each camera's colour named in its legend
    texture.json       views (names, palette colours), per-view figures, options
    heldout.png        true held-out image | render of the textured head | |difference| x 4, titled

Figures (``metrics.json["texture"]``): :func:`run` gives ``bg_leak_fraction`` (see
:mod:`workbench.texture.bake`) and ``sampled_fraction`` of the configured bake; :func:`evaluate`
(the runner calls it when the rig has ground truth) adds ``heldout_psnr_db``, ``heldout_ssim``
(inside the true held-out mask; skimage.metrics) and, opted in under ``evaluate``, the same three
under ``warp_on`` and ``warp_off`` (``compare_warp``: one more bake) and under ``misfit`` the
leakage with and without the warp on the fitted mesh deliberately scaled by ``misfit_scale``
about its centroid (the warp's own test: the target is a >= 50 % cut; two more bakes).

The held-out render is unlit (ambient 1): the photographs' shading is baked into the texture.
Vertices of ``warp_exclude_regions`` (default the card's ``neck``: head masks end in a cut across
the neck, which is no silhouette) are never warp sources and stay out of the leakage figure.
"""

from __future__ import annotations

import io
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydantic import BaseModel, ConfigDict, Field
from skimage.metrics import structural_similarity

from workbench.config import StageConfig
from workbench.core.figures import round_figure
from workbench.errors import InputError
from workbench.generic.model import load_model
from workbench.io.images import read_image, read_mask, shrink, write_png
from workbench.io.jsonfile import write_json
from workbench.io.mesh import write_mtl, write_obj
from workbench.pipeline import StageContext
from workbench.progress import Steps
from workbench.stages import refine
from workbench.render.legend import ColourScale, legend, titled, with_key
from workbench.render.raycast import Scene, Surface
from workbench.rig.rigfile import load_rig
from workbench.texture.bake import Bake, BakeOptions, View, bake_variants

NAME = "texture"
NEEDS = ("fit",)
USES = ("calibrate", "masks", "refine")  # the refined head replaces the fitted one
COLOUR_IMAGES = True  # the texture is blended from the capture images: the run checks up front that they are in colour

TEXTURE_PNG, OBJ, MTL = "texture.png", "head.obj", "head.mtl"
CONFIDENCE_PNG, SOURCE_PNG, INFO_JSON, HELDOUT_PNG = "confidence.png", "source_view.png", "texture.json", "heldout.png"
MAPS_NPZ = "maps.npz"
PICTURE_PX = 1024
"""Longer side of the atlas pictures and of each held-out panel, px (the data is in maps.npz)."""
CONFIDENCE_SCALE = ColourScale("largest view weight", 1.0, cmap="gray", note="0: no view saw the texel")
"""The colour scale of ``confidence.png``."""
MATERIAL = "head"

PALETTE = [(230, 25, 75), (60, 180, 75), (0, 130, 200), (255, 225, 25), (145, 30, 180), (70, 240, 240), (245, 130, 48), (240, 50, 230)]
"""Source-view colours of the first eight views."""


def view_colour(k: int) -> tuple[int, int, int]:
    """Distinct RGB of view k in ``source_view.png`` (PALETTE, then a unique (k, 255 - k, 128))."""
    return PALETTE[k] if k < len(PALETTE) else (k % 256, 255 - k % 256, 128 + k // 256)


class Evaluation(BaseModel):
    """What the texture stage scores after baking (its ``evaluate`` section). The held-out render
    is always scored when the rig has one; the two experiments are opt-in (each bakes again)."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    heldout_supersample: int = Field(2, ge=1, le=4, description="anti-aliasing of the held-out render (s x s rays per pixel)")
    compare_warp: bool = Field(False, description="experiment: also bake with the warp switched the other way, for the warp_on / warp_off figures")
    misfit_scale: float = Field(0.0, ge=0, description="experiment: scale of a deliberately misfit mesh baked with and without the warp, for the misfit leakage figures (0 or 1: off)")
    misfit_resolution: int = Field(1024, ge=64, le=8192, description="texture size of the misfit bakes")


class Config(StageConfig):
    bake: BakeOptions = Field(default_factory=BakeOptions, description="the bake (workbench.texture.bake.BakeOptions)")
    warp_exclude_regions: list[str] = Field(["neck"], description="card regions that are never warp sources nor counted as leakage: a head mask's neck cut is no silhouette")
    evaluate: Evaluation = Field(default_factory=Evaluation, description="scores against the held-out camera and opt-in experiments")


@dataclass(frozen=True)
class TextureOutput:
    """What :func:`load` returns: the baked texture and its maps, with the textured mesh's path."""

    texture: np.ndarray
    confidence: np.ndarray
    source_view: np.ndarray
    views: list[str]
    obj: Path


def check(ctx: StageContext, cfg: Config) -> None:
    """Up-front: every capture camera names an image (masks are optional, but then that view
    gets neither the mask test nor the silhouette warp)."""
    entries = ctx.rig.entries("capture")
    if not entries:
        raise InputError(ctx.rig.path, "cameras", "no capture cameras to take texture from")
    for i, e in enumerate(ctx.rig.doc.cameras):
        if e.role == "capture" and e.image is None:
            raise InputError(ctx.rig.path, f"cameras[{i}].image", "the texture stage needs an image for every capture camera")
        if e.role == "capture":  # decodes at the rig's size: a bad image stops the run before any work
            read_image(ctx.rig.resolve(e.image), (e.width, e.height), f"cameras[{i}].image")

    regions = load_model(ctx.generic_card).regions
    unknown = [r for r in cfg.warp_exclude_regions if r not in regions]
    if unknown:
        source = getattr(getattr(ctx, "pipeline", None), "source", "pipeline")
        raise InputError(source, "texture.warp_exclude_regions",
                         f"regions {unknown} are not in the generic model {ctx.generic_card}")


def _views(ctx: StageContext) -> list[View]:
    cams = ctx.cameras()
    entries = {e.name: e for e in ctx.rig.entries("capture")}
    masks = ctx.masks()  # the masks stage's when the run has one, else the rig's files
    index = {c.name: i for i, c in enumerate(ctx.rig.doc.cameras)}
    views = []
    for cam in cams:
        e, i = entries[cam.name], index[cam.name]
        if e.image is None:
            raise InputError(ctx.rig.path, f"cameras[{i}].image", "the texture stage needs an image for every capture camera")
        img = read_image(ctx.rig.resolve(e.image), (cam.width, cam.height), f"cameras[{i}].image")
        mask = masks.get(cam.name)
        if mask is not None and not mask.any():
            raise InputError(ctx.rig.resolve(e.mask) if e.mask else ctx.rig.path, f"cameras[{i}].mask", "the head mask is empty")
        views.append(View(cam, img, mask))
    if not views:
        raise InputError(ctx.rig.path, "cameras", "no capture cameras to take texture from")
    return views


def _heldout(ctx: StageContext):
    """(camera with its TRUE calibration, true image, true mask) of the rig's held-out camera, or None."""
    entries = ctx.rig.entries("heldout")
    gt = ctx.rig.doc.ground_truth
    if not entries or gt is None or entries[0].image is None:
        return None
    truth = ctx.rig.resolve(gt) / "rig.yaml"
    if not truth.is_file():
        return None
    e = entries[0]
    truth_rig = load_rig(truth)
    if e.name not in [c.name for c in truth_rig.doc.cameras]:
        ctx.log.warning("texture: held-out camera %r is not in %s; no held-out figures", e.name, truth)
        return None
    cam = truth_rig.camera(e.name)
    img = read_image(ctx.rig.resolve(e.image), (cam.width, cam.height), f"cameras[{e.name}].image")
    mask = read_mask(ctx.rig.resolve(e.mask), (cam.width, cam.height), f"cameras[{e.name}].mask") if e.mask else None
    return cam, img, mask


def heldout_scores(V, F, UV, FUV, textures: list[np.ndarray], heldout, supersample: int = 2) -> list[tuple]:
    """Render the mesh with each of ``textures`` from the held-out camera (the rays traced once);
    per texture PSNR (dB) and mean SSIM inside the true mask (the whole image when there is none).
    Returns per texture (psnr, ssim, render rgb, |difference| x 4 inside the union of the true
    and rendered head masks)."""
    cam, true_img, mask = heldout
    surfaces = [[Surface(V, F, texture=t, UV=UV, FUV=FUV)] for t in textures]
    renders = Scene(surfaces[0]).render_materials(cam, surfaces, ambient=1.0, supersample=supersample)
    m = np.ones(true_img.shape[:2], dtype=bool) if mask is None else mask
    out = []
    for r in renders:
        rgb = r.rgb
        diff = np.clip(4 * np.abs(rgb.astype(np.int16) - true_img.astype(np.int16)), 0, 255).astype(np.uint8)
        diff[~(m | r.mask)] = 0
        err = rgb.astype(np.float64)[m] - true_img.astype(np.float64)[m]
        mse = float(np.mean(err**2))
        psnr = float("inf") if mse == 0 else float(10 * np.log10(255.0**2 / mse))
        _, smap = structural_similarity(true_img, rgb, channel_axis=2, data_range=255, full=True)
        out.append((psnr, float(smap.mean(axis=2)[m].mean()), rgb, diff))
    return out


def _figures(b: Bake, scores) -> dict:
    out = {"bg_leak_fraction": round_figure(b.stats["bg_leak_fraction"], 6)}
    if scores is not None:
        out = {"heldout_psnr_db": round_figure(scores[0], 3), "heldout_ssim": round_figure(scores[1], 5)} | out
    return out


def _inputs(ctx: StageContext, cfg: Config):
    """The fitted mesh (V, F, UV, FUV), the views and the (#V,) bool vertices excluded from the warp."""
    model = refine.head(ctx)
    V, F, UV, FUV = model.V, model.F, model.UV, model.FUV
    if UV is None or FUV is None:
        raise InputError(ctx.generic_card, "UV", "the generic model card has no UV atlas; the texture stage needs one")
    not_sil = np.zeros(len(V), dtype=bool)
    for name in cfg.warp_exclude_regions:
        if name not in model.regions:
            raise InputError(ctx.generic_card, "regions", f"texture.warp_exclude_regions names {name!r}, not a region of the model card")
        not_sil[np.asarray(model.regions[name], dtype=np.int64)] = True
    return (V, F, UV, FUV), _views(ctx), not_sil


def run(ctx: StageContext, cfg: Config) -> dict:
    step = Steps(ctx.progress, "texture", ["read photos", f"bake {cfg.bake.resolution}^2", "write"])
    step("read photos")
    mesh, views, not_sil = _inputs(ctx, cfg)
    step(f"bake {cfg.bake.resolution}^2")
    # No coverage kept here: the bake rasterises the atlas and frees its (R, R) buffers early.
    main = bake_variants(*mesh, views, [cfg.bake], not_silhouette=not_sil)[0]
    ctx.log.info("texture: %d chart texels at %d^2, %d views", main.stats["chart_texels"], cfg.bake.resolution, len(views))
    figures: dict = {"resolution": cfg.bake.resolution, "silhouette_warp": cfg.bake.silhouette_warp, "mode": cfg.bake.mode}
    figures["bg_leak_fraction"] = round_figure(main.stats["bg_leak_fraction"], 6)
    figures["sampled_fraction"] = round_figure(main.stats["sampled_fraction"], 6)
    figures["views"] = main.stats["views"]
    step("write")
    _write(ctx.out, *mesh, main, [v.camera.name for v in views], cfg)
    step.done()
    return figures


def evaluate(ctx: StageContext, cfg: Config) -> dict:
    """Scores of the bake in ``ctx.out``: the held-out render (``heldout_psnr_db``,
    ``heldout_ssim``, ``heldout.png``) when the rig has a held-out camera with ground truth, and
    the opt-in experiments of ``cfg.evaluate`` (``warp_on`` / ``warp_off``, ``misfit``)."""
    ev = cfg.evaluate
    misfit = ev.misfit_scale > 0 and ev.misfit_scale != 1
    step = Steps(ctx.progress, "texture: evaluate", ["read photos"] + ["bake without the warp"] * ev.compare_warp
                 + ["held-out render"] + ["misfit bakes"] * misfit)
    step("read photos")
    heldout = _heldout(ctx)
    mesh, views, not_sil = _inputs(ctx, cfg)
    leak = round_figure(json.loads((ctx.out / INFO_JSON).read_text(encoding="utf-8"))["stats"]["bg_leak_fraction"], 6)
    textures = [read_image(ctx.out / TEXTURE_PNG)]
    if ev.compare_warp:
        step("bake without the warp")
        flipped = cfg.bake.model_copy(update={"silhouette_warp": not cfg.bake.silhouette_warp})
        other = bake_variants(*mesh, views, [flipped], not_silhouette=not_sil)[0]
        textures.append(other.texture)
    step("held-out render")
    scores = heldout_scores(*mesh, textures, heldout, ev.heldout_supersample) if heldout else [None] * len(textures)
    figures: dict = {}
    if scores[0] is not None:
        figures = {"heldout_psnr_db": round_figure(scores[0][0], 3), "heldout_ssim": round_figure(scores[0][1], 5)}
        write_png(ctx.out / HELDOUT_PNG, heldout_picture(heldout[0].name, heldout[1], scores[0][2], scores[0][3]))
    if ev.compare_warp:
        this = dict(figures) | {"bg_leak_fraction": leak}
        pair = {cfg.bake.silhouette_warp: this, (not cfg.bake.silhouette_warp): _figures(other, scores[1])}
        figures["warp_on"], figures["warp_off"] = pair[True], pair[False]
    if misfit:
        step("misfit bakes")
        figures["misfit"] = _misfit(mesh, views, not_sil, cfg)
    step.done()
    return figures


def _misfit(mesh, views: list[View], not_sil: np.ndarray, cfg: Config) -> dict:
    """Leakage with and without the warp on the fitted mesh scaled by ``misfit_scale`` about its centroid."""
    V, F, UV, FUV = mesh
    ev = cfg.evaluate
    c = V.mean(axis=0)
    Vm = c + ev.misfit_scale * (V - c)
    variants = [cfg.bake.model_copy(update={"resolution": ev.misfit_resolution, "silhouette_warp": w}) for w in (False, True)]
    off, on = bake_variants(Vm, F, UV, FUV, views, variants, not_silhouette=not_sil)
    leak = {False: off.stats["bg_leak_fraction"], True: on.stats["bg_leak_fraction"]}
    return {
        "scale": ev.misfit_scale,
        "bg_leak_fraction_warp_off": round_figure(leak[False], 6),
        "bg_leak_fraction_warp_on": round_figure(leak[True], 6),
        "leak_cut": round_figure(1 - leak[True] / leak[False], 4) if leak[False] > 0 else None,
    }


def _write(out: Path, V, F, UV, FUV, b: Bake, names: list[str], cfg: Config) -> None:
    write_png(out / TEXTURE_PNG, b.texture)
    write_mtl(out / MTL, MATERIAL, TEXTURE_PNG)
    write_obj(out / OBJ, V, F, UV, FUV, material=MATERIAL, mtllib=MTL)
    conf = np.clip(np.rint(255 * b.confidence), 0, 255).astype(np.uint8)
    source = np.where(b.source >= 0, b.source, -1).astype(np.int16)
    buf = io.BytesIO()
    np.savez_compressed(buf, confidence=conf, source=source)
    (out / MAPS_NPZ).write_bytes(buf.getvalue())
    pal = np.array([view_colour(k) for k in range(len(names))] + [(0, 0, 0)], dtype=np.uint8)
    lut = CONFIDENCE_SCALE.colours(np.arange(256) / 255.0)
    write_png(out / CONFIDENCE_PNG, with_key(lut[shrink(conf, PICTURE_PX)], CONFIDENCE_SCALE))
    key = legend([*zip(names, map(tuple, pal[:-1])), ("none", (0, 0, 0))], min(PICTURE_PX, conf.shape[0]), "source view")
    write_png(out / SOURCE_PNG, with_key(pal[shrink(source, PICTURE_PX, nearest=True)], key))
    write_json(out / INFO_JSON, {
        "views": [{"name": n, "colour": list(map(int, pal[k]))} for k, n in enumerate(names)],
        "resolution": cfg.bake.resolution,
        "options": cfg.model_dump(mode="json"),
        "stats": b.stats,
    })


def heldout_picture(camera: str, true_rgb: np.ndarray, render_rgb: np.ndarray, diff_rgb: np.ndarray) -> np.ndarray:
    """(h, w, 3) uint8: the three held-out panels side by side, each titled."""
    titles = (f"true image ({camera})", "render of the textured head", "|difference| x 4")
    return np.hstack([titled(shrink(im, PICTURE_PX), t) for im, t in zip((true_rgb, render_rgb, diff_rgb), titles)])


def load(stage_dir: Path) -> TextureOutput:
    """Read the texture stage's outputs: texture, confidence (float in [0, 1]), source view index
    per texel (-1 = none), view names and the OBJ path."""
    stage_dir = Path(stage_dir)
    info = json.loads((stage_dir / INFO_JSON).read_text(encoding="utf-8"))
    with np.load(stage_dir / MAPS_NPZ) as maps:
        conf, source = maps["confidence"].astype(np.float32) / 255.0, maps["source"]
    return TextureOutput(read_image(stage_dir / TEXTURE_PNG), conf, source, [v["name"] for v in info["views"]], stage_dir / OBJ)
