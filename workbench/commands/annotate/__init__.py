"""``workbench annotate RIG_DIR``: place and correct landmarks in every view, in a local web page.

    workbench annotate RIG_DIR [--run RUN_DIR] [--port 8765] [--host 127.0.0.1] [--no-browser]
    workbench annotate --mesh MESH --out LANDMARKS.json [--units auto|mm|cm|m] [--port ...] [--no-browser]

Serves the page on http://HOST:PORT/ (Flask; every asset from the package, nothing from the
network) until Ctrl+C. Points are pre-filled from the rig's landmark files, else the run's
triangulated points projected into each view (``--run``), else detection (the ``detect`` extra).
With cameras (``--run``, or prior K, R, t in rig.yaml) the page draws the selected point's
epipolar lines from the other views and each mark's error after a live re-triangulation. Saving
(Ctrl+S) writes the rig's landmark files (see :mod:`~workbench.commands.annotate.session`).

With ``--mesh`` the page shows renderings of a head mesh from virtual cameras around it
(:mod:`~workbench.commands.annotate.mesh_views`), pre-filled from LANDMARKS.json when it exists,
and saving writes the marked points' surface points there as ``workbench card`` reads them
(:mod:`~workbench.commands.annotate.mesh_points`).
Bad input exits with code 2 and one line naming the file and field.
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

LOOPBACK = ("127.0.0.1", "localhost", "::1")
"""Addresses only this machine reaches."""
HELP = "mark and correct landmarks in every view in a local web page (Ctrl+S saves the landmark files)"


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser("annotate", help=HELP, description=HELP)
    p.add_argument("rig_dir", metavar="RIG_DIR", type=Path, nargs="?", help="rig folder (holding rig.yaml); or give --mesh")
    p.add_argument("--run", type=Path, metavar="RUN_DIR", help="a run of this rig: its cameras (epipolar lines, "
                   "re-triangulation) and triangulated points (pre-fill)")
    p.add_argument("--mesh", type=Path, metavar="MESH", help="instead of a rig: pick the landmarks on renderings of this "
                   "head mesh (.obj, .ply or .glb, in the head frame: +x the subject's left, +y up, +z out of the face)")
    p.add_argument("--out", type=Path, metavar="LANDMARKS.json", help="with --mesh: the landmark file for workbench card "
                   "(pre-fills the page when it exists)")
    p.add_argument("--units", choices=("auto", "mm", "cm", "m"), default="auto",
                   help="with --mesh: the mesh's units (auto: as workbench card decides them)")
    p.add_argument("--port", type=int, default=8765, help="port to serve on (0: any free port; default 8765)")
    p.add_argument("--host", default="127.0.0.1", help="address to serve on (default 127.0.0.1: this machine only)")
    p.add_argument("--no-browser", action="store_true", help="do not open the page in a browser")
    p.set_defaults(func=main)
    return p


def main(args: argparse.Namespace) -> int:
    """Run ``workbench annotate``; bad input raises :class:`~workbench.errors.InputError`."""
    import webbrowser

    from werkzeug.serving import make_server

    from workbench.commands.annotate.server import create_app
    from workbench.errors import InputError

    if not getattr(args, "verbose", False):  # the development server's line per request only with -v
        logging.getLogger("werkzeug").setLevel(logging.WARNING)
    if not 0 <= args.port <= 65535:
        raise InputError("--port", str(args.port), "expected 0..65535")
    session = _session(args)
    try:
        server = make_server(args.host, args.port, create_app(session), threaded=True)
    except OSError as e:
        raise InputError("--port", str(args.port), f"cannot serve on {args.host}:{args.port} ({e.strerror or e})") from None
    url = f"http://{args.host}:{server.server_port}/"
    quiet = getattr(args, "quiet", False)
    if not quiet:
        for v in session.views:
            print(f"annotate: {v.name}: {len(v.points)} points from {v.source}")
        for note in session.notes:
            print(f"annotate: {note}")
        print(f"annotate: serving {url} (Ctrl+C stops; unsaved marks are lost)")
    if args.host not in LOOPBACK:
        print(f"annotate: warning: --host {args.host} lets other machines open the page and save into the rig", file=sys.stderr)
    if not args.no_browser:
        webbrowser.open(url)
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        server.server_close()
    return 0


def _session(args: argparse.Namespace):
    """The rig's session, or with ``--mesh`` the mesh's; the options must fit the one asked for."""
    from workbench.commands.annotate.session import open_session
    from workbench.errors import InputError

    if (args.rig_dir is None) == (args.mesh is None):
        raise InputError("annotate", "RIG_DIR", "give a rig folder or --mesh MESH --out LANDMARKS.json (one of the two)")
    if args.mesh is None:
        if args.out is not None:
            raise InputError("annotate", "--out", "goes with --mesh (a rig's landmark files are named in its rig.yaml)")
        return open_session(args.rig_dir, args.run)
    from workbench.commands.annotate.mesh_views import VIEWS, MeshRequest, open_mesh_session

    if args.out is None:
        raise InputError(args.mesh, "--out", "give --out LANDMARKS.json, the file saving writes")
    if args.run is not None:
        raise InputError(args.mesh, "--run", "goes with a rig folder, not --mesh")
    if not getattr(args, "quiet", False):  # the renders take some seconds: say so before them
        print(f"annotate: rendering {args.mesh} from {len(VIEWS)} views", flush=True)
    return open_mesh_session(MeshRequest(args.mesh, args.out, args.units))
