"""Stage ``masks``: one head mask per capture view, from the rig's mask files or segmented (GrabCut).

``source: files`` validates the rig's mask files (``cameras[i].mask``) and copies them;
``source: detect`` segments the head in every capture image with GrabCut seeded by that view's
landmarks (:mod:`workbench.landmarks.headmask`): the raw detections of a ``landmarks`` stage
that ran with ``source: detect`` (``detections.json``: all 68 points, also the ones the
multi-view check dropped, since the mask only needs the face's outline in that view), else the
landmarks stage's observed points, else (too few of them) a fresh detection in the image.

Output: ``masks/<camera>.png`` (white = head) and ``masks.json`` ``{camera: "masks/<camera>.png"}``.
Figures: ``source``, ``area_px`` per view; scored (:func:`evaluate`, a rig with ground truth) when
the source is ``detect`` and the rig names mask files: ``iou`` ``{"median", "min", "per_view"}``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field

from workbench.core.figures import round_figure
from workbench.errors import InputError
from workbench.io.images import read_image, read_mask, write_png
from workbench.io.jsonfile import read_json, write_json
from workbench.landmarks.detect import DetectorUnavailable, detect
from workbench.landmarks.headmask import MaskParams, head_mask, iou
from workbench.landmarks.scheme import IBUG68
from workbench.pipeline import StageConfig, StageContext

NAME = "masks"
NEEDS: tuple[str, ...] = ()
USES = ("landmarks",)
FILE = "masks.json"


class Config(StageConfig):
    source: Literal["files", "detect"] = Field("files", description="files: the rig's mask files; detect: GrabCut seeded by the landmarks")
    neck: float = Field(0.35, ge=0, description="detect: keep the neck down to this many chin-to-nose-bridge lengths below the chin")
    work_px: int = Field(512, ge=64, description="detect: longest side (px) of the copy GrabCut runs on")
    iterations: int = Field(5, ge=1, description="detect: GrabCut iterations")


def check(ctx: StageContext, cfg: Config) -> None:
    """Up-front validation: every capture camera names a mask (files: that decodes at the rig's size) or an image (detect)."""
    for i, e in enumerate(ctx.rig.doc.cameras):
        if e.role != "capture":
            continue
        if cfg.source == "files" and e.mask is None:
            raise InputError(ctx.rig.path, f"cameras[{i}].mask", f"camera {e.name!r} names no mask file (or use masks.source: detect)")
        if cfg.source == "files":
            read_mask(ctx.rig.resolve(e.mask), (e.width, e.height), f"cameras[{i}].mask")
        if cfg.source == "detect" and e.image is None:
            raise InputError(ctx.rig.path, f"cameras[{i}].image", f"camera {e.name!r} names no image to segment")


def run(ctx: StageContext, cfg: Config) -> dict:
    check(ctx, cfg)
    rig = ctx.rig
    (ctx.out / "masks").mkdir()
    entries = [(i, e) for i, e in enumerate(rig.doc.cameras) if e.role == "capture"]
    points = _landmarks(ctx) if cfg.source == "detect" else {}
    params = MaskParams(neck=cfg.neck, work_px=cfg.work_px, iterations=cfg.iterations)
    index, area = {}, {}
    for i, e in ctx.progress(entries, total=len(entries), description="masks"):
        size = (e.width, e.height)
        if cfg.source == "files":
            m = read_mask(rig.resolve(e.mask), size, f"cameras[{i}].mask")
        else:
            img = read_image(rig.resolve(e.image), size, f"cameras[{i}].image")
            p = points.get(e.name)
            if p is None or not np.all(np.isfinite(p[[8, 27]])):
                p = _detect(img, rig.path, i, e.name)
            m = head_mask(img, p, params)
        rel = f"masks/{e.name}.png"
        write_png(ctx.out / rel, m)
        index[e.name] = rel
        area[e.name] = int(m.sum())
        ctx.log.info("%s: mask %d px", e.name, area[e.name])
    write_json(ctx.out / FILE, index)
    return {"source": cfg.source, "area_px": area}


def evaluate(ctx: StageContext, cfg: Config) -> dict:
    """``iou`` ``{"median", "min", "per_view"}`` of the segmented masks in ``ctx.out`` against the
    rig's mask files (a synthetic rig's true masks); nothing for ``source: files`` (the masks are
    those files) or a rig without mask files."""
    if cfg.source != "detect":
        return {}
    written = load(ctx.out)
    ious = {}
    for i, e in enumerate(ctx.rig.doc.cameras):
        if e.role == "capture" and e.mask is not None and e.name in written:
            ious[e.name] = round_figure(iou(written[e.name], read_mask(ctx.rig.resolve(e.mask), (e.width, e.height), f"cameras[{i}].mask")), 6)
            ctx.log.info("%s: mask IoU %.4f", e.name, ious[e.name])
    if not ious:
        return {}
    v = np.array(list(ious.values()))
    return {"iou": {"median": round_figure(np.median(v), 6), "min": round_figure(v.min(), 6), "per_view": ious}}


def load(stage_dir: Path) -> dict[str, np.ndarray]:
    """``{camera: (H, W) bool mask}`` of a finished masks stage."""
    stage_dir = Path(stage_dir)
    return {cam: read_mask(stage_dir / rel) for cam, rel in read_json(stage_dir / FILE).items()}


def _landmarks(ctx: StageContext) -> dict[str, np.ndarray]:
    """Per camera (68, 2) iBUG points from an upstream landmarks stage (NaN where absent): its
    raw detections when it detected them, else its observed points."""
    lv = ctx.input("landmarks")
    if lv is None:
        return {}
    if lv.detections is not None:
        return lv.detections
    out = {}
    for v, cam in enumerate(lv.cameras):
        p = np.full((68, 2), np.nan)
        for j, n in enumerate(lv.names):
            if n in IBUG68:
                p[int(n)] = lv.observed[v, j]
        out[cam.name] = p
    return out


def _detect(img: np.ndarray, rig_path: Path, i: int, name: str) -> np.ndarray:
    try:
        d = detect(img)
    except DetectorUnavailable as e:
        raise InputError(rig_path, f"cameras[{i}]", f"no landmarks for camera {name!r} to seed its mask, and {e}") from None
    if d is None:
        raise InputError(rig_path, f"cameras[{i}].image", f"no face found in camera {name!r}'s image: cannot segment the head")
    return d.points
