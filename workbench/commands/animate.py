"""``workbench animate RUN_DIR TAKE.csv``: a Live Link Face take played on the run's head, as a .glb.

    workbench animate RUN_DIR TAKE.csv [--out anim.glb] [--fps N]

The .glb holds the run's head (textured when the run has a texture stage) with ARKit's 52
blendshapes (the run's blendshapes stage) as morph targets named as Apple names them, one
animation keying their weights at every frame of the take and, when the take has the head's
yaw / pitch / roll, the head node's rotation. The eyes' rotation columns are not used: the gaze is
in the eyeLook shapes the take also carries. Default output: ``RUN_DIR/animate/<take>.glb``.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import numpy as np

from workbench.errors import InputError


def head_quaternions(ypr: np.ndarray) -> np.ndarray:
    """(K, 4) x, y, z, w quaternions of head yaw (about +y), pitch (about +x), roll (about +z),
    radians ``ypr (K, 3)``, applied roll first: q = q_yaw q_pitch q_roll (intrinsic Y, X, Z)."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_euler("YXZ", np.asarray(ypr, dtype=np.float64)).as_quat()


def write_animation(run_dir: Path, take_path: Path, out: Path, fps: float | None = None) -> dict:
    """Write the take on the run's head to ``out`` (.glb); returns what was written."""
    from workbench.expression.livelink import read_take
    from workbench.io.gltf import GlbMesh, write_glb
    from workbench.stages import blendshapes, texture
    from workbench.stages.runfolder import RunFolder

    run = RunFolder(run_dir)
    if not run.has("blendshapes"):
        raise InputError(run_dir, "blendshapes", "the run has no blendshapes stage (add it to the pipeline's stages and run again)")
    take = read_take(take_path, fps)
    shapes = blendshapes.load(run.folder("blendshapes"))
    head = run.head
    if shapes.D.shape[1] != len(head.V):
        raise InputError(run.folder("blendshapes"), "deltas", f"{shapes.D.shape[1]} vertices, the run's head has {len(head.V)}")
    tex = run.texture
    UV, FUV, png = head.UV, head.FUV, None
    if tex is not None:  # the texture stage's PNG goes in as it is, not decoded and encoded again
        UV, FUV, png = tex[1], tex[2], (run.folder("texture") / texture.TEXTURE_PNG).read_bytes()
    targets = {n: shapes.V + d for n, d in zip(shapes.names, shapes.D)}
    rotation = (take.times, head_quaternions(take.head)) if take.head is not None else None
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.tmp")  # the file appears whole or not at all
    write_glb(tmp, GlbMesh(shapes.V, np.asarray(head.F), UV, FUV, png, targets, (take.times, take.weights), rotation), name="head")
    os.replace(tmp, out)
    return {"frames": len(take.times), "fps": take.fps, "seconds": float(take.times[-1]), "targets": len(targets),
            "head_rotation": rotation is not None}


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser("animate", help="a Live Link Face take (CSV) on a run's head, as an animated .glb",
                              description=__doc__.split("\n\n")[0])
    p.add_argument("run_dir", type=Path, metavar="RUN_DIR", help="a run folder with a blendshapes stage")
    p.add_argument("take", type=Path, metavar="TAKE.csv", help="the Live Link Face CSV take")
    p.add_argument("--out", type=Path, help="the .glb written (default RUN_DIR/animate/<take>.glb)")
    p.add_argument("--fps", type=float, help="the take's frame rate (default: from its timecodes)")
    p.set_defaults(func=main)
    return p


def main(args: argparse.Namespace) -> int:
    if args.fps is not None and not args.fps > 0:
        raise InputError("workbench animate", "--fps", f"must be > 0, got {args.fps}")
    out = args.out or args.run_dir / "animate" / f"{args.take.stem}.glb"
    if out.suffix.lower() != ".glb":
        raise InputError(out, "--out", "the animation is written as a .glb file")
    info = write_animation(args.run_dir, args.take, out, args.fps)
    if not getattr(args, "quiet", False):
        print(f"wrote {out} ({info['frames']} frames at {info['fps']:g} fps, {info['seconds']:.2f} s; "
              f"{info['targets']} morph targets{'; head rotation' if info['head_rotation'] else ''})")
    return 0
