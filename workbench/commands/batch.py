"""``workbench batch``: one pipeline over many rigs on a Dask cluster, one summary for the set.

    workbench batch PIPELINE.yaml RIG... [--out DIR] [--workers N | --scheduler ADDRESS] [--set ...] [--force]

``RIG``: rig files, folders holding a ``rig.yaml``, glob patterns (quoted), or ``@FILE``, a text
file of such paths (one a line, ``#`` comments). Subject = the rig folder's name (they must
differ). Each subject runs exactly as ``workbench run PIPELINE --set rig=RIG --out OUT/<subject>``
would (atomic stages, cache, resume), in a Dask worker process: a ``LocalCluster`` of ``--workers``
processes (default: the machine's cores), one thread each, or the cluster at ``--scheduler``
(``dask scheduler`` and ``dask worker`` on other machines, sharing the filesystem the paths name).
Workers inherit ``OPENBLAS_NUM_THREADS=1`` as the CLI sets it.

Subjects captured with one rig calibrate once: subjects whose calibrate stage has one cache key
(:func:`workbench.pipeline.stage_keys`: the same rig document, calibration images and settings,
whatever their face images) share a calibration run, ``OUT/_shared/calibrate-<first subject>/``,
made by one worker before their runs start; each of them then takes its calibrate stage from
there (copied and checked, :func:`workbench.pipeline.run_pipeline`'s ``reuse``), so its run
folder is byte-identical to a serial run's and its calibrate stage counts as skipped.

A subject's bad input is its own: its one line is recorded and the others go on (exit 2 at the
end when any failed). A worker lost mid-run is Dask's to survive: the subject is retried up to
:data:`RETRIES` times and, its stages being atomic, resumes from the last finished one.

Writes ``OUT/batch.json`` (every subject: status, error line, stage times, key figures; the
shared calibration runs),
``OUT/batch.csv`` (the same as one row a subject) and ``OUT/index.html`` (one self-contained page:
:mod:`workbench.report.batch`).
"""

from __future__ import annotations

import argparse
import csv
import glob
import importlib
import multiprocessing
import os
import time
from dataclasses import dataclass, replace
from pathlib import Path

from workbench.errors import EXIT_BAD_INPUT, InputError
from workbench.io.jsonfile import write_json

RETRIES = 2
"""Times a subject is resubmitted when its worker dies (not when its input is bad)."""
WARM_MODULES = ("workbench.stages", "workbench.pipeline", "workbench.config")
"""What a subject's run imports (the stages pull in NumPy, SciPy, Open3D, OpenCV, pycolmap):
imported before the local workers are forked, so they start with it."""

SHARED = "_shared"
"""Folder of the batch folder holding the run folders of stages shared by several subjects."""

KEY_FIGURES = (
    "calibrate.reproj_rms_px", "triangulate.reproj_rms_px", "triangulate.rmse_mm",
    "fit.landmark_residual_mm.rbf.median", "fit.surface_err_mm.median", "fit.surface_err_mm.p95",
    "texture.sampled_fraction", "texture.bg_leak_fraction", "texture.heldout_psnr_db",
)
"""Dotted metrics.json paths in the summary, where the pipeline has them."""


@dataclass(frozen=True)
class Subject:
    """One rig of the batch: its name (the rig folder's), rig file and run folder."""

    name: str
    rig: Path
    out: Path


def expand_rigs(items: list[str], out: Path) -> list[Subject]:
    """The subjects named by ``items`` (files, folders, globs, ``@list`` files), in the given order."""
    paths: list[Path] = []
    for item in items:
        if item.startswith("@"):
            listing = Path(item[1:])
            if not listing.is_file():
                raise InputError(listing, "RIG", "rig list file not found")
            lines = [ln.split("#")[0].strip() for ln in listing.read_text(encoding="utf-8").splitlines()]
            paths += [(listing.parent / ln) for ln in lines if ln]
        elif any(c in item for c in "*?["):
            found = sorted(glob.glob(item))
            if not found:
                raise InputError("workbench batch", "RIG", f"no rig matches {item!r}")
            paths += [Path(p) for p in found]
        else:
            paths.append(Path(item))
    subjects, seen = [], {}
    for p in paths:
        rig = (p / "rig.yaml") if p.is_dir() else p
        if not rig.is_file():
            raise InputError(p, "RIG", "no rig file here (a rig.yaml, or a folder holding one)")
        rig = rig.absolute()  # not resolved: a folder of links to another rig is a subject of its own name
        name = rig.parent.name
        if name == SHARED:
            raise InputError(rig, "RIG", f"subject name {SHARED!r} (the rig folder's name) is the batch's folder of shared stages")
        if name in seen:
            raise InputError(rig, "RIG", f"subject name {name!r} (the rig folder's name) is also {seen[name]}")
        seen[name] = rig
        subjects.append(Subject(name, rig, (out / name).absolute()))
    if not subjects:
        raise InputError("workbench batch", "RIG", "no rigs given")
    return subjects


