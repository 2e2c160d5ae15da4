"""Silhouette constraints for the 3D fit: extra RBF targets from the head masks (our extension).

The landmarks of Sec. 2.2 say nothing about the surface between them (cheeks, jaw line, skull),
where the generic head can be off by a centimetre.  The captures do: each camera's head mask
is the outline of the true head.  Where the fitted mesh's occluding contour (its rim) projects
off that outline, the rim vertex is moved onto the viewing ray of the nearest outline pixel
(the ray the true surface is tangent to), and the moved positions join the landmarks as extra,
smoothed RBF targets.  A few rounds of (rim, targets, refit) converge.  It is the 3D
counterpart of the texture stage's 2D silhouette warp (Sec. 2.3), which the paper applies only
to the projections.

Choices
-------
* Rim: vertices of edges shared by a front- and a back-facing triangle, not occluded, whose
  projection lies on the *outer* silhouette of the fitted mesh (within ``2 * step`` px of the
  boundary of its ray-cast mask, cast every ``step`` pixels).
* Candidates: vertices of the card regions in :data:`SILHOUETTE_REGIONS` (face, skull, ears;
  never neck, eyes or mouth: the neck cut is not a silhouette of the head); at most one per
  ``spacing_mm`` voxel, none within ``spacing_mm`` of a landmark vertex.
* Target: the closest point to the vertex on the ray through the nearest mask-outline pixel,
  accepted when that pixel is within ``max_px``.
* Weights: landmarks keep (almost) exact interpolation (weight 1e6), silhouette targets are
  smoothed (``lambda / 1``), so a wrong outline match bends the surface gently.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from scipy.spatial import cKDTree

from workbench.core.camera import Camera
from workbench.core.mesh import face_cross
from workbench.core.rayscene import RayScene
from workbench.fit.model_fit import RBFOptions, fit_landmarks
from workbench.progress import no_progress

SILHOUETTE_REGIONS = ("face", "skull", "ears")
"""Card regions whose vertices may take silhouette targets."""

LANDMARK_WEIGHT = 1e6
"""Weight of a landmark relative to a silhouette target (lambda / w on the kernel diagonal)."""


@dataclass(frozen=True)
class SilhouetteTargets:
    """Silhouette targets of one round.

    Attributes
    ----------
    vertices : (k,) int vertex indices; targets : (k, 3) mm; offsets_px : (k,) outline distance, px.
    per_camera : camera name -> number of targets it gave.
    """

    vertices: np.ndarray
    targets: np.ndarray
    offsets_px: np.ndarray
    per_camera: dict[str, int]


def rim_vertices(V: np.ndarray, F: np.ndarray, center: np.ndarray) -> np.ndarray:
    """(k,) sorted vertex indices on the contour generator seen from ``center`` (mm).

    A vertex is on it when one of its edges joins a triangle facing the point with one facing
    away (Eq. (6)'s back-face test, N . (V - C) > 0, applied per triangle).
    """
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    N = face_cross(V, F)
    back = np.einsum("ij,ij->i", N, V[F[:, 0]] - center) > 0
    E = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    face = np.tile(np.arange(len(F)), 3)
    key = np.sort(E, axis=1)
    order = np.lexsort((key[:, 1], key[:, 0]))
    key, face = key[order], face[order]
    same = np.all(key[1:] == key[:-1], axis=1)
    a, b = face[:-1][same], face[1:][same]
    rim_edges = key[:-1][same][back[a] != back[b]]
    return np.unique(rim_edges)


def _visible(scene: RayScene, V: np.ndarray, center: np.ndarray, tol_mm: float = 0.5) -> np.ndarray:
    d = V - center
    dist = np.linalg.norm(d, axis=1)
    return ~scene.occluded(np.broadcast_to(center, V.shape), d / dist[:, None], tnear=0.0, tfar=dist - tol_mm)


def _fitted_mask(scene: RayScene, cam: Camera, step: int) -> np.ndarray:
    """Ray-cast silhouette of the mesh on a grid of every ``step``-th pixel: (H//step, W//step) bool."""
    u = np.arange(0, cam.width, step, dtype=np.float64)
    v = np.arange(0, cam.height, step, dtype=np.float64)
    uu, vv = np.meshgrid(u, v)
    dirs = cam.rays(np.column_stack([uu.ravel(), vv.ravel()]))
    return scene.cast(cam.center, dirs).hit.reshape(len(v), len(u))


def _outline(mask: np.ndarray) -> np.ndarray:
    """(H, W) bool: mask pixels with a 4-neighbour outside the mask."""
    inner = ndimage.binary_erosion(mask, structure=ndimage.generate_binary_structure(2, 1), border_value=0)
    return mask & ~inner


def silhouette_targets(V: np.ndarray, F: np.ndarray, candidates: np.ndarray, cameras: list[Camera],
                       masks: list[np.ndarray], max_px: float = 40.0, step: int = 2) -> SilhouetteTargets:
    """Targets moving rim vertices of the mesh (V, F) onto the viewing rays of the mask outlines.

    Parameters
    ----------
    V : (#V, 3) current (fitted) vertices, mm; F : (#F, 3) triangles.
    candidates : (#V,) bool, vertices allowed to take a target.
    cameras, masks : calibrated cameras and their head masks ((H, W) bool, True = head).
    max_px : largest accepted distance from a projected rim vertex to the outline, px.
    step : pixel step of the ray-cast silhouette used to keep only outer-contour vertices.

    Returns
    -------
    SilhouetteTargets (a vertex seen on the rim by several cameras gets the mean target).
    """
    V = np.asarray(V, dtype=np.float64)
    scene = RayScene(V, F)
    acc: dict[int, list[np.ndarray]] = {}
    off: dict[int, list[float]] = {}
    per_camera = {}
    for cam, mask in zip(cameras, masks):
        C = cam.center
        rim = rim_vertices(V, F, C)
        rim = rim[candidates[rim]]
        rim = rim[_visible(scene, V[rim], C)]
        uv, z = cam.project(V[rim])
        ok = np.all(np.isfinite(uv), axis=1) & cam.in_image(uv, margin=1.0)
        rim, uv = rim[ok], uv[ok]
        # Only the outer silhouette of the fitted mesh.
        fit_out = _outline(_fitted_mask(scene, cam, step))
        d_fit = ndimage.distance_transform_edt(~fit_out) * step
        iu = np.clip(np.rint(uv / step).astype(int), 0, np.array(fit_out.shape[::-1]) - 1)
        outer = d_fit[iu[:, 1], iu[:, 0]] <= 2.0 * step
        rim, uv = rim[outer], uv[outer]
        # Nearest outline pixel of the true mask.
        line = _outline(np.asarray(mask, dtype=bool))
        dist, (ri, ci) = ndimage.distance_transform_edt(~line, return_indices=True)
        px = np.clip(np.rint(uv).astype(int), 0, np.array(line.shape[::-1]) - 1)
        d = dist[px[:, 1], px[:, 0]]
        near = d <= max_px
        rim, px, d = rim[near], px[near], d[near]
        star = np.column_stack([ci[px[:, 1], px[:, 0]], ri[px[:, 1], px[:, 0]]]).astype(np.float64)
        rays = cam.rays(star)
        P = V[rim] - C
        T = C + np.einsum("ij,ij->i", P, rays)[:, None] * rays
        per_camera[cam.name] = int(len(rim))
        for k, t, dd in zip(rim.tolist(), T, d):
            acc.setdefault(k, []).append(t)
            off.setdefault(k, []).append(float(dd))
    idx = np.array(sorted(acc), dtype=np.int64)
    targets = np.array([np.mean(acc[k], axis=0) for k in idx]).reshape(-1, 3)
    offsets = np.array([np.mean(off[k]) for k in idx])
    return SilhouetteTargets(idx, targets, offsets, per_camera)


def thin(V: np.ndarray, idx: np.ndarray, landmark_idx: np.ndarray, spacing_mm: float) -> np.ndarray:
    """(len(idx),) bool: keep at most one of the vertices ``idx`` per ``spacing_mm`` voxel of
    ``V`` (the lowest index) and none within ``spacing_mm`` of a landmark vertex, so the RBF
    centres stay well separated."""
    V = np.asarray(V, dtype=np.float64)
    keep = np.zeros(len(idx), dtype=bool)
    if len(idx) == 0:
        return keep
    far = cKDTree(V[landmark_idx]).query(V[idx])[0] > spacing_mm
    cand = np.flatnonzero(far)
    cell = np.floor(V[idx[cand]] / spacing_mm).astype(np.int64)
    _, first = np.unique(cell, axis=0, return_index=True)
    keep[cand[first]] = True
    return keep


def silhouette_candidates(model) -> np.ndarray:
    """(#V,) bool: the card's vertices that may take silhouette targets (:data:`SILHOUETTE_REGIONS`)."""
    allowed = np.zeros(len(model.V), dtype=bool)
    for name in SILHOUETTE_REGIONS:
        if name in model.regions:
            allowed[np.asarray(model.regions[name], dtype=np.int64)] = True
    return allowed


@dataclass(frozen=True)
class SilhouetteRounds:
    """How :func:`refine_with_silhouettes` refits: ``rounds`` (rim, targets, refit) rounds;
    ``smoothing``, the lambda of the silhouette targets (landmarks get ``lambda / LANDMARK_WEIGHT``);
    ``max_px`` and ``spacing_mm``, see :func:`silhouette_targets` and :func:`thin`."""

    rounds: int = 2
    smoothing: float = 10.0
    max_px: float = 40.0
    spacing_mm: float = 6.0


def refine_with_silhouettes(model, fit, cameras: list[Camera], masks: list[np.ndarray],
                            options: SilhouetteRounds = SilhouetteRounds(), progress=no_progress):
    """Refit ``model`` with the landmarks of ``fit`` plus silhouette targets, ``options.rounds`` times.

    Parameters
    ----------
    model : the generic model (``V``, ``F``, ``landmarks``, ``regions``, ``warp``).
    fit : :class:`workbench.fit.model_fit.LandmarkFit` of the landmarks alone (its source rows
        are the generic landmark vertices ``fit.names``).
    cameras, masks : calibrated capture cameras and their head masks ((H, W) bool).
    options : the rounds and their parameters.
    progress : ``progress(iterable, total, description)`` shown over the rounds (:mod:`workbench.progress`).

    Returns
    -------
    fitted model, the final LandmarkFit (landmarks first, then ``"silhouette:<vertex>"`` rows),
    info dict ``{"rounds": [{"targets": k, "median_offset_px": ..., "per_camera": {...}}]}``.
    """
    allowed = silhouette_candidates(model)
    lm_idx = np.array([model.landmarks[n] for n in fit.names], dtype=np.int64)
    w_lm = np.full(len(lm_idx), LANDMARK_WEIGHT)
    if fit.rbf.weights is not None:
        w_lm = w_lm * fit.rbf.weights
    aligned = fit.similarity(model.V)
    current, info = fit, {"rounds": []}
    fitted = model.warp(fit)
    n = int(options.rounds)
    for _ in progress(range(n), total=n, description="fit: silhouette rounds"):
        st = silhouette_targets(fitted.V, model.F, allowed, cameras, masks, max_px=options.max_px)
        keep = thin(aligned, st.vertices, lm_idx, options.spacing_mm)
        vid = st.vertices[keep]
        info["rounds"].append({"targets": int(keep.sum()), "per_camera": st.per_camera,
                               "median_offset_px": float(np.median(st.offsets_px[keep])) if keep.any() else 0.0})
        if not keep.any():
            break
        current = fit_landmarks(
            np.vstack([fit.source, model.V[vid]]), np.vstack([fit.target, st.targets[keep]]),
            fit.names + tuple(f"silhouette:{k}" for k in vid.tolist()),
            RBFOptions(kernel=fit.rbf.kernel, epsilon=fit.rbf.epsilon, smoothing=options.smoothing), np.concatenate([w_lm, np.ones(len(vid))]),
        )
        fitted = model.warp(current)
    return fitted, current, info
