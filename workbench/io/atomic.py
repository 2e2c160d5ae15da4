"""Files that appear whole or not at all: write a temporary file beside the target, then rename.

A reader (another process, the pipeline, an editor) sees either the old content or the new one,
never a half-written file, because ``os.replace`` within one folder is atomic on POSIX and
Windows. The temporary name carries the process and thread id, so two writers of one file (a web
server's threads) never share a temporary file.
"""

from __future__ import annotations

import os
import threading
from pathlib import Path


def write_text_atomic(path: str | Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically; the temporary file is removed on failure."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}-{threading.get_ident()}")
    try:
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
