"""Expression presets (muscle activations + jaw angle) and keyframed animation between them.

The shipped presets are package data, ``workbench/expression/presets.yaml``; a user file of the
same schema replaces them (:func:`load_presets`). A preset names muscles by their *base* name
(``zygomatic_major``), which acts on every muscle of the card called that name or that name with
a side suffix (``_l``/``_r``/``_left``/``_right``, any case), or by a full name
(``zygomatic_major_l``) for one side alone. Activations are in [0, 1]; the contraction K a muscle
receives is ``activation * gain`` with the gains of the same file (mm of pull for Waters' linear
form, a fraction of the distance for the paper's form and for sphincters; see ``muscles.py``).

Animation (:func:`animate`): a timeline of (time s, preset) keyframes becomes frames at a fixed
rate by interpolating the activations and the jaw angle between the neighbouring keys with
smoothstep easing (3u^2 - 2u^3: zero velocity at each key, so a face comes to rest on an
expression instead of bouncing through it). Because the muscles of an expression add their
displacements from the neutral mesh (``muscles.py``), interpolating activations interpolates
the muscle part of the shape linearly as well.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Iterable, Mapping, Sequence

from pydantic import BaseModel, ConfigDict, Field

from workbench.errors import InputError
from workbench.io.yamlfile import parse, read_yaml

SIDE_SUFFIX = re.compile(r"^(?P<base>.+?)(?:[_.\-](?:l|r|left|right))$", re.IGNORECASE)
"""A muscle name with a side suffix: ``zygomatic_major_l`` -> base ``zygomatic_major``."""


class _Preset(BaseModel):
    model_config = ConfigDict(extra="forbid")
    muscles: dict[str, float] = Field(default_factory=dict, description="muscle (base) name -> activation in [0, 1]")
    jaw_deg: float = Field(0.0, ge=-5.0, le=40.0, description="jaw opening angle, degrees (> 0 opens)")
    doc: str = Field("", description="what the expression is")


class _Gains(BaseModel):
    model_config = ConfigDict(extra="forbid")
    linear_waters_mm: float = Field(gt=0, description="K of a linear muscle at activation 1, Waters' form, mm")
    linear_paper: float = Field(gt=0, lt=1, description="K of a linear muscle at activation 1, the paper's form")
    sphincter: float = Field(gt=0, lt=2, description="K of a sphincter at activation 1 (fraction)")
    muscle: dict[str, float] = Field(default_factory=dict, description="per muscle (base) name: factor on its gain")
    bulge: dict[str, float] = Field(default_factory=dict, description="per sphincter (base) name: forward bulge per mm gathered in")


class _PresetFile(BaseModel):
    model_config = ConfigDict(extra="forbid")
    gains: _Gains
    presets: dict[str, _Preset]


@dataclass(frozen=True)
class Expression:
    """One pose: activations by muscle name (base or full) in [0, 1] and a jaw angle (degrees)."""

    name: str
    muscles: Mapping[str, float] = field(default_factory=dict)
    jaw_deg: float = 0.0


@dataclass(frozen=True)
class Gains:
    """Contraction K at activation 1 per muscle kind (see ``presets.yaml``) and per-muscle factors."""

    linear_waters_mm: float
    linear_paper: float
    sphincter: float
    muscle: Mapping[str, float] = field(default_factory=dict)
    bulge: Mapping[str, float] = field(default_factory=dict)

    def bulge_of(self, name: str) -> float:
        """The out-of-plane bulge of a sphincter (full or base name; 0 when not given)."""
        return float(self.bulge.get(name, self.bulge.get(base_name(name), 0.0)))


@dataclass(frozen=True)
class PresetLibrary:
    presets: dict[str, Expression]
    gains: Gains
    source: str

    def __getitem__(self, name: str) -> Expression:
        if name not in self.presets:
            raise InputError(self.source, f"presets.{name}", f"no such preset (known: {', '.join(self.presets)})")
        return self.presets[name]


def default_presets_path() -> Path:
    """The shipped ``presets.yaml`` (package data)."""
    return Path(str(resources.files("workbench.expression").joinpath("presets.yaml")))


def load_presets(path: str | Path | None = None) -> PresetLibrary:
    """Read and validate a presets file (default: the shipped one). Bad input -> InputError."""
    path = Path(path) if path is not None else default_presets_path()
    doc = parse(_PresetFile, read_yaml(path), path)
    for name, p in doc.presets.items():
        for m, a in p.muscles.items():
            if not 0.0 <= a <= 1.0:
                raise InputError(path, f"presets.{name}.muscles.{m}", f"activation must be in [0, 1], got {a}")
    g = doc.gains
    return PresetLibrary(
        {n: Expression(n, dict(p.muscles), float(p.jaw_deg)) for n, p in doc.presets.items()},
        Gains(g.linear_waters_mm, g.linear_paper, g.sphincter, dict(g.muscle), dict(g.bulge)),
        str(path),
    )


def base_name(muscle_name: str) -> str:
    """``zygomatic_major_l`` -> ``zygomatic_major``; a name without a side suffix is its own base."""
    m = SIDE_SUFFIX.match(muscle_name)
    return m.group("base") if m else muscle_name


def activations_for(expression: Expression, muscle_names: Iterable[str]) -> tuple[dict[str, float], list[str]]:
    """Per-muscle activation of an expression on a card's muscles, and the preset names it lacks.

    A full name in the expression wins over its base name. Returns ``({muscle: activation},
    [expression keys matching no muscle])``.
    """
    names = list(muscle_names)
    out: dict[str, float] = {}
    used: set[str] = set()
    for n in names:
        if n in expression.muscles:
            out[n] = float(expression.muscles[n])
            used.add(n)
        elif base_name(n) in expression.muscles:
            out[n] = float(expression.muscles[base_name(n)])
            used.add(base_name(n))
    missing = sorted(k for k in expression.muscles if k not in used)
    return out, missing


def contractions(activations: Mapping[str, float], muscles: Sequence, gains: Gains, form: str) -> dict[str, float]:
    """Muscle name -> K = activation * gain of its kind (* its per-muscle factor)."""
    kinds = {m.name: m for m in muscles}
    K = {}
    for name, a in activations.items():
        m = kinds[name]
        if hasattr(m, "semi_axes_mm"):
            g = gains.sphincter
        else:
            g = gains.linear_waters_mm if form == "waters" else gains.linear_paper
        factor = gains.muscle.get(name, gains.muscle.get(base_name(name), 1.0))
        K[name] = a * g * factor
    return K


def blend(a: Expression, b: Expression, u: float, name: str = "") -> Expression:
    """The expression a fraction u in [0, 1] of the way from ``a`` to ``b`` (linear in activations)."""
    keys = sorted(set(a.muscles) | set(b.muscles))
    mus = {k: (1 - u) * a.muscles.get(k, 0.0) + u * b.muscles.get(k, 0.0) for k in keys}
    return Expression(name or f"{a.name}->{b.name}@{u:.3f}", {k: v for k, v in mus.items() if v != 0.0},
                      (1 - u) * a.jaw_deg + u * b.jaw_deg)


def smoothstep(u: float) -> float:
    """3u^2 - 2u^3 on [0, 1]: the easing between keyframes."""
    u = min(max(u, 0.0), 1.0)
    return u * u * (3.0 - 2.0 * u)


def animate(timeline: Sequence[tuple[float, str | Expression]], fps: float = 25.0,
            library: PresetLibrary | None = None) -> list[tuple[float, Expression]]:
    """Frames of a keyframed animation: (time s, expression) at ``fps`` from the first key to the last.

    Parameters
    ----------
    timeline : (time in s, preset name or :class:`Expression`) keys, times strictly increasing.
    fps : frames per second (> 0).
    library : presets for names (default: the shipped ones).

    Returns
    -------
    list of (t, Expression): frame k at t = t0 + k / fps, the last key included exactly.
    """
    if len(timeline) == 0:
        raise ValueError("an animation needs at least one keyframe")
    if fps <= 0:
        raise ValueError(f"fps must be > 0, got {fps}")
    times = [float(t) for t, _ in timeline]
    if any(t1 <= t0 for t0, t1 in zip(times, times[1:])):
        raise ValueError(f"keyframe times must increase strictly, got {times}")
    lib = library
    keys = []
    for _, p in timeline:
        if isinstance(p, Expression):
            keys.append(p)
        else:
            lib = lib or load_presets()
            keys.append(lib[p])
    n = int(round((times[-1] - times[0]) * fps))
    frames = []
    seg = 0
    for k in range(n + 1):
        t = times[0] + k / fps if k < n else times[-1]
        while seg < len(times) - 2 and t > times[seg + 1]:
            seg += 1
        if len(times) == 1:
            frames.append((t, Expression(f"frame{k:04d}", dict(keys[0].muscles), keys[0].jaw_deg)))
            continue
        u = smoothstep((t - times[seg]) / (times[seg + 1] - times[seg]))
        frames.append((t, blend(keys[seg], keys[seg + 1], u, f"frame{k:04d}")))
    return frames
