"""Which surface points a camera sees: back faces (Eq. (6)), hidden surfaces, image and mask bounds.

The paper (Sec. 2.3; docs/method.md#visibility) removes back faces and hidden surfaces before texture is taken from a view, so
occluded parts do not get a second, wrong texture. Here both run per texel surface point:

- Back faces, Eq. (6): with ``N`` the face normal and ``V`` the vector from the camera centre to
  the point, the point is on a back face when ``N . V > 0``.
- Hidden surfaces: a ray from the surface point towards the camera centre is cast in
  :class:`~workbench.render.scene.RayScene` (Embree); anything on it before the camera hides the
  point. The ray starts ``eps_mm`` off the surface (along the ray) so that the point's own
  triangle does not hide it.
- Inside the image (the camera's pixel bounds) and inside the head mask (nearest mask pixel).

See also: :mod:`workbench.texture.atlas` (the surface points), :mod:`workbench.texture.bake`.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from workbench.render.scene import RayScene
from workbench.rig.camera import Camera


def backfacing(N: np.ndarray, P: np.ndarray, camera_center: np.ndarray) -> np.ndarray:
    """Back-face test of Eq. (6).

    Parameters
    ----------
    N : (M, 3) face normals (outward, from the winding).
    P : (M, 3) points on the faces, mm.
    camera_center : (3,) camera centre, mm.

    Returns
    -------
    (M,) bool, True where ``N . (P - C) > 0`` (the face turns away from the camera).
    """
    Vv = np.asarray(P, dtype=np.float64) - np.asarray(camera_center, dtype=np.float64)
    return np.einsum("md,md->m", np.asarray(N, dtype=np.float64), Vv) > 0


def occluded(scene: RayScene, P: np.ndarray, camera_center: np.ndarray, eps_mm: float = 0.05) -> np.ndarray:
    """Hidden-surface test: is anything between each point and the camera centre?

    Parameters
    ----------
    scene : the mesh the points lie on (and any other occluder), as a :class:`RayScene`.
    P : (M, 3) surface points, mm.
    camera_center : (3,) mm.
    eps_mm : the ray starts this far from the point, so the point's own triangle does not count.

    Returns
    -------
    (M,) bool, True where the point is hidden from the camera.

    Notes
    -----
    A segment from a point inside the scene's bounding box to a centre outside it cannot meet
    the mesh beyond the centre (the ray leaves the convex box once), so for such cameras the
    test runs as an unbounded occlusion query, Embree's fastest; otherwise the far limit is the
    distance to the centre.
    """
    P = np.asarray(P, dtype=np.float32)  # the ray caster's precision
    C = np.asarray(camera_center, dtype=np.float64)
    d = C.astype(np.float32) - P
    dist = np.sqrt(np.einsum("md,md->m", d, d))
    d /= np.maximum(dist, 1e-30)[:, None]
    lo, hi = scene.V.min(axis=0), scene.V.max(axis=0)
    tfar: float | np.ndarray = np.inf if np.any((C < lo) | (C > hi)) else dist
    return scene.occluded(P, d, tnear=eps_mm, tfar=tfar)


def in_image(camera: Camera, uv: np.ndarray, margin_px: float = 0.0) -> np.ndarray:
    """(M,) bool: pixel positions (M, 2) inside the camera's image, ``margin_px`` from its border
    (NaN positions, behind the camera, are outside)."""
    return camera.in_image(np.asarray(uv, dtype=np.float64), margin=margin_px)


def in_mask(mask: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """(M,) bool: the nearest pixel of ``uv`` (M, 2) is inside ``mask`` (H, W) bool; positions
    outside the image are outside the mask."""
    H, W = mask.shape
    with np.errstate(invalid="ignore"):
        c = np.rint(uv[:, 0])
        r = np.rint(uv[:, 1])
        ok = (c >= 0) & (c < W) & (r >= 0) & (r < H)
    out = np.zeros(len(uv), dtype=bool)
    out[ok] = mask[r[ok].astype(np.int64), c[ok].astype(np.int64)]
    return out


def visible(
    scene: RayScene, camera: Camera, P: np.ndarray, front: np.ndarray, eps_mm: float = 0.05,
    texel_uv: Callable[[np.ndarray], np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The points ``camera`` sees: front-facing, inside the image and unoccluded.

    Parameters
    ----------
    scene : the mesh as a :class:`RayScene`.
    P : (M, 3) surface points, mm.
    front : (M,) bool, not back-facing (Eq. (6); see :func:`backfacing`). On a planar triangle
        ``N . (P - C)`` has one sign for all its points, so callers test once per triangle.
    eps_mm : occlusion ray offset (:func:`occluded`).
    texel_uv : optional ``indices (K,) -> (K, 2)`` image positions of those points (e.g.
        interpolated from projected vertices); default ``camera.project(P[indices])``.

    Returns
    -------
    sel : (K,) int64 indices of the visible points (increasing).
    uv : (K, 2) their projections, px (distortion applied).

    The occlusion rays are cast only for the points that pass the cheaper tests.
    """
    sel = np.flatnonzero(front)
    if texel_uv is None:
        uv, depth = camera.project(P[sel])
        keep = in_image(camera, uv) & (depth > 0)
    else:
        uv = texel_uv(sel)
        keep = in_image(camera, uv)  # NaN (behind the camera) is outside
    sel, uv = sel[keep], uv[keep]
    if len(sel):
        keep = ~occluded(scene, P[sel], camera.center, eps_mm)
        sel, uv = sel[keep], uv[keep]
    return sel, uv
