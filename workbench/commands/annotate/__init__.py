"""``workbench annotate RIG_DIR``: place and correct landmarks in every view, in a local web page.

    workbench annotate RIG_DIR [--run RUN_DIR] [--port 8765] [--host 127.0.0.1] [--no-browser]

Serves the page on http://HOST:PORT/ (Flask; every asset from the package, nothing from the
network) until Ctrl+C. Points are pre-filled from the rig's landmark files, else the run's
triangulated points projected into each view (``--run``), else detection (the ``detect`` extra).
With cameras (``--run``, or prior K, R, t in rig.yaml) the page draws the selected point's
epipolar lines from the other views and each mark's error after a live re-triangulation. Saving
(Ctrl+S) writes the rig's landmark files (see :mod:`~workbench.commands.annotate.session`).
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
    p.add_argument("rig_dir", metavar="RIG_DIR", type=Path, help="rig folder (holding rig.yaml)")
    p.add_argument("--run", type=Path, metavar="RUN_DIR", help="a run of this rig: its cameras (epipolar lines, "
                   "re-triangulation) and triangulated points (pre-fill)")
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
    from workbench.commands.annotate.session import open_session
    from workbench.errors import InputError

    if not getattr(args, "verbose", False):  # the development server's line per request only with -v
        logging.getLogger("werkzeug").setLevel(logging.WARNING)
    if not 0 <= args.port <= 65535:
        raise InputError("--port", str(args.port), "expected 0..65535")
    session = open_session(args.rig_dir, args.run)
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
