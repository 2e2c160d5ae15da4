"""Pipeline YAML: one typed, validated schema built from the registered stages.

A pipeline file names the run, the rig and the generic model, lists the stages to run and
holds one section per stage::

    name: sample
    rig: ../sample_rigs/synthetic_3cam/rig.yaml
    stages: [calibrate, landmarks, triangulate, fit]
    fit:
      kernel: linear

Every stage's section is that stage's ``Config`` model (a pydantic model with a default and a
one-line description per field); omitted sections and keys take their defaults, unknown keys
and wrong types are rejected. Relative paths resolve against the pipeline file's folder.
``--set stage.key=value`` overrides reach every field (values are parsed as YAML scalars).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from pathlib import Path
from collections.abc import Sequence
from types import ModuleType
from typing import Any

import yaml
from pydantic import BaseModel, ConfigDict, Field, create_model

from workbench.errors import InputError, not_a_file, resolved
from workbench.generic.model import default_card_path
from workbench.io.yamlfile import dump_yaml, parse, read_yaml


class StageConfig(BaseModel):
    """Base of every stage's config section: unknown keys are errors, and so are NaN and inf
    (no stage parameter means anything with them; they would reach the outputs as invalid JSON)."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class _PipelineBase(BaseModel):
    model_config = ConfigDict(extra="forbid")

    name: str = Field(description="run name; outputs go to runs/<name>/ unless --out is given")
    rig: str = Field(description="the rig file (rig.yaml), relative to this pipeline file")
    generic: str | None = Field(None, description="generic model card; default: the workbench's own head")
    stages: list[str] = Field(description="stages to run; each after the stages it needs or uses (their NEEDS / USES)")


@dataclass(frozen=True)
class Pipeline:
    """A resolved pipeline: validated config plus where it came from."""

    source: Path
    config: BaseModel
    rig: Path
    generic: Path

    @property
    def name(self) -> str:
        return self.config.name

    @property
    def stages(self) -> list[str]:
        return list(self.config.stages)

    def section(self, stage: str) -> StageConfig:
        return getattr(self.config, stage)

    def resolved(self) -> dict[str, Any]:
        """The whole config with defaults filled in and paths absolute (what ``workbench config`` prints)."""
        d = self.config.model_dump(mode="json")
        d["rig"], d["generic"] = str(self.rig), str(self.generic)
        return d

    def dump(self) -> str:
        return dump_yaml(self.resolved())


EVERY_STAGE = "*"
"""``USES = EVERY_STAGE``: the stage reads every other stage of the pipeline (the report)."""


def inputs_of(stage: ModuleType, among: Sequence[str]) -> tuple[str, ...]:
    """The upstream stages a stage module declares: its ``NEEDS`` (required), then those of its
    ``USES`` (optional) that are among ``among``; ``USES = EVERY_STAGE`` means every stage of
    ``among`` that does not itself use every stage."""
    needs = tuple(getattr(stage, "NEEDS", ()))
    uses = getattr(stage, "USES", ())
    if uses == EVERY_STAGE:
        uses = tuple(n for n in among if n != stage.NAME and n not in needs)
    return needs + tuple(n for n in uses if n in among and n not in needs)


def stage_order(stages: Sequence[ModuleType]) -> list[ModuleType]:
    """The stage modules in a stable topological order of their declared inputs.

    Kahn's algorithm that, among the stages whose inputs are all placed, always places the one
    given first: the order of ``stages`` decides only between independent stages. Inputs that
    are not among ``stages`` are ignored (a registry may hold a subset of the stages).

    Raises
    ------
    ValueError
        When the declarations form a cycle (names the stages on it).
    """
    known = {m.NAME for m in stages}
    names = [m.NAME for m in stages if getattr(m, "USES", ()) != EVERY_STAGE]
    placed: list[ModuleType] = []
    done: set[str] = set()
    waiting = list(stages)
    while waiting:
        ready = next((m for m in waiting if all(d in done or d not in known for d in inputs_of(m, names))), None)
        if ready is None:
            raise ValueError(f"stage inputs form a cycle among: {', '.join(m.NAME for m in waiting)}")
        placed.append(ready)
        done.add(ready.NAME)
        waiting.remove(ready)
    return placed


