"""Debug layers of a run folder as plain arrays: what the viewer shows and the snapshot draws.

A :class:`Layer` is a named list of items, each a :class:`MeshItem` (triangles with a
material), :class:`LineItem` (segments) or :class:`PointItem` (dots), all in world mm. The
builders below are pure functions of arrays;
:func:`workbench.stages.runfolder.build_layers` reads a run folder through each stage module's
own ``load`` function and builds the layers the run has data for (the muscle items with it:
they read the generic model's muscle types).

Layers (:data:`LAYERS`, in drawing order):

- ``cameras``: each capture camera's frustum (centre to the four image corners at
  ``frustum_depth``, the image outline) and its photograph as a textured quad at that depth.
  The corners are cast with :meth:`Camera.rays`, so distortion is honoured.
- ``landmarks``: the triangulated 3D landmarks. ``rays``: from every camera centre through each
  landmark it marked (undistorted with :meth:`Camera.rays`) to just beyond the 3D point, so
  how well the rays meet shows at a glance.
- ``generic``, ``fitted``: the generic model as loaded and the fitted model (solid colours).
- ``textured``: the fitted mesh with the baked texture. ``heatmap``: the fit-error colours.
- ``muscles``: linear muscles as V1 -> V2 segments (attachment to insertion), sphincters as their
  ellipses (semi-axes l_M, l_m in the plane of the major and minor axes).
- ``jaw_axis``: the segment through the two temporomandibular joints, extended 20 % each side.
- ``springs``: the mass-spring edges (``igl.edges`` of the fitted mesh).
- ``preset:<name>``: one mesh per expression preset (group ``presets``; hidden by default in
  the viewer).

Choices: the frustum depth defaults to 25 % of the camera's distance to the head centre (the
picture stays near its camera); the photographs are downscaled to 256 px for display; in
snapshots muscles show through up to :data:`MUSCLE_XRAY_MM` of skin and the jaw axis through
everything (both lie inside the head).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence, Union

import numpy as np

from workbench.core.camera import Camera
from workbench.core.mesh import edges

LAYERS = ("cameras", "landmarks", "rays", "generic", "fitted", "textured", "heatmap", "muscles", "jaw_axis", "springs", "presets")
"""Every layer name (``presets`` stands for all the ``preset:<name>`` layers)."""

COLORS = {
    "cameras": (0.20, 0.60, 1.00), "landmarks": (0.10, 1.00, 0.10), "rays": (1.00, 0.85, 0.10),
    "generic": (0.55, 0.60, 0.75), "fitted": (0.80, 0.64, 0.54), "linear_muscle": (0.95, 0.10, 0.10),
    "sphincter": (1.00, 0.00, 1.00), "jaw_axis": (0.00, 1.00, 1.00), "springs": (0.25, 0.18, 0.15),
    "preset": (0.80, 0.64, 0.54),
}
"""RGB in [0, 1] of every layer's items."""

LEGEND_KEYS = {"muscles": (("linear muscle", "linear_muscle"), ("sphincter", "sphincter")), "jaw_axis": (("jaw axis", "jaw_axis"),)}
"""Legend rows of the layers drawn in more than one colour, or named otherwise than their layer."""


def legend_entries(names: Sequence[str]) -> list[tuple[str, tuple[int, int, int]]]:
    """``(label, rgb uint8)`` legend rows of the layers ``names`` drawn in flat colours, in order
    (a textured head or a heat map has no flat colour: its picture explains it)."""
    rows: list[tuple[str, tuple[int, int, int]]] = []
    for name in names:
        base = "preset" if name.startswith("preset:") else name
        for label, key in LEGEND_KEYS.get(base, ((name, base),)):
            rgb = tuple(int(round(255 * c)) for c in COLORS[key]) if key in COLORS else None
            if rgb is not None and (label, rgb) not in rows:
                rows.append((label, rgb))
    return rows


MUSCLE_XRAY_MM = 30.0
"""Muscles show through up to this much skin in snapshots (their attachments are on the bone)."""


@dataclass(frozen=True, eq=False)
class MeshItem:
    """Triangles ``V (#V, 3) mm``, ``F (#F, 3)`` with a texture (``UV``, ``FUV``), vertex colours (uint8) or a colour."""

    V: np.ndarray
    F: np.ndarray
    color: tuple[float, float, float] = (0.7, 0.7, 0.7)
    vertex_colors: np.ndarray | None = None
    texture: np.ndarray | None = None
    UV: np.ndarray | None = None
    FUV: np.ndarray | None = None


