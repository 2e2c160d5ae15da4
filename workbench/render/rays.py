"""Ray directions through a camera's pixels: the one home of "a ray per pixel (or sub-pixel)".

Every image the workbench ray casts (renders, synthetic captures, the bake's depth maps) starts
from :func:`camera_directions`: unit world directions from the camera centre through a regular
grid of (sub-)pixel positions (:meth:`Camera.pixel_grid`, (0, 0) = centre of the top-left
pixel), with the lens distortion undone. Two ways to undo it:

- exact (default): :meth:`Camera.rays` per sample (Gauss-Newton to machine precision), in
  chunks of 65536 samples (faster than one big batch: the iteration stays in cache). The last
  few full-image grids are cached: a synthetic rig renders many scenes from the same cameras.
- ``step = n``: the undistortion runs on a grid of nodes every ``n`` pixels and is interpolated
  bilinearly in between (the way undistortion maps are built). The distortion field is smooth,
  so the error is far below a pixel (tested: < 1/20 px at f = 300 px with strong barrel
  distortion); the bake needs one depth map per view per bake, where the exact per-pixel
  undistortion would dominate its time. Not cached.

Directions are float32: what Embree casts (1e-7 relative is 1e-4 mm at 1 m).
"""

from __future__ import annotations

from collections import OrderedDict

import cv2
import numpy as np

from workbench.rig.camera import Camera

_DIR_CACHE: OrderedDict[tuple, np.ndarray] = OrderedDict()
_CACHE_SIZE = 8


def camera_directions(
    camera: Camera, supersample: int = 1, box: tuple[int, int, int, int] | None = None, step: int | None = None
) -> np.ndarray:
    """(h*s*w*s, 3) float32 unit world ray directions through the camera's sub-pixel grid, row-major.

    Parameters
    ----------
    camera : the camera (rays start at ``camera.center``).
    supersample : s, s x s samples per pixel (:meth:`Camera.pixel_grid`).
    box : ``(x0, y0, x1, y1)`` pixel columns x0..x1-1 and rows y0..y1-1 (default: the image).
    step : None for the exact undistortion, else the node spacing (px) of the interpolated one
        (``supersample`` 1 only).

    Returns
    -------
    Read-only (cached) array for the exact full-image grid, a fresh one otherwise.
    """
    s = int(supersample)
    if step is not None:
        if s != 1:
            raise ValueError("interpolated undistortion (step) is for pixel centres only (supersample 1)")
        return _interpolated(camera, int(step), box or (0, 0, camera.width, camera.height))
    if box is not None:
        return _exact(camera, camera.pixel_grid(s, box))
    key = (camera.width, camera.height, s, camera.K.tobytes(), camera.dist.tobytes(), camera.R.tobytes())
    d = _DIR_CACHE.get(key)
    if d is None:
        d = _exact(camera, camera.pixel_grid(s))
        d.setflags(write=False)
        _DIR_CACHE[key] = d
        while len(_DIR_CACHE) > _CACHE_SIZE:
            _DIR_CACHE.popitem(last=False)
    else:
        _DIR_CACHE.move_to_end(key)
    return d


def _exact(camera: Camera, grid: np.ndarray) -> np.ndarray:
    """(N, 3) float32 :meth:`Camera.rays` of the pixel positions ``grid`` (N, 2), in chunks."""
    return np.vstack([camera.rays(grid[a : a + 65536]) for a in range(0, len(grid), 65536)]).astype(np.float32)


def _interpolated(camera: Camera, step: int, box: tuple[int, int, int, int]) -> np.ndarray:
    """(h*w, 3) float32 directions through the pixel centres of ``box``, undistorted on a node grid."""
    x0, y0, x1, y1 = box
    gx = np.append(np.arange(x0, x1 - 1, step, dtype=np.float64), x1 - 1)
    gy = np.append(np.arange(y0, y1 - 1, step, dtype=np.float64), y1 - 1)
    nodes = np.column_stack([np.tile(gx, len(gy)), np.repeat(gy, len(gx))])
    xn = camera.undistort(camera.pixels_to_normalized(nodes)).reshape(len(gy), len(gx), 2)
    # Fractional node coordinates of every pixel, then one bilinear remap of the node grid.
    fx = np.interp(np.arange(x0, x1), gx, np.arange(len(gx))).astype(np.float32)
    fy = np.interp(np.arange(y0, y1), gy, np.arange(len(gy))).astype(np.float32)
    mx, my = np.meshgrid(fx, fy)
    xy = cv2.remap(xn.astype(np.float32), mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    d = np.empty((mx.size, 3), dtype=np.float32)
    d[:, :2] = xy.reshape(-1, 2)
    d[:, 2] = 1.0
    d = d @ camera.R.astype(np.float32)  # R^T applied to row vectors
    d /= np.sqrt(np.einsum("nd,nd->n", d, d))[:, None]
    return d
