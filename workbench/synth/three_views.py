"""A seeded synthetic triangulation scene: three cameras around a head-sized ellipsoid of points.

No files and no images: cameras (OPENCV model, principal point off centre, fy a little above
fx, so that a code path ignoring either shows), points on the front half of an ellipsoid of a
head's size (mm), and their distorted projections. The landmark, triangulation and COLMAP tests
and the triangulation benchmark use the same scene, so their figures compare.
"""

from __future__ import annotations

import numpy as np

from workbench.render.views import look_at
from workbench.core.camera import Camera

DIST = np.array([-0.12, 0.05, 1e-3, -5e-4])
"""OPENCV distortion (k1, k2, p1, p2) of every scene camera."""


def view_camera(name: str, centre, target=(0.0, 0.0, 0.0), f: float = 1500.0, size=(1024, 1024), dist=DIST) -> Camera:
    """An OPENCV camera at ``centre`` (mm) looking at ``target`` (mm), world +y up in the image.

    ``f`` is fx in px (fy = 1.002 fx); the principal point sits (+7.3, -4.1) px off the image
    centre; ``size`` is (width, height) px; ``dist`` the (k1, k2, p1, p2) coefficients.
    """
    C = np.asarray(centre, float)
    R, t = look_at(C, np.asarray(target, float))
    K = np.array([[f, 0, size[0] / 2 - 0.5 + 7.3], [0, f * 1.002, size[1] / 2 - 0.5 - 4.1], [0, 0, 1]])
    return Camera(name, size[0], size[1], K, R, t, np.asarray(dist, float), "OPENCV")


def three_cameras(distance: float = 600.0) -> list[Camera]:
    """Cameras right, front, left (yaw -35, 0, +35 degrees) at ``distance`` mm, 40 mm above the origin."""
    out = []
    for name, yaw in (("right", -35.0), ("front", 0.0), ("left", 35.0)):
        a = np.radians(yaw)
        out.append(view_camera(name, (distance * np.sin(a), 40.0, distance * np.cos(a))))
    return out


def head_points(n: int, seed: int = 0) -> np.ndarray:
    """(n, 3) points on the front half (z >= 0) of a head-sized ellipsoid (semi-axes 75, 100, 90 mm)."""
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(n, 3))
    d[:, 2] = np.abs(d[:, 2])
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return d * np.array([75.0, 100.0, 90.0])


def observe(cameras: list[Camera], X: np.ndarray, noise_px: float = 0.0, seed: int = 1) -> np.ndarray:
    """(V, N, 2) distorted pixel projections of ``X`` (N, 3) plus Gaussian noise of ``noise_px`` px."""
    rng = np.random.default_rng(seed)
    obs = np.stack([c.project(X)[0] for c in cameras])
    return obs + noise_px * rng.normal(size=obs.shape)
