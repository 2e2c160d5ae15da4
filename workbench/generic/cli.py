"""``workbench card MESH --landmarks FILE --out CARD_DIR [--units mm|cm|m|auto]``: a model card from your own head mesh.

See :mod:`workbench.generic.card_maker` for what the card holds and what is checked. Bad input
exits with code 2 and one line; nothing is written then.
"""

from __future__ import annotations

import argparse
from pathlib import Path

CARD_HELP = "a generic-model card (regions, jaw, muscles, UV atlas) from your own head mesh and its landmarks"


def add_parser(sub) -> argparse.ArgumentParser:
    """Register ``card`` on an ``argparse`` subparsers object."""
    p = sub.add_parser("card", help=CARD_HELP, description=CARD_HELP)
    p.add_argument("mesh", metavar="MESH", type=Path, help="head mesh: .obj, .ply or .glb (any topology; UVs kept when present)")
    p.add_argument("--landmarks", type=Path, required=True, metavar="FILE",
                   help='JSON {name: vertex_index} or {name: [x, y, z]} (mesh units): iBUG "0".."67" required, ear_* optional')
    p.add_argument("--out", type=Path, required=True, metavar="CARD_DIR", help="folder for model.yaml, model.ply, model.npz (new or empty)")
    p.add_argument("--units", choices=("auto", "mm", "cm", "m"), default="auto",
                   help="the mesh's units (auto: from the outer eye-corner distance, about 90 mm)")
    p.set_defaults(func=main)
    return p


def main(args: argparse.Namespace) -> int:
    """Run ``workbench card``; bad input raises :class:`~workbench.errors.InputError`."""
    from workbench.generic.card_maker import CardRequest, make_card

    report = make_card(CardRequest(args.mesh, args.landmarks, args.out, args.units))
    for w in report.warnings:
        print(f"card: warning: {w}")
    if not getattr(args, "quiet", False):
        for line in report.lines:
            print(f"card: {line}")
        print(f"next: set `generic: {args.out / 'model.yaml'}` in your pipeline")
    return 0
