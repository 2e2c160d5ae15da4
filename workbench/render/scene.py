"""The one home of ray casting: a triangle mesh in Open3D's RaycastingScene (Embree).

Every visibility test, render, occlusion query and surface-distance measurement in the
workbench goes through :class:`RayScene`, so rays are cast one way everywhere.
"""

from __future__ import annotations

import numpy as np
import open3d as o3d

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
