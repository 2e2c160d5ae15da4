"""``workbench card``: a model card from your own head mesh and its landmarks.

    workbench card MESH --landmarks FILE --out CARD_DIR [--units mm|cm|m|auto]

MESH is an OBJ, PLY or GLB head of any topology and scale (read by
:func:`workbench.io.mesh.read_textured_mesh`); FILE its landmarks
(:mod:`workbench.generic.card_landmarks`). The card (``CARD_DIR/model.yaml`` with
``model.ply`` in mm and ``model.npz``) loads with :func:`~workbench.generic.model.load_model` and
serves as a pipeline's ``generic:``. What the card holds and the rule for each:

- the mesh in mm, moved in x so the landmarks' midline is x = 0 (the rig is mirror-symmetric
  about it), without the components that are neither skin, eyeballs nor mouth parts
  (:mod:`workbench.generic.card_regions`); vertex order otherwise the file's;
- the file's UVs when it has them on every face (a multi-tile atlas fitted into the unit square,
  :func:`workbench.core.mesh.unit_square_uv`), else the xatlas atlas
  (:func:`workbench.generic.builder.uv_atlas`, as the shipped head's);
- the regions (:func:`~workbench.generic.card_regions.skin_regions`);
- the jaw axis from the jaw line (:func:`~workbench.generic.rigging.estimate_jaw_axis`), the jaw
  weights of the skin as the shipped head's (:func:`~workbench.generic.rigging.jaw_weights`),
  eyeballs and mouth parts rigid, then the fold repair
  (:func:`~workbench.generic.rigging.even_out_folds`) on the float32 weights the card stores, at
  :data:`FOLD_FREE_DEG` (an artist's mesh has slivers at the lip corners that a repair before
  the rounding leaves folding);
- the muscles placed from the landmarks as the shipped head's
  (:func:`~workbench.generic.rigging.place_muscles` with the skin as the surface), about the
  centre of the skin's bounding box above the chin.

Checks (one line, exit 2, nothing written): the mesh reads, is finite and has triangles; the
landmarks (:mod:`~workbench.generic.card_landmarks`: units, snapping, frame, distinct vertices,
and every landmark on the skin); the skin's triangles wind consistently (no edge run the same
way by two triangles) and outward (signed volume > 0), and so do the eyeballs'. An open skin
(boundary loops, e.g. a neck cut) is a warning only: the stages cast rays and test triangles,
none needs a closed surface. The card is written into a temporary folder beside ``CARD_DIR``,
loaded back with ``load_model`` and then renamed into place.
"""

from __future__ import annotations

import os
import shutil
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from workbench.core.mesh import unit_square_uv
from workbench.core.rayscene import RayScene
from workbench.core.topology import boundary_loops, compact, components, orientation_faults, signed_volume
from workbench.errors import InputError
from workbench.generic import card_landmarks as cl
from workbench.generic.card_regions import Parts, part_jaw_weights, skin_regions, sort_parts
from workbench.generic.model import GenericModel, load_model, save_model
from workbench.generic.rigging import estimate_jaw_axis, even_out_folds, jaw_weights, place_muscles
from workbench.io.mesh import TexturedMesh, read_textured_mesh

CARD_NAME = "model.yaml"
FOLD_FREE_DEG = (5.0, 10.0, 15.0, 20.0, 25.0)
"""Jaw angles (degrees) at which the weighted jaw rotation alone must fold no triangle of the card."""


@dataclass(frozen=True)
class CardRequest:
    """What ``workbench card`` is asked: mesh file, landmark file, output folder, units (mm, cm, m or auto)."""

    mesh: Path
    landmarks: Path
    out: Path
    units: str = "auto"


@dataclass
class CardReport:
    """What making the card found: ``lines`` to print, ``warnings`` to show."""

    lines: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)


