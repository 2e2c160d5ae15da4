"""What a synthetic camera records besides the image: head masks, visible landmarks, baked albedo.

Choices: a landmark is visible in a view when it projects inside the image and the ray from the
camera centre reaches it with nothing in between (tested with :meth:`RayScene.occluded`,
stopping ``tol_mm`` = 3 mm short of the point, so neither the surface it sits on nor an eyeball
touching a lid margin hides it; a point on the far side of the head is hidden by the near side). Pixel noise is isotropic Gaussian (``noise_px`` standard deviation per
coordinate). The head mask is the render's hit mask above a horizontal neck cut.
"""

from __future__ import annotations

from typing import Callable

import cv2
import numpy as np

from workbench.core.camera import Camera
from workbench.render.raycast import Render, camera_directions
from workbench.core.rayscene import RayScene


def hit_points(render: Render, camera: Camera) -> np.ndarray:
    """(H, W, 3) world points seen at the pixel centres (NaN where nothing is hit), mm."""
    d = camera_directions(camera, 1).astype(np.float64)
    z = d @ camera.R[2]
    depth = render.depth.reshape(-1)
    with np.errstate(invalid="ignore"):
        P = camera.center + d * (depth / z)[:, None]
    P[~render.mask.reshape(-1)] = np.nan
    return P.reshape(camera.height, camera.width, 3)


def head_mask(render: Render, camera: Camera, neck_cut_y: float, surface: int = 0) -> np.ndarray:
    """(H, W) bool: pixels showing ``surface`` of the render at world height y >= ``neck_cut_y`` (mm)."""
    P = hit_points(render, camera)
    with np.errstate(invalid="ignore"):
        return render.mask & (render.surface == surface) & (P[:, :, 1] >= neck_cut_y)


def visible_landmarks(
    scene: RayScene,
    camera: Camera,
    landmarks: dict[str, np.ndarray],
    *,
    noise_px: float = 0.0,
    rng: np.random.Generator | None = None,
    tol_mm: float = 3.0,
    margin_px: float = 2.0,
) -> dict[str, list[float]]:
    """Project the landmarks a camera sees.

    Parameters
    ----------
    scene : every occluder of the view (the head).
    landmarks : name -> (3,) world point on the surface, mm.
    noise_px : standard deviation of the added pixel noise (needs ``rng``).

    Returns
    -------
    name -> [x, y] pixels, only for visible points, in the order of ``landmarks``.
    """
    names = list(landmarks)
    if not names:
        return {}
    X = np.array([landmarks[n] for n in names], dtype=np.float64)
    uv, depth = camera.project(X)
    C = camera.center
    ray = X - C
    dist = np.linalg.norm(ray, axis=1)
    dirs = ray / dist[:, None]
    blocked = scene.occluded(np.broadcast_to(C, X.shape), dirs, tnear=0.0, tfar=dist - tol_mm)
    ok = (depth > 0) & camera.in_image(uv, margin_px) & ~blocked
    if noise_px > 0:
        if rng is None:
            raise ValueError("noise_px > 0 needs an rng")
        uv = uv + rng.normal(0.0, noise_px, uv.shape)  # drawn for every point: stable across visibility
    return {n: [float(u), float(v)] for n, (u, v), k in zip(names, uv, ok) if k}  # full precision: noise-free means exact


def bake_albedo(albedo: Callable[[np.ndarray], np.ndarray], V: np.ndarray, F: np.ndarray, UV: np.ndarray, FUV: np.ndarray,
                size: int = 1024, pad_px: int = 4) -> np.ndarray:
    """Bake a solid-texture albedo into the mesh's texture atlas.

    Each texel centre is located in the atlas by casting a ray onto the flattened (u, v, 0)
    triangles (:class:`RayScene`), mapped to 3D by its barycentrics and coloured by ``albedo``;
    texels outside every chart take the nearest chart colour within ``pad_px`` (seam padding).

    Returns
    -------
    (size, size, 3) uint8 texture (row 0 = v 1, OBJ's convention).
    """
    flat = RayScene(np.column_stack([UV, np.zeros(len(UV))]), FUV)
    j, i = np.mgrid[0:size, 0:size]
    u = (i.reshape(-1) + 0.5) / size
    v = 1.0 - (j.reshape(-1) + 0.5) / size
    origins = np.column_stack([u, v, np.ones(len(u))])
    hits = flat.cast(origins, np.tile([0.0, 0.0, -1.0], (len(u), 1)))
    ok = hits.hit
    tex = np.zeros((size * size, 3))
    b = hits.bary[ok]
    tri = np.asarray(F)[hits.prim[ok]]
    P = (1 - b[:, 0:1] - b[:, 1:2]) * V[tri[:, 0]] + b[:, 0:1] * V[tri[:, 1]] + b[:, 1:2] * V[tri[:, 2]]
    tex[ok] = albedo(P)
    img = np.clip(np.rint(tex * 255), 0, 255).astype(np.uint8).reshape(size, size, 3)
    covered = ok.reshape(size, size)
    for _ in range(pad_px):
        grown = cv2.dilate(img, np.ones((3, 3), np.uint8))
        ring = cv2.dilate(covered.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool) & ~covered
        img[ring] = grown[ring]
        covered |= ring
    return img
