"""``workbench synth RIG_DIR``: write a synthetic rig folder with ground truth."""

from __future__ import annotations

import argparse
from pathlib import Path

from workbench.errors import InputError

HELP = "render a synthetic rig (captures, calibration captures, ground truth) into RIG_DIR"


REPRODUCIBLE = ("subject_seed", "subject_mesh", "subject_landmarks", "subject_texture", "subject_scale", "subject_keep_vertices",
                "toy", "seed", "cameras", "noise_px", "image_size", "board_poses", "supersample")
"""The flags that determine a rig's content (recorded in ground_truth/synth.yaml)."""


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``synth`` on an ``argparse`` subparsers object; returns its parser."""
    p = subparsers.add_parser("synth", help=HELP, description=HELP)
    add_arguments(p)
    p.set_defaults(func=main)
    return p


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("rig_dir", metavar="RIG_DIR", type=Path, help="folder to write (must be absent or empty, see --force)")
    p.add_argument("--subject-seed", type=int, default=0, help="identity seed of the built subject and seed of its skin")
    p.add_argument("--subject-mesh", type=Path, help="render this head mesh (OBJ/PLY) instead of a built subject")
    p.add_argument("--subject-landmarks", type=Path, help="landmarks of --subject-mesh: JSON/YAML {name: vertex index | [x, y, z]} or a list")
    p.add_argument("--subject-texture", type=Path, help="albedo image for the UVs of --subject-mesh (default: procedural skin)")
    p.add_argument("--subject-scale", type=float, default=1.0, help="mesh units -> mm (10 for a head in cm)")
    p.add_argument("--subject-keep-vertices", help="only faces within these vertex ranges, e.g. 0-14061,21451-24590")
    p.add_argument("--toy", action="store_true", help="render the toy ellipsoid head (fast; for tests)")
    p.add_argument("--seed", type=int, default=0, help="seed of the rig: camera jitter, board poses, landmark noise")
    p.add_argument("--cameras", type=int, default=3, help="number of capture cameras (plus one held-out)")
    p.add_argument("--noise-px", type=float, default=0.5, help="landmark pixel noise (standard deviation)")
    p.add_argument("--image-size", type=int, default=1024, help="square image size, px")
    p.add_argument("--board-poses", type=int, default=24, help="poses of the planar calibration board")
    p.add_argument("--supersample", type=int, default=2, help="anti-aliasing rays per pixel along each axis")
    p.add_argument("--preview", action="store_true", help="also write RIG_DIR/preview.png (a contact sheet of heads and the rig's images)")
    p.add_argument("--force", action="store_true", help="replace an existing RIG_DIR")


def main(args: argparse.Namespace) -> int:
    """Run ``workbench synth`` with parsed arguments; bad input raises :class:`InputError`."""
    # Imported when the command runs: the CLI imports every command module to build its parser.
    from workbench.progress import console, progress_for
    from workbench.synth.rig import SynthOptions, synthesize_rig

    if args.cameras < 1:
        raise InputError("--cameras", "", f"expected at least 1, got {args.cameras}")
    if args.image_size < 64:
        raise InputError("--image-size", "", f"expected at least 64 px, got {args.image_size}")
    if args.noise_px < 0:
        raise InputError("--noise-px", "", f"expected >= 0, got {args.noise_px}")
    if args.supersample < 1:
        raise InputError("--supersample", "", f"expected >= 1, got {args.supersample}")
    if args.board_poses < 1:
        raise InputError("--board-poses", "", f"expected >= 1, got {args.board_poses}")
    subject = build_subject(args)
    opts = SynthOptions(cameras=args.cameras, noise_px=args.noise_px, image_size=args.image_size,
                        board_poses=args.board_poses, seed=args.seed, supersample=args.supersample)
    # Each phase prints its line; on a terminal a bar with ETA follows the phase's renders; -q: nothing.
    quiet = getattr(args, "quiet", False)
    say = (lambda m: None) if quiet else (lambda m: print(f"synth: {m}", flush=True))
    bars = progress_for(quiet=quiet or not console.is_terminal)
    summary = synthesize_rig(args.rig_dir, subject, opts, force=args.force, log=say, command=command_line(args), progress=bars)
    say(f"wrote {args.rig_dir} ({len(summary['cameras'])} cameras, visible landmarks {summary['visible_landmarks']}, "
        f"{summary['board_poses']} board poses)")
    if args.preview:
        from workbench.synth.preview import write_preview  # as the imports above

        say(f"wrote {write_preview(args.rig_dir, subject)} (preview)")
    return 0


def command_line(args: argparse.Namespace) -> str:
    """The ``workbench synth`` line that reproduces ``args`` (RIG_DIR left symbolic; no --preview/--force)."""
    parts = ["workbench synth RIG_DIR"]
    for key in REPRODUCIBLE:
        value = getattr(args, key, None)
        if value is None or value is False:
            continue
        flag = "--" + key.replace("_", "-")
        parts.append(flag if value is True else f"{flag} {value}")
    return " ".join(parts)


def build_subject(args: argparse.Namespace):
    """The subject the flags ask for: a mesh file, the toy head, or a built identity."""
    from workbench.synth import subject as subj  # as in main(): only when the command runs

    if args.subject_mesh is not None:
        if args.subject_landmarks is None:
            raise InputError("--subject-landmarks", "", "required with --subject-mesh (vertex indices or 3D points)")
        return subj.mesh_subject(args.subject_mesh, args.subject_landmarks, texture=args.subject_texture,
                                 scale=args.subject_scale, keep_vertices=args.subject_keep_vertices, seed=args.subject_seed)
    for flag in ("subject_landmarks", "subject_texture"):
        if getattr(args, flag) is not None:
            raise InputError("--" + flag.replace("_", "-"), "", "only valid with --subject-mesh")
    if args.toy:
        return subj.toy_subject(args.subject_seed)
    return subj.built_subject(args.subject_seed)
