"""A run folder read for its debug layers: :class:`RunFolder`, :func:`build_layers` and the
export stage's :func:`overview` sheet.

Every stage output is read through its stage module's own ``load`` function (never parsed a
second time here), so this reader sits beside the stages it reads: the export stage draws its
preview from it, and the viewer and ``workbench view`` (above the stages) show it. The items
are built by the pure functions of :mod:`workbench.render.layers` (see there for what each
layer shows) and by :func:`muscle_items` here, which reads the generic model's muscle types.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Sequence

import numpy as np

from workbench.core.camera import Camera
from workbench.errors import InputError
from workbench.generic.model import LinearMuscle, SheetMuscle, load_model
from workbench.io.images import read_image, shrink
from workbench.io.mesh import read_mesh, read_obj
from workbench.io.yamlfile import read_yaml
from workbench.render.layers import (COLORS, LAYERS, MUSCLE_XRAY_MM, Item, Layer, LineItem, MeshItem, PointItem, frustum, legend_entries,
                                     jaw_axis_item, landmark_rays, spring_item)
from workbench.render.legend import INK, legend, scale_bar, with_key
from workbench.render.sheet import contact_sheet
from workbench.render.snapshot import framing_camera, framing_sphere, snapshot
from workbench.render.views import px_per_mm
from workbench.rig.rigfile import load_rig
from workbench.stages import calibrate, expressions, fit, landmarks, refine, texture, triangulate


@dataclass
class RunFolder:
    """A finished run folder, read lazily through the stage modules' ``load`` functions.

    ``stages`` (stage name -> folder) and ``rig_path`` / ``generic_path`` replace what the run
    folder's own listing and ``config.yaml`` say: a stage (export) builds the layers of exactly
    its pipeline's upstream folders with :meth:`from_context`.
    """

    root: Path
    frustum_fraction: float = 0.25
    image_px: int = 256
    stages: dict[str, Path] | None = None
    rig_path: Path | None = None
    generic_path: Path | None = None

    def __post_init__(self) -> None:
        self.root = Path(self.root)
        if self.stages is None and not (self.root / "config.yaml").is_file():
            raise InputError(self.root, "config.yaml", "not a run folder (no config.yaml; run `workbench run` first)")

    @classmethod
    def from_context(cls, ctx) -> "RunFolder":
        """The layers' view of a running stage: its upstream folders, rig and generic model."""
        root = next(iter(ctx.inputs.values())).parent if ctx.inputs else Path(ctx.out).parent
        return cls(root, stages=dict(ctx.inputs), rig_path=Path(ctx.rig.path), generic_path=Path(ctx.generic_card))

    def folder(self, stage: str) -> Path:
        return Path(self.stages[stage]) if self.stages is not None else self.root / stage

    def has(self, stage: str) -> bool:
        if self.stages is not None and stage not in self.stages:
            return False
        return (self.folder(stage) / "manifest.json").is_file()

    @cached_property
    def config(self) -> dict:
        return read_yaml(self.root / "config.yaml")

    @cached_property
    def rig(self):
        return load_rig(self.rig_path or self.config["rig"])

    @cached_property
    def cameras(self) -> list[Camera]:
        """The calibrated capture cameras (calibrate stage), else the rig file's priors."""
        if self.has("calibrate"):
            return calibrate.load(self.folder("calibrate"))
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
        e = self.rig.entry(name)
        return None if e.image is None else read_image(self.rig.resolve(e.image))

    @cached_property
    def generic(self):
        return load_model(self.generic_path or self.config["generic"])

    @cached_property
    def fitted(self):
        """The head the later stages used: the refined card when the run refines, else the fitted one."""
        if self.has("refine"):
            return refine.load(self.folder("refine"))
        return fit.load(self.folder("fit")) if self.has("fit") else None

    @property
    def head(self):
        """The fitted model if the run has one, else the generic one."""
        return self.fitted if self.fitted is not None else self.generic

    @cached_property
    def points(self):
        return triangulate.load(self.folder("triangulate")) if self.has("triangulate") else None

    @cached_property
    def marks(self):
        return landmarks.load(self.folder("landmarks")) if self.has("landmarks") else None

    @cached_property
    def texture(self):
        """(texture image, UV, FUV) of the texture stage, or None."""
        if not self.has("texture"):
            return None
        tex = texture.load(self.folder("texture"))
        _, _, UV, FUV = read_obj(tex.obj)
        return None if UV is None else (tex.texture, UV, FUV)

    @cached_property
    def heatmap(self):
        return fit.load_heatmap(self.folder("fit")) if self.has("fit") else None

    @cached_property
    def expressions(self) -> dict | None:
        if not self.has("expressions"):
            return None
        return expressions.load(self.folder("expressions"))

    def preset_mesh(self, name: str) -> np.ndarray:
        """(#V, 3) posed vertices of one expression preset (its PLY, mm)."""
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
    centre = run.head.V.mean(axis=0)
    items: list[Item] = []
    for cam in run.cameras:
        depth = run.frustum_fraction * float(cam.to_camera(centre[None])[0, 2])
        img = run.image(cam.name)
        items += frustum(cam, depth, shrink(img, run.image_px) if img is not None else None)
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
        "rays": (_rays, lambda r: r.has("landmarks")),
        "generic": (lambda r: [MeshItem(r.generic.V, r.generic.F, COLORS["generic"])], lambda r: True),
        "fitted": (lambda r: [MeshItem(r.fitted.V, r.fitted.F, COLORS["fitted"])], lambda r: r.has("fit")),
        "textured": (_textured, lambda r: r.has("fit") and r.has("texture")),
        "heatmap": (lambda r: [MeshItem(r.heatmap[0], r.heatmap[1], vertex_colors=r.heatmap[2])], _has_heatmap),
        "muscles": (lambda r: muscle_items(r.head.muscles), lambda r: bool(r.head.muscles)),
        "jaw_axis": (lambda r: [jaw_axis_item(r.head.jaw_axis)], lambda r: True),
        "springs": (lambda r: [spring_item(r.head.V, r.head.F)], lambda r: True),
    }


