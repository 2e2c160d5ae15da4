"""YAML documents in and out: safe loading, schema validation, deterministic dumping."""

from __future__ import annotations

from pathlib import Path
from typing import Any, TypeVar

import yaml
from pydantic import BaseModel, ValidationError

from workbench.errors import InputError, not_a_file

M = TypeVar("M", bound=BaseModel)


def read_yaml(path: str | Path) -> Any:
    """Parse a YAML file; a missing or unparsable file raises :class:`InputError`."""
    path = Path(path)
    if not path.is_file():
        raise InputError(path, "", not_a_file(path).removesuffix(f": {path}"))
    try:
        return yaml.safe_load(path.read_text(encoding="utf-8"))
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        line = f"line {mark.line + 1}" if mark is not None else ""
        raise InputError(path, line, f"not valid YAML ({getattr(e, 'problem', e)})") from None
    except UnicodeDecodeError:
        raise InputError(path, "", "not a UTF-8 text file") from None


def write_yaml(path: str | Path, data: Any) -> None:
    """Write ``data`` as block-style YAML, keys in insertion order (byte-stable)."""
    Path(path).write_text(dump_yaml(data), encoding="utf-8")


def dump_yaml(data: Any) -> str:
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=120, allow_unicode=True)


def parse(model: type[M], data: Any, source: str | Path, prefix: str = "") -> M:
    """Validate ``data`` against a pydantic model; the first problem becomes an :class:`InputError`.

    The error names the dotted key path (``fit.kernel``) and what was expected.
    """
    try:
        return model.model_validate(data if data is not None else {})
    except ValidationError as e:
        err = e.errors()[0]
        kind = err["type"]
        loc = _user_loc(err["loc"], keep_last=kind == "extra_forbidden")
        field = ".".join(p for p in (prefix, loc) if p)
        if kind == "extra_forbidden":
            msg = "unknown key"
            allowed = sorted(model.model_fields) if "." not in loc else None
            if allowed:
                msg += f" (expected one of: {', '.join(allowed)})"
        elif kind == "missing":
            msg = "required key is missing"
        elif kind in ("model_type", "model_attributes_type", "dict_type"):
            got = err.get("input")
            msg = f"expected a section (a mapping of keys), got {type(got).__name__ if isinstance(got, (dict, list)) else repr(got)[:60]}"
        else:
            got = err.get("input")
            got_s = repr(got) if not isinstance(got, (dict, list)) else type(got).__name__
            msg = f"{err['msg']} (got {got_s[:60]})"
        raise InputError(source, field, msg) from None


_VALIDATOR_TAGS = frozenset({"int", "float", "str", "bool", "none", "list", "dict", "tuple", "set"})
"""Names pydantic gives the members of a union in an error's location (``float`` in ``x.float``)."""


def _user_loc(loc: tuple, keep_last: bool = False) -> str:
    """An error location as the user wrote it: keys joined by dots, list indices as ``[i]``,
    without the validator tags pydantic adds for union members (``constrained-float``,
    ``list[str]``, ``literal['auto']``, ``function-after[...]``). ``keep_last`` keeps the last
    part whatever it is (an unknown key is the user's own name)."""
    out = ""
    for i, part in enumerate(loc):
        last = keep_last and i == len(loc) - 1
        if isinstance(part, int):
            out += f"[{part}]"
        elif last or not (part in _VALIDATOR_TAGS or any(c in part for c in "-[]('\" ")):
            out += f".{part}" if out else str(part)
    return out
