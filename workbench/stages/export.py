"""export: the fitted head for other tools — OBJ + MTL + PNG, PLY, and glTF 2.0 binary (.glb).

Reads the fit stage's model (the fitted mesh, generic topology) and, when the pipeline ran them
before this stage, the texture stage's texture and atlas and the expressions stage's posed
presets and animation (each through its stage's ``load``). Writes (``runs/<run>/export/``)::

    head.obj, head.mtl, head.png   the mesh with its atlas UVs; material ``head`` -> head.png
                                   (no MTL/PNG without a texture stage)
    head.ply                       binary PLY, positions and triangles (mm)
    head.glb                       glTF 2.0: the textured mesh, one morph target per expression
                                   preset (POSITION deltas, named), the animation's keyframed
                                   morph weights (LINEAR); metres (node scale 0.001)
    preview.png                    the run's debug layers from three views
                                   (:func:`workbench.stages.runfolder.overview`; the report shows it)

Choices: the UVs are the texture stage's (the OBJ it wrote) when there is one, else the model
card's atlas; every preset becomes a target, ``neutral`` included (a zero target keeps the
animation's weight columns one-to-one with the presets); the animation is the expressions
stage's ``animation.json`` (times, per-preset weights), absent without a ``timeline``.

Figures (metrics.json ``export.*``): ``vertices``, ``faces``, ``glb_vertices`` (after splitting
UV seams), ``textured``, ``morph_targets``, ``animation_keys``, ``bytes`` per file.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pydantic import Field

from workbench.config import StageConfig
from workbench.errors import InputError
from workbench.io.gltf import GlbMesh, split_seams, write_glb
from workbench.io.images import write_png
from workbench.io.mesh import read_mesh, write_mtl, write_obj, write_ply
from workbench.pipeline import StageContext
from workbench.progress import Steps
from workbench.stages import refine, texture
from workbench.stages.runfolder import RunFolder, overview

NAME = "export"
NEEDS = ("fit",)
USES = ("calibrate", "landmarks", "triangulate", "masks", "refine", "texture", "expressions")  # the preview shows them all
BASENAME, MATERIAL = "head", "head"
OBJ, MTL, PNG, PLY, GLB = (f"{BASENAME}.{ext}" for ext in ("obj", "mtl", "png", "ply", "glb"))
PREVIEW = "preview.png"


class Config(StageConfig):
    obj: bool = Field(True, description="write head.obj (+ head.mtl and head.png with a texture)")
    ply: bool = Field(True, description="write head.ply")
    glb: bool = Field(True, description="write head.glb (glTF 2.0 binary)")
    morph_targets: bool = Field(True, description="expression presets as glTF morph targets (needs an expressions stage)")
    animation: bool = Field(True, description="the expressions timeline as a glTF animation of the morph weights")
    preview: bool = Field(True, description="write preview.png: the debug layers seen from three views (for the report)")
    preview_px: int = Field(360, ge=64, le=2048, description="size of one preview view, px")


def _texture(ctx: StageContext, run: RunFolder, F: np.ndarray):
    """(texture (h, w, 3) uint8, UV, FUV) of an earlier texture stage (through the run folder's
    reader, which the preview shares: the stage's files are read once), or None."""
    if "texture" not in ctx.inputs:
        return None
    if run.texture is None or run.texture[2].shape != F.shape:
        raise InputError(run.folder("texture") / texture.OBJ, "faces", f"the textured mesh does not have the fitted mesh's {len(F)} triangles")
    return run.texture


def _targets(ctx: StageContext, nV: int) -> tuple[dict[str, np.ndarray], dict | None]:
    """Preset name -> posed vertices (#V, 3) mm, and the animation record, from an expressions stage."""
    info = ctx.input("expressions")
    if info is None:
        return {}, None

    targets = {}
    for name, p in info["presets"].items():
        ply = next(f for f in p["files"] if f.endswith(".ply"))
        X = read_mesh(ply)[0]
        if X.shape != (nV, 3):
            raise InputError(ply, "vertices", f"expected {nV} vertices (the fitted mesh), got {len(X)}")
        targets[name] = X
    return targets, info.get("animation")


def animation_arrays(animation: dict, names: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """(times (K,) s, weights (K, #names)) from an ``animation.json`` record ({"times", "weights": {name: [...]}})."""
    times = np.asarray(animation["times"], dtype=np.float64)
    W = np.zeros((len(times), len(names)))
    for j, n in enumerate(names):
        if n in animation["weights"]:
            W[:, j] = animation["weights"][n]
    return times, W


def run(ctx: StageContext, cfg: Config) -> dict:
    step = Steps(ctx.progress, "export", ["read"] + ["OBJ / PLY"] * (cfg.obj or cfg.ply) + ["glTF"] * cfg.glb + ["preview"] * cfg.preview)
    step("read")
    model = refine.head(ctx)
    V, F = model.V, np.asarray(model.F)
    run = RunFolder.from_context(ctx)
    tex = _texture(ctx, run, F)
    UV, FUV = (tex[1], tex[2]) if tex is not None else (model.UV, model.FUV)
    if tex is not None:
        write_png(ctx.out / PNG, tex[0])
    if cfg.obj or cfg.ply:
        step("OBJ / PLY")
    if cfg.obj:
        if tex is not None:
            write_mtl(ctx.out / MTL, MATERIAL, PNG)
        write_obj(ctx.out / OBJ, V, F, UV, FUV, material=MATERIAL if tex is not None else None,
                  mtllib=MTL if tex is not None else None)
    if cfg.ply:
        write_ply(ctx.out / PLY, V, F)
    figures = {"vertices": len(V), "faces": len(F), "textured": tex is not None, "morph_targets": 0, "animation_keys": 0}
    if cfg.glb:
        step("glTF")
        targets, animation = _targets(ctx, len(V)) if cfg.morph_targets else ({}, None)
        anim = animation_arrays(animation, list(targets)) if (cfg.animation and animation and targets) else None
        png = (ctx.out / PNG).read_bytes() if tex is not None else None
        write_glb(ctx.out / GLB, GlbMesh(V, F, UV, FUV, png, targets or None, anim), name=BASENAME)
        figures.update(glb_vertices=len(split_seams(F, FUV)[0]), morph_targets=len(targets),
                       animation_keys=0 if anim is None else len(anim[0]))
    if not tex and cfg.obj:
        ctx.log.info("export: no texture stage in the pipeline; %s has the model's UVs and no material", OBJ)
    if cfg.preview:
        step("preview")
        write_png(ctx.out / PREVIEW, overview(run, cfg.preview_px))
    step.done()
    figures["bytes"] = {p.name: p.stat().st_size for p in sorted(ctx.out.iterdir()) if p.is_file()}
    return figures


def load(stage_dir: Path) -> dict[str, Path]:
    """The exported files of a finished export stage: format ("obj", "mtl", "png", "ply", "glb") -> path."""
    stage_dir = Path(stage_dir)
    return {name.split(".")[-1]: stage_dir / name for name in (OBJ, MTL, PNG, PLY, GLB) if (stage_dir / name).is_file()}
