"""``workbench targets OUT_DIR`` and ``workbench init RIG_DIR --images DIR``: the first steps of your own capture.

    workbench targets OUT_DIR [--board 18x13 --square-mm 15 --marker-mm 11 --dictionary DICT_4X4_250]
                              [--object 7x5 --object-square-mm 30 --object-marker-mm 22
                               --object-dictionary DICT_5X5_1000 --gap-mm 15] [--margin-mm 10] [--dpi 300]
    workbench init RIG_DIR --images DIR [--calib DIR] [--targets rig_calibration.yaml] [--link]

Defaults of ``targets`` are the shipped sample rig's board and object. Bad values exit with
code 2 and one line.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from workbench.errors import InputError

TARGETS_HELP = "print-ready ChArUco board and calibration-object plates at true scale, with rig_calibration.yaml"
INIT_HELP = "a rig folder (rig.yaml with comments, copied images) from a folder of captures and calibration shots"


def add_parser(sub) -> argparse.ArgumentParser:
    """Register ``targets`` and ``init`` on an ``argparse`` subparsers object; returns the ``init`` parser."""
    t = sub.add_parser("targets", help=TARGETS_HELP, description=TARGETS_HELP)
    t.add_argument("out_dir", metavar="OUT_DIR", type=Path, help="folder for the print files (created)")
    g = t.add_argument_group("planar board (default: the sample rig's)")
    g.add_argument("--board", metavar="COLSxROWS", help="squares along x and y, e.g. 18x13")
    g.add_argument("--square-mm", type=float, help="square side, mm")
    g.add_argument("--marker-mm", type=float, help="marker side, mm (smaller than the square)")
    g.add_argument("--dictionary", help="ArUco dictionary, e.g. DICT_4X4_250")
    g.add_argument("--margin-mm", type=float, help="white quiet zone around the board, mm (default 10)")
    o = t.add_argument_group("calibration object, each of its two plates (default: the sample rig's)")
    o.add_argument("--object", metavar="COLSxROWS", help="squares of each plate, e.g. 7x5")
    o.add_argument("--object-square-mm", type=float, help="plate square side, mm")
    o.add_argument("--object-marker-mm", type=float, help="plate marker side, mm")
    o.add_argument("--object-dictionary", help="ArUco dictionary of the plates (both plates together must fit in it)")
    o.add_argument("--gap-mm", type=float, help="ridge-to-squares distance, mm, also the plates' quiet zone (default 15)")
    t.add_argument("--dpi", type=int, help="PNG resolution, pixels per inch (default 300)")
    t.set_defaults(func=main_targets)

    p = sub.add_parser("init", help=INIT_HELP, description=INIT_HELP)
    p.add_argument("rig_dir", metavar="RIG_DIR", type=Path, help="rig folder to create (absent or empty)")
    p.add_argument("--images", type=Path, required=True, metavar="DIR", help="one capture per camera: <camera>.jpg|.png")
    p.add_argument("--calib", type=Path, metavar="DIR", help="calibration shots: board_<camera>_<pose>.*, object_<camera>.* "
                   "(default: the --images folder)")
    p.add_argument("--targets", type=Path, metavar="FILE", help="rig_calibration.yaml of the printed targets "
                   "(default: the one in the calibration folder, else the sample rig's targets)")
    p.add_argument("--link", action="store_true", help="symlink the images into the rig folder instead of copying them")
    p.set_defaults(func=main_init)
    return p


def _squares(text: str | None, flag: str) -> tuple[int, int] | None:
    if text is None:
        return None
    try:
        cols, rows = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise InputError(flag, "", f"expected COLSxROWS such as 9x7, got {text!r}") from None
    return cols, rows


def targets_from_args(args: argparse.Namespace):
    """The :class:`~workbench.capture.targets.TargetSet` the flags ask for (defaults: the sample rig's)."""
    from workbench.capture.targets import default_targets, with_options

    return with_options(
        default_targets(),
        board_squares=_squares(args.board, "--board"), board_square_mm=args.square_mm, board_marker_mm=args.marker_mm,
        board_dictionary=args.dictionary,
        plate_squares=_squares(args.object, "--object"), plate_square_mm=args.object_square_mm,
        plate_marker_mm=args.object_marker_mm, plate_dictionary=args.object_dictionary,
        gap_mm=args.gap_mm, margin_mm=args.margin_mm, dpi=args.dpi,
    )


def main_targets(args: argparse.Namespace) -> int:
    """Run ``workbench targets``; bad values raise :class:`InputError`."""
    from workbench.capture.targets import ruler_check, sheet_size_mm, write_targets

    t = targets_from_args(args)
    written = write_targets(args.out_dir, t)
    if getattr(args, "quiet", False):
        return 0
    bw, bh = sheet_size_mm(t.board, t.margin_mm)
    pw, ph = sheet_size_mm(t.plate, t.gap_mm)
    print(f"targets: wrote {len(written)} files to {args.out_dir}/")
    print(f"  board.pdf          {bw:g} x {bh:g} mm; check with a ruler: {ruler_check(t.board)}")
    print(f"  object_*.pdf       two plates of {pw:g} x {ph:g} mm; check: {ruler_check(t.plate)}")
    print("  object_assembly.*  how to mount the plates; rig_calibration.yaml: the matching calibration section")
    print("print at 100 % (actual size, no fit to page); PNGs at", t.dpi, "dpi")
    return 0


def main_init(args: argparse.Namespace) -> int:
    """Run ``workbench init``; a bad folder raises :class:`InputError` naming the file."""
    from workbench.capture.init import InitOptions, init_rig

    report = init_rig(args.rig_dir, InitOptions(images=args.images, calib=args.calib, targets=args.targets, link=args.link))
    if not getattr(args, "quiet", False):
        for line in report.lines:
            print(f"init: {line}")
        print(f"next: {report.next_command}")
    return 0