@dataclass(frozen=True)
class Share:
    """A shared calibration run while the batch submits: its run folder and its Dask future."""

    run: Path
    ready: object


def run_subject(pipeline: str, subject: Subject, overrides: tuple[str, ...], force: bool, share: Path | None = None,
                only_calibrate: bool = False, after: object = None) -> dict:
    """Run the pipeline on one subject (in a worker); its summary row (never raises for bad input).

    ``share``: the shared calibration run folder to take the calibrate stage from (see the
    module's docs). ``only_calibrate``: run the pipeline's calibrate stage alone (a shared
    calibration run). ``after``: unused; a Dask future passed here (the shared calibration's)
    makes Dask run this subject after it.
    """
    from workbench.config import load_pipeline
    from workbench.pipeline import run_pipeline
    from workbench.stages import STAGES

    t0 = time.perf_counter()
    row = {"subject": subject.name, "rig": str(subject.rig), "run": str(subject.out), "status": "ok", "error": None}
    if share is not None:
        row["calibration_from"] = str(share)
    try:
        pipe = load_pipeline(pipeline, STAGES, [*overrides, f"rig={subject.rig}"])
        if only_calibrate:
            pipe = replace(pipe, config=pipe.config.model_copy(update={"stages": ["calibrate"]}))
        reuse = {"calibrate": Path(share)} if share is not None else None
        command = f"workbench batch {pipeline} ({'calibration shared by the subjects of' if only_calibrate else 'subject'} {subject.name}, rig {subject.rig})"
        metrics = run_pipeline(pipe, STAGES, subject.out, force=force, command=command, reuse=reuse)
    except InputError as e:
        return row | {"status": "bad input", "error": str(e), "wall_s": round(time.perf_counter() - t0, 3)}
    except Exception as e:  # noqa: BLE001 - a subject's crash is its row, not the batch's end
        return row | {"status": "error", "error": f"internal error ({type(e).__name__}: {e})", "wall_s": round(time.perf_counter() - t0, 3)}
    stages = {k: v for k, v in metrics.items() if isinstance(v, dict) and "wall_s" in v}
    return row | {"wall_s": round(time.perf_counter() - t0, 3),
                  "stage_s": {k: v["wall_s"] for k, v in stages.items()},
                  "skipped": [k for k, v in stages.items() if v.get("skipped")],
                  "figures": {k: _get(metrics, k) for k in KEY_FIGURES if _get(metrics, k) is not None}}


def _get(doc: dict, dotted: str):
    for k in dotted.split("."):
        if not isinstance(doc, dict) or k not in doc:
            return None
        doc = doc[k]
    return doc if isinstance(doc, (int, float)) and not isinstance(doc, bool) else None


def _client(workers: int | None, scheduler: str | None):
    """A Dask client: of the cluster at ``scheduler``, else of a new local cluster of processes.

    The local workers are started without the ``MALLOC_TRIM_THRESHOLD_`` Dask sets by default:
    fixing glibc's trim threshold also fixes its mmap threshold, so every large NumPy temporary is
    mapped and faulted in afresh, which made a subject's run 1.5-2x slower inside a worker than in
    ``workbench run`` (``benchmarks/bench_batch.py``; README: the same for ``dask worker``).
    Dask's statistical profiler is off in them: sampling the running task's stack every 10 ms
    takes the interpreter lock from a run that is Python between its NumPy calls.
    Where the OS can fork, they are forked from this process after it has imported the stages
    (:data:`WARM_MODULES`), so no worker pays those seconds of imports again (a spawned worker
    starts a fresh interpreter); this process runs no ray casting or BLAS before, so the workers inherit
    no thread pool.
    """
    import dask
    from dask.distributed import Client, LocalCluster

    if scheduler:
        try:
            return Client(scheduler, timeout="10s"), None
        except OSError as e:
            raise InputError("workbench batch", "--scheduler", f"no Dask scheduler at {scheduler} ({e})") from None
    n = workers or os.cpu_count() or 1
    settings = {"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,  # read by each nanny as it is made
                "distributed.worker.profile.enabled": False}
    if "fork" in multiprocessing.get_all_start_methods():
        for name in WARM_MODULES:
            importlib.import_module(name)
        settings["distributed.worker.multiprocessing-method"] = "fork"
    with dask.config.set(settings):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0", silence_logs=40)
    return Client(cluster), cluster


