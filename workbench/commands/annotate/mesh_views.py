"""A head mesh as a calibrated rig of virtual cameras, for ``workbench annotate --mesh MESH --out FILE``.

The mesh is read by the reader ``workbench card`` uses (:func:`workbench.io.mesh.read_textured_mesh`)
and rendered shaded (the reader brings no texture image) through the virtual cameras of
:data:`VIEWS`, with the project's ray-cast renderer (:func:`workbench.render.raycast.render`), so a
point projected with :meth:`Camera.project` lands on the pixel that shows it. The views are a
session like a rig's (:class:`~workbench.commands.annotate.session.Session`): the page's
epipolar lines and live re-triangulation work on them unchanged, and saving turns the marks into
surface points (:mod:`~workbench.commands.annotate.mesh_points`).

Rules and reasons:

- The cameras look at the centre of the mesh's bounding box from the front (+z) and from 45 and
  90 degrees to the subject's left (+x) and right (the 90 degree views show the ears), at
  :data:`DISTANCE_FACTOR` half box diagonals with a focal length that frames the box's whole
  bounding sphere: a mesh in the head frame ``workbench card`` needs (+x the subject's left,
  +y up, +z out of the face) faces the front view, upright.
- The page's frame is the mesh scaled to millimetres by the units rule of ``workbench card``
  (:data:`~workbench.generic.card_landmarks.UNITS_TO_MM`; ``auto`` with an existing landmark
  file: :func:`~workbench.generic.card_landmarks.mm_per_unit` on its eye corners; ``auto``
  without one: the unit putting the box's largest side nearest :data:`HEAD_MM`). Only the
  page's geometry depends on it (the epipolar curves are sampled from 1 mm to 10 km in front of
  a camera); the file is written in the mesh's own units.
- Each light is a headlight from above its camera (a side view lit from the front would be
  dark where the ear is).
- Pre-filling from an existing FILE (read with
  :func:`~workbench.generic.card_landmarks.read_landmark_file`, incomplete files too) puts each
  point into the one view that faces it (the view azimuth nearest the point's azimuth about the
  box centre's vertical axis, among the views where nothing hides it): a mark in one view is
  already a surface point, so moving it there moves the point. A point no view sees is put into
  every view it projects into.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from workbench.commands.annotate.geometry import projected_points
from workbench.commands.annotate.session import Session, View, point_lists
from workbench.core.camera import Camera
from workbench.core.rayscene import RayScene
from workbench.errors import InputError
from workbench.generic import card_landmarks as cl
from workbench.generic.card_maker import skin_part
from workbench.io.images import encode_png
from workbench.io.mesh import read_textured_mesh
from workbench.render.raycast import render
from workbench.render.views import orbit_camera, orbit_direction

VIEWS = (("front", 0.0), ("left45", 45.0), ("right45", -45.0), ("left90", 90.0), ("right90", -90.0))
"""(name, azimuth in degrees about +y from the front towards the subject's left) of each virtual camera."""
VIEW_PX = 1024
"""Side of the square rendered views, px."""
DISTANCE_FACTOR = 3.0
"""Camera distance from the box centre, in half box diagonals."""
FRAME_MARGIN = 1.07
"""The image's half side at the box centre's depth over the bounding sphere's radius: seen from
:data:`DISTANCE_FACTOR` = 3 radii, the sphere's outline reaches 3 tan(asin(1/3)) = 1.061 radii there."""
HEAD_MM = 250.0
"""Largest side of a head's bounding box, mm: the page frame's scale for ``--units auto`` without a landmark file."""
LIGHT_ELEVATION_DEG = 30.0
"""Each view's light comes from its camera's side, this far above it."""
SKIN_RGB = (0.80, 0.64, 0.54)
BACKGROUND_RGB = (68, 74, 83)
VISIBLE_SHARE = 2e-3
"""A point is hidden in a view when the surface crosses its ray short of it by more than this share of its distance."""


@dataclass(frozen=True)
class MeshRequest:
    """What ``workbench annotate --mesh`` is asked: mesh file, landmark file, units, view size (px), supersampling."""

    mesh: Path
    out: Path
    units: str = "auto"
    size: int = VIEW_PX
    supersample: int = 2


@dataclass(frozen=True, eq=False)
class MeshTarget:
    """The mesh being marked, in the page's frame.

    Attributes
    ----------
    path : the mesh file.  out : the landmark file saving writes.
    V : (#V, 3) vertices, mm (the file's times ``scale``).  F : (#F, 3) triangles.
    scale : page units (mm) per mesh unit.  units : ``--units`` as given (``auto``, mm, cm, m).
    scene : the ray scene of the skin (the largest connected part, as ``workbench card`` takes it):
        the save's ray hits, closest points and the pre-fill's visibility. Landmarks lie on the
        skin, so a mark picks the skin through lashes or lid shells drawn in front of it.
    file_vertex : (#V_file,) the vertex of ``V`` each vertex of the file became (its vertex indices).
    """

    path: Path
    out: Path
    V: np.ndarray
    F: np.ndarray
    scale: float
    units: str
    scene: RayScene
    file_vertex: np.ndarray


def virtual_cameras(V: np.ndarray, size: int = VIEW_PX) -> list[Camera]:
    """The cameras of :data:`VIEWS` around the bounding box of ``V`` (#V, 3) mm (module notes)."""
    lo, hi = V.min(axis=0), V.max(axis=0)
    centre, radius = 0.5 * (lo + hi), max(0.5 * float(np.linalg.norm(hi - lo)), 1e-9)
    return [orbit_camera(centre, radius, az, size=size, distance_factor=DISTANCE_FACTOR, margin=FRAME_MARGIN, name=name)
            for name, az in VIEWS]


def render_png(target: MeshTarget, camera: Camera, azimuth_deg: float, supersample: int = 2) -> bytes:
    """The mesh shaded through ``camera``, lit from above it, as PNG bytes."""
    light = orbit_direction(azimuth_deg, LIGHT_ELEVATION_DEG)
    img = render(target.V, target.F, camera, light_dir=light, supersample=supersample,
                 background=BACKGROUND_RGB, color=SKIN_RGB).rgb
    return encode_png(img)


def visible(scene: RayScene, camera: Camera, X: np.ndarray) -> np.ndarray:
    """(N,) bool: the points ``X`` (N, 3) mm project into ``camera``'s image with no surface in front of them."""
    uv, z = camera.project(X)
    C = camera.center
    d = X - C
    dist = np.linalg.norm(d, axis=1)
    hidden = scene.occluded(np.broadcast_to(C, X.shape), d / dist[:, None], tfar=dist * (1.0 - VISIBLE_SHARE))
    return (z > 0) & camera.in_image(uv) & ~hidden


def open_mesh_session(req: MeshRequest) -> Session:
    """The annotation session of a head mesh: its virtual views, rendered, pre-filled from ``req.out``
    when it exists (module notes).

    Raises
    ------
    InputError
        The mesh does not read; ``--out``'s folder is missing or ``--out`` is a folder; the existing
        landmark file does not read.
    """
    out = Path(req.out)
    if not out.parent.is_dir():
        raise InputError(out, "--out", f"folder not found: {out.parent} (the landmark file's folder must exist)")
    if out.is_dir():
        raise InputError(out, "--out", "is a folder: give the landmark file's name, e.g. head_landmarks.json")
    tm = read_textured_mesh(req.mesh)
    entries = cl.read_landmark_file(out, complete=False) if out.exists() else None
    prior = cl.file_positions(entries, tm.V, tm.file_vertex, out) if entries else None
    scale, how = _page_scale(tm.V, req.units, prior, out)
    V = tm.V * scale
    F = np.asarray(tm.F, dtype=np.int64)
    target = MeshTarget(Path(req.mesh), out, V, F, scale, req.units, RayScene(V, skin_part(F, len(V))[2]), tm.file_vertex)
    cameras = virtual_cameras(V, req.size)
    views = [View(cam.name, cam.width, cam.height, None, out, True, cam,
                  png=render_png(target, cam, az, req.supersample)) for cam, (_, az) in zip(cameras, VIEWS)]
    notes = [f"{Path(req.mesh).name}: the views look at the mesh's bounding-box centre from the front (+z: 'front') and from "
             "45 and 90 degrees to the subject's left (+x: 'left45', 'left90') and right; if 'front' does not show the face "
             "upright, the mesh is not in the head frame workbench card needs (+x the subject's left, +y up, +z out of the "
             "face): turn it in a 3D editor first",
             f"saving writes {out} as {{name: [x, y, z]}} in the mesh's units: a point marked in one view becomes the surface "
             "point under its mark, one marked in two or more views their triangulation snapped to the surface",
             f"units: {how}"]
    session = Session(Path(req.mesh), views, notes, mesh=target)
    if prior:
        _prefill(session, target, {n: p * scale for n, p in prior.items()})
    return session


def _page_scale(V: np.ndarray, units: str, prior: dict[str, np.ndarray] | None, out: Path) -> tuple[float, str]:
    """(mm per mesh unit, how it was decided) by the units rule (module notes)."""
    if units != "auto":
        return cl.UNITS_TO_MM[units], f"{units} (--units)"
    if prior and "36" in prior and "45" in prior:
        try:
            s = cl.mm_per_unit(prior, "auto", out)
            return s, f"{next(u for u, f in cl.UNITS_TO_MM.items() if f == s)} (auto, from {out.name}'s outer eye corners)"
        except InputError:
            pass
    side = float(np.max(V.max(axis=0) - V.min(axis=0)))
    u = min(cl.UNITS_TO_MM, key=lambda k: abs(np.log(max(side, 1e-300) * cl.UNITS_TO_MM[k] / HEAD_MM)))
    return cl.UNITS_TO_MM[u], (f"{u} (auto, from the mesh's size: its largest side would be {side * cl.UNITS_TO_MM[u]:.0f} mm; "
                               "only the page's framing depends on it, give --units if it is wrong)")


def _prefill(session: Session, target: MeshTarget, P: dict[str, np.ndarray]) -> None:
    """Put each point of ``P`` (name -> (3,) mm) into the view that faces it (module notes)."""
    names = list(P)
    X = np.array([P[n] for n in names])
    lo, hi = target.V.min(axis=0), target.V.max(axis=0)
    c = 0.5 * (lo + hi)
    azimuth = np.degrees(np.arctan2(X[:, 0] - c[0], X[:, 2] - c[2]))
    score = np.full((len(session.views), len(names)), -np.inf)
    for v, (view, (_, az)) in enumerate(zip(session.views, VIEWS)):
        off = np.abs((azimuth - az + 180.0) % 360.0 - 180.0)
        score[v] = np.where(visible(target.scene, view.camera, X), -off, -np.inf)
    best = np.argmax(score, axis=0)
    unseen = [names[i] for i in range(len(names)) if not np.isfinite(score[best[i], i])]
    for v, view in enumerate(session.views):
        mine = [names[i] for i in range(len(names)) if best[i] == v and np.isfinite(score[v, i])] + unseen
        uv = projected_points(view.camera, mine, np.array([P[m] for m in mine]).reshape(-1, 3))
        view.points = point_lists(uv)
        view.source = f"file {target.out.name} ({len(uv)} points: each in the view that faces it)"
    if unseen:
        session.notes.append(f"{target.out.name}: no view sees {', '.join(unseen)}: marked in every view they project into")
