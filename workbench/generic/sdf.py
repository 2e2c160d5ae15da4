"""Signed-distance primitives and blends for sculpting heads (negative inside, mm).

Pure NumPy. Points come as ``X (3, N)`` (one contiguous row per coordinate: this layout is
several times faster than ``(N, 3)`` for the element-wise arithmetic here); every primitive
returns ``(N,)`` distances. The ellipsoid distance is the usual first-order bound (exact on
the surface, close near it), which is all marching cubes and surface projection need.

:class:`Sculpture` accumulates smooth unions / subtractions and skips, for each primitive, the
points its bounding sphere shows it cannot change (the main cost saver on a dense grid).
"""

from __future__ import annotations

from typing import Callable

import numpy as np

Prim = Callable[[np.ndarray], np.ndarray]


def rot(yaw_deg: float = 0.0, pitch_deg: float = 0.0, roll_deg: float = 0.0) -> np.ndarray:
    """(3, 3) rotation R = Ry(yaw) Rx(pitch) Rz(roll); primitives evaluate at ``R^T (p - c)``."""
    y, p, r = np.radians([yaw_deg, pitch_deg, roll_deg])
    Ry = np.array([[np.cos(y), 0, np.sin(y)], [0, 1, 0], [-np.sin(y), 0, np.cos(y)]])
    Rx = np.array([[1, 0, 0], [0, np.cos(p), -np.sin(p)], [0, np.sin(p), np.cos(p)]])
    Rz = np.array([[np.cos(r), -np.sin(r), 0], [np.sin(r), np.cos(r), 0], [0, 0, 1]])
    return Ry @ Rx @ Rz


def local(X: np.ndarray, c, R: np.ndarray | None = None) -> np.ndarray:
    """(3, N) coordinates of ``X`` in the frame centred at ``c`` with axes = columns of ``R``."""
    q = X - np.asarray(c, dtype=np.float64)[:, None]
    return q if R is None else R.T @ q


def ellipsoid(X: np.ndarray, c, radii, R: np.ndarray | None = None) -> np.ndarray:
    """Ellipsoid with centre ``c`` (3,), semi-axes ``radii`` (3,) along the columns of ``R``."""
    q = local(X, c, R)
    rx, ry, rz = (float(v) for v in radii)
    ax, ay, az = q[0] / rx, q[1] / ry, q[2] / rz
    k0 = np.sqrt(ax * ax + ay * ay + az * az)
    ax /= rx
    ay /= ry
    az /= rz
    k1 = np.sqrt(ax * ax + ay * ay + az * az)
    return k0 * (k0 - 1.0) / np.maximum(k1, 1e-9)


def sphere(X: np.ndarray, c, r: float) -> np.ndarray:
    """Sphere of radius ``r`` around ``c``."""
    q = local(X, c)
    return np.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]) - r


def capsule(X: np.ndarray, a, b, ra: float, rb: float | None = None) -> np.ndarray:
    """Segment a-b swept by a radius going linearly from ``ra`` to ``rb``."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    rb = ra if rb is None else rb
    ab = b - a
    q = local(X, a)
    h = np.clip((ab @ q) / (ab @ ab), 0.0, 1.0)
    q -= ab[:, None] * h
    return np.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]) - (ra + (rb - ra) * h)


def smooth_union(a: np.ndarray, b: np.ndarray, k: float) -> np.ndarray:
    """Polynomial smooth minimum with blend radius ``k`` mm (``k = 0``: plain union)."""
    if k <= 0:
        return np.minimum(a, b)
    h = np.clip(0.5 + 0.5 * (b - a) / k, 0.0, 1.0)
    return b + (a - b) * h - k * h * (1.0 - h)


def smooth_subtract(a: np.ndarray, b: np.ndarray, k: float) -> np.ndarray:
    """``a`` minus ``b`` with a rounded rim of radius ``k`` mm."""
    return -smooth_union(-a, b, k)


def smooth_intersect(a: np.ndarray, b: np.ndarray, k: float) -> np.ndarray:
    """Intersection of ``a`` and ``b`` with a rounded seam of radius ``k`` mm."""
    return -smooth_union(-a, -b, k)


class Sculpture:
    """A solid built up by smooth unions and subtractions of primitives, evaluated at ``X (3, N)``.

    Each operation gets a bounding sphere (centre, radius) of its primitive; points farther than
    ``radius + k + |d|`` from it are left unchanged without evaluating the primitive.
    """

    def __init__(self, X: np.ndarray, d: np.ndarray | None = None):
        self.X = np.ascontiguousarray(X, dtype=np.float64)
        self.d = np.full(self.X.shape[1], 1e3) if d is None else np.asarray(d, dtype=np.float64)

    def _near(self, centre, radius: float, k: float) -> np.ndarray:
        q = local(self.X, centre)
        dist = np.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]) - radius
        return np.flatnonzero(dist < np.abs(self.d) + k + 1e-6)

    def union(self, prim: Prim, k: float, centre, radius: float) -> "Sculpture":
        """d <- smooth_union(d, prim, k)."""
        i = self._near(centre, radius, k)
        if len(i):
            self.d[i] = smooth_union(self.d[i], prim(self.X[:, i]), k)
        return self

    def subtract(self, prim: Prim, k: float, centre, radius: float) -> "Sculpture":
        """d <- smooth_subtract(d, prim, k); ``k = 0`` is the sharp max(d, -prim)."""
        i = self._near(centre, radius, k)
        if len(i):
            b = prim(self.X[:, i])
            self.d[i] = np.maximum(self.d[i], -b) if k <= 0 else smooth_subtract(self.d[i], b, k)
        return self
