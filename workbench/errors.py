"""The one error type users see: bad input, reported as one line naming file and field."""

from __future__ import annotations

from pathlib import Path

EXIT_BAD_INPUT = 2


class InputError(Exception):
    """Bad user input: a missing file, a malformed value, a degenerate configuration.

    The CLI prints ``str(err)`` as one line and exits with code 2 (no traceback unless ``-v``).

    Parameters
    ----------
    source : str or Path
        The file (or other input) the problem is in.
    field : str
        The key, column or element of ``source`` at fault (``""`` when the whole file is).
    message : str
        What was expected or what is wrong, in one short sentence.
    """

    def __init__(self, source: str | Path, field: str, message: str):
        self.source = str(source)
        self.field = field
        self.message = " ".join(str(message).split())  # keep it on one line
        super().__init__(self.__str__())

    def __str__(self) -> str:
        where = f"{self.source}: {self.field}" if self.field else self.source
        return f"{where}: {self.message}"



def not_a_file(path: str | Path) -> str:
    """Why ``path``, which is not a readable file, is not one, for an :class:`InputError` message:
    a folder, a symbolic link to nothing (dangling or a loop), or missing (``file not found: ...``)."""
    path = Path(path)
    try:
        if path.is_dir():
            return f"is a folder, not a file: {path}"
        if path.is_symlink():
            return f"is a symbolic link that leads to no file (dangling, or a loop): {path}"
    except OSError:
        pass
    return f"file not found: {path}"


def resolved(path: str | Path) -> Path:
    """``Path(path).resolve()``, or the absolute path when resolving fails (a symbolic-link loop),
    so the caller's own check reports the file (:func:`not_a_file`) instead of crashing."""
    try:
        return Path(path).resolve()
    except (RuntimeError, OSError):
        return Path(path).absolute()
