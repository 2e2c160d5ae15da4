"""Debug layers of a run folder as plain arrays: what the viewer shows and the snapshot draws.

A :class:`Layer` is a named list of items, each a :class:`MeshItem` (triangles with a
material), :class:`LineItem` (segments) or :class:`PointItem` (dots), all in world mm. The
builders below are pure functions of arrays;
:func:`workbench.render.runfolder.build_layers` reads a run folder through each stage module's
own ``load`` function and builds the layers the run has data for.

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

LAYERS = ("cameras", "landmarks", "rays", "generic", "fitted", "textured", "heatmap", "muscles", "jaw_axis", "springs", "presets")
"""Every layer name (``presets`` stands for all the ``preset:<name>`` layers)."""

COLORS = {
    "cameras": (0.20, 0.60, 1.00), "landmarks": (0.10, 1.00, 0.10), "rays": (1.00, 0.85, 0.10),
    "generic": (0.55, 0.60, 0.75), "fitted": (0.80, 0.64, 0.54), "linear_muscle": (0.95, 0.10, 0.10),
    "sphincter": (1.00, 0.00, 1.00), "jaw_axis": (0.00, 1.00, 1.00), "springs": (0.25, 0.18, 0.15),
    "preset": (0.80, 0.64, 0.54),
}
"""RGB in [0, 1] of every layer's items."""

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


def ellipse(center: np.ndarray, axes: np.ndarray, semi_axes: Sequence[float], n: int = 48) -> tuple[np.ndarray, np.ndarray]:
    """A closed polyline of ``n`` points ``C + l_M cos(s) a_M + l_m sin(s) a_m``: (n, 3) points, (n, 2) edges."""
    s = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    P = center + np.cos(s)[:, None] * (semi_axes[0] * axes[0]) + np.sin(s)[:, None] * (semi_axes[1] * axes[1])
    k = np.arange(n)
    return P, np.column_stack([k, (k + 1) % n])


def muscle_items(muscles: Sequence) -> list[LineItem]:
    """Linear muscles as V1 -> V2 segments and sheet muscles as their rectangles (one item, the
    linear colour), sphincters as ellipses (another)."""
    from workbench.generic.model import LinearMuscle, SheetMuscle

    lin = [m for m in muscles if isinstance(m, LinearMuscle)]
    sheets = [m for m in muscles if isinstance(m, SheetMuscle)]
    sph = [m for m in muscles if not isinstance(m, (LinearMuscle, SheetMuscle))]
    items = []
    if lin or sheets:
        segs = [np.stack([m.attachment, m.insertion]) for m in lin]
        for m in sheets:  # the rectangle's four sides: bony edge, skin edge and the two fibre sides
            h = 0.5 * m.width_mm * np.asarray(m.width_axis)
            a, b = np.asarray(m.attachment), np.asarray(m.insertion)
            segs += [np.stack([a - h, a + h]), np.stack([b - h, b + h]), np.stack([a - h, b - h]), np.stack([a + h, b + h])]
        P = np.vstack(segs)
        items.append(LineItem(P, np.arange(len(P)).reshape(-1, 2), COLORS["linear_muscle"], MUSCLE_XRAY_MM))
    if sph:
        Ps, Es, base = [], [], 0
        for m in sph:
            P, E = ellipse(m.center, m.axes, m.semi_axes_mm)
            Ps.append(P)
            Es.append(E + base)
            base += len(P)
        items.append(LineItem(np.vstack(Ps), np.vstack(Es), COLORS["sphincter"], MUSCLE_XRAY_MM))
    return items


def jaw_axis_item(jaw_axis: np.ndarray, extend: float = 0.2) -> LineItem:
    """The jaw's rotation axis through the two joints ``jaw_axis (2, 3)``, extended by ``extend`` each side."""
    a, b = np.asarray(jaw_axis, dtype=np.float64)
    P = np.stack([a - extend * (b - a), b + extend * (b - a)])
    return LineItem(P, np.array([[0, 1]]), COLORS["jaw_axis"], np.inf)


def spring_item(V: np.ndarray, F: np.ndarray) -> LineItem:
    """The mass-spring network: every unique mesh edge (:func:`workbench.core.mesh.edges`, libigl ``edges``)."""
    from workbench.core.mesh import edges

    return LineItem(np.asarray(V, dtype=np.float64), edges(F), COLORS["springs"])