def order_problem(listed: Sequence[str], modules: dict[str, ModuleType]) -> str | None:
    """Why the pipeline's ``stages`` list cannot run in that order (one line), or None.

    Every stage is listed once, every ``NEEDS`` stage of a listed stage must be listed, and every listed stage a stage
    ``NEEDS`` or ``USES`` must come before it: the listing is then a topological order of the
    declarations and the runner follows it.
    """
    twice = next((n for i, n in enumerate(listed) if n in listed[:i]), None)
    if twice is not None:
        return f"stage {twice!r} is listed twice (a run folder holds one folder per stage)"
    at = {n: i for i, n in enumerate(listed)}
    plain = [n for n in listed if getattr(modules[n], "USES", ()) != EVERY_STAGE]
    for i, name in enumerate(listed):
        m = modules[name]
        for need in getattr(m, "NEEDS", ()):
            if need not in at:
                return f"stage {name!r} needs stage {need!r}"
        for dep in inputs_of(m, plain):
            if dep in at and at[dep] > i:
                verb = "needs" if dep in getattr(m, "NEEDS", ()) else "uses"
                return f"{dep!r} must come before {name!r} ({name!r} {verb} {dep!r})"
    return None


def schema(stages: tuple[ModuleType, ...]) -> type[BaseModel]:
    """The pipeline model for a registry of stage modules (each with ``NAME`` and ``Config``)."""
    fields = {m.NAME: (m.Config, Field(default_factory=m.Config, description=(m.__doc__ or "").strip().splitlines()[0] if m.__doc__ else "")) for m in stages}
    return create_model("PipelineConfig", __base__=_PipelineBase, **fields)


def parse_overrides(items: list[str]) -> list[tuple[list[str], Any]]:
    """Parse ``--set a.b=value`` strings into (key path, YAML-parsed value) pairs."""
    out = []
    for item in items:
        key, sep, raw = item.partition("=")
        path = key.strip().split(".")
        if not sep or not all(path):
            raise InputError("--set", item, "expected stage.key=value")
        try:
            value = yaml.safe_load(raw) if raw.strip() else ""
        except yaml.YAMLError:
            raise InputError("--set", key, f"value {raw!r} is not a YAML scalar") from None
        out.append((path, value))
    return out


def blame_overrides(err: InputError, source: Path, overrides: Sequence[str]) -> InputError:
    """``err`` naming the ``--set`` item that set the value at fault instead of the pipeline file.

    An error blames an override when it names the pipeline file ``source`` and a field that the
    override's key is, or holds (``--set fit.rbf=...`` for ``fit.rbf.kernel``); other errors are
    returned as they are.
    """
    if err.source != str(source):
        return err
    for item in reversed(overrides):  # the last override of a key is the one that counts
        key = item.partition("=")[0].strip()
        if err.field == key or err.field.startswith((f"{key}.", f"{key}[")):
            return InputError(f"--set {item}", err.field, err.message)
    return err


def apply_overrides(doc: dict, overrides: list[tuple[list[str], Any]]) -> dict:
    """Return a copy of ``doc`` with each override set (intermediate sections created)."""
    doc = copy.deepcopy(doc)
    for path, value in overrides:
        node = doc
        for k in path[:-1]:
            nxt = node.get(k)
            if nxt is None:
                nxt = node[k] = {}
            if not isinstance(nxt, dict):
                raise InputError("--set", ".".join(path), f"{k!r} is not a section")
            node = nxt
        node[path[-1]] = value
    return doc


def _check_name_and_stages(cfg: BaseModel, path: Path, known: list[str]) -> None:
    """The run name is one plain folder name (the run goes to ``runs/<name>/``, never elsewhere)
    and the pipeline lists at least one stage (a run that does nothing is a mistake, not a success)."""
    name = cfg.name
    if name in ("", ".", "..") or any(c in name for c in "/\\") or any(ord(c) < 32 for c in name):
        raise InputError(path, "name", f"{name!r} is not a plain folder name (the run goes to runs/<name>/): "
                                       "no '/', '\\', control characters, '.' or '..'")
    if not cfg.stages:
        raise InputError(path, "stages", f"lists no stage; name the stages to run (of: {', '.join(known)})")


