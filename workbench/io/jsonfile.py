"""JSON documents in and out: validated reading, deterministic, readable writing.

Floats are written with ``repr`` (shortest round-trip form), so a float64 reads back
bit-identical; arrays of scalars stay on one line (``[x, y, z]``), everything else is indented.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import numpy as np

from workbench.errors import InputError
from workbench.io.atomic import write_text_atomic

_SCALAR = r'(?:"[^"\\\n]*"|-?[0-9][-+0-9.eE]*|null|true|false)'
_SCALAR_LIST = re.compile(r"\[\s+(" + _SCALAR + r"(?:,\s+" + _SCALAR + r")*)\s+\]")


def read_json(path: str | Path) -> Any:
    """Parse a JSON file; a missing or unparsable file, or a key repeated in one object, raises :class:`InputError`."""
    path = Path(path)
    if not path.is_file():
        raise InputError(path, "", "file not found")
    def unique(pairs: list[tuple[str, Any]]) -> dict:
        keys = [k for k, _ in pairs]
        for i, k in enumerate(keys):
            if keys.index(k) != i:
                raise InputError(path, k, "key appears more than once (the file is ambiguous)")
        return dict(pairs)

    try:
        return json.loads(path.read_text(encoding="utf-8"), object_pairs_hook=unique)
    except UnicodeDecodeError:
        raise InputError(path, "", "not a UTF-8 text file") from None
    except json.JSONDecodeError as e:
        raise InputError(path, f"line {e.lineno}", f"not valid JSON ({e.msg})") from None


def _default(o: Any) -> Any:
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return o.as_posix()
    raise TypeError(f"not JSON-serialisable: {type(o).__name__}")


def dumps_json(doc: Any) -> str:
    """``doc`` as indented JSON text with scalar lists on one line, ending in a newline.

    NumPy scalars and arrays are written as numbers and lists; NaN and inf are refused.
    """
    text = json.dumps(doc, indent=2, allow_nan=False, default=_default)
    return _SCALAR_LIST.sub(lambda m: "[" + ", ".join(re.findall(_SCALAR, m.group(1))) + "]", text) + "\n"


def write_json(path: str | Path, doc: Any) -> None:
    """Write ``doc`` with :func:`dumps_json`: byte-stable, and atomic (temporary file, then rename)."""
    write_text_atomic(path, dumps_json(doc))
