"""Apple ARKit's 52 blendshapes made by the muscle rig, and their evaluation.

Each shape of ``arkit.yaml`` (package data; the table's header documents its fields) is posed on
the fitted head exactly like an expression preset (Waters muscles, jaw, lids, mass-spring
relaxation: :class:`~workbench.expression.pose.ExpressionRig`), then its corrective is added
(eye turn, jaw turn or shift, local skin shifts or puffs, or closing the lips over another
shape's gap). The result
is a linear delta at weight 1: a frame is ``V + sum_k w_k D_k`` (:class:`Blendshapes`), which is
how ARKit, glTF morph targets and every engine combine them.

Reference: Apple, "ARFaceAnchor.BlendShapeLocation" (the 52 names and their meaning); Ekman &
Friesen, *Facial Action Coding System* (1978) for the action units cited per shape.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Literal

import numpy as np
import scipy.sparse as sp
from pydantic import BaseModel, ConfigDict, Field

from workbench.core.mesh import vertex_normals
from workbench.errors import InputError
from workbench.expression.guard import fold_guard
from workbench.expression.pose import inverted_triangles
from workbench.expression.presets import Expression
from workbench.io.yamlfile import parse, read_yaml

NAMES = (
    "eyeBlinkLeft", "eyeLookDownLeft", "eyeLookInLeft", "eyeLookOutLeft", "eyeLookUpLeft", "eyeSquintLeft", "eyeWideLeft",
    "eyeBlinkRight", "eyeLookDownRight", "eyeLookInRight", "eyeLookOutRight", "eyeLookUpRight", "eyeSquintRight", "eyeWideRight",
    "jawForward", "jawLeft", "jawRight", "jawOpen",
    "mouthClose", "mouthFunnel", "mouthPucker", "mouthLeft", "mouthRight", "mouthSmileLeft", "mouthSmileRight",
    "mouthFrownLeft", "mouthFrownRight", "mouthDimpleLeft", "mouthDimpleRight", "mouthStretchLeft", "mouthStretchRight",
    "mouthRollLower", "mouthRollUpper", "mouthShrugLower", "mouthShrugUpper", "mouthPressLeft", "mouthPressRight",
    "mouthLowerDownLeft", "mouthLowerDownRight", "mouthUpperUpLeft", "mouthUpperUpRight",
    "browDownLeft", "browDownRight", "browInnerUp", "browOuterUpLeft", "browOuterUpRight",
    "cheekPuff", "cheekSquintLeft", "cheekSquintRight", "noseSneerLeft", "noseSneerRight", "tongueOut",
)
"""ARKit's 52 blendshape names, in Apple's order (ARFaceAnchor.BlendShapeLocation)."""


class _Eye(BaseModel):
    model_config = ConfigDict(extra="forbid")
    side: Literal["l", "r"]
    yaw_deg: float = 0.0
    pitch_deg: float = 0.0


class _Shift(BaseModel):
    model_config = ConfigDict(extra="forbid")
    at: list[str] = Field(min_length=1, description="landmark names; the bump is centred on their mean")
    radius_mm: float = Field(gt=0)
    mm: list[float] = Field(min_length=3, max_length=3, description="the move at the centre, head frame, mm")


class _Puff(BaseModel):
    model_config = ConfigDict(extra="forbid")
    at: list[str] = Field(min_length=1, description="landmark names; the bump is centred on their mean")
    radius_mm: float = Field(gt=0)
    mm: float = Field(description="the push along the outward normal at the centre, mm")


class _Close(BaseModel):
    model_config = ConfigDict(extra="forbid")
    shape: str
    upper: str
    lower: str
    radius_mm: float = Field(gt=0)


class Shape(BaseModel):
    """One row of ``arkit.yaml``: the drive (muscles, jaw) and the corrective of one blendshape."""

    model_config = ConfigDict(extra="forbid")
    facs: str
    muscles: dict[str, float] = Field(default_factory=dict)
    jaw_deg: float = 0.0
    eye: _Eye | None = None
    jaw_shift_mm: list[float] | None = Field(None, min_length=3, max_length=3)
    jaw_yaw_deg: float = 0.0
    shift: list[_Shift] = Field(default_factory=list)
    puff: list[_Puff] = Field(default_factory=list)
    close: _Close | None = None


def default_table_path() -> Path:
    """The shipped ``arkit.yaml``."""
    return Path(str(resources.files("workbench.expression") / "arkit.yaml"))


def load_table(path: str | Path | None = None) -> dict[str, Shape]:
    """The 52 shapes by name, in :data:`NAMES` order; a table that is not exactly those 52 is refused."""
    path = Path(path) if path is not None else default_table_path()
    doc = read_yaml(path) or {}
    rows = doc.get("shapes") if isinstance(doc, dict) else None
    if not isinstance(rows, dict):
        raise InputError(path, "shapes", "expected a mapping of the 52 ARKit shape names")
    if tuple(rows) != NAMES:
        missing, extra = [n for n in NAMES if n not in rows], [n for n in rows if n not in NAMES]
        what = f"missing {missing}" if missing else f"unknown {extra}" if extra else "not in Apple's order"
        raise InputError(path, "shapes", f"must be ARKit's 52 names in Apple's order: {what}")
    out = {}
    for name, row in rows.items():
        out[name] = parse(Shape, row, path, f"shapes.{name}")
        if out[name].close is not None and out[name].close.shape not in NAMES:
            raise InputError(path, f"shapes.{name}.close.shape", f"{out[name].close.shape!r} is not an ARKit shape")
    return out


@dataclass(frozen=True)
class Blendshapes:
    """Linear blendshapes: ``names`` and their deltas ``D (#names, #V, 3)`` mm at weight 1 from ``V``."""

    names: tuple[str, ...]
    V: np.ndarray
    D: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "_sparse", sp.csr_matrix(np.asarray(self.D, dtype=np.float64).reshape(len(self.names), -1).T))

    def evaluate(self, weights: np.ndarray) -> np.ndarray:
        """(#V, 3) positions of one frame: ``V + sum_k w_k D_k`` (weights (#names,)). Float64
        throughout: a sliver turned near 90 degrees by a shape can flip in float32."""
        return self.V + (self._sparse @ np.asarray(weights, dtype=np.float64)).reshape(-1, 3)