@dataclass(frozen=True)
class BatchOptions:
    """How a batch runs: ``--set`` overrides, ``--force``, local ``workers`` or a ``scheduler``
    address, and whether subjects of one calibrate key share one calibration run."""

    overrides: tuple[str, ...] = ()
    force: bool = False
    workers: int | None = None
    scheduler: str | None = None
    share_calibration: bool = True


def run_batch(pipeline: Path, subjects: list[Subject], out: Path, options: BatchOptions = BatchOptions(),
              say=print, progress=None) -> list[dict]:
    """Run every subject on a Dask cluster; write batch.json, batch.csv, index.html into ``out``; the rows."""
    from dask.distributed import as_completed

    from workbench.report.batch import batch_page

    out.mkdir(parents=True, exist_ok=True)
    client, cluster = _client(options.workers, options.scheduler)
    try:
        say(f"Dask dashboard: {client.dashboard_link}")
        shares = _submit_shared_calibrations(client, pipeline, subjects, out, options)
        if shares:
            say(f"{len(shares)} subjects share {len({sh.run for sh in shares.values()})} calibration run(s) in {out / SHARED}")
        futures = {client.submit(run_subject, str(pipeline), s, options.overrides, options.force, *_share_args(shares.get(s.name)),
                                 key=f"subject-{i}-{s.name}", pure=False, retries=RETRIES): s for i, s in enumerate(subjects)}
        done = as_completed(futures)
        rows = {f.key: _result(f, futures[f]) for f in (progress(done, total=len(futures), description="subjects") if progress else done)}
        shared = _shared_rows(shares, subjects)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    ordered = [rows[f.key] for f in futures]
    write_json(out / "batch.json", {"pipeline": str(pipeline), "subjects": ordered, "shared": shared})
    _write_csv(out / "batch.csv", ordered)
    (out / "index.html").write_text(batch_page(ordered, out), encoding="utf-8")
    return ordered


def calibrate_key(pipeline: str, subject: Subject, overrides: tuple[str, ...]) -> str | None:
    """The cache key a run of the subject would give its calibrate stage (in a worker, which also
    warms its imports for the runs), or None: no calibrate stage, or a pipeline or rig that does
    not load (the subject's own run reports why)."""
    from workbench.config import load_pipeline
    from workbench.pipeline import stage_keys
    from workbench.stages import STAGES

    try:
        pipe = load_pipeline(pipeline, STAGES, [*overrides, f"rig={subject.rig}"])
        return stage_keys(pipe, STAGES, upto="calibrate")["calibrate"] if "calibrate" in pipe.stages else None
    except Exception:  # noqa: BLE001 - the subject's own run reports its bad input
        return None


def calibration_groups(keys: list[str | None]) -> list[list[int]]:
    """The subjects (indices, in order) of each calibrate key that two or more of them share."""
    by_key: dict[str, list[int]] = {}
    for i, key in enumerate(keys):
        if key is not None:
            by_key.setdefault(key, []).append(i)
    return [members for members in by_key.values() if len(members) > 1]


def _submit_shared_calibrations(client, pipeline: Path, subjects: list[Subject], out: Path, options: BatchOptions) -> dict[str, Share]:
    """Submit one calibration run per group of :func:`calibration_groups` (into ``out/_shared/``,
    named for its first subject); the :class:`Share` of each subject in a group, by subject name.
    The keys are computed by the workers, one task a subject."""
    if not options.share_calibration or len(subjects) < 2:
        return {}
    try:
        keys = client.gather([client.submit(calibrate_key, str(pipeline), s, options.overrides, key=f"calibrate-key-{i}-{s.name}",
                                            pure=False, retries=RETRIES) for i, s in enumerate(subjects)])
    except Exception:  # noqa: BLE001 - workers lost again and again: every subject calibrates in its own run
        return {}
    shares: dict[str, Share] = {}
    for members in calibration_groups(keys):
        first = subjects[members[0]]
        source = Subject(first.name, first.rig, (out / SHARED / f"calibrate-{first.name}").absolute())
        ready = client.submit(run_subject, str(pipeline), source, options.overrides, options.force, None, True,
                              key=f"calibrate-{first.name}", pure=False, retries=RETRIES)
        for i in members:
            shares[subjects[i].name] = Share(source.out, ready)
    return shares


