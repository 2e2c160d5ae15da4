"""``workbench view RUN_DIR``: the Open3D viewer of a run's debug layers, or a headless snapshot.

    workbench view RUN_DIR [--layers a,b,...] [--preset NAME]
    workbench view RUN_DIR --snapshot OUT.png [--layers ...] [--camera NAME] [--size WxH]

Layers: cameras, landmarks, rays, generic, fitted, textured, heatmap, muscles, jaw_axis, springs,
presets (or preset:NAME). Without ``--layers`` the viewer loads every layer the run has and shows
:data:`~workbench.stages.runfolder.DEFAULT_SHOWN` at first (the rest is ticked on in the scene
panel; presets form a group), and the snapshot draws the same minus the cameras. ``--preset NAME``
shows that posed preset (in a snapshot instead of the neutral head). Without a display the viewer
says so in one line and exits with code 2. A snapshot draws every layer it is given.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from workbench.errors import EXIT_BAD_INPUT, InputError



def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser("view", help="view a run's layers (Open3D), or --snapshot a headless picture",
                       description=__doc__.split("\n\n")[0])
    p.add_argument("run_dir", type=Path, metavar="RUN_DIR", help="a run folder (runs/<name>)")
    p.add_argument("--layers", help="comma-separated layer names (default: all in the viewer; textured,landmarks in a snapshot)")
    p.add_argument("--preset", help="expression preset to show (adds layer preset:NAME)")
    p.add_argument("--snapshot", type=Path, metavar="OUT.png", help="write a headless picture instead of opening the viewer")
    p.add_argument("--no-legend", action="store_true", help="the bare render: no layers' legend on the right, no scale bar")
    p.add_argument("--camera", help="snapshot through this rig camera (calibrated) instead of a framing camera")
    p.add_argument("--size", help="snapshot size WxH px (default: the rig camera's, or 800x800)")
    p.add_argument("--azimuth", type=float, default=20.0, help="framing camera azimuth about +y from the front, degrees")
    p.add_argument("--elevation", type=float, default=10.0, help="framing camera elevation, degrees")
    p.add_argument("--supersample", type=int, default=2, help="s x s rays per pixel for the meshes")
    p.set_defaults(func=main)
    return p


def _size(text: str | None) -> tuple[int, int] | None:
    if text is None:
        return None
    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise InputError("--size", text, "expected WxH, e.g. 800x600") from None
    if not (8 <= w <= 8192 and 8 <= h <= 8192):
        raise InputError("--size", text, "width and height must be 8..8192 px")
    return w, h


def _names(args, run, snapshot: bool) -> tuple[list[str] | None, list[str] | None]:
    """(layer names to build, names shown at first) from --layers and --preset."""
    # Imported when the command runs: the CLI imports every command module to build its parser.
    from workbench.stages.runfolder import available, default_shown

    names = [n.strip() for n in args.layers.split(",") if n.strip()] if args.layers else None
    if names is None and snapshot:
        names = [n for n in default_shown(available(run)) if n != "cameras"]
    shown = None
    if args.preset:
        preset = f"preset:{args.preset}"
        have = [n.split(":", 1)[1] for n in available(run) if n.startswith("preset:")]
        if args.preset not in have:
            raise InputError(run.root, "--preset", f"this run has no preset {args.preset!r} "
                                                   f"(available: {', '.join(have) or 'none: the run has no expressions stage'})")
        shown = (list(names) if names is not None else default_shown(available(run))) + [preset]
        if snapshot:  # the posed preset replaces the neutral head
            shown = [n for n in shown if n not in ("textured", "fitted", "generic")]
            names = shown
        elif names is not None:
            names.append(preset)
    return names, shown


def main(args: argparse.Namespace) -> int:
    # Imported when the command runs: the CLI imports every command module to build its parser.
    from workbench.stages.runfolder import RunFolder, build_layers

    if args.snapshot is not None:
        _check_writable(args.snapshot)
    if args.snapshot is None and (args.camera or args.size):
        raise InputError("workbench view", "--camera/--size", "only with --snapshot OUT.png")
    if args.snapshot is None:
        from workbench.viewer import display_available

        if not display_available():
            print("error: no display (DISPLAY / WAYLAND_DISPLAY unset); use --snapshot OUT.png for a headless picture",
                  file=sys.stderr)
            return EXIT_BAD_INPUT
    run = RunFolder(args.run_dir)
    names, shown = _names(args, run, args.snapshot is not None)
    layers = build_layers(run, names, shown)
    if args.snapshot is None:
        from workbench.viewer import show

        show(layers, title=f"workbench view {args.run_dir}")
        return 0
    from workbench.io.images import write_png
    from workbench.render.layers import legend_entries
    from workbench.render.legend import INK, legend, scale_bar, with_key
    from workbench.render.snapshot import framing_camera, framing_sphere, snapshot
    from workbench.render.views import px_per_mm, resized

    size = _size(args.size)
    if args.camera:
        cam = run.camera(args.camera)
        if size is not None:
            cam = resized(cam, *size)
    else:
        cam = framing_camera(layers, size or (800, 800), args.azimuth, args.elevation)
    picture = snapshot(layers, cam, supersample=max(1, args.supersample))
    if not args.no_legend:
        picture = scale_bar(picture, px_per_mm(cam, framing_sphere(layers)[0]), INK, "at the centre")
        entries = legend_entries([layer.name for layer in layers])
        if entries:
            picture = with_key(picture, legend(entries, picture.shape[0], "layers"))
    try:
        write_png(args.snapshot, picture)
    except OSError as e:  # e.g. a read-only folder (the check above cannot see one when run as root)
        raise InputError(args.snapshot, "--snapshot", f"cannot write the picture ({e.strerror or e})") from None
    if not getattr(args, "quiet", False):
        print(f"wrote {args.snapshot} ({picture.shape[1]}x{picture.shape[0]} px; layers: {', '.join(layer.name for layer in layers)})")
    return 0


def _check_writable(path: Path) -> None:
    """Stop before any rendering unless ``path`` can be a new or replaced file: its folder exists
    and is writable, and it is not a folder itself."""
    folder = path.absolute().parent
    if path.is_dir():
        raise InputError(path, "--snapshot", "is a folder; give the picture's file name (OUT.png)")
    if not folder.is_dir():
        raise InputError(path, "--snapshot", f"its folder {folder} does not exist or is not a folder")
    if not os.access(folder, os.W_OK):
        raise InputError(path, "--snapshot", f"its folder {folder} is not writable")
