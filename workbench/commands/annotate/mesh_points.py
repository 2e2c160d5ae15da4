"""Saving the marks made on a mesh's virtual views as surface points, the landmark file of ``workbench card``.

Rules and reasons:

- A point marked in one view becomes the first hit of that pixel's viewing ray (from the camera
  centre, :meth:`~workbench.core.camera.Camera.rays`) with the mesh: the surface point the view
  shows under the mark. A ray that grazes the outline and misses (a mark on the silhouette's
  last pixel) takes the surface point nearest to it when that lies within
  :data:`GRAZE_PX` pixels' width at its depth (:func:`grazing_points`).
- A point marked in two or more views is triangulated as the page's re-triangulation does it
  (:func:`workbench.reconstruct.triangulate.triangulate`, every mark counts), then moved to the
  closest surface point; one farther than :data:`~workbench.generic.card_landmarks.SNAP_MAX_MM`
  from the surface gets a note (its marks disagree: the page shows each one's error).
- A ray that hits nothing (a mark on the background), or marks whose rays meet behind a camera,
  fail the save with one line naming every such point; nothing is written then.
- The file is JSON ``{name: [x, y, z]}`` in the mesh's own units and frame, in scheme order,
  written atomically (:func:`workbench.io.jsonfile.write_json`), so ``workbench card MESH
  --landmarks FILE`` takes it as it is. A point the save moves by less than :data:`KEEP_MM`
  keeps its entry as the file had it (a vertex index stays an index; re-deriving a point from
  its own projection moves it by float32 noise), so a save that moves no point leaves the file alone.
- The save notes what ``workbench card`` would refuse: iBUG points not marked yet, eye corners
  implausible in the units (:func:`~workbench.generic.card_landmarks.mm_per_unit`), landmarks
  outside the head frame (:func:`~workbench.generic.card_landmarks.check_frame`).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from workbench.commands.annotate.mesh_views import MeshTarget
from workbench.commands.annotate.session import SaveResult, Session, point_lists
from workbench.core.camera import Camera
from workbench.core.errors import FieldError
from workbench.errors import InputError
from workbench.generic import card_landmarks as cl
from workbench.io.jsonfile import dumps_json, read_json, write_json
from workbench.landmarks.io import parse_landmarks
from workbench.landmarks.scheme import IBUG68, NAMES
from workbench.reconstruct.triangulate import triangulate


KEEP_MM = 0.01
"""A point the save moves less than this (mm) keeps the file's entry."""
JITTER_PX = 1e-3
"""Offset of the four neighbour rays of :func:`first_hits`, px."""
LEAK_MM = 1.0
"""A neighbour ray's hit nearer than the pixel's own by more than this (mm) shows the pixel's ray slipped through."""
GRAZE_PX = 1.0
"""A missing ray within this many pixels' width of the surface still picks the surface point nearest to it."""
GRAZE_SAMPLES = 256
"""Points per ray of each of the two samplings of :func:`grazing_points` (coarse, then around the best)."""


@dataclass(frozen=True)
class Picked:
    """Surface points of the marks: ``X`` (N, 3) mm, NaN where unmarked; ``missed``: "name (view)" of
    each ray that hit nothing; ``far``: notes on triangulations far from the surface."""

    X: np.ndarray
    missed: list[str]
    far: list[str]


