"""The one home of ray casting: a triangle mesh in Open3D's RaycastingScene (Embree), and the rays
through a camera's pixels.

Every visibility test, render, occlusion query and surface-distance measurement in the
workbench goes through :class:`RayScene`, so rays are cast one way everywhere.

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
import open3d as o3d

from workbench.core.camera import Camera

MISS = np.uint32(4294967295)
"""Open3D's primitive id for a ray that hits nothing."""


class _Widened:
    """A field of :class:`Hits`: Open3D's array converted to ``dtype`` on first access, then cached
    in the instance (the raw array is dropped); primitive ids get -1 for a miss."""

    def __init__(self, key: str, dtype):
        self.key, self.dtype = key, dtype

    def __set_name__(self, owner, name: str) -> None:
        self.name = name

    def __get__(self, obj, owner=None):
        if obj is None:
            return self
        a = obj._raw.pop(self.key).astype(self.dtype)
        if self.key == "primitive_ids":
            a[a == int(MISS)] = -1
        obj.__dict__[self.name] = a  # a non-data descriptor: the instance attribute wins from now on
        return a


class Hits:
    """Result of casting N rays.

    Attributes
    ----------
    t : (N,) float64 distance along the (unit) ray to the hit, ``inf`` for a miss (mm).
    prim : (N,) int64 triangle index, -1 for a miss.
    bary : (N, 2) float64 barycentrics (u, v): ``p = (1-u-v) V0 + u V1 + v V2``.
    normal : (N, 3) float64 unit geometric normal of the hit triangle (from its winding).

    Embree answers in float32 / uint32; each field is widened (exactly) on first access only,
    so a caller that reads ``t`` alone never pays for the other three.
    """

    t = _Widened("t_hit", np.float64)
    prim = _Widened("primitive_ids", np.int64)
    bary = _Widened("primitive_uvs", np.float64)
    normal = _Widened("primitive_normals", np.float64)

    def __init__(self, answer: dict):
        self._raw = {k: answer[k].numpy() for k in ("t_hit", "primitive_ids", "primitive_uvs", "primitive_normals")}

    @property
    def hit(self) -> np.ndarray:
        """(N,) bool: the ray hit the mesh."""
        return self.prim >= 0


class RayScene:
    """A triangle mesh prepared for ray queries (BVH built lazily by Embree on first query).

    Parameters
    ----------
    V : (#V, 3) float vertex positions, mm.
    F : (#F, 3) int triangle indices.
    """

    def __init__(self, V: np.ndarray, F: np.ndarray):
        self.V = np.asarray(V, dtype=np.float64)
        self.F = np.asarray(F, dtype=np.int64)
        self._scene = o3d.t.geometry.RaycastingScene()
        self._scene.add_triangles(
            o3d.core.Tensor(self.V.astype(np.float32)), o3d.core.Tensor(self.F.astype(np.uint32))
        )

    @staticmethod
    def _rays(origins: np.ndarray, dirs: np.ndarray) -> o3d.core.Tensor:
        """(N, 6) float32 rays ``[origin, dir]``, built once and handed to Open3D without a copy."""
        origins, dirs = np.asarray(origins, dtype=np.float32), np.asarray(dirs, dtype=np.float32)
        rays = np.empty((*np.broadcast_shapes(origins.shape, dirs.shape)[:-1], 6), dtype=np.float32)
        rays[..., :3] = origins
        rays[..., 3:] = dirs
        return o3d.core.Tensor.from_numpy(rays)

    def cast(self, origins: np.ndarray, dirs: np.ndarray) -> Hits:
        """First hits of rays ``origins + s * dirs`` (``dirs`` unit; each (N, 3) or (3,), broadcast)."""
        return Hits(self._scene.cast_rays(self._rays(origins, dirs)))

    def occluded(self, origins: np.ndarray, dirs: np.ndarray, tnear: float = 0.0, tfar: np.ndarray | float = np.inf) -> np.ndarray:
        """(N,) bool: something lies on the ray between ``tnear`` and ``tfar`` (mm along unit dirs).

        ``tfar`` may be per ray ((N,) array), e.g. the distance to a camera centre.
        """
        rays = self._rays(origins, dirs)
        tfar = np.broadcast_to(np.asarray(tfar, dtype=np.float64), (len(rays),))
        if np.all(np.isinf(tfar)) or np.ptp(tfar) == 0:
            return self._scene.test_occlusions(rays, tnear=tnear, tfar=float(tfar[0])).numpy().astype(bool)
        # Per-ray far limits: cast once and compare with the first hit beyond tnear.
        o = rays.numpy()  # the same buffer: the origins move to tnear in place, no copy
        o[:, :3] += tnear * o[:, 3:]
        return self._scene.cast_rays(rays)["t_hit"].numpy() + tnear < tfar

    def closest(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Closest surface points.

        Returns
        -------
        q : (N, 3) closest points on the mesh, prim : (N,) triangle ids, dist : (N,) distances (mm).
        """
        P = np.asarray(points, dtype=np.float32)
        ans = self._scene.compute_closest_points(o3d.core.Tensor(P))
        q = ans["points"].numpy().astype(np.float64)
        return q, ans["primitive_ids"].numpy().astype(np.int64), np.linalg.norm(q - np.asarray(points, dtype=np.float64), axis=1)

    def distance(self, points: np.ndarray) -> np.ndarray:
        """(N,) unsigned point-to-surface distance, mm."""
        return self._scene.compute_distance(o3d.core.Tensor(np.asarray(points, dtype=np.float32))).numpy().astype(np.float64)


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
    Read-only array, cached per camera, supersampling and box for the exact undistortion (the last
    few kept); a fresh one for the interpolated one.
    """
    s = int(supersample)
    if step is not None:
        if s != 1:
            raise ValueError("interpolated undistortion (step) is for pixel centres only (supersample 1)")
        return _interpolated(camera, int(step), box or (0, 0, camera.width, camera.height))
    full = (0, 0, camera.width, camera.height)
    box = full if box is None else tuple(int(v) for v in box)
    key = (camera.width, camera.height, s, box, camera.K.tobytes(), camera.dist.tobytes(), camera.R.tobytes())
    d = _DIR_CACHE.get(key)
    if d is None:
        d = _exact(camera, camera.pixel_grid(s, None if box == full else box))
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