def make_card(req: CardRequest) -> CardReport:
    """Read, check, derive and write the card (see the module docstring); returns the report."""
    out = Path(req.out)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise InputError(out, "--out", "exists and is not an empty folder: give a new folder for the card")
    tm = read_textured_mesh(req.mesh)
    entries = cl.read_landmark_file(req.landmarks)
    s = cl.mm_per_unit(cl.file_positions(entries, tm.V, tm.file_vertex, req.landmarks), req.units, req.landmarks)
    report = CardReport()
    model = card_model(tm, entries, s, req.landmarks, report)
    write_card_dir(model, out)
    report.lines.insert(0, f"wrote {out / CARD_NAME}: {len(model.V)} vertices, {len(model.F)} triangles, "
                           f"{len(model.landmarks)} landmarks, {len(model.muscles)} muscles")
    return report


def _landmark_vertices(entries: dict, V: np.ndarray, file_vertex: np.ndarray, s: float, skin_F: np.ndarray,
                       skin: np.ndarray, source, report: CardReport) -> dict[str, int]:
    """Name -> vertex id on the skin: indices mapped through ``file_vertex``, points (file units x ``s``) snapped."""
    idx = {n: int(file_vertex[v]) for n, v in entries.items() if isinstance(v, int)}
    pts = [n for n, v in entries.items() if not isinstance(v, int)]
    if pts:
        P = np.array([entries[n] for n in pts]) * s
        ids, d = cl.snap_to_skin(P, V, skin_F)
        far = int(np.argmax(d))
        if d[far] > cl.SNAP_MAX_MM:
            raise InputError(source, pts[far], f"lies {d[far]:.2f} mm from the skin (more than {cl.SNAP_MAX_MM:g} mm): "
                                               "a point must be on the head's surface, in the mesh's units")
        idx |= {n: int(i) for n, i in zip(pts, ids)}
        report.lines.append(f"snapped {len(pts)} landmark point(s) to skin vertices: median {np.median(d):.3f} mm, "
                            f"largest {d[far]:.3f} mm ({pts[far]})")
    on_skin = np.zeros(len(V), bool)
    on_skin[skin] = True
    for n, i in idx.items():
        if not on_skin[i]:
            raise InputError(source, n, f"vertex {i} is not on the skin (the mesh's largest connected part)")
    cl.check_distinct(idx, source)
    return {n: idx[n] for n in sorted(idx, key=cl.NAMES.index)}


def _keep_parts(V, F, UV, FUV, parts: Parts, idx: dict[str, int]):
    """The mesh without the dropped components: (V, F, UV or None, FUV or None, landmark ids)."""
    keep = np.zeros(len(V), bool)
    keep[parts.kept()] = True
    faces = keep[F].all(axis=1)
    used, F2 = compact(F[faces], len(V))
    new = np.full(len(V), -1, dtype=np.int64)
    new[used] = np.arange(len(used))
    UV2 = FUV2 = None
    if UV is not None:
        UV2, FUV2 = unit_square_uv(UV, FUV[faces])
    return V[used], F2, UV2, FUV2, {n: int(new[i]) for n, i in idx.items()}


def check_orientation(V: np.ndarray, F: np.ndarray, ids: np.ndarray, what: str, source) -> None:
    """Raise :class:`InputError` unless the triangles of vertices ``ids`` wind consistently and outward."""
    mask = np.zeros(len(V), bool)
    mask[ids] = True
    sub = F[mask[F].all(axis=1)]
    if len(sub) == 0:
        return
    same, _ = orientation_faults(sub)
    if same:
        raise InputError(source, "faces", f"the {what}'s triangles wind inconsistently ({same} edge(s) run the same way "
                                          "by two triangles): orient the mesh consistently")
    if signed_volume(V, sub) <= 0:
        raise InputError(source, "faces", f"the {what} is inside out (its triangles wind clockwise seen from outside): flip the faces")