def surface_points(target: MeshTarget, cameras: list[Camera], obs: np.ndarray, names: list[str]) -> Picked:
    """The surface point of each marked point (module notes).

    Parameters
    ----------
    target : the mesh (page frame, mm).  cameras : V virtual cameras.
    obs : (V, N, 2) marked pixels, NaN where a view has no mark.  names : (N,) point names.

    Raises
    ------
    InputError
        A point's marks' rays meet behind a camera (naming the point and the view).
    """
    obs = np.asarray(obs, dtype=np.float64)
    marked = np.all(np.isfinite(obs), axis=2)
    count = marked.sum(axis=0)
    X = np.full((len(names), 3), np.nan)
    missed, far = [], []
    for v, cam in enumerate(cameras):
        idx = np.flatnonzero(marked[v] & (count == 1))
        if not idx.size:
            continue
        hit, X[idx] = first_hits(target, cam, obs[v, idx])
        miss = idx[~hit]
        if miss.size:
            X[miss] = grazing_points(target, cam, cam.rays(obs[v, miss]))
            missed += [f"{names[i]} ({cam.name})" for i in miss if not np.isfinite(X[i, 0])]
    many = np.flatnonzero(count >= 2)
    if many.size:
        try:
            tri = triangulate(cameras, obs[:, many], pixel_sigma=1.0, outlier_px=None, names=[names[i] for i in many],
                              sources=[c.name for c in cameras])
        except FieldError as e:
            raise InputError(target.out, e.field, f"not saved: {e.message}" + (f" (view {e.where})" if e.where else "")) from None
        ok = np.all(np.isfinite(tri.X), axis=1)
        q, _, dist = target.scene.closest(np.where(ok[:, None], tri.X, 0.0))
        X[many[ok]] = q[ok]
        missed += [f"{names[i]} (its marks' rays do not meet)" for i in many[~ok]]
        far += [f"{names[i]}: its marks triangulate {dist[k]:.1f} mm from the surface (moved onto it): check its marks"
                for k, i in enumerate(many) if ok[k] and dist[k] > cl.SNAP_MAX_MM]
    return Picked(X, missed, far)


