"""Debug layers of a run folder as plain arrays: what the viewer shows and the snapshot draws.

A :class:`Layer` is a named list of items, each a :class:`MeshItem` (triangles with a
material), :class:`LineItem` (segments) or :class:`PointItem` (dots), all in world mm. The
builders below are pure functions of arrays; :func:`build_layers` reads a run folder through
each stage module's own ``load`` function (never parsing a stage's files itself) and builds the
layers the run has data for.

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

from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Sequence, Union

import numpy as np

from workbench.errors import InputError
from workbench.rig.camera import Camera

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
    """Linear muscles as V1 -> V2 segments (one item), sphincters as ellipses (another)."""
    from workbench.generic.model import LinearMuscle

    lin = [m for m in muscles if isinstance(m, LinearMuscle)]
    sph = [m for m in muscles if not isinstance(m, LinearMuscle)]
    items = []
    if lin:
        P = np.vstack([np.stack([m.attachment, m.insertion]) for m in lin])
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
    """The mass-spring network: every unique mesh edge (``igl.edges``)."""
    import igl

    return LineItem(np.asarray(V, dtype=np.float64), np.asarray(igl.edges(np.asarray(F, dtype=np.int64))), COLORS["springs"])


# --------------------------------------------------------------------------- a run folder
@dataclass
class RunFolder:
    """A finished run folder, read lazily through the stage modules' ``load`` functions."""

    root: Path
    frustum_fraction: float = 0.25
    image_px: int = 256
    _cache: dict = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        self.root = Path(self.root)
        if not (self.root / "config.yaml").is_file():
            raise InputError(self.root, "config.yaml", "not a run folder (no config.yaml; run `workbench run` first)")

    def has(self, stage: str) -> bool:
        return (self.root / stage / "manifest.json").is_file()

    @cached_property
    def config(self) -> dict:
        from workbench.io.yamlfile import read_yaml

        return read_yaml(self.root / "config.yaml")

    @cached_property
    def rig(self):
        from workbench.rig.rigfile import load_rig

        return load_rig(self.config["rig"])

    @cached_property
    def cameras(self) -> list[Camera]:
        """The calibrated capture cameras (calibrate stage), else the rig file's priors."""
        if self.has("calibrate"):
            from workbench.stages import calibrate

            return calibrate.load(self.root / "calibrate")
        return self.rig.cameras()

    def camera(self, name: str) -> Camera:
        for c in self.cameras:
            if c.name == name:
                return c
        entries = [e.name for e in self.rig.doc.cameras]
        if name in entries:
            return self.rig.camera(name)  # e.g. the held-out camera: its prior (raises if none)
        raise InputError(self.root, "--camera", f"no camera named {name!r} (cameras: {', '.join(entries)})")

    def image(self, name: str) -> np.ndarray | None:
        from workbench.io.images import read_image

        e = self.rig.entry(name)
        return None if e.image is None else read_image(self.rig.resolve(e.image))

    @cached_property
    def generic(self):
        from workbench.generic.model import load_model

        return load_model(self.config["generic"])

    @cached_property
    def fitted(self):
        from workbench.stages import fit

        return fit.load(self.root / "fit") if self.has("fit") else None

    @property
    def head(self):
        """The fitted model if the run has one, else the generic one."""
        return self.fitted if self.fitted is not None else self.generic

    @cached_property
    def points(self):
        from workbench.stages import triangulate

        return triangulate.load(self.root / "triangulate") if self.has("triangulate") else None

    @cached_property
    def marks(self):
        from workbench.stages import landmarks

        return landmarks.load(self.root / "landmarks") if self.has("landmarks") else None

    @cached_property
    def texture(self):
        """(texture image, UV, FUV) of the texture stage, or None."""
        if not self.has("texture"):
            return None
        from workbench.io.mesh import read_obj
        from workbench.stages import texture

        tex = texture.load(self.root / "texture")
        _, _, UV, FUV = read_obj(tex.obj)
        return None if UV is None else (tex.texture, UV, FUV)

    @cached_property
    def heatmap(self):
        from workbench.stages import fit

        return fit.load_heatmap(self.root / "fit") if self.has("fit") else None

    @cached_property
    def expressions(self) -> dict | None:
        if not self.has("expressions"):
            return None
        from workbench.stages import expressions

        return expressions.load(self.root / "expressions")

    def preset_mesh(self, name: str) -> np.ndarray:
        """(#V, 3) posed vertices of one expression preset (its PLY, mm)."""
        from workbench.io.mesh import read_mesh

        info = self.expressions["presets"][name]
        ply = next(f for f in info["files"] if f.endswith(".ply"))
        return read_mesh(ply)[0]


def available(run: RunFolder) -> list[str]:
    """The layer names this run has data for (``preset:<name>`` expanded)."""
    out = []
    for name in LAYERS:
        if name == "presets":
            out += [f"preset:{p}" for p in (run.expressions or {}).get("presets", {})]
        elif _builders()[name][1](run):
            out.append(name)
    return out


