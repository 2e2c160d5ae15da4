"""Virtual cameras that look at something: the one home of look-at and orbit :class:`Camera` building.

Every synthetic rig camera, preview, heat-map view, contact-sheet view and headless snapshot
camera is built here, so "looking at" means one thing everywhere: OpenCV axes (x right, y down,
z forward), the world ``up`` vector (default +y, the head frame's up) drawn upwards in the image,
an optional roll about the viewing axis. Orbit azimuths turn about +y from the front (+z, the
face's side) towards +x (the subject's left); elevations tilt up towards +y.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from workbench.core.camera import Camera

UP = np.array([0.0, 1.0, 0.0])
"""The head frame's up direction."""


def look_at(center: np.ndarray, target: np.ndarray, up: np.ndarray = UP, roll_deg: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """cam_from_world (R, t) of a camera at ``center`` looking at ``target`` with world ``up`` up in the image.

    Parameters
    ----------
    center : (3,) camera centre, mm.  target : (3,) point on the optical axis, mm.
    up : (3,) world direction shown upwards (must not be parallel to the viewing direction).
    roll_deg : rotation of the image about the optical axis, degrees.

    Returns
    -------
    R : (3, 3), t : (3,) with ``X_cam = R X + t`` (OpenCV axes: x right, y down, z forward).
    """
    z = np.asarray(target, float) - np.asarray(center, float)
    z /= np.linalg.norm(z)
    x = np.cross(-np.asarray(up, float), z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    R = np.array([x, y, z])
    if roll_deg:
        c, s = np.cos(np.radians(roll_deg)), np.sin(np.radians(roll_deg))
        R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ R
    return R, -R @ np.asarray(center, float)


def look_at_camera(eye: np.ndarray, target: np.ndarray, width: int, height: int, focal_px: float,
                   name: str = "view", up: np.ndarray = UP, roll_deg: float = 0.0) -> Camera:
    """A PINHOLE camera at ``eye`` (mm) looking at ``target`` (mm), principal point at the image centre.

    ``focal_px`` is the focal length in pixels (square pixels).
    """
    R, t = look_at(eye, target, up, roll_deg)
    K = np.array([[focal_px, 0, (width - 1) / 2], [0, focal_px, (height - 1) / 2], [0, 0, 1.0]])
    return Camera(name=name, width=int(width), height=int(height), K=K, R=R, t=t)


def orbit_direction(azimuth_deg: float, elevation_deg: float = 0.0) -> np.ndarray:
    """(3,) unit direction from the target to an orbit camera (azimuth about +y from +z, elevation towards +y)."""
    a, b = np.radians(azimuth_deg), np.radians(elevation_deg)
    return np.array([np.sin(a) * np.cos(b), np.sin(b), np.cos(a) * np.cos(b)])


def orbit_camera(center: np.ndarray, radius_mm: float, azimuth_deg: float = 0.0, elevation_deg: float = 0.0,
                 size: int | Sequence[int] = 480, distance_factor: float = 3.0, margin: float = 1.1,
                 name: str = "view") -> Camera:
    """A camera on an orbit about ``center`` framing a sphere of ``radius_mm``.

    Parameters
    ----------
    center : (3,) mm.  radius_mm : radius of the sphere to frame.
    azimuth_deg, elevation_deg : where on the orbit (0, 0 = in front of the face, on +z).
    size : image size, ``n`` (square) or ``(width, height)`` px.
    distance_factor : camera distance = ``distance_factor * radius_mm``.
    margin : the sphere's radius spans ``1 / margin`` of the half of the image's shorter side.
    """
    w, h = (int(size), int(size)) if np.ndim(size) == 0 else (int(size[0]), int(size[1]))
    dist = distance_factor * radius_mm
    eye = np.asarray(center, dtype=np.float64) + dist * orbit_direction(azimuth_deg, elevation_deg)
    up = UP if abs(elevation_deg) < 89.0 else np.array([0.0, 0.0, -np.sign(elevation_deg)])
    f = 0.5 * min(w, h) * dist / (margin * radius_mm)
    return look_at_camera(eye, center, w, h, f, name=name, up=up)


def bounding_sphere(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Centre (3,) and radius of the sphere about the bounding-box centre of ``points`` (N, 3).

    The radius is half the box's largest side (what frames a head in a square view), at least 1 mm.
    """
    P = np.asarray(points, dtype=np.float64)
    lo, hi = P.min(axis=0), P.max(axis=0)
    return 0.5 * (lo + hi), max(0.5 * float(np.max(hi - lo)), 1.0)


def resized(camera: Camera, width: int, height: int) -> Camera:
    """The same camera with its image resampled to ``width`` x ``height`` px (K scaled; pixel centres kept)."""
    sx, sy = width / camera.width, height / camera.height
    K = camera.K.copy()
    K[0, 0], K[0, 1], K[1, 1] = K[0, 0] * sx, K[0, 1] * sx, K[1, 1] * sy
    K[0, 2], K[1, 2] = (K[0, 2] + 0.5) * sx - 0.5, (K[1, 2] + 0.5) * sy - 0.5
    return Camera(camera.name, int(width), int(height), K, camera.R, camera.t, camera.dist, camera.model)


def px_per_mm(camera: Camera, point: np.ndarray) -> float:
    """Image scale of ``camera`` at the depth of ``point (3,)`` mm: focal length (px) over depth (mm)."""
    depth = float((camera.R @ np.asarray(point, dtype=np.float64) + camera.t)[2])
    return float(camera.K[0, 0]) / depth