def _share_args(share: Share | None) -> tuple:
    """``run_subject``'s ``share``, ``only_calibrate`` and ``after`` arguments for a subject."""
    return () if share is None else (share.run, False, share.ready)


def _shared_rows(shares: dict[str, Share], subjects: list[Subject]) -> list[dict]:
    """One entry per shared calibration run: its row (status, error, stage time) and its subjects."""
    out: dict[Path, dict] = {}
    for name, share in shares.items():
        if share.run not in out:
            first = next(s for s in subjects if s.name == name)
            row = _result(share.ready, Subject(first.name, first.rig, share.run))
            out[share.run] = {"stage": "calibrate", "subjects": []} | {k: row.get(k) for k in ("run", "status", "error", "wall_s", "stage_s")}
        out[share.run]["subjects"].append(name)
    return list(out.values())


def _result(future, subject: Subject) -> dict:
    """The subject's row, or an error row when Dask gave up on it (its workers died ``RETRIES + 1`` times)."""
    try:
        return future.result()
    except Exception as e:  # noqa: BLE001 - a lost subject is a row, the others still count
        return {"subject": subject.name, "rig": str(subject.rig), "run": str(subject.out), "status": "error",
                "error": f"worker lost ({type(e).__name__}: {e})"}


def _write_csv(path: Path, rows: list[dict]) -> None:
    stages = sorted({k for r in rows for k in r.get("stage_s", {})})
    head = ["subject", "status", "error", "calibration_from", "wall_s"] + [f"{s}_s" for s in stages] + list(KEY_FIGURES)
    with path.open("w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(head)
        for r in rows:
            w.writerow([r["subject"], r["status"], r["error"] or "", r.get("calibration_from") or "", r.get("wall_s", "")]
                       + [r.get("stage_s", {}).get(s, "") for s in stages]
                       + [r.get("figures", {}).get(k, "") for k in KEY_FIGURES])


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser("batch", help="run a pipeline over many rigs on a Dask cluster", description=__doc__.split("\n\n")[0])
    p.add_argument("pipeline", type=Path, help="pipeline YAML file (its rig: is replaced by each RIG)")
    p.add_argument("rigs", nargs="+", metavar="RIG", help="rig files, folders, globs or @list files")
    p.add_argument("--out", type=Path, default=Path("runs/batch"), help="batch folder: one run folder per subject (default runs/batch)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--workers", type=int, help="local worker processes (default: the machine's cores)")
    g.add_argument("--scheduler", help="address of a running Dask scheduler (tcp://host:8786)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="STAGE.KEY=VALUE")
    p.add_argument("--force", action="store_true", help="redo every stage of every subject")
    p.add_argument("--no-shared-calibration", dest="share_calibration", action="store_false",
                   help="every subject calibrates on its own, even when subjects share a rig's calibration shots")
    p.set_defaults(func=main)
    return p


def main(args: argparse.Namespace) -> int:
    from workbench.progress import console, progress_for

    if args.workers is not None and args.workers < 1:
        raise InputError("workbench batch", "--workers", f"must be at least 1, got {args.workers}")
    if not args.pipeline.is_file():
        raise InputError(args.pipeline, "PIPELINE", "pipeline file not found")
    subjects = expand_rigs(args.rigs, args.out)
    quiet = getattr(args, "quiet", False)
    say = (lambda s: None) if quiet else (lambda s: console.print(s))
    options = BatchOptions(tuple(args.overrides), args.force, args.workers, args.scheduler, args.share_calibration)
    rows = run_batch(args.pipeline.resolve(), subjects, args.out, options, say, progress_for(quiet))
    bad = [r for r in rows if r["status"] != "ok"]
    for r in bad:
        console.print(f"[red]{r['subject']}[/]: {r['error']}")
    say(f"{len(rows) - len(bad)} of {len(rows)} subject(s) done; summary in {args.out / 'index.html'}")
    return EXIT_BAD_INPUT if bad else 0
