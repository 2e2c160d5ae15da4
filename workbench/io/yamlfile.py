"""YAML documents in and out: safe loading, schema validation, deterministic dumping."""

from __future__ import annotations

from pathlib import Path
from typing import Any, TypeVar

import yaml
from pydantic import BaseModel, ValidationError

from workbench.errors import InputError

M = TypeVar("M", bound=BaseModel)


def read_yaml(path: str | Path) -> Any:
    """Parse a YAML file; a missing or unparsable file raises :class:`InputError`."""
    path = Path(path)
    if not path.is_file():
        raise InputError(path, "", "file not found")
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
        loc = ".".join(str(p) for p in err["loc"])
        field = ".".join(p for p in (prefix, loc) if p)
        kind = err["type"]
        if kind == "extra_forbidden":
            msg = "unknown key"
            allowed = sorted(model.model_fields) if "." not in loc else None
            if allowed:
                msg += f" (expected one of: {', '.join(allowed)})"
        elif kind == "missing":
            msg = "required key is missing"
        else:
            got = err.get("input")
            got_s = repr(got) if not isinstance(got, (dict, list)) else type(got).__name__
            msg = f"{err['msg']} (got {got_s[:60]})"
        raise InputError(source, field, msg) from None
