"""Which cameras see which surface points: facing, inside the image (and mask), not occluded.

A photometric match must never use a camera that cannot see the point, or it compares the skin
with whatever hides it. Three tests, cheapest first, the occlusion rays cast only for the points
that pass the other two:

- facing: the cosine between the point's normal and the direction to the camera centre is at
  least ``min_cos`` (the back-face test of docs/method.md#visibility, with a margin: a grazing
  view foreshortens the patch into a line and matches nothing);
- inside the image by ``margin_px`` (the patch must fit) and, with a head mask, on the head;
- unoccluded: a ray from the point to the camera centre, cast in the mesh's
  :class:`~workbench.core.rayscene.RayScene`, meets nothing between ``eps_mm`` from the point
  and the centre.
"""

from __future__ import annotations

import numpy as np

from workbench.core.rayscene import RayScene
from workbench.refine.views import Views, in_mask


def seeing(scene: RayScene, views: Views, X: np.ndarray, N: np.ndarray, min_cos: float = 0.2,
           margin_px: float = 4.0, eps_mm: float = 0.05) -> np.ndarray:
    """(#cameras, M) bool: camera c sees point m.

    Parameters
    ----------
    scene : the whole current mesh (every part that may hide the skin) as a RayScene.
    views : the cameras (and their masks).
    X : (M, 3) surface points, mm; N : (M, 3) their unit outward normals.
    min_cos : smallest cosine between normal and direction to the camera.
    margin_px : distance the projection keeps from the image border, px (full resolution).
    eps_mm : the occlusion ray starts this far from the point, so its own triangles do not hide it.
    """
    X = np.asarray(X, dtype=np.float64)
    out = np.zeros((len(views.cameras), len(X)), dtype=bool)
    for c, (cam, mask) in enumerate(zip(views.cameras, views.masks)):
        d = cam.center - X
        dist = np.linalg.norm(d, axis=1)
        d /= np.maximum(dist, 1e-12)[:, None]
        ok = np.einsum("ij,ij->i", N, d) >= min_cos
        uv, z = cam.project(X[ok])
        sub = (z > 0) & cam.in_image(uv, margin=margin_px) & in_mask(mask, uv)
        idx = np.flatnonzero(ok)[sub]
        if len(idx):
            idx = idx[~scene.occluded(X[idx], d[idx], tnear=eps_mm, tfar=dist[idx])]
        out[c, idx] = True
    return out