SIDE_FADE_MM = (2.0, -6.0)
"""A one-sided shape (a name ending in Left / Right, but mouthLeft / mouthRight and jawLeft /
jawRight, which move the whole mouth or jaw sideways) is kept in full on its side of the midline
down to the first distance (mm, along the head's x towards its side) and fades to 0 at the second
(smoothstep): Waters' zones reach across the lips, and ARKit's one-sided shapes leave the other
side still."""

WHOLE_MOUTH = ("mouthLeft", "mouthRight", "jawLeft", "jawRight")


def side_of(name: str) -> int:
    """+1 for a shape of the subject's left, -1 of the right, 0 for both (or a sideways move)."""
    if name in WHOLE_MOUTH:
        return 0
    return 1 if name.endswith("Left") else -1 if name.endswith("Right") else 0


def midline_x(model) -> np.ndarray:
    """(#V,) mm: each vertex's distance from the midline along the head's x (+ the subject's
    left), measured from the middle of the outer eye corners (landmarks 36, 45)."""
    mid = 0.5 * (model.V[model.landmarks["36"]] + model.V[model.landmarks["45"]])
    return (np.asarray(model.V, dtype=np.float64) - mid) @ head_frame(model)[:, 0]


def side_fade(model, side: int) -> np.ndarray:
    """(#V,) weight of a one-sided shape's motion (:data:`SIDE_FADE_MM`); ones for ``side`` 0."""
    if side == 0:
        return np.ones(len(model.V))
    x = side * midline_x(model)
    full, zero = SIDE_FADE_MM
    t = np.clip((x - zero) / (full - zero), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def _bump(V: np.ndarray, center: np.ndarray, radius: float) -> np.ndarray:
    """(#V,) weight 1 at ``center`` falling smoothly (cos^2) to 0 at ``radius`` mm."""
    r = np.linalg.norm(V - center, axis=1) / radius
    return np.where(r < 1.0, np.cos(0.5 * np.pi * np.minimum(r, 1.0)) ** 2, 0.0)


def _center(model, names: list[str]) -> np.ndarray:
    missing = [n for n in names if n not in model.landmarks]
    if missing:
        raise KeyError(f"the model has no landmarks {missing}")
    return np.mean([model.V[model.landmarks[n]] for n in names], axis=0)


def head_frame(model) -> np.ndarray:
    """(3, 3) the head's axes in the model's frame, as columns: x from the right eye's outer corner
    to the left's (landmarks 36 -> 45, the subject's left), y up (chin 8 -> the brows' middle
    19/24, made orthogonal), z = x cross y (out of the face). The table's directions are in
    this frame, so a head fitted in any rig's world frame moves the same way."""
    L = {n: model.V[model.landmarks[n]] for n in ("36", "45", "8", "19", "24")}
    x = L["45"] - L["36"]
    x /= np.linalg.norm(x)
    y = 0.5 * (L["19"] + L["24"]) - L["8"]
    y -= (y @ x) * x
    y /= np.linalg.norm(y)
    return np.column_stack([x, y, np.cross(x, y)])


def _rotation(yaw_deg: float, pitch_deg: float) -> np.ndarray:
    """(3, 3) in the head frame: a turn of ``yaw`` about +y (+z towards +x) after ``pitch`` (+z towards +y)."""
    a, b = np.radians(yaw_deg), np.radians(pitch_deg)
    Ry = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    Rx = np.array([[1, 0, 0], [0, np.cos(b), -np.sin(b)], [0, np.sin(b), np.cos(b)]])
    return Ry @ Rx.T


def _jaw_yaw(model, H: np.ndarray, angle_deg: float) -> np.ndarray:
    """(#V, 3) mm: each vertex turned by (jaw weight x ``angle_deg``) about the head's vertical
    through the middle of the jaw axis, + taking the chin (in front of the axis) towards +x."""
    V = np.asarray(model.V, dtype=np.float64)
    w = np.asarray(model.jaw_weights, dtype=np.float64)
    c = np.asarray(model.jaw_axis, dtype=np.float64).mean(axis=0)
    a = np.radians(angle_deg) * w
    P = (V - c) @ H  # head-frame coordinates
    x, z = P[:, 0] * np.cos(a) + P[:, 2] * np.sin(a), -P[:, 0] * np.sin(a) + P[:, 2] * np.cos(a)
    return (np.column_stack([x, P[:, 1], z]) - P) @ H.T


def corrective(model, shape: Shape, skin: np.ndarray, N: np.ndarray) -> np.ndarray:
    """(#V, 3) mm: the corrective of ``shape`` on the neutral ``model`` (all but ``close``).

    ``skin`` (#V,) in [0, 1]: how much of a shift or puff each vertex takes (0 on the eyeballs, a
    smooth fade into the mouth cavity, so that no triangle at the lips' inner edge is sheared);
    ``N`` (#V, 3) unit normals.
    """
    V = np.asarray(model.V, dtype=np.float64)
    H = head_frame(model)
    d = np.zeros_like(V)
    if shape.eye is not None:
        eyes = np.asarray(model.regions["eyeballs"], dtype=np.int64)
        left = np.linalg.norm(V[eyes] - _center(model, ["42", "45"]), axis=1) < np.linalg.norm(V[eyes] - _center(model, ["36", "39"]), axis=1)
        idx = eyes[left == (shape.eye.side == "l")]
        c = V[idx].mean(axis=0)
        R = H @ _rotation(shape.eye.yaw_deg, shape.eye.pitch_deg) @ H.T
        d[idx] = (V[idx] - c) @ R.T + c - V[idx]
    if shape.jaw_shift_mm is not None:
        d += np.asarray(model.jaw_weights, dtype=np.float64)[:, None] * (H @ np.asarray(shape.jaw_shift_mm, dtype=np.float64))
    if shape.jaw_yaw_deg:
        d += _jaw_yaw(model, H, shape.jaw_yaw_deg)
    for s in shape.shift:
        d += (_bump(V, _center(model, s.at), s.radius_mm) * skin)[:, None] * (H @ np.asarray(s.mm, dtype=np.float64))
    for s in shape.puff:
        d += (_bump(V, _center(model, s.at), s.radius_mm) * skin * s.mm)[:, None] * N
    return d


def lip_close(model, opened: np.ndarray, c: _Close) -> np.ndarray:
    """(#V, 3) mm: the lips closed over the gap that ``opened (#V, 3)`` (a shape's delta) makes
    between landmarks ``c.upper`` and ``c.lower``. With ``s`` the jaw weight relative to the lower
    landmark's (0 on the upper lip, 1 on the lower), every vertex moves by ``b (1 - 2 s) g / 2``:
    ``g`` the gap vector, ``b`` a bump of ``c.radius_mm`` about the two landmarks' middle. So the
    upper lip comes half-way down, the lower lip half-way up, and the skin around only stretches."""
    V = np.asarray(model.V, dtype=np.float64)
    up, low = model.landmarks[c.upper], model.landmarks[c.lower]
    g = opened[low] - opened[up]
    w = np.asarray(model.jaw_weights, dtype=np.float64)
    s = np.clip(w / w[low], 0.0, 1.0) if w[low] > 0 else np.zeros(len(V))
    b = _bump(V, 0.5 * (V[up] + V[low]), c.radius_mm)
    return (b * (1.0 - 2.0 * s))[:, None] * (0.5 * g)


def bake(rig, table: dict[str, Shape]) -> Blendshapes:
    """The table's shapes on ``rig``'s model as deltas at weight 1 (mm).

    Every shape is posed by the rig (muscles, jaw, lids, springs: one batched relaxation) with its
    corrective added to the driven positions like the jaw's motion, so the springs relax it too;
    ``close`` (:func:`lip_close`) is added after, from the posed shape it closes; a one-sided
    shape fades across the midline (:func:`side_fade`). A shape that would turn a
    triangle over goes through the rig's fold guard as a whole (scaled down there,
    :func:`~workbench.expression.guard.fold_guard`), so no shape at weight 1 inverts one.
    """
    model, V = rig.model, rig.V
    skin = np.ones(len(V)) if rig.muscle_share is None else rig.muscle_share.copy()  # fades into the mouth cavity
    if "eyeballs" in model.regions:
        skin[np.asarray(model.regions["eyeballs"], dtype=np.int64)] = 0.0
    N = vertex_normals(V, rig.F)
    names = list(table)
    extra = [corrective(model, table[n], skin, N) for n in names]
    posed = rig.pose_many([Expression(n, table[n].muscles, table[n].jaw_deg) for n in names],
                          extra=[d if d.any() else None for d in extra])
    D = np.stack([(p.X - V) * side_fade(model, side_of(n))[:, None] for n, p in zip(names, posed)])
    for k, n in enumerate(names):
        c = table[n].close
        if c is not None:
            D[k] += lip_close(model, D[names.index(c.shape)], c)
        if inverted_triangles(V, V + D[k], rig.F):  # the shape as a whole, from the neutral head
            X, _, _ = fold_guard(V, rig.F, V, D[k], adjacency=rig.adjacency)
            D[k] = X - V
    return Blendshapes(tuple(names), V, D)
