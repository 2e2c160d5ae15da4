"""The parametric head builder: identity parameters -> a rigged, closed head mesh.

``build_head(params)`` polygonises the skin distance of :mod:`workbench.generic.shape`
(marching cubes on a ``resolution_mm`` grid, decimated to ``n_vertices``), adds the eyeballs
as separate closed spheres in their sockets, and defines on the result the landmarks
(:mod:`workbench.generic.features`), regions, jaw axis and weights and the Waters muscles
(:mod:`workbench.generic.rigging`). ``build_generic()`` adds the xatlas UV atlas and gives a
:class:`~workbench.generic.model.GenericModel`; the shipped head is made by::

    python -m workbench.generic.builder --out workbench/data/generic_head

Subjects for synthetic rigs: ``build_head(random_subject(seed), **SUBJECT_TESSELLATION)``
builds at another grid resolution and vertex count than the generic head, so its topology
differs; ``BuiltHead.landmark_points`` are its true 3D landmarks (on its mesh).

Choices: regions are read off the sculpture (which primitive a vertex lies on), not painted:
"eyeballs" (the eyeball shells), "eye_sockets" (the skin inside the lids), "mouth_cavity"
(skin inside the mouth slit and cavity), "face" (outer facial skin), "skull" (scalp, back of
the head, ears and neck: what stays put in the spring relaxation), "lips", "ears", "neck".
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import xatlas

from workbench.core.rayscene import RayScene
from workbench.generic import features, meshing, rigging, shape
from workbench.generic.model import GenericModel, Muscle, save_model
from workbench.generic.shape import HeadParams, anatomy, random_subject  # noqa: F401  (re-exported)

GENERIC_TESSELLATION = {"resolution_mm": 1.0, "n_vertices": 24000}
SUBJECT_TESSELLATION = {"resolution_mm": 1.5, "n_vertices": 30000}
BOUNDS_LO = np.array([-100.0, -172.0, -112.0])
BOUNDS_HI = np.array([100.0, 125.0, 135.0])


@dataclass
class BuiltHead:
    """A built head (mm, head frame).

    Attributes
    ----------
    V : (#V, 3) float64 (values exactly representable in float32), F : (#F, 3) int32.
    landmarks : name -> vertex index (the skin vertex nearest each landmark point).
    landmark_points : name -> (3,) the landmark on the mesh surface (true position).
    jaw_weights : (#V,), jaw_axis : (2, 3) right and left joint, regions : name -> vertex ids.
    muscles : Waters muscles. params : the identity. n_skin : vertices 0..n_skin-1 are the skin.
    """

    V: np.ndarray
    F: np.ndarray
    landmarks: dict[str, int]
    landmark_points: dict[str, np.ndarray]
    jaw_weights: np.ndarray
    jaw_axis: np.ndarray
    regions: dict[str, np.ndarray]
    muscles: list[Muscle]
    params: HeadParams = field(default_factory=HeadParams)
    n_skin: int = 0


def build_skin(a: shape.Anatomy, resolution_mm: float, n_vertices: int, repair: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """The closed skin shell: marching cubes of the skin distance, decimation, and (``repair``)
    local smoothing of any self-intersection the decimation made."""
    lo = BOUNDS_LO * [a.p.head_width, 1.0, a.p.head_depth] - 5.0
    hi = BOUNDS_HI * [a.p.head_width, a.p.head_height, 1.0] + 5.0
    V, F = meshing.polygonise(lambda P: shape.skin_sdf(P, a), lo, hi, resolution_mm)
    if len(V) > n_vertices:
        V, F = meshing.decimate(V, F, n_vertices)
    V = V.astype(np.float32).astype(np.float64)
    if repair:
        V = meshing.relax_self_intersections(V, F)
    return V, F


def _regions(V: np.ndarray, n_skin: int, a: shape.Anatomy) -> dict[str, np.ndarray]:
    X = shape._fold(V)
    skin = np.arange(len(V)) < n_skin
    cavity = skin & ((shape.mouth_cavity_sdf(X, a) < 1.5) | ((shape.mouth_slit_sdf(X, a) < 0.8) & (V[:, 2] < a.mouth_z - 6.0)))
    sockets = skin & (shape.eye_socket_sdf(X, a) < 0.8)
    ec = a.ear_c
    ears = skin & (np.linalg.norm((X.T - ec) / [20.0, 40.0 * a.ear_s, 30.0 * a.ear_s], axis=1) < 1.0) & (X[0] > ec[0] - 8.0)
    neck = skin & (V[:, 1] < a.chin[1] - 25.0)
    brow_top = a.eye_c[1] + 55.0
    face = skin & ~cavity & ~sockets & ~ears & (V[:, 2] > 20.0) & (V[:, 1] < brow_top) & (V[:, 1] > a.chin[1] - 20.0) & (X[0] < 80.0)
    lips = face & (np.abs(V[:, 1] - a.mouth_y) < 2.2 * a.lip_th) & (X[0] < a.mouth_half + 3.0) & (V[:, 2] > a.mouth_z - 18.0)
    skull = skin & ~face & ~cavity & ~sockets & ((V[:, 1] >= brow_top) | (V[:, 2] < 0.0) | ears | neck)
    ids = lambda m: np.flatnonzero(m).astype(np.int64)  # noqa: E731
    return {"eyeballs": np.arange(n_skin, len(V), dtype=np.int64), "eye_sockets": ids(sockets), "mouth_cavity": ids(cavity),
            "face": ids(face), "lips": ids(lips), "ears": ids(ears), "neck": ids(neck), "skull": ids(skull)}


def build_head(params: HeadParams | None = None, resolution_mm: float = GENERIC_TESSELLATION["resolution_mm"],
               n_vertices: int = GENERIC_TESSELLATION["n_vertices"], snap_landmarks: bool = True,
               repair: bool = True) -> BuiltHead:
    """Build the head with identity ``params`` (default: the generic head).

    Parameters
    ----------
    params : identity; resolution_mm : marching-cubes grid step (mm); n_vertices : about how
    many vertices the whole mesh (skin + eyeballs) gets. Different tessellation parameters
    give a different topology of (nearly) the same surface. snap_landmarks : move each
    landmark's vertex onto the exact landmark point (so the landmark vertices are symmetric).
    repair : check for self-intersections (exact test, ~5-20 s) and smooth them away; the
    shipped generic head is built with it, synthetic subjects may skip it.
    """
    params = params or HeadParams()
    a = anatomy(params)
    eye_lat, eye_lon = (16, 24) if resolution_mm <= 1.1 else (14, 22)
    n_eye = 2 * ((eye_lat - 1) * eye_lon + 2)
    Vs, Fs = build_skin(a, resolution_mm, n_vertices - n_eye, repair)
    parts_V, parts_F, n = [Vs], [Fs], len(Vs)
    for s in (-1.0, 1.0):
        c = a.eye_c * [s, 1.0, 1.0]
        Ve, Fe = meshing.uv_sphere(c, a.eye_r, np.array([0.08 * s, -0.02, 1.0]), eye_lat, eye_lon)
        parts_V.append(Ve)
        parts_F.append(Fe + n)
        n += len(Ve)
    V = np.vstack(parts_V).astype(np.float32).astype(np.float64)
    F = np.vstack(parts_F).astype(np.int32)
    n_skin = len(Vs)

    # landmarks: analytic surface points, snapped onto the skin mesh
    pts = features.surface_landmarks(a)
    names = list(pts)
    Q = np.stack([pts[k] for k in names])
    skin_F = F[np.all(F < n_skin, axis=1)]
    q, prim, _ = RayScene(V, skin_F).closest(Q)
    tri = skin_F[prim]  # the nearest vertex of the triangle the point lies on: never across a lip gap
    best = np.argmin(np.linalg.norm(V[tri] - q[:, None, :], axis=2), axis=1)
    idx = tri[np.arange(len(tri)), best]
    if snap_landmarks:  # put the landmark vertices exactly on the analytic landmark points
        V[idx] = Q.astype(np.float32).astype(np.float64)
        if repair:
            V[:n_skin] = meshing.relax_self_intersections(V[:n_skin], Fs, keep=idx)
        q = V[idx]
    landmarks = {k: int(i) for k, i in zip(names, idx)}
    landmark_points = {k: q[i] for i, k in enumerate(names)}

    jaw_axis = np.stack([a.tmj * [-1.0, 1.0, 1.0], a.tmj])
    w = rigging.jaw_weights(V, landmark_points, jaw_axis, F=skin_F)
    w[n_skin:] = 0.0
    w = w.astype(np.float32).astype(np.float64)
    regions = _regions(V, n_skin, a)
    skin_scene = RayScene(V, skin_F)
    muscles = rigging.place_muscles(landmark_points, head_centre=np.array([0.0, -20.0, 0.0]),
                                    surface=lambda P: skin_scene.closest(P)[0])
    return BuiltHead(V=V, F=F, landmarks=landmarks, landmark_points=landmark_points, jaw_weights=w, jaw_axis=jaw_axis,
                     regions=regions, muscles=muscles, params=params, n_skin=n_skin)


def build_subject(seed: int, repair: bool = False) -> BuiltHead:
    """A random subject (identity ``random_subject(seed)``) at the subject tessellation.

    Its ``V, F`` differ in topology from the generic head; ``landmark_points`` are its true
    3D landmarks (mm, head frame, on its surface). Deterministic for a given seed.
    """
    return build_head(random_subject(seed), repair=repair, **SUBJECT_TESSELLATION)


def uv_atlas(V: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """xatlas UV atlas of a mesh: UV (#T, 2) in [0, 1], FUV (#F, 3) int32 (seconds: compute once)."""
    _, indices, uvs = xatlas.parametrize(V.astype(np.float32), F.astype(np.uint32))
    return uvs.astype(np.float32).astype(np.float64), indices.astype(np.int32)


def build_generic(params: HeadParams | None = None, **tessellation) -> GenericModel:
    """The generic model (head + UV atlas) for ``params`` (default: the shipped generic head)."""
    h = build_head(params, **(tessellation or GENERIC_TESSELLATION))
    UV, FUV = uv_atlas(h.V, h.F)
    return GenericModel(V=h.V, F=h.F, UV=UV, FUV=FUV, landmarks=h.landmarks, jaw_weights=h.jaw_weights,
                        jaw_axis=h.jaw_axis, regions=h.regions, muscles=h.muscles)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m workbench.generic.builder", description="Build the generic head model and its card.")
    ap.add_argument("--out", type=Path, default=Path("workbench/data/generic_head"), help="output folder")
    ap.add_argument("--name", default="generic_head", help="card / file stem")
    args = ap.parse_args(argv)
    model = build_generic()
    save_model(model, args.out / f"{args.name}.yaml")
    print(f"wrote {args.out / (args.name + '.yaml')}: {len(model.V)} vertices, {len(model.F)} faces")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
