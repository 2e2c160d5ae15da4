"""The stage runner: order, content-hash caching, atomic stage folders, metrics.

A run folder ``runs/<name>/`` holds one folder per completed stage, the resolved
``config.yaml`` and ``metrics.json``. A stage's folder appears only when the stage completed:
the stage writes into ``.tmp-<stage>-<pid>/`` and the runner renames it into place, so a
failing or killed stage leaves nothing half-written and earlier results untouched.

A run that fails (any exception, e.g. an :class:`InputError` found by a stage) leaves the run
folder byte-for-byte as it was before the run started: stage folders it completed are removed
and the folders they replaced are moved back (they wait as ``.old-<stage>-<pid>/`` until the
run ends), ``config.yaml``, ``metrics.json`` and published files get their old bytes back, and
a run folder the run created is removed. An interrupted run (Ctrl-C, ``kill -9``) keeps the
stages it completed; the same command again skips them and finishes the rest.

Each stage folder carries ``manifest.json``: the stage's cache key (:func:`stage_key`: a hash of
the stage module's import closure, the stage's config section, what the stage reads of the rig,
the generic model and the keys of the upstream stages it declares), the SHA-256 of every file the
stage wrote, and its figures. A re-run whose
key is unchanged and whose files all still have their SHA-256 skips the stage (``--force`` redoes
it); a deleted or edited file makes the stage run again, and the log names the file.

A stage may also be taken from another run folder (``reuse``, e.g. ``workbench run
--calibration-from RUN``, or ``workbench batch`` for subjects of one rig): when that folder's
stage has this run's key, its files are copied in, checked against its manifest's SHA-256s, and
those that name paths are rewritten for this run folder by the stage's ``relocate``; the result is
byte-identical to running the stage here, and ``metrics.json`` marks it skipped.

Run folders are the workbench's (:mod:`workbench.run_claim`): a run goes only into a new or empty
folder or one that holds the workbench's ``.workbench-run`` marker, never into a folder holding
the rig file, and holds the folder's lock while it runs (a second run stops with "run folder busy").

``metrics.json`` schema::

    {"workbench": "<version>",
     "run": "<name>",
     "stages": ["calibrate", ...],           # the stages of this pipeline, in order
     "<stage>": {"wall_s": <float, seconds of the run that made the folder>,
                 "skipped": <bool, this invocation reused the cached folder>,
                 ...the stage's own figures (nested dicts of numbers, lists, strings)...}}

Everything in a run folder is byte-identical between runs with the same inputs, except the
``wall_s`` and ``skipped`` entries of ``metrics.json`` and the run record of a stage that
describes the run (``DESCRIBES_RUN = True``: the report's date, command and stage times, between
the markers of :func:`workbench.report.html.without_run_record`). Such a stage runs every time.

Every WARNING the ``workbench`` logger emits while a stage runs is kept in the stage's manifest
(``"warnings"``), so a skipped stage still reports the warnings of the run that made it; the
run record (:attr:`StageContext.run_record`) lists them with each stage's time.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import shutil
import time
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

import workbench
from workbench.config import Pipeline, StageConfig, inputs_of
from workbench.core.camera import Camera
from workbench.import_closure import closure_digest
from workbench.input_checks import check_rig_files
from workbench.io.images import read_mask
from workbench.io.jsonfile import dumps_json, write_json
from workbench.io.yamlfile import read_yaml
from workbench.progress import no_progress
from workbench.rig.rigfile import Rig, load_rig
from workbench.run_claim import MARKER as OWNER_MARKER
from workbench.run_claim import Claim, RunLayout, claimed_run_folder

__all__ = ["StageConfig", "StageContext", "run_pipeline", "file_digest", "tree_digest"]

log = logging.getLogger("workbench")
MANIFEST = "manifest.json"


@dataclass
class StageContext:
    """What a stage function gets besides its config section.

    Attributes
    ----------
    out : Path
        The (temporary) folder the stage writes into; renamed into place on success.
    inputs : dict[str, Path]
        Finished folders of the stage's declared upstream stages (``NEEDS`` and the ``USES``
        this run has), in pipeline order. Read them through :meth:`input`.
    rig : Rig
        The loaded rig file.
    generic_card : Path
        The generic model card.
    pipeline : Pipeline
        The whole resolved pipeline (for stages that need another stage's settings).
    log : logging.Logger
    progress : callable
        ``progress(iterable, total=None, description="", announce=False)``: a progress bar on a
        terminal, a line per phase otherwise (:func:`workbench.progress.progress_for`); named
        steps that are not a loop go through :class:`workbench.progress.Steps`.
    readers : dict[str, callable]
        The one reader (``load(folder)``) of each upstream stage's output, by stage name; the
        registry supplies them, so the runner itself imports no stage.
    run_record : dict
        This invocation so far: ``started`` (UTC, ISO 8601), ``command``, and ``stages``
        ``{name: {"wall_s", "skipped", "warnings": [str]}}`` of the stages before this one.
    """

    out: Path
    inputs: dict[str, Path]
    rig: Rig
    generic_card: Path
    pipeline: Pipeline
    log: logging.Logger = log
    progress: Callable[..., Iterable] = no_progress
    readers: Mapping[str, Callable[[Path], Any]] = field(default_factory=dict)
    run_record: dict = field(default_factory=dict)
    _loaded: dict[str, Any] = field(default_factory=dict, repr=False)

    def input(self, stage: str) -> Any:
        """The output of upstream stage ``stage`` read by that stage's ``load``, or None when this
        run has no such stage (an optional input). Read once per context."""
        if stage not in self.inputs:
            return None
        if stage not in self._loaded:
            reader = self.readers.get(stage)
            if reader is None:
                raise LookupError(f"no reader for stage {stage!r}: the registry did not supply its load()")
            self._loaded[stage] = reader(self.inputs[stage])
        return self._loaded[stage]

    def cameras(self, role: str = "capture") -> list[Camera]:
        """The calibrated cameras: the calibrate stage's rig if this run has one, else the rig file's priors."""
        calibrated = self.input("calibrate") if role == "capture" else None
        return calibrated if calibrated is not None else self.rig.cameras(role)

    def masks(self) -> dict[str, np.ndarray | None]:
        """Head masks (H, W) bool of the capture cameras, by name: the masks stage's if this run
        has one, else the rig's mask files (None for a camera without one)."""
        staged = self.input("masks")
        if staged is not None:
            return staged
        return {
            e.name: read_mask(self.rig.resolve(e.mask), (e.width, e.height), f"cameras[{i}].mask") if e.mask else None
            for i, e in enumerate(self.rig.doc.cameras)
            if e.role == "capture"
        }


def file_digest(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def tree_digest(root: Path, pattern: str = "**/*") -> str:
    """SHA-256 over the relative paths and contents of every file below ``root`` (sorted)."""
    h = hashlib.sha256()
    root = Path(root)
    for p in sorted(q for q in root.glob(pattern) if q.is_file() and "__pycache__" not in q.parts and not q.name.startswith(".")):
        h.update(p.relative_to(root).as_posix().encode())
        h.update(file_digest(p).encode())
    return h.hexdigest()


def _clean_figures(fig: Any) -> Any:
    """Make a stage's figures JSON-safe: numpy scalars to Python, NaN/inf to None."""
    if isinstance(fig, dict):
        return {str(k): _clean_figures(v) for k, v in fig.items()}
    if isinstance(fig, (list, tuple)):
        return [_clean_figures(v) for v in fig]
    if isinstance(fig, np.ndarray):
        return _clean_figures(fig.tolist())
    if isinstance(fig, np.generic):
        fig = fig.item()
    if isinstance(fig, float) and not np.isfinite(fig):
        return None
    return fig


def document_digest(path: Path) -> str:
    """Hash of a YAML document and of every file or folder it references by a relative path.

    Rig files and model cards name their images, meshes and side files as string values;
    whatever such a string names (relative to the document's folder) is part of the digest.
    """
    path = Path(path)
    h = hashlib.sha256(file_digest(path).encode())

    def strings(node: Any) -> Iterator[str]:
        if isinstance(node, str):
            yield node
        elif isinstance(node, dict):
            for v in node.values():
                yield from strings(v)
        elif isinstance(node, list):
            for v in node:
                yield from strings(v)

    seen = set()
    for s in strings(read_yaml(path)):
        if not s or len(s) > 4096 or "\n" in s or s in seen:
            continue
        seen.add(s)
        p = path.parent / s
        try:
            if p.is_file():
                h.update(f"{s}\0{file_digest(p)}".encode())
            elif p.is_dir() and s not in (".", ".."):
                h.update(f"{s}\0{tree_digest(p)}".encode())
        except OSError:
            continue
    return h.hexdigest()


def source_digest(stage: ModuleType) -> str:
    """Hash of the source a stage runs: the workbench version and the stage module's import
    closure inside the package (:mod:`workbench.import_closure`), so an edit elsewhere in the
    package keeps the stage cached. A stage module outside the package hashes its own file."""
    root = Path(workbench.__file__).parent
    h = hashlib.sha256(workbench.__version__.encode())
    name = getattr(stage, "__name__", "")
    if name.startswith("workbench."):
        h.update(closure_digest(name, root).encode())
    else:
        f = getattr(stage, "__file__", None)
        h.update(file_digest(Path(f)).encode() if f and Path(f).is_file() else name.encode())
    return h.hexdigest()


def stage_key(stage: ModuleType, pipe: Pipeline, rig_digest: str, generic_digest: str, upstream: dict[str, str]) -> str:
    """The cache key of a stage: its source (:func:`source_digest`), its config section, the rig
    and generic model digests and the keys of its declared upstream stages in this run.

    ``rig_digest`` covers what the stage reads of the rig (:func:`stage_rig_digest`): by default
    the whole rig (:func:`document_digest`: the rig file and every file it names); a stage that
    reads only part of it (calibrate: the rig document and the calibration captures, not the face
    images) defines ``rig_digest(rig)`` so that rigs differing elsewhere give it the same key.
    The rule: two runs whose keys are equal write byte-identical stage folders, up to the paths
    a stage's ``relocate`` rewrites for its run folder.
    """
    payload = {
        "stage": stage.NAME,
        "source": source_digest(stage),
        "config": pipe.section(stage.NAME).model_dump(mode="json"),
        "rig": rig_digest,
        "generic": generic_digest,
        "upstream": upstream,
    }
    return hashlib.sha256(dumps_json(payload).encode()).hexdigest()


def stage_rig_digest(stage: ModuleType, rig: Rig, whole: str) -> str:
    """The rig digest in ``stage``'s key: its own ``rig_digest(rig)`` when the stage module
    defines one (the part of the rig it reads), else ``whole`` (the rig's :func:`document_digest`)."""
    own = getattr(stage, "rig_digest", None)
    return own(rig) if own is not None else whole


def pipeline_keys(pipe: Pipeline, modules: Mapping[str, ModuleType], rig: Rig, rig_digest: str, generic_digest: str,
                  upto: str | None = None) -> dict[str, str]:
    """The cache key (:func:`stage_key`) of every stage of ``pipe`` (up to and including ``upto``),
    by name, in pipeline order. Keys depend on inputs and code only, never on outputs, so they are
    known before any stage runs."""
    keys: dict[str, str] = {}
    for name in pipe.stages[: pipe.stages.index(upto) + 1] if upto is not None else pipe.stages:
        stage = modules[name]
        upstream = {s: keys[s] for s in inputs_of(stage, pipe.stages) if s in keys}
        keys[name] = stage_key(stage, pipe, stage_rig_digest(stage, rig, rig_digest), generic_digest, upstream)
    return keys


def stage_keys(pipe: Pipeline, registry: tuple[ModuleType, ...], upto: str | None = None) -> dict[str, str]:
    """The cache keys a run of ``pipe`` would give its stages (up to and including ``upto``; reads
    the rig and the generic model card, runs nothing): equal keys of two pipelines mean a stage one
    of them finished can serve the other (``reuse`` of :func:`run_pipeline`)."""
    modules = {m.NAME: m for m in registry}
    return pipeline_keys(pipe, modules, load_rig(pipe.rig), document_digest(pipe.rig), document_digest(pipe.generic), upto)


def _read_manifest(folder: Path) -> dict | None:
    try:
        return json.loads((folder / MANIFEST).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def _manifest(folder: Path, key: str, figures: dict) -> dict:
    files = {
        p.relative_to(folder).as_posix(): file_digest(p)
        for p in sorted(folder.rglob("*"))
        if p.is_file() and p.name != MANIFEST
    }
    return {"key": key, "files": files, "figures": figures}


def _intact(name: str, folder: Path, manifest: dict) -> bool:
    """Whether every file ``manifest`` lists is in ``folder`` with the SHA-256 it lists; logs the
    first one that is missing or changed (the stage is then redone instead of skipped)."""
    files = manifest.get("files")
    if not isinstance(files, dict):
        log.warning("%s: its manifest lists no files; redoing the stage", name)
        return False
    for rel, digest in files.items():
        p = folder / rel
        if not p.is_file():
            log.warning("%s: %s is missing since the stage ran; redoing the stage", name, p)
            return False
        if file_digest(p) != digest:
            log.warning("%s: %s changed since the stage ran; redoing the stage", name, p)
            return False
    return True


def clean_stale(run_dir: Path) -> None:
    """Remove temporary folders left by an interrupted earlier run."""
    if run_dir.is_dir():
        for p in run_dir.iterdir():
            if p.name.startswith((".tmp-", ".old-")) and p.is_dir():
                shutil.rmtree(p, ignore_errors=True)
            elif p.name.startswith(".") and ".tmp" in p.name and p.is_file():
                p.unlink(missing_ok=True)


def run_pipeline(
    pipe: Pipeline,
    registry: tuple[ModuleType, ...],
    run_dir: Path,
    force: bool = False,
    progress: Callable[..., Iterable] | None = None,
    on_stage: Callable[[str, str, float], None] | None = None,
    command: str = "",
    reuse: Mapping[str, Path] | None = None,
) -> dict:
    """Run the pipeline's stages in order into ``run_dir``; returns the metrics dict.

    Parameters
    ----------
    pipe : the resolved pipeline.
    registry : the stage modules (``NAME``, ``NEEDS``, optional ``USES``, ``Config``, ``run``,
        optional ``check``, ``evaluate`` and ``load``, the one reader of a stage's output).
    run_dir : the run folder: created, or an existing run folder of the workbench; any other
        folder is refused, and the run holds the folder's lock throughout (:mod:`workbench.run_claim`).
    force : redo every stage even when its cache key is unchanged.
    on_stage : called as ``on_stage(stage, status, seconds)`` with status "done" or "skipped".
    command : the command line that started the run, for the run record (the report shows it).
    reuse : ``{stage: other run folder}``: take the stage from that folder when its finished
        stage there has this run's key (copied and checked, see the module's docs; even with
        ``force``, the named folder being the source the caller chose); otherwise the stage is
        skipped or run here as usual.

    Stages may define ``PUBLISH``: names of files in their folder that are also copied to the
    run folder's root (``report.html``).

    Stages may define ``check(ctx, cfg)``: it runs for every stage of the pipeline before any
    stage runs, so bad input that can be seen up front stops the run before any work. Before
    them every camera's image, mask and landmark file is checked
    (:func:`workbench.input_checks.check_rig_files`); a stage that sets ``COLOUR_IMAGES = True``
    needs the capture images in colour.
    """
    modules = {m.NAME: m for m in registry}
    readers = {m.NAME: m.load for m in registry if hasattr(m, "load")}
    rig = load_rig(pipe.rig)
    rig_digest = document_digest(pipe.rig)
    generic_digest = document_digest(pipe.generic)
    run_dir = Path(run_dir)
    record = {"started": datetime.now(timezone.utc).isoformat(timespec="seconds"), "command": command, "stages": {}}

    def context(name: str, out: Path) -> StageContext:
        declared = inputs_of(modules[name], pipe.stages)
        inputs = {s: run_dir / s for s in pipe.stages[: pipe.stages.index(name)] if s in declared}
        return StageContext(out=out, inputs=inputs, rig=rig, generic_card=pipe.generic, pipeline=pipe,
                            progress=progress or no_progress,
                            readers={s: readers[s] for s in inputs if s in readers},
                            run_record={**record, "stages": dict(record["stages"])})

    root_files = ("config.yaml", "metrics.json", *(r for m in modules.values() for r in getattr(m, "PUBLISH", ())))
    layout = RunLayout(stages=tuple(modules), root_files=root_files,
                       inputs={"rig file": Path(pipe.rig), "generic model card": Path(pipe.generic)})
    with claimed_run_folder(run_dir, layout) as claim:  # a folder not ours, or busy, stops before any check
        try:  # up-front checks: they write nothing; the claim is undone if they fail
            check_rig_files(rig, colour=any(getattr(modules[n], "COLOUR_IMAGES", False) for n in pipe.stages))
            for name in pipe.stages:
                check = getattr(modules[name], "check", None)
                if check is not None:
                    check(context(name, run_dir / name), pipe.section(name))
        except Exception:
            claim.undo()
            raise
        clean_stale(run_dir)
        saved = {r: (run_dir / r).read_bytes() if (run_dir / r).is_file() else None for r in root_files}
        replaced: list[tuple[Path, Path | None]] = []  # (stage folder made by this run, its predecessor moved aside)
        try:
            keys = pipeline_keys(pipe, modules, rig, rig_digest, generic_digest)
            run = _Run(pipe, modules, run_dir, context, keys, force, on_stage, replaced, record["stages"], dict(reuse or {}))
            metrics = _run_stages(run, has_ground_truth=bool(getattr(rig.doc, "ground_truth", None)))
        except Exception:
            _roll_back(run_dir, replaced, saved, claim)
            raise
        for _, old in replaced:
            if old is not None:
                shutil.rmtree(old, ignore_errors=True)
    return metrics


def _roll_back(run_dir: Path, replaced: list[tuple[Path, Path | None]], saved: dict[str, bytes | None],
               claim: Claim) -> None:
    """Put the run folder back as it was before this run (a failed run changes nothing).

    Stage folders this run completed are removed and their predecessors moved back; the root
    files (config.yaml, metrics.json, published files) get their old bytes back; a run folder
    this run created is removed, a marker it added is removed (:meth:`Claim.undo`).
    """
    for final, old in reversed(replaced):
        shutil.rmtree(final, ignore_errors=True)
        if old is not None:
            os.rename(old, final)
    if claim.created is None:
        for rel, data in saved.items():
            p = run_dir / rel
            if data is None:
                p.unlink(missing_ok=True)
            elif not p.is_file() or p.read_bytes() != data:
                tmp = run_dir / f".{rel}.tmp"
                tmp.write_bytes(data)
                os.replace(tmp, p)
    claim.undo()


@dataclass
class _Run:
    """The state one invocation of :func:`run_pipeline` threads through its stages."""

    pipe: Pipeline
    modules: dict[str, ModuleType]
    run_dir: Path
    context: Callable[[str, Path], StageContext]
    keys: dict[str, str]
    force: bool = False
    on_stage: Callable[[str, str, float], None] | None = None
    replaced: list[tuple[Path, Path | None]] = field(default_factory=list)
    record: dict[str, dict] = field(default_factory=dict)
    reuse: dict[str, Path] = field(default_factory=dict)


class _Warnings(logging.Handler):
    """Collects the WARNING (and worse) messages of the ``workbench`` logger, the temporary stage
    folder's path written as the final one (so that a manifest's warnings are reproducible)."""

    def __init__(self) -> None:
        super().__init__(logging.WARNING)
        self.messages: list[str] = []
        self.rename = ("", "")

    def emit(self, record: logging.LogRecord) -> None:
        msg = record.getMessage()
        self.messages.append(msg.replace(*self.rename) if self.rename[0] else msg)


def _run_stages(run: _Run, has_ground_truth: bool) -> dict:
    """Run (or skip, when cached) every stage of ``run.pipe`` in order; returns the metrics.

    A stage's figures are those of its ``run`` and, when the rig has ground truth and the
    stage defines ``evaluate(ctx, cfg)``, those of its ``evaluate`` (called on the same context
    after ``run``, before the folder is sealed), in one section of ``metrics.json``.
    """
    pipe, run_dir = run.pipe, run.run_dir
    old_metrics = {}
    if (run_dir / "metrics.json").is_file():
        try:
            old_metrics = json.loads((run_dir / "metrics.json").read_text(encoding="utf-8"))
        except ValueError:
            old_metrics = {}
    metrics: dict[str, Any] = {"workbench": workbench.__version__, "run": pipe.name, "stages": pipe.stages}
    (run_dir / ".config.yaml.tmp").write_text(pipe.dump(), encoding="utf-8")
    os.replace(run_dir / ".config.yaml.tmp", run_dir / "config.yaml")

    caught = _Warnings()
    log.addHandler(caught)
    try:
        for name in pipe.stages:
            caught.messages, caught.rename = [], ("", "")
            _run_stage(run, name, metrics, old_metrics, has_ground_truth, caught)
            run.record[name] = {"wall_s": metrics[name]["wall_s"], "skipped": metrics[name]["skipped"],
                                "warnings": caught.messages + run.record.pop(name, {}).get("warnings", [])}
            write_json(run_dir / "metrics.json", metrics)
    finally:
        log.removeHandler(caught)
    return metrics


def _run_stage(run: _Run, name: str, metrics: dict, old_metrics: dict, has_ground_truth: bool, caught: _Warnings) -> None:
    """Skip (when cached and intact), take (from ``run.reuse``) or run one stage, sealing its
    folder; puts its metrics section into ``metrics``. A skipped stage's manifest warnings go
    to ``run.record[name]``; those of a stage that runs are in ``caught`` (and its manifest)."""
    pipe, run_dir, stage = run.pipe, run.run_dir, run.modules[name]
    key = run.keys[name]
    final = run_dir / name
    manifest = _read_manifest(final)
    fresh = (run.force and name not in run.reuse) or getattr(stage, "DESCRIBES_RUN", False)
    if not fresh and manifest is not None and manifest.get("key") == key and _intact(name, final, manifest):
        prev = old_metrics.get(name, {}) if isinstance(old_metrics.get(name), dict) else {}
        metrics[name] = {"wall_s": prev.get("wall_s"), "skipped": True, **manifest["figures"]}
        run.record[name] = {"warnings": list(manifest.get("warnings", []))}
        log.info("%s: unchanged, skipped (use --force to redo)", name)
        if run.on_stage:
            run.on_stage(name, "skipped", 0.0)
        return
    tmp = run_dir / f".tmp-{name}-{os.getpid()}"
    t0 = time.perf_counter()
    try:
        figures = _adopt(run, stage, tmp) if name in run.reuse else None
        taken = figures is not None
        if taken:  # a stage whose run warned is never taken (see _adopt)
            write_json(tmp / MANIFEST, _manifest(tmp, key, figures) | {"warnings": []})
        else:
            shutil.rmtree(tmp, ignore_errors=True)
            tmp.mkdir()
            log.info("%s: running", name)
            caught.rename = (str(tmp), str(final))
            first = len(caught.messages)
            figures = produce(stage, run.context(name, tmp), pipe.section(name), has_ground_truth)
            write_json(tmp / MANIFEST, _manifest(tmp, key, figures) | {"warnings": caught.messages[first:]})
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    wall = time.perf_counter() - t0
    _seal(run, stage, tmp, final)
    metrics[name] = {"wall_s": round(wall, 3), "skipped": taken, **figures}
    log.info("%s: %s in %.2f s", name, f"taken from {run.reuse[name]}" if taken else "done", wall)
    if run.on_stage:
        run.on_stage(name, "skipped" if taken else "done", wall)


def _adopt(run: _Run, stage: ModuleType, tmp: Path) -> dict | None:
    """Copy stage ``stage`` of the run folder ``run.reuse[stage]`` into the new folder ``tmp`` when
    its manifest has this run's key and the copies all have the SHA-256 it lists, and let the stage
    rewrite the paths in it for this run folder (its ``relocate(ctx)``). Returns the stage's figures
    (from that manifest), or None (``tmp`` absent) when the folder cannot serve: the stage then runs.
    A stage whose manifest records warnings is not taken: they may name the other run's files.
    """
    name = stage.NAME
    source = Path(run.reuse[name]) / name
    manifest = _read_manifest(source)
    files = manifest.get("files") if manifest is not None else None
    if manifest is None or not isinstance(files, dict):
        log.warning("%s: %s holds no finished %s stage; running it here", name, source.parent, name)
        return None
    if manifest.get("key") != run.keys[name]:
        log.warning("%s: the one in %s has other inputs, settings or code (another cache key); running it here",
                    name, source.parent)
        return None
    if manifest.get("warnings"):  # they may name that run's files: running it here words them for this run
        log.info("%s: the one in %s warned; running it here", name, source.parent)
        return None
    shutil.rmtree(tmp, ignore_errors=True)
    try:
        for rel in files:
            (tmp / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(source / rel, tmp / rel)
    except OSError as e:
        log.warning("%s: cannot copy it from %s (%s); running it here", name, source.parent, e)
        shutil.rmtree(tmp, ignore_errors=True)
        return None
    if not _intact(name, tmp, manifest):  # the source changed since it was made, or while it was copied
        shutil.rmtree(tmp, ignore_errors=True)
        return None
    relocate = getattr(stage, "relocate", None)
    if relocate is not None:
        relocate(run.context(name, tmp))
    return manifest["figures"]


def produce(stage: ModuleType, ctx: StageContext, cfg: StageConfig, has_ground_truth: bool) -> dict:
    """The stage's ``run`` and, with ground truth, its ``evaluate``: their figures, JSON-safe."""
    figures = dict(stage.run(ctx, cfg) or {})
    evaluate = getattr(stage, "evaluate", None)
    if evaluate is not None and has_ground_truth:
        figures |= evaluate(ctx, cfg) or {}
    return _clean_figures(figures)


def _seal(run: _Run, stage: ModuleType, tmp: Path, final: Path) -> None:
    """Rename the finished ``tmp`` folder into place (its predecessor moved aside for a roll-back)
    and copy the stage's ``PUBLISH`` files to the run root."""
    if not (run.run_dir / OWNER_MARKER).is_file():  # never replace a folder in a folder that is not a run folder
        raise RuntimeError(f"{run.run_dir} lost its {OWNER_MARKER} marker during the run; not replacing {final.name}/")
    old = run.run_dir / f".old-{stage.NAME}-{os.getpid()}"
    if final.exists():
        os.rename(final, old)
        run.replaced.append((final, old))
    else:
        run.replaced.append((final, None))
    os.rename(tmp, final)
    for rel in getattr(stage, "PUBLISH", ()):  # files the stage also places at the run root
        shutil.copyfile(final / rel, run.run_dir / f".{rel}.tmp")
        os.replace(run.run_dir / f".{rel}.tmp", run.run_dir / rel)
