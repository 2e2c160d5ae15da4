"""A stage's figures as tables: units from the key names, per-item figures in rows and columns.

Figures are nested dicts of numbers, strings and lists (``metrics.json``). :func:`figure_blocks`
turns them into what a reader can scan: single values in one key / value / unit table, and every
group of per-item figures (per camera, per preset, per statistic) as a table of its own, one row
per item, one column per field.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

UNITS = (("_mm", "mm"), ("_px", "px"), ("_deg", "deg"), ("_pct", "%"), ("_db", "dB"), ("_kb", "KB"),
         ("_fraction", "fraction"), ("_s", "s"), ("bytes", "bytes"))
"""Key-name suffix -> unit (the workbench names every figure with a unit by its unit)."""


def unit_of(key: str) -> str:
    """The unit of the dotted figure ``key``: that of its innermost segment with a unit suffix
    ("" when none has one, e.g. a ratio, and for a count: ``n``, ``n_*``, ``*_vertices``)."""
    last = key.split(".")[-1]
    if last == "n" or last.startswith("n_") or last.endswith(("_vertices", "_texels", "_targets")):
        return ""
    for part in reversed(key.split(".")):
        for suffix, unit in UNITS:
            if part.endswith(suffix):
                return unit
    return ""


def _scalar(v: Any) -> bool:
    return v is None or isinstance(v, (bool, int, float, str))


def _is_row(v: Any, least: int = 2) -> bool:
    """A dict of >= ``least`` single values: one row of a table."""
    return isinstance(v, dict) and len(v) >= least and all(_scalar(x) for x in v.values())


@dataclass
class Table:
    """Per-item figures: ``key`` (dotted, the group's), ``columns``, ``rows`` of (item name, cells)."""

    key: str
    columns: list[str]
    rows: list[tuple[str, list[Any]]]


def _table(key: str, items: dict[str, dict]) -> Table:
    columns: list[str] = []
    for row in items.values():
        columns += [c for c in row if c not in columns]
    return Table(key, columns, [(str(name), [row.get(c) for c in columns]) for name, row in items.items()])


def figure_blocks(figures: dict[str, Any], prefix: str = "") -> tuple[list[tuple[str, Any]], list[Table]]:
    """``(single, tables)``: (dotted key, value) of every single figure, and a :class:`Table` for
    every group of per-item figures, both in the order of ``figures``.

    A dict of single values is a one-row table (``surface_err_mm``: median, p95, max); a dict of
    such dicts, or a list of them, is a table with a row per item (``reproj_px`` per camera,
    ``views`` per view); a list of more than 8 numbers is summarised (its histogram is drawn
    apart).
    """
    single: list[tuple[str, Any]] = []
    tables: list[Table] = []
    for k, v in figures.items():
        key = f"{prefix}.{k}" if prefix else str(k)
        if _is_row(v):
            tables.append(_table(key, {"": v}))
        elif isinstance(v, dict) and v and all(_is_row(x, 1) for x in v.values()):
            tables.append(_table(key, v))
        elif isinstance(v, list) and v and all(_is_row(x, 1) for x in v):
            name = next((c for c in ("camera", "name", "view") if all(c in x for x in v)), None)
            tables.append(_table(key, {(str(x[name]) if name else str(i)): {c: y for c, y in x.items() if c != name}
                                       for i, x in enumerate(v)}))
        elif isinstance(v, dict) and v:
            s, t = figure_blocks(v, key)
            single += s
            tables += t
        elif isinstance(v, dict):
            continue
        else:
            single.append((key, summarised(v)))
    return single, tables


def summarised(v: Any) -> Any:
    """A long list of numbers as its count, median and max; anything else as it is."""
    if isinstance(v, list) and len(v) > 8 and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
        a = np.asarray(v, dtype=np.float64)
        return f"{len(a)} values, median {np.median(a):.4g}, max {a.max():.4g}"
    return v


def fmt(v: Any) -> str:
    """A figure as text: floats to 6 significant digits, lists comma-separated, None as a dash."""
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, list):
        return ", ".join(fmt(x) for x in v)
    return str(v)
