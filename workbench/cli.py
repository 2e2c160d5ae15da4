"""The ``workbench`` command.

    workbench run PIPELINE.yaml [--set stage.key=value ...] [--out DIR] [--force]
    workbench config PIPELINE.yaml [--set ...]     # the resolved config, defaults filled in
    workbench config --doc                         # every stage's keys, defaults and docs
    workbench synth RIG_DIR [...]                  # synthetic rig captures with ground truth
    workbench check-colmap RUN_DIR                 # COLMAP export + cross-check
    workbench view RUN_DIR [--snapshot OUT.png]    # Open3D viewer of the debug layers, or a headless picture
    workbench batch PIPELINE.yaml RIG... [--workers N | --scheduler ADDR]   # many subjects on a Dask cluster
    workbench animate RUN_DIR TAKE.csv [--out anim.glb]   # a Live Link Face take on the head's ARKit shapes
    workbench annotate RIG_DIR [--run RUN_DIR]    # mark and correct landmarks in a local web page
    workbench card MESH --landmarks FILE --out CARD_DIR   # a generic-model card from your own head mesh

Bad input exits with code 2 and one line naming the file and field; ``-v`` adds tracebacks.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import shlex
import signal
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

# The workbench's linear algebra is many small solves: OpenBLAS threads only add overhead on
# them (many times slower on few cores). Set before NumPy is imported; a user's value wins.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from workbench.errors import EXIT_BAD_INPUT, InputError
from workbench.progress import console, progress_for, setup_logging

log = logging.getLogger("workbench")

# Subcommands that live with their subpackage: name -> module with add_parser(sub) and main(args).
PLUGINS = ("workbench.synth.cli", "workbench.commands.check_colmap", "workbench.commands.view", "workbench.capture.cli",
           "workbench.commands.batch", "workbench.commands.animate", "workbench.commands.annotate",
           "workbench.generic.cli")


def _common(top: bool = False) -> argparse.ArgumentParser:
    """-v/-q for the top parser (defaults False) and for subcommands (no defaults: a subcommand
    must not reset ``workbench -q run ...`` to not-quiet)."""
    p = argparse.ArgumentParser(add_help=False)
    g = p.add_mutually_exclusive_group()
    default = False if top else argparse.SUPPRESS
    g.add_argument("-v", "--verbose", action="store_true", default=default, help="debug output and tracebacks")
    g.add_argument("-q", "--quiet", action="store_true", default=default, help="warnings and errors only")
    return p


def build_parser() -> argparse.ArgumentParser:
    common = _common()
    parser = argparse.ArgumentParser(prog="workbench", description=__doc__.split("\n\n")[0], parents=[_common(top=True)])
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    r = sub.add_parser("run", parents=[common], help="run a pipeline")
    r.add_argument("pipeline", type=Path, help="pipeline YAML file")
    r.add_argument("--set", dest="overrides", action="append", default=[], metavar="STAGE.KEY=VALUE",
                   help="override a config value (repeatable)")
    r.add_argument("--out", type=Path, help="run folder (default: runs/<name>)")
    r.add_argument("--force", action="store_true", help="redo every stage even if unchanged")
    r.add_argument("--calibration-from", type=Path, metavar="RUN",
                   help="take the calibrate stage from run folder RUN when it has this run's key "
                        "(the same rig document, calibration images and calibrate settings)")
    r.set_defaults(func=cmd_run)

    c = sub.add_parser("config", parents=[common], help="print the resolved pipeline config")
    c.add_argument("pipeline", type=Path, nargs="?", help="pipeline YAML file")
    c.add_argument("--set", dest="overrides", action="append", default=[], metavar="STAGE.KEY=VALUE")
    c.add_argument("--doc", action="store_true", help="print every stage's keys with defaults and docs")
    c.set_defaults(func=cmd_config)

    for modname in PLUGINS:
        p = importlib.import_module(modname).add_parser(sub)
        for a in common._actions:
            if a.dest in ("verbose", "quiet") and not any(x.dest == a.dest for x in p._actions):
                p._add_action(a)
    return parser


def registry():
    # The stages (Open3D, OpenCV, pycolmap) load only for the commands that run them, not for every
    # parser build (`workbench --help`, the plugins).
    from workbench.stages import STAGES

    return STAGES


def cmd_config(args: argparse.Namespace) -> int:
    # Loaded when the command runs, like registry()'s stages.
    from workbench.config import describe, load_pipeline

    if args.doc:
        sys.stdout.write(describe(registry()))
        return 0
    if args.pipeline is None:
        raise InputError("workbench config", "PIPELINE", "give a pipeline file or --doc")
    with _overrides_named(args):
        sys.stdout.write(load_pipeline(args.pipeline, registry(), args.overrides).dump())
    return 0


@contextmanager
def _overrides_named(args: argparse.Namespace) -> Iterator[None]:
    """An :class:`InputError` about a value a ``--set`` gave names that ``--set``, not the pipeline file."""
    from workbench.config import blame_overrides

    try:
        yield
    except InputError as e:
        raise blame_overrides(e, Path(args.pipeline).resolve(), args.overrides) from None


def _calibration_source(run: Path | None, pipe) -> dict[str, Path]:
    """``reuse`` for :func:`~workbench.pipeline.run_pipeline` from ``--calibration-from RUN``."""
    if run is None:
        return {}
    if "calibrate" not in pipe.stages:
        raise InputError(run, "--calibration-from", "the pipeline has no calibrate stage to take")
    if not (run / "calibrate" / "manifest.json").is_file():
        raise InputError(run, "--calibration-from", "no finished calibrate stage here (expected a run folder holding calibrate/manifest.json)")
    return {"calibrate": run}


def _command(args: argparse.Namespace) -> str:
    """The ``workbench run`` command line that ``args`` stand for (for the run record)."""
    words = ["workbench", "run", str(args.pipeline)]
    for o in args.overrides:
        words += ["--set", o]
    words += ["--out", str(args.out)] if args.out is not None else []
    words += ["--calibration-from", str(args.calibration_from)] if args.calibration_from is not None else []
    return shlex.join(words + (["--force"] if args.force else []))


def cmd_run(args: argparse.Namespace) -> int:
    # Loaded when the command runs, like registry()'s stages.
    from workbench.config import load_pipeline
    from workbench.pipeline import run_pipeline

    stages = registry()
    with _overrides_named(args):
        pipe = load_pipeline(args.pipeline, stages, args.overrides)
        out = args.out if args.out is not None else Path("runs") / pipe.name
        reuse = _calibration_source(args.calibration_from, pipe)
        metrics = run_pipeline(pipe, stages, out, force=args.force, progress=progress_for(args.quiet), command=_command(args),
                               reuse=reuse)
    ran = [s for s in pipe.stages if not metrics[s]["skipped"]]
    skipped = [s for s in pipe.stages if metrics[s]["skipped"]]
    if not args.quiet:
        console.print(f"[bold]{pipe.name}[/]: {len(ran)} stage(s) ran, {len(skipped)} unchanged and skipped"
                      f"{' (' + ', '.join(skipped) + ')' if skipped else ''}; results in {out}/")
    return 0


def _quiet_sigterm() -> None:
    """Give SIGTERM back its default action (end the process, print nothing).

    pycolmap's glog replaces the handler when pycolmap is first imported with one that prints a
    30-line stack trace, so ``kill`` of a run or of the annotate server looked like a crash; it is
    imported once here, first, and the default restored. Stages are atomic, so a run ended this
    way leaves no half-written file.
    """
    import pycolmap  # noqa: F401  (the import installs glog's handlers)

    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    setup_logging(verbose=args.verbose, quiet=args.quiet)
    if threading.current_thread() is threading.main_thread():
        _quiet_sigterm()
    try:
        return int(args.func(args) or 0)
    except InputError as e:
        if args.verbose:
            log.exception("bad input")
        print(f"error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except Exception as e:  # noqa: BLE001 - the one place that turns crashes into a line
        if args.verbose:
            raise
        print(f"error: internal error ({type(e).__name__}: {e}); run again with -v for the traceback", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