def skin_part(F: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(n,) connected-component label of every vertex, the skin's vertex ids and its (k, 3) triangles
    of a mesh with ``n`` vertices and triangles ``F`` (#F, 3): the skin is the largest connected part."""
    F = np.asarray(F, dtype=np.int64)
    labels = components(F, n)
    skin = np.flatnonzero(labels == np.argmax(np.bincount(labels)))
    return labels, skin, F[np.isin(F[:, 0], skin)]


def card_model(tm: TexturedMesh, entries: dict, s: float, source, report: CardReport) -> GenericModel:
    """The card's model (mm, head frame) from a mesh read in file units, its landmark entries and ``s`` mm per unit."""
    V = tm.V * s
    F = np.asarray(tm.F, dtype=np.int64)
    labels, skin, skin_F = skin_part(F, len(V))
    idx = _landmark_vertices(entries, V, tm.file_vertex, s, skin_F, skin, source, report)
    V = V - [cl.midline_x({n: V[i] for n, i in idx.items()}), 0.0, 0.0]
    V = V.astype(np.float32).astype(np.float64)  # the card's PLY holds float32: derive from what it will hold
    L = {n: V[i] for n, i in idx.items()}
    cl.check_frame(L, source)
    parts = sort_parts(V, labels, L)
    if parts.dropped:
        report.warnings.append(f"left out {parts.dropped} part(s) of the mesh ({parts.dropped_vertices} vertices) that are "
                               "neither skin, eyeballs nor mouth parts (lashes, lid shells, hair ...)")
    V, F, UV, FUV, idx = _keep_parts(V, F, tm.UV, tm.FUV, parts, idx)
    parts = sort_parts(V, components(F, len(V)), L)
    check_orientation(V, F, parts.skin, "skin", source)
    check_orientation(V, F, parts.eyeballs, "eyeballs", source)
    skin_F = F[np.isin(F[:, 0], parts.skin)]
    loops, edges = boundary_loops(skin_F, len(V))
    if loops:
        report.warnings.append(f"the skin is open: {loops} boundary loop(s), {edges} edges (fine for every stage)")
    if UV is None:
        from workbench.generic.builder import uv_atlas  # xatlas: seconds

        UV, FUV = uv_atlas(V, F)
        report.lines.append("no UVs on every face: made the xatlas atlas")
    regions = skin_regions(V, F, parts, L)
    if len(parts.eyeballs) == 0:
        report.warnings.append("no eyeballs found (a sphere-like part at each eye): the lids will not blink")
    axis = estimate_jaw_axis(L)
    w = _f32(part_jaw_weights(jaw_weights(V, L, axis), V, parts, L))
    w = _f32(even_out_folds(V, F, w, axis, angles_deg=FOLD_FREE_DEG, max_rounds=100))
    above = parts.skin[V[parts.skin, 1] > L["8"][1]]
    centre = 0.5 * (V[above].min(axis=0) + V[above].max(axis=0)) * [0.0, 1.0, 1.0]
    scene = RayScene(V, skin_F)
    muscles = place_muscles(L, centre, surface=lambda P: scene.closest(P)[0])
    report.lines.append("regions: " + ", ".join(f"{k} {len(v)}" for k, v in regions.items()))
    return GenericModel(V=V, F=F.astype(np.int32), UV=UV, FUV=FUV.astype(np.int32), landmarks=idx, jaw_weights=w,
                        jaw_axis=axis, regions=regions, muscles=muscles)


def _f32(a: np.ndarray) -> np.ndarray:
    """``a`` rounded to float32, as the card's arrays store it."""
    return np.asarray(a, dtype=np.float32).astype(np.float64)


def write_card_dir(model: GenericModel, out: Path) -> None:
    """Write the card into a temporary folder beside ``out``, load it back, then rename it to ``out``
    (an existing empty ``out`` is replaced); on any failure nothing is left."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.parent / f".{out.name}.tmp-{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    try:
        save_model(model, tmp / CARD_NAME)
        load_model(tmp / CARD_NAME)
        if out.is_dir():
            out.rmdir()
        os.rename(tmp, out)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