DEFAULT_SHOWN = ("cameras", "landmarks", "textured")
"""Layers the viewer shows at first when given no names (``fitted`` stands in for a missing
``textured``, ``generic`` for a missing fit); the others are loaded but hidden until ticked."""


def default_shown(have: Sequence[str]) -> list[str]:
    """:data:`DEFAULT_SHOWN` among the available layer names ``have``, with the stand-ins."""
    shown = [n for n in DEFAULT_SHOWN if n in have]
    if "textured" not in have:
        shown.append("fitted" if "fitted" in have else "generic")
    return shown


def build_layers(run: RunFolder, names: Sequence[str] | None = None, shown: Sequence[str] | None = None) -> list[Layer]:
    """The named layers of a run (default: every available one), in :data:`LAYERS` order.

    ``presets`` selects every preset layer, ``preset:<name>`` one. ``shown``: the layers visible
    at first in the viewer (default: those named, except the ones ``presets`` brought in; with no
    names, :func:`default_shown`). An unknown or unavailable name raises :class:`InputError`
    listing what the run has.
    """
    have = available(run)
    wanted = set(have) if names is None else _expand(list(names), have, run.root)
    if shown is None:
        shown = default_shown(have) if names is None else [n for n in names if n in wanted]
    out = []
    for name in have:
        if name not in wanted:
            continue
        if name.startswith("preset:"):
            out.append(_preset_layer(run, name.split(":", 1)[1], visible=name in shown))
        else:
            out.append(Layer(name, tuple(_builders()[name][0](run)), visible=name in shown))
    return out


def _expand(names: list[str], have: list[str], root: Path) -> set[str]:
    wanted = set()
    for n in names:
        if n == "presets":
            wanted |= {h for h in have if h.startswith("preset:")}
        elif n in have:
            wanted.add(n)
        else:
            why = "unknown layer" if n not in LAYERS and not n.startswith("preset:") else "this run has no data for layer"
            raise InputError(root, "--layers", f"{why} {n!r} (available: {', '.join(have)})")
    return wanted


def _preset_layer(run: RunFolder, name: str, visible: bool) -> Layer:
    head = run.head
    tex = run.texture
    X = run.preset_mesh(name)
    item = (MeshItem(X, head.F, texture=tex[0], UV=tex[1], FUV=tex[2]) if tex is not None and len(tex[2]) == len(head.F)
            else MeshItem(X, head.F, COLORS["preset"]))
    return Layer(f"preset:{name}", (item,), group="presets", visible=visible)


def _cameras(run: RunFolder) -> list[Item]:
    import cv2

    centre = run.head.V.mean(axis=0)
    items: list[Item] = []
    for cam in run.cameras:
        depth = run.frustum_fraction * float(cam.to_camera(centre[None])[0, 2])
        img = run.image(cam.name)
        if img is not None and max(img.shape[:2]) > run.image_px:
            s = run.image_px / max(img.shape[:2])
            img = cv2.resize(img, (max(1, round(img.shape[1] * s)), max(1, round(img.shape[0] * s))), interpolation=cv2.INTER_AREA)
        items += frustum(cam, depth, img)
    return items


def _rays(run: RunFolder) -> list[Item]:
    m, p = run.marks, run.points
    X = np.full((len(m.names), 3), np.nan)
    if p is not None:
        at = {n: i for i, n in enumerate(p.names)}
        for j, n in enumerate(m.names):
            if n in at:
                X[j] = p.X[at[n]]
    return [landmark_rays(m.cameras, m.observed, X)]


def _textured(run: RunFolder) -> list[Item]:
    tex, V, F = run.texture, run.fitted.V, run.fitted.F
    return [MeshItem(V, F, texture=tex[0], UV=tex[1], FUV=tex[2])]


def _builders() -> dict:
    """layer name -> (builder(run) -> items, has_data(run) -> bool)."""
    return {
        "cameras": (_cameras, _has_cameras),
        "landmarks": (lambda r: [PointItem(r.points.X[np.all(np.isfinite(r.points.X), axis=1)], COLORS["landmarks"])],
                      lambda r: r.points is not None and len(r.points.X) > 0),
        "rays": (_rays, lambda r: r.marks is not None),
        "generic": (lambda r: [MeshItem(r.generic.V, r.generic.F, COLORS["generic"])], lambda r: True),
        "fitted": (lambda r: [MeshItem(r.fitted.V, r.fitted.F, COLORS["fitted"])], lambda r: r.fitted is not None),
        "textured": (_textured, lambda r: r.fitted is not None and r.texture is not None),
        "heatmap": (lambda r: [MeshItem(r.heatmap[0], r.heatmap[1], vertex_colors=r.heatmap[2])], lambda r: r.heatmap is not None),
        "muscles": (lambda r: muscle_items(r.head.muscles), lambda r: bool(r.head.muscles)),
        "jaw_axis": (lambda r: [jaw_axis_item(r.head.jaw_axis)], lambda r: True),
        "springs": (lambda r: [spring_item(r.head.V, r.head.F)], lambda r: True),
    }


def _has_cameras(run: RunFolder) -> bool:
    try:
        return bool(run.cameras)
    except InputError:  # no calibrate stage and no priors in the rig file
        return False
