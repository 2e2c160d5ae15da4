"""Synthetic calibration data for the calib tests: a 3-camera rig, a 3-plane object, board poses."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from workbench.calib.observations import OBJECT, Observations
from workbench.rig.camera import Camera


def look_at(center, target=(0, 0, 0), up=(0, 1, 0)) -> tuple[np.ndarray, np.ndarray]:
    """cam_from_world R, t of a camera at ``center`` looking at ``target`` (OpenCV axes, y down)."""
    c = np.asarray(center, float)
    z = np.asarray(target, float) - c
    z /= np.linalg.norm(z)
    x = np.cross(z, -np.asarray(up, float))
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    R = np.stack([x, y, z])
    return R, -R @ c


def rig(model: str = "OPENCV", f: float = 1500.0, size=(1280, 960)) -> list[Camera]:
    """Three cameras ~1 m from the origin (left, centre, right), slightly different intrinsics."""
    w, h = size
    cams = []
    for i, (ang, fy_off, dist) in enumerate([(-30, 3, (-0.08, 0.05, 0.001, -0.0005)), (0, -2, (0.05, -0.02, 0, 0.0008)), (28, 1, (-0.12, 0.1, -0.0007, 0))]):
        a = np.radians(ang)
        R, t = look_at([1000 * np.sin(a), 80.0 * (i - 1), 1000 * np.cos(a)])
        K = np.array([[f + 10 * i, 0, w / 2 - 0.5 + 7 * (i - 1)], [0, f + 10 * i + fy_off, h / 2 - 0.5 - 5 * (i - 1)], [0, 0, 1]])
        cams.append(Camera(f"cam{i}", w, h, K, R, t, np.array(dist) if model == "OPENCV" else np.zeros(0), model))
    return cams


def object_points(square: float = 25.0, n: int = 8) -> np.ndarray:
    """(3 n^2, 3) corners on three mutually orthogonal planes forming a corner facing +z (world mm)."""
    g = (np.stack(np.meshgrid(np.arange(n), np.arange(n)), -1).reshape(-1, 2) + 1) * square
    off = -80.0
    a = np.column_stack([g[:, 0] + off, g[:, 1] + off, np.zeros(len(g)) + off])  # z = off plane (back)
    b = np.column_stack([np.zeros(len(g)) + off, g[:, 1] + off, g[:, 0] + off])  # x = off plane
    c = np.column_stack([g[:, 0] + off, np.zeros(len(g)) + off, g[:, 1] + off])  # y = off plane
    P = np.vstack([a, b, c])
    # rotate the corner so that all three planes face the cameras (+z)
    Rw = Rotation.from_euler("yx", [45, -35], degrees=True).as_matrix()
    return P @ Rw.T


def board_poses(n: int = 12, seed: int = 0) -> np.ndarray:
    """(n, 4, 4) world_from_board poses of a 9x7-square, 30 mm board near the origin, facing +z."""
    rng = np.random.default_rng(seed)
    out = np.zeros((n, 4, 4))
    for k in range(n):
        R = Rotation.from_euler("xyz", [180 + rng.uniform(-25, 25), rng.uniform(-25, 25), rng.uniform(-20, 20)], degrees=True).as_matrix()
        centre = rng.uniform([-250, -180, -150], [250, 180, 150])
        T = np.eye(4)
        T[:3, :3] = R
        T[:3, 3] = centre - R @ np.array([150.0, 120.0, 0.0])  # the board's centre at `centre`
        out[k] = T
    return out


def board_points(squares=(9, 7), square: float = 30.0) -> np.ndarray:
    """(N, 3) inner corners of a ChArUco board, board frame (mm), OpenCV's corner order."""
    sx, sy = squares
    i = np.arange((sx - 1) * (sy - 1))
    return np.column_stack([(i % (sx - 1) + 1) * square, (i // (sx - 1) + 1) * square, np.zeros(len(i))])


def observe(cams: list[Camera], boards: np.ndarray | None, noise: float = 0.0, seed: int = 1, with_object: bool = True) -> Observations:
    """Project the object and the boards into every camera (visible corners only) + Gaussian noise (px)."""
    rng = np.random.default_rng(seed)
    parts = []
    for ci, cam in enumerate(cams):
        if with_object:
            X = object_points()
            uv, z = cam.project(X)
            ok = (z > 0) & cam.in_image(uv)
            parts.append(Observations.of(ci, OBJECT, np.flatnonzero(ok), X[ok], uv[ok] + rng.normal(0, noise, (ok.sum(), 2))))
        if boards is not None:
            Xb = board_points()
            for k, T in enumerate(boards):
                uv, z = cam.project(Xb @ T[:3, :3].T + T[:3, 3])
                ok = (z > 0) & cam.in_image(uv)
                parts.append(Observations.of(ci, k, np.flatnonzero(ok), Xb[ok], uv[ok] + rng.normal(0, noise, (ok.sum(), 2))))
    return Observations.concat(parts)
