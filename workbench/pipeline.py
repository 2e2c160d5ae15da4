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

Each stage folder carries ``manifest.json``: the stage's cache key (a hash of the stage
module's import closure, the stage's config section, the rig folder, the generic model and the
keys of the upstream stages it declares), the SHA-256 of every file the stage wrote, and its figures. A re-run whose
key is unchanged and whose files all still have their SHA-256 skips the stage (``--force`` redoes
it); a deleted or edited file makes the stage run again, and the log names the file.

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
``wall_s`` and ``skipped`` entries of ``metrics.json``.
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
        ``progress(iterable, total=None, description="")``: a progress bar on a terminal,
        silent in non-interactive output.
    readers : dict[str, callable]
        The one reader (``load(folder)``) of each upstream stage's output, by stage name; the
        registry supplies them, so the runner itself imports no stage.
    """

    out: Path
    inputs: dict[str, Path]
    rig: Rig
    generic_card: Path
    pipeline: Pipeline
    log: logging.Logger = log
    progress: Callable[..., Iterable] = field(default=lambda it, total=None, description="": it)
    readers: Mapping[str, Callable[[Path], Any]] = field(default_factory=dict)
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
    and generic model digests and the keys of its declared upstream stages in this run."""
    payload = {
        "stage": stage.NAME,
        "source": source_digest(stage),
        "config": pipe.section(stage.NAME).model_dump(mode="json"),
        "rig": rig_digest,
        "generic": generic_digest,
        "upstream": upstream,
    }
    return hashlib.sha256(dumps_json(payload).encode()).hexdigest()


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

    def context(name: str, out: Path) -> StageContext:
        declared = inputs_of(modules[name], pipe.stages)
        inputs = {s: run_dir / s for s in pipe.stages[: pipe.stages.index(name)] if s in declared}
        return StageContext(out=out, inputs=inputs, rig=rig, generic_card=pipe.generic, pipeline=pipe,
                            progress=progress or (lambda it, total=None, description="": it),
                            readers={s: readers[s] for s in inputs if s in readers})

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
            run = _Run(pipe, modules, run_dir, context, rig_digest, generic_digest, force, on_stage, replaced)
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
    rig_digest: str
    generic_digest: str
    force: bool = False
    on_stage: Callable[[str, str, float], None] | None = None
    replaced: list[tuple[Path, Path | None]] = field(default_factory=list)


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
    keys: dict[str, str] = {}
    (run_dir / ".config.yaml.tmp").write_text(pipe.dump(), encoding="utf-8")
    os.replace(run_dir / ".config.yaml.tmp", run_dir / "config.yaml")

    for name in pipe.stages:
        stage = run.modules[name]
        key = stage_key(stage, pipe, run.rig_digest, run.generic_digest, {s: keys[s] for s in inputs_of(stage, pipe.stages) if s in keys})
        final = run_dir / name
        manifest = _read_manifest(final)
        if not run.force and manifest is not None and manifest.get("key") == key and _intact(name, final, manifest):
            keys[name] = key
            prev = old_metrics.get(name, {}) if isinstance(old_metrics.get(name), dict) else {}
            metrics[name] = {"wall_s": prev.get("wall_s"), "skipped": True, **manifest["figures"]}
            log.info("%s: unchanged, skipped (use --force to redo)", name)
            if run.on_stage:
                run.on_stage(name, "skipped", 0.0)
            write_json(run_dir / "metrics.json", metrics)
            continue
        tmp = run_dir / f".tmp-{name}-{os.getpid()}"
        shutil.rmtree(tmp, ignore_errors=True)
        tmp.mkdir()
        t0 = time.perf_counter()
        try:
            log.info("%s: running", name)
            figures = produce(stage, run.context(name, tmp), pipe.section(name), has_ground_truth)
            write_json(tmp / MANIFEST, _manifest(tmp, key, figures))
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        wall = time.perf_counter() - t0
        _seal(run, stage, tmp, final)
        keys[name] = key
        metrics[name] = {"wall_s": round(wall, 3), "skipped": False, **figures}
        write_json(run_dir / "metrics.json", metrics)
        log.info("%s: done in %.2f s", name, wall)
        if run.on_stage:
            run.on_stage(name, "done", wall)
    return metrics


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