def load_pipeline(path: str | Path, stages: tuple[ModuleType, ...], overrides: list[str] = ()) -> Pipeline:
    """Read, override, validate and resolve a pipeline file.

    Raises :class:`InputError` (one line: file, key, what was expected) for a missing file, bad
    YAML, an unknown key or stage, a wrong type, or a referenced file that does not exist.
    """
    path = resolved(path)
    doc = read_yaml(path)
    if not isinstance(doc, dict):
        raise InputError(path, "", "expected a mapping of keys (name, rig, stages, <stage sections>)")
    doc = apply_overrides(doc, parse_overrides(list(overrides)))
    known = [m.NAME for m in stages]
    for i, s in enumerate(doc.get("stages") or []):
        if s not in known:
            raise InputError(path, f"stages[{i}]", f"unknown stage {s!r} (expected one of: {', '.join(known)})")
    cfg = parse(schema(stages), doc, path)
    problem = order_problem(cfg.stages, {m.NAME: m for m in stages})
    if problem:
        raise InputError(path, "stages", problem)
    base = path.parent
    rig = resolved(base / cfg.rig)
    if not rig.is_file():
        raise InputError(path, "rig", not_a_file(rig))
    if cfg.generic is None:
        generic = default_card_path()
    else:
        generic = resolved(base / cfg.generic)
    if not generic.is_file():
        raise InputError(path, "generic", not_a_file(generic))
    _check_name_and_stages(cfg, path, known)
    for m in stages:
        _resolve_paths(getattr(cfg, m.NAME), base, path, m.NAME)
    return Pipeline(source=path, config=cfg, rig=rig, generic=generic)


PATH_MARK = "workbench:path"
"""Put ``json_schema_extra={PATH_MARK: True}`` on a str field to make it a file path (resolved, checked)."""


def _resolve_paths(section: BaseModel, base: Path, source: Path, prefix: str) -> None:
    for name, info in type(section).model_fields.items():
        extra = info.json_schema_extra or {}
        value = getattr(section, name)
        if isinstance(extra, dict) and extra.get(PATH_MARK) and value:
            p = resolved(base / value)
            if not p.exists():
                raise InputError(source, f"{prefix}.{name}", not_a_file(p))
            object.__setattr__(section, name, str(p))


def path_field(description: str, default: str | None = None) -> Any:
    """A config field holding a file path (relative to the pipeline file; must exist)."""
    return Field(default, description=description, json_schema_extra={PATH_MARK: True})


def _allowed(info: Any) -> str:
    """The allowed values of a field as text: Literal choices and numeric bounds, or ""."""
    import typing

    import annotated_types as at

    choices: list[str] = []

    def walk(t: Any) -> None:
        origin = typing.get_origin(t)
        if origin is typing.Literal:
            choices.extend(repr(v) if not isinstance(v, str) else v for v in typing.get_args(t))
        elif origin is not None:
            for a in typing.get_args(t):
                walk(a)

    walk(info.annotation)
    bounds = []
    for m in info.metadata:
        for name, op in (("ge", ">="), ("gt", ">"), ("le", "<="), ("lt", "<")):
            if isinstance(m, getattr(at, name.capitalize())):
                bounds.append(f"{op} {getattr(m, name)}")
    parts = ([" | ".join(choices)] if choices else []) + ([", ".join(bounds)] if bounds else [])
    return f" [{'; '.join(parts)}]" if parts else ""


def _describe_model(model: type[BaseModel], indent: str) -> list[str]:
    lines = []
    for name, info in model.model_fields.items():
        default = info.get_default(call_default_factory=True)
        if isinstance(default, BaseModel):
            lines.append(f"{indent}{name}:   # {info.description or ''}")
            lines.extend(_describe_model(type(default), indent + "  "))
            continue
        text = yaml.safe_dump(default, default_flow_style=True).strip().removesuffix("...").strip()
        lines.append(f"{indent}{name}: {text}   # {info.description or ''}{_allowed(info)}")
    return lines


def describe(stages: tuple[ModuleType, ...]) -> str:
    """Every stage's config fields (sub-sections nested) with defaults, docs and allowed values
    (Literal choices, numeric bounds), as YAML-like text (``workbench config --doc``)."""
    lines = []
    for m in stages:
        lines.append(f"{m.NAME}:   # {(m.__doc__ or '').strip().splitlines()[0] if m.__doc__ else ''}")
        lines.extend(_describe_model(m.Config, "  "))
    return "\n".join(lines) + "\n"
