"""Run folders are owned by the workbench and used by one run at a time.

Ownership. Every run folder carries the marker file ``.workbench-run`` (one line,
``workbench <version>``: the version that claimed the folder), written when a run first claims
the folder. A run goes only into a folder that

- does not exist yet, or is empty (the run creates it and writes the marker);
- holds the marker (a run folder of this or a later workbench);
- is a run folder of a workbench from before the marker: every entry is a root file of a run
  (``config.yaml``, ``metrics.json``, the files stages publish), a folder named for a known stage
  holding ``manifest.json``, or a leftover of an interrupted run (``.tmp-<stage>-<pid>``,
  ``.old-<stage>-<pid>`` folders, ``.<root file>.tmp[<pid>]`` files). Such a folder gets the marker.

Any other folder is refused with one line before anything in it is touched: the workbench
replaces stage folders and root files as a whole, so a folder holding the user's own files must
never be a run folder. Nor may the run folder be, or hold, the folder of the rig file or of the
generic model card (a run would replace files the run reads); a new run folder inside the rig
folder is fine.

Locking. A run holds an exclusive ``fcntl.flock`` on ``.workbench-lock`` in the run folder for
its whole length; the file holds the holder's pid and is removed when the run ends. A second run
on the same folder does not wait: it stops with ``run folder busy (pid N)`` (exit code 2), so
two runs never interleave their stage folders. The operating system releases the lock of a
killed run (``kill -9``), so the same command resumes the folder at once; the stale lock file
it leaves is reused.
"""

from __future__ import annotations

import fcntl
import os
import shutil
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import workbench
from workbench.errors import InputError, resolved

MARKER = ".workbench-run"
LOCK = ".workbench-lock"
LEFTOVER_PREFIXES = (".tmp-", ".old-")
"""Names of the temporary stage folders an interrupted run leaves (removed by the next run)."""


@dataclass(frozen=True)
class RunLayout:
    """What may be in a run folder and what it must not hold.

    Attributes
    ----------
    stages : names of the stages a run folder may hold a folder for.
    root_files : names of the files a run writes at the folder's root.
    inputs : {what the file is ("rig file"): its path}: files the run reads, which the run folder
        may not hold.
    """

    stages: tuple[str, ...]
    root_files: tuple[str, ...]
    inputs: Mapping[str, Path] = field(default_factory=dict)


@dataclass
class Claim:
    """A run folder this process holds.

    Attributes
    ----------
    run_dir : the run folder.
    created : the outermost folder this claim created (the run folder or one of its parents), or
        None when the run folder existed.
    marked : this claim wrote the marker into a folder that existed without it.
    """

    run_dir: Path
    created: Path | None
    marked: bool
    fd: int = -1

    def undo(self) -> None:
        """Leave the file system as before the claim (a failed run changes nothing): remove the
        folders the claim created, or the marker it added to an existing folder."""
        if self.created is not None:
            shutil.rmtree(self.created, ignore_errors=True)
        elif self.marked:
            (self.run_dir / MARKER).unlink(missing_ok=True)


def _refuse(run_dir: Path, message: str) -> InputError:
    return InputError(run_dir, "", message)


def _is_run_entry(p: Path, layout: RunLayout) -> bool:
    """Whether ``p``, an entry of a folder without the marker, is something a run writes."""
    if p.name in (MARKER, LOCK):
        return True
    if p.name.startswith(LEFTOVER_PREFIXES):  # .tmp-<stage>-<pid>, .old-<stage>-<pid>
        stage, _, pid = p.name[len(".tmp-"):].rpartition("-")
        return p.is_dir() and stage in layout.stages and pid.isdigit()
    if p.name in layout.root_files:
        return p.is_file()
    for r in layout.root_files:  # a root file's temporary copy, .<file>.tmp[<pid>]
        stem = f".{r}.tmp"
        if p.name.startswith(stem) and (p.name == stem or p.name[len(stem):].isdigit()):
            return p.is_file()
    return p.name in layout.stages and p.is_dir() and (p / "manifest.json").is_file()


