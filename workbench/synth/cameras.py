"""The synthetic rig's cameras: a fan around the head at about 1 m, with small lens distortion.

Choices: ``n`` capture cameras spread evenly in yaw over ``[-yaw_span, +yaw_span]`` (default
+-30 degrees; three cameras are named ``right`` (-x, the subject's right), ``center``, ``left``
(+x)), each jittered by a degree or two in yaw, pitch and roll and +-3 % in distance so no two
are alike; one held-out camera between centre and left, 15 degrees above the others. Focal
length ``focal_fraction * image_size`` px (default 2.9: at 1 m a 1024 px image spans about
35 cm, a head fills most of it). Principal point within +-1 % of the centre; OPENCV distortion
k1 in [-0.08, -0.02], k2 in [-0.02, 0.06], |p1|, |p2| < 5e-4 (a few px at the corners).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.core.camera import Camera
from workbench.render.views import look_at


def camera_names(n: int) -> list[str]:
    """Names of ``n`` capture cameras, ordered from the subject's right (-x) to left (+x)."""
    return ["right", "center", "left"] if n == 3 else [f"cam{k}" for k in range(n)]


def rig_cameras(
    n: int,
    target: np.ndarray,
    rng: np.random.Generator,
    *,
    image_size: int = 1024,
    distance_mm: float = 1000.0,
    yaw_span_deg: float = 30.0,
    focal_fraction: float = 2.9,
) -> tuple[list[Camera], Camera]:
    """The capture cameras and the held-out camera, all looking at ``target`` (mm).

    Returns
    -------
    cameras : ``n`` :class:`Camera` (OPENCV), held-out : one more :class:`Camera` named ``heldout``.
    """
    if n < 1:
        raise ValueError(f"need at least one camera, got {n}")
    yaws = np.linspace(-yaw_span_deg, yaw_span_deg, n) if n > 1 else np.zeros(1)
    names = camera_names(n)
    lens = _Lens(image_size, distance_mm, focal_fraction)
    cams = [
        _camera(name, (yaw + rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-1.5, 1.5)), target, rng, lens)
        for name, yaw in zip(names, yaws)
    ]
    held = _camera("heldout", (0.5 * yaw_span_deg, 15.0, 0.0), target, rng, lens)
    return cams, held


@dataclass(frozen=True)
class _Lens:
    """The nominal camera every rig camera jitters: square image (px), distance (mm), focal / image size."""

    size: int
    distance: float
    focal_fraction: float


def _camera(name: str, angles_deg: tuple[float, float, float], target: np.ndarray, rng: np.random.Generator, lens: _Lens) -> Camera:
    """A jittered OPENCV camera looking at ``target`` from (yaw, pitch, roll) ``angles_deg``.

    The draws from ``rng``, in this order: distance factor, focal factor, principal point
    (x, y), distortion (k1, k2, p1, p2) (the order fixes the sample rig's cameras).
    """
    yaw, pitch, roll = angles_deg
    size, distance, focal_fraction = lens.size, lens.distance, lens.focal_fraction
    a, b = np.radians(yaw), np.radians(pitch)
    d = distance * rng.uniform(0.97, 1.03)
    C = np.asarray(target, float) + d * np.array([np.sin(a) * np.cos(b), np.sin(b), np.cos(a) * np.cos(b)])
    R, t = look_at(C, target, roll_deg=roll)
    f = focal_fraction * size * rng.uniform(0.98, 1.02)
    c0 = (size - 1) / 2.0
    K = np.array([[f, 0, c0 + rng.uniform(-0.01, 0.01) * size], [0, f, c0 + rng.uniform(-0.01, 0.01) * size], [0, 0, 1.0]])
    dist = np.array([rng.uniform(-0.08, -0.02), rng.uniform(-0.02, 0.06), rng.uniform(-5e-4, 5e-4), rng.uniform(-5e-4, 5e-4)])
    return Camera(name, size, size, K, R, t, dist, "OPENCV")
