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

