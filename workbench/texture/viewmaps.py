"""Per-view image maps for the bake: depth of the fitted mesh, distances to its silhouette and
depth discontinuities, signed distance to the head mask's outline, and bilinear image sampling.

All maps are (H, W) arrays in the camera's pixel grid ((0, 0) = centre of the top-left pixel).
The depth map is ray cast through :class:`~workbench.core.rayscene.RayScene` with
:func:`~workbench.core.rayscene.camera_directions` at ``step = RAY_STEP`` (undistortion on a node
grid, interpolated: the bake needs one map per view per bake, and the exact per-pixel
Gauss-Newton undistortion would dominate its time).

See also: :mod:`workbench.texture.bake`.
"""

from __future__ import annotations

import cv2
import numpy as np

from workbench.core.camera import Camera
from workbench.core.rayscene import camera_directions
from workbench.core.rayscene import RayScene

RAY_STEP = 4
"""Node spacing (px) of the depth maps' interpolated undistortion."""


def depth_map(scene: RayScene, camera: Camera, box: tuple[int, int, int, int] | None = None) -> np.ndarray:
    """(H, W) float32 distance from the camera centre to the first hit through every pixel
    centre (mm, ``inf`` where the ray misses); rays (:func:`camera_directions`, ``step =
    RAY_STEP``) are cast only inside ``box`` ``(x0, y0, x1, y1)`` (e.g. the bounding box of the
    projected mesh), ``inf`` outside."""
    x0, y0, x1, y1 = box or (0, 0, camera.width, camera.height)
    out = np.full((camera.height, camera.width), np.inf, dtype=np.float32)
    if x1 > x0 and y1 > y0:
        hits = scene.cast(camera.center.astype(np.float32), camera_directions(camera, box=(x0, y0, x1, y1), step=RAY_STEP))
        out[y0:y1, x0:x1] = hits.t.reshape(y1 - y0, x1 - x0)
    return out


def discontinuity_distance(depth: np.ndarray, jump_mm: float) -> tuple[np.ndarray, np.ndarray]:
    """Distances (px) of every pixel to the silhouette and to the nearest depth discontinuity.

    Parameters
    ----------
    depth : (H, W) depth map (``inf`` = background).
    jump_mm : neighbouring depths differing by more than this are a discontinuity.

    Returns
    -------
    silhouette : (H, W) float32 distance to the nearest hit/miss boundary pixel.
    discontinuity : (H, W) float32 distance to the nearest silhouette or depth-jump pixel.
    """
    hit = np.isfinite(depth)
    d = np.where(hit, depth, 0.0)
    sil = np.zeros_like(hit)
    jump = np.zeros_like(hit)
    for axis in (0, 1):
        a = [slice(None)] * 2
        b = [slice(None)] * 2
        a[axis], b[axis] = slice(1, None), slice(None, -1)
        a, b = tuple(a), tuple(b)
        s = hit[a] != hit[b]
        j = hit[a] & hit[b] & (np.abs(d[a] - d[b]) > jump_mm)
        sil[a] |= s
        sil[b] |= s
        jump[a] |= j
        jump[b] |= j
    dist_sil = cv2.distanceTransform((~sil).astype(np.uint8), cv2.DIST_L2, 5)
    dist_all = cv2.distanceTransform((~(sil | jump)).astype(np.uint8), cv2.DIST_L2, 5)
    return dist_sil, dist_all


def signed_mask_distance(mask: np.ndarray) -> np.ndarray:
    """(H, W) float32 signed distance to the mask outline, px: >= 1 inside (distance to the
    nearest outside pixel), <= -1 outside; bilinear samples are >= 0 exactly where the nearest
    pixel is inside."""
    m = np.asarray(mask, dtype=np.uint8)
    return cv2.distanceTransform(m, cv2.DIST_L2, 5) - cv2.distanceTransform(1 - m, cv2.DIST_L2, 5)


def sample_bilinear(img: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """Bilinear samples of ``img`` (H, W, C) float32 at pixel positions ``uv`` (M, 2) -> (M, C)
    float32 (pixel (0, 0) = centre of the top-left pixel; 0 outside the image)."""
    M = len(uv)
    cols = 4096
    rows = max(1, -(-M // cols))
    mx = np.zeros(rows * cols, dtype=np.float32)
    my = np.full(rows * cols, -10.0, dtype=np.float32)
    mx[:M] = uv[:, 0]
    my[:M] = uv[:, 1]
    out = cv2.remap(img, mx.reshape(rows, cols), my.reshape(rows, cols), cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=0)
    return out.reshape(rows * cols, -1)[:M]