def first_hits(target: MeshTarget, camera: Camera, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(k,) bool hit and (k, 3) mm first hit (NaN on a miss) of the viewing rays through pixels ``uv`` (k, 2).

    A ray through exactly a vertex or an edge (a mark pre-filled from a vertex index) can slip
    between the float32 triangles of the ray scene and hit what lies behind; so four more rays,
    :data:`JITTER_PX` away, are cast too, and the nearest of their hits replaces the pixel's own
    when it is nearer by more than :data:`LEAK_MM` (a smaller difference is the surface's own
    slope: at the outline a shift of a thousandth of a pixel moves the hit along it).
    """
    C = camera.center
    d = camera.rays(uv)
    t = target.scene.cast(np.broadcast_to(C, d.shape), d).t
    best_t, best_d = t.copy(), d.copy()
    for off in ((JITTER_PX, 0.0), (-JITTER_PX, 0.0), (0.0, JITTER_PX), (0.0, -JITTER_PX)):
        dn = camera.rays(uv + off)
        tn = target.scene.cast(np.broadcast_to(C, dn.shape), dn).t
        nearer = (tn < t - LEAK_MM) & (tn < best_t)
        best_t[nearer], best_d[nearer] = tn[nearer], dn[nearer]
    hit = np.isfinite(best_t)
    return hit, np.where(hit[:, None], C + np.where(hit, best_t, 0.0)[:, None] * best_d, np.nan)


def grazing_points(target: MeshTarget, camera: Camera, d: np.ndarray) -> np.ndarray:
    """(k, 3) mm: for each ray from ``camera``'s centre along ``d`` (k, 3) unit, the surface point
    nearest to it, NaN when that lies more than :data:`GRAZE_PX` pixels' width from the ray.

    The ray is sampled between the near and far side of the mesh's bounding sphere
    (:data:`GRAZE_SAMPLES` points), then as densely again around the sample nearest to the
    surface; the pixel's width at a depth is depth / focal length.
    """
    lo, hi = target.V.min(axis=0), target.V.max(axis=0)
    reach = 0.5 * float(np.linalg.norm(hi - lo))
    C = camera.center
    mid = float(np.linalg.norm(0.5 * (lo + hi) - C))
    t = np.broadcast_to(np.linspace(max(mid - reach, 0.0), mid + reach, GRAZE_SAMPLES), (len(d), GRAZE_SAMPLES))
    for _ in range(2):
        dist = target.scene.distance((C + t[..., None] * d[:, None, :]).reshape(-1, 3)).reshape(t.shape)
        best = t[np.arange(len(d)), np.argmin(dist, axis=1)]
        step = t[:, 1] - t[:, 0]
        t = best[:, None] + np.linspace(-1.0, 1.0, GRAZE_SAMPLES)[None, :] * step[:, None]
    q, _, gap = target.scene.closest(C + best[:, None] * d)
    depth = (camera.to_camera(q))[:, 2]
    return np.where((gap <= GRAZE_PX * depth / camera.K[0, 0])[:, None], q, np.nan)


def save_surface_points(session: Session, marks: dict) -> SaveResult:
    """Validate every view's marks (as a rig's landmark files are), turn them into surface points and
    write the landmark file (module notes).

    Parameters
    ----------
    session : a mesh session (:func:`~workbench.commands.annotate.mesh_views.open_mesh_session`).
    marks : camera name -> {landmark name: [x, y] px or null (unseen)}.

    Raises
    ------
    InputError
        An invalid view's marks, a ray that hits nothing, marks meeting behind a camera, no point
        marked at all; nothing is written then.
    """
    target = session.mesh
    if not isinstance(marks, dict):
        raise InputError("save", "marks", "expected {camera: {name: [x, y]}}")
    obs = np.full((len(session.views), len(NAMES), 2), np.nan)
    order = {v.name: k for k, v in enumerate(session.views)}
    parsed = {}
    for cam, doc in marks.items():
        view = session.view(str(cam))
        parsed[view.name] = parse_landmarks(doc, f"view {view.name}", view.width, view.height)
        for n, p in parsed[view.name].items():
            obs[order[view.name], NAMES.index(n)] = p
    picked = surface_points(target, [v.camera for v in session.views], obs, list(NAMES))
    if picked.missed:
        raise InputError(target.out, picked.missed[0].split()[0],
                         f"not saved: {len(picked.missed)} mark(s) show no part of the mesh: {', '.join(picked.missed)} "
                         "(mark the points on the head, not on the background)")
    P = {n: picked.X[i] / target.scale for i, n in enumerate(NAMES) if np.isfinite(picked.X[i, 0])}
    if not P:
        raise InputError(target.out, "", "not saved: no point is marked")
    doc = _kept_entries(target, P)
    notes = picked.far + card_notes(P, target.units, target.out)
    for view in session.views:
        if view.name in parsed:
            view.points = point_lists(parsed[view.name])
    out = Path(target.out)
    if out.is_file() and _holds(out, doc):
        return SaveResult([], [str(out)], notes)
    try:
        write_json(out, doc)
    except OSError as e:
        raise OSError(e.errno, e.strerror or str(e), str(out)) from None
    return SaveResult([str(out)], [], notes)


def _holds(path: Path, doc: dict) -> bool:
    """The file already holds ``doc`` (its own layout is then kept: a hand-written file is not
    rewritten by a save that moved none of its points)."""
    try:
        return read_json(path) == json.loads(dumps_json(doc))
    except InputError:
        return False


def _kept_entries(target: MeshTarget, P: dict[str, np.ndarray]) -> dict:
    """The file's document for the points ``P`` (name -> (3,) mesh units): the existing file's entry
    for each point moved by less than :data:`KEEP_MM`, ``[x, y, z]`` for the rest (module notes)."""
    old = cl.read_landmark_file(target.out, complete=False) if target.out.is_file() else {}
    V = target.V / target.scale
    at = cl.file_positions(old, V, target.file_vertex, target.out) if old else {}
    keep = {n for n in P if n in at and np.linalg.norm(P[n] - at[n]) * target.scale < KEEP_MM}
    return {n: (old[n] if isinstance(old[n], int) else old[n].tolist()) if n in keep else P[n].tolist() for n in P}


def card_notes(P: dict[str, np.ndarray], units: str, source) -> list[str]:
    """What ``workbench card`` would refuse in the points ``P`` (name -> (3,) mesh units), one line each."""
    missing = [n for n in IBUG68 if n not in P]
    notes = []
    if missing:
        notes.append(f"{len(missing)} of the 68 iBUG points are not marked yet ({', '.join(missing[:8])}"
                     f"{' ...' if len(missing) > 8 else ''}): workbench card needs every one")
    if "36" not in P or "45" not in P:
        return notes
    try:
        s = cl.mm_per_unit(P, units, source)
        if not missing:
            L = {n: p * s for n, p in P.items()}
            mid = cl.midline_x(L)
            cl.check_frame({n: p - [mid, 0.0, 0.0] for n, p in L.items()}, source)
    except InputError as e:
        notes.append(f"workbench card would refuse this file: {e}")
    return notes