def check_run_folder(run_dir: Path, layout: RunLayout) -> None:
    """Raise :class:`InputError` (one line naming ``run_dir``) unless a run may go into ``run_dir``
    (the rules in the module docstring). Reads only; touches nothing."""
    run_dir = Path(run_dir)
    target = resolved(run_dir)
    for what, path in layout.inputs.items():
        if target in resolved(path).parents:
            raise _refuse(run_dir, f"holds the {what} {path}; a run would replace files it reads: "
                                   "give --out a folder outside it (a new folder inside the rig folder is fine)")
    if run_dir.exists() and not run_dir.is_dir():
        raise _refuse(run_dir, "is a file, not a folder: --out needs a run folder")
    existing = next((p for p in run_dir.absolute().parents if p.exists()), None)
    if not run_dir.exists() and existing is not None and not existing.is_dir():
        raise _refuse(run_dir, f"cannot be made: {existing} is a file, not a folder")
    if not run_dir.is_dir() or (run_dir / MARKER).is_file():
        return
    try:
        entries = list(run_dir.iterdir())
    except OSError as e:
        raise _refuse(run_dir, f"cannot read the folder ({e.strerror})") from None
    foreign = sorted(p.name for p in entries if not _is_run_entry(p, layout))
    if foreign:
        shown = ", ".join(foreign[:3]) + (", ..." if len(foreign) > 3 else "")
        raise _refuse(run_dir, f"is not empty and not a workbench run folder (no {MARKER}; holds {shown}); "
                               "nothing in it was touched: give --out a new or empty folder")


@contextmanager
def claimed_run_folder(run_dir: Path, layout: RunLayout) -> Iterator[Claim]:
    """Check (:func:`check_run_folder`), create, mark and lock ``run_dir`` for the ``with`` body.

    Raises :class:`InputError` when the folder may not be used, is busy (``run folder busy (pid
    N)``) or cannot be written (read-only, a file in the way). The lock is released, and its file
    removed, when the body ends in any way; :meth:`Claim.undo` is the caller's (a failed run).
    """
    run_dir = Path(run_dir)
    check_run_folder(run_dir, layout)
    claim = _claim(run_dir)
    try:
        yield claim
    finally:
        _release(claim)


def _claim(run_dir: Path, attempts: int = 3) -> Claim:
    """Create (when missing), lock and mark ``run_dir``. The folder can vanish between its
    creation and its lock (another run made it, then failed and removed it): that is tried again."""
    for attempt in range(attempts):
        missing = _first_missing(run_dir)
        claim = Claim(run_dir, created=None, marked=False)
        try:
            run_dir.parent.mkdir(parents=True, exist_ok=True)
            try:
                run_dir.mkdir()
                claim.created = missing
            except FileExistsError:
                pass  # there already, or another run made it a moment ago
            claim.fd = _lock(run_dir)
            if not (run_dir / MARKER).is_file():
                (run_dir / MARKER).write_text(f"workbench {workbench.__version__}\n", encoding="utf-8")
                claim.marked = claim.created is None
            return claim
        except OSError as e:
            if claim.fd >= 0:  # locked, then failed: this claim's folders go
                claim.undo()
                _release(claim)
            elif isinstance(e, FileNotFoundError) and not run_dir.exists() and attempt + 1 < attempts:
                continue
            raise _refuse(run_dir, f"cannot write the run folder ({e.strerror or e})") from None
    raise AssertionError("unreachable")


def _first_missing(path: Path) -> Path | None:
    """The outermost folder of ``path`` (itself included) that does not exist yet, or None."""
    missing = None
    for p in [path, *path.parents]:
        if p.exists():
            break
        missing = p
    return missing


def _lock(run_dir: Path) -> int:
    """An open descriptor of ``run_dir/.workbench-lock`` holding an exclusive flock, the pid written in it.

    The lock file is removed by the holder when it is done, so a descriptor may lock a file that
    is no longer at the path; the lock counts only when the locked file is the one at the path.
    """
    path = run_dir / LOCK
    for _ in range(20):
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            pid = os.pread(fd, 32, 0).decode(errors="replace").strip() or "unknown"
            os.close(fd)
            raise _refuse(run_dir, f"run folder busy (pid {pid}): another workbench run is using it; "
                                   "run again when it has finished") from None
        try:
            here = os.stat(path)
            mine = os.fstat(fd)
            same = (here.st_dev, here.st_ino) == (mine.st_dev, mine.st_ino)
        except FileNotFoundError:
            same = False
        if same:
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
            return fd
        os.close(fd)
    raise _refuse(run_dir, "run folder busy: its lock changed hands 20 times in a row; run again")


def _release(claim: Claim) -> None:
    """Remove the lock file (when it is still the one this claim locked) and drop the lock."""
    if claim.fd < 0:
        return
    try:
        here = os.stat(claim.run_dir / LOCK)
        mine = os.fstat(claim.fd)
        if (here.st_dev, here.st_ino) == (mine.st_dev, mine.st_ino):
            os.unlink(claim.run_dir / LOCK)
    except FileNotFoundError:
        pass
    os.close(claim.fd)
    claim.fd = -1