def _has_cameras(run: RunFolder) -> bool:
    try:
        return bool(run.cameras)
    except InputError:  # no calibrate stage and no priors in the rig file
        return False


def _has_heatmap(run: RunFolder) -> bool:
    return run.has("fit") and (run.folder("fit") / fit.HEATMAP_PLY).is_file()


# --------------------------------------------------------------------------- items from the model
def ellipse(center: np.ndarray, axes: np.ndarray, semi_axes: Sequence[float], n: int = 48) -> tuple[np.ndarray, np.ndarray]:
    """A closed polyline of ``n`` points ``C + l_M cos(s) a_M + l_m sin(s) a_m``: (n, 3) points, (n, 2) edges."""
    s = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    P = center + np.cos(s)[:, None] * (semi_axes[0] * axes[0]) + np.sin(s)[:, None] * (semi_axes[1] * axes[1])
    k = np.arange(n)
    return P, np.column_stack([k, (k + 1) % n])


def muscle_items(muscles: Sequence) -> list[LineItem]:
    """Linear muscles as V1 -> V2 segments and sheet muscles as their rectangles (one item, the
    linear colour), sphincters as ellipses (another)."""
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


OVERVIEW = (
    ("head and landmarks", ("textured", "landmarks"), 20.0, 10.0),
    ("muscles and jaw axis", ("fitted", "muscles", "jaw_axis"), 0.0, 0.0),
    ("cameras and landmark rays", ("cameras", "rays", "landmarks", "fitted"), 0.0, 40.0),
)
"""The overview sheet's views: caption, layers (those a run has), azimuth and elevation (degrees)."""


def overview(run, size_px: int = 400, supersample: int = 1) -> np.ndarray:
    """(h, w, 3) uint8 contact sheet of the :data:`OVERVIEW` views of a run (``RunFolder``)."""
    have = available(run)
    images, labels, drawn = [], [], []
    for caption, names, az, el in OVERVIEW:
        names = [n for n in names if n in have] or [n for n in ("fitted", "generic") if n in have][:1]
        if "textured" in names and "fitted" in names:
            names.remove("fitted")
        if "textured" not in have and "fitted" not in names and "fitted" in have and caption.startswith("head"):
            names.insert(0, "fitted")
        layers = build_layers(run, names)
        cam = framing_camera(layers, (size_px, size_px), az, el)
        scale = px_per_mm(cam, framing_sphere(layers)[0])
        images.append(scale_bar(snapshot(layers, cam, supersample=supersample), scale, INK, "at the centre"))
        labels.append(caption)
        drawn += [n for n in names if n not in drawn]
    sheet = contact_sheet(images, labels, cols=len(images), tile=size_px)
    return with_key(sheet, legend(legend_entries(drawn), sheet.shape[0], "layers"))