@dataclass(frozen=True, eq=False)
class LineItem:
    """Segments ``E (M, 2)`` between points ``P (N, 3) mm`` in one colour.

    ``xray_mm``: how far below a surface the segments still show in a snapshot (muscles lie
    under the skin, the jaw axis inside the head: ``inf`` draws them through everything).
    """

    P: np.ndarray
    E: np.ndarray
    color: tuple[float, float, float]
    xray_mm: float = 0.0


@dataclass(frozen=True, eq=False)
class PointItem:
    """Dots at ``P (N, 3) mm``, ``size_px`` across in a snapshot."""

    P: np.ndarray
    color: tuple[float, float, float]
    size_px: int = 7


Item = Union[MeshItem, LineItem, PointItem]


@dataclass(frozen=True)
class Layer:
    """A named, toggleable set of items; ``group`` gathers layers in the viewer (e.g. ``presets``)."""

    name: str
    items: tuple[Item, ...]
    group: str = ""
    visible: bool = True


# --------------------------------------------------------------------------- pure builders
def frustum(camera: Camera, depth_mm: float, image: np.ndarray | None = None) -> list[Item]:
    """A camera's frustum lines to its image corners at camera depth ``depth_mm``, and the image as a quad.

    Returns [LineItem (centre + 4 corners, 8 segments)] plus a textured :class:`MeshItem` when
    ``image`` (h, w, 3) uint8 is given (2 triangles; UV v up: the image's top row at v = 1).
    """
    W, H = camera.width, camera.height
    corners_px = np.array([[-0.5, -0.5], [W - 0.5, -0.5], [W - 0.5, H - 0.5], [-0.5, H - 0.5]])
    d = camera.rays(corners_px)
    corners = camera.center + d * (depth_mm / (d @ camera.R[2]))[:, None]
    P = np.vstack([camera.center, corners])
    E = np.array([[0, 1], [0, 2], [0, 3], [0, 4], [1, 2], [2, 3], [3, 4], [4, 1]])
    items: list[Item] = [LineItem(P, E, COLORS["cameras"])]
    if image is not None:
        UV = np.array([[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]])
        F = np.array([[0, 2, 1], [0, 3, 2]])
        items.append(MeshItem(corners, F, texture=np.ascontiguousarray(image[..., :3]), UV=UV, FUV=F))
    return items


def landmark_rays(cameras: Sequence[Camera], observed: np.ndarray, X: np.ndarray, overshoot: float = 1.05) -> LineItem:
    """Rays from each camera centre through its marked landmarks.

    Parameters
    ----------
    cameras : V cameras.  observed : (V, N, 2) marked pixels, NaN where unmarked.
    X : (N, 3) the triangulated points (NaN where there is none), mm; a ray ends at
        ``overshoot`` times the distance to its point (or to the mean point when NaN).
    """
    X = np.asarray(X, dtype=np.float64)
    finite = np.all(np.isfinite(X), axis=1)
    fallback = X[finite].mean(axis=0) if finite.any() else np.zeros(3)
    P, E = [], []
    for v, cam in enumerate(cameras):
        seen = np.flatnonzero(np.all(np.isfinite(observed[v]), axis=1))
        if seen.size == 0:
            continue
        d = cam.rays(observed[v, seen])
        target = np.where(finite[seen, None], X[seen], fallback)
        length = overshoot * np.linalg.norm(target - cam.center, axis=1)
        base = sum(len(p) for p in P)
        P.append(np.vstack([cam.center, cam.center + d * length[:, None]]))
        E.append(np.column_stack([np.full(seen.size, base), base + 1 + np.arange(seen.size)]))
    if not P:
        return LineItem(np.zeros((0, 3)), np.zeros((0, 2), np.int64), COLORS["rays"])
    return LineItem(np.vstack(P), np.vstack(E), COLORS["rays"])


def jaw_axis_item(jaw_axis: np.ndarray, extend: float = 0.2) -> LineItem:
    """The jaw's rotation axis through the two joints ``jaw_axis (2, 3)``, extended by ``extend`` each side."""
    a, b = np.asarray(jaw_axis, dtype=np.float64)
    P = np.stack([a - extend * (b - a), b + extend * (b - a)])
    return LineItem(P, np.array([[0, 1]]), COLORS["jaw_axis"], np.inf)


def spring_item(V: np.ndarray, F: np.ndarray) -> LineItem:
    """The mass-spring network: every unique mesh edge (:func:`workbench.core.mesh.edges`, libigl ``edges``)."""
    return LineItem(np.asarray(V, dtype=np.float64), edges(F), COLORS["springs"])
