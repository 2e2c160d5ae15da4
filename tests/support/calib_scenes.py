"""Synthetic calibration data for the calib tests: a 3-camera rig, a 3-plane object, board poses."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from workbench.calib.observations import OBJECT, Observations
from workbench.core.camera import Camera
from workbench.render.views import look_at


def rig(model: str = "OPENCV", f: float = 1500.0, size=(1280, 960)) -> list[Camera]:
    """Three cameras ~1 m from the origin (left, centre, right), slightly different intrinsics."""
    w, h = size
    cams = []
    for i, (ang, fy_off, dist) in enumerate([(-30, 3, (-0.08, 0.05, 0.001, -0.0005)), (0, -2, (0.05, -0.02, 0, 0.0008)), (28, 1, (-0.12, 0.1, -0.0007, 0))]):
        a = np.radians(ang)
        R, t = look_at([1000 * np.sin(a), 80.0 * (i - 1), 1000 * np.cos(a)], np.zeros(3))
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


# ---------------------------------------------------------------------------- image rendering
def object_planes() -> list[dict]:
    """Three ChArUco planes (rig-file TargetPlane dicts): a 90-degree V opening to +z plus a floor."""
    c = np.sqrt(0.5)
    common = {"squares": [7, 5], "square_mm": 30.0, "marker_mm": 22.0}
    return [
        common | {"name": "left", "first_id": 0, "origin": [float(-210 * c), 100.0, float(-100 + 210 * c)], "x_axis": [float(c), 0.0, float(-c)], "y_axis": [0.0, -1.0, 0.0]},
        common | {"name": "right", "first_id": 17, "origin": [0.0, 100.0, -100.0], "x_axis": [float(c), 0.0, float(c)], "y_axis": [0.0, -1.0, 0.0]},
        common | {"name": "floor", "first_id": 34, "origin": [-105.0, -50.0, 10.0], "x_axis": [1.0, 0.0, 0.0], "y_axis": [0.0, 0.0, 1.0]},
    ]


_RAYS: dict = {}
_TEX: dict = {}


def render_planes(cam: Camera, planes: list[dict], dictionary: str = "DICT_5X5_1000", ss: int = 2, ppm: float = 6.0) -> np.ndarray:
    """(H, W) uint8 view of ChArUco planes by per-pixel ray casting (distortion included), supersampled."""
    import cv2

    from workbench.calib.targets import charuco_board

    key = (id(cam), ss)
    if key not in _RAYS:
        _RAYS.clear()
        uv = cam.pixel_grid(ss).astype(np.float64).reshape(-1, 1, 2)
        dist = np.zeros(5)
        dist[: cam.dist.size] = cam.dist
        crit = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 30, 1e-12)
        xn = cv2.undistortPoints(uv, cam.K, dist, R=np.eye(3), P=np.eye(3), criteria=crit).reshape(-1, 2)
        ray = np.column_stack([xn, np.ones(len(xn))]) @ cam.R
        _RAYS[key] = ray / np.linalg.norm(ray, axis=1, keepdims=True)
    rays = _RAYS[key]
    C = cam.center
    Ws = cam.width * ss
    best = np.full(len(rays), np.inf)
    out = np.full(len(rays), 128.0)
    for p in planes:
        sx, sy = p["squares"]
        W, H = sx * p["square_mm"], sy * p["square_mm"]
        tkey = (sx, sy, p["square_mm"], p["marker_mm"], dictionary, p["first_id"], ppm)
        if tkey not in _TEX:
            board = charuco_board((sx, sy), p["square_mm"], p["marker_mm"], dictionary, p["first_id"])
            _TEX[tkey] = board.generateImage((int(round(W * ppm)), int(round(H * ppm))), marginSize=0).astype(np.float32)
        tex = _TEX[tkey]
        o, x, y = (np.asarray(p[k], float) for k in ("origin", "x_axis", "y_axis"))
        # only the pixels near the plane's projection (bounding box of its outline + margin)
        t = np.linspace(0, 1, 9)[:, None]
        outline = np.vstack([o + t * W * x, o + W * x + t * H * y, o + H * y + t * W * x, o + t * H * y])
        uv, z = cam.project(outline)
        if not np.any(z > 0):
            continue
        lo = np.floor((np.nanmin(uv, axis=0) - 8 + 0.5) * ss).astype(int).clip(0, [Ws - 1, cam.height * ss - 1])
        hi = np.ceil((np.nanmax(uv, axis=0) + 8 + 0.5) * ss).astype(int).clip(0, [Ws - 1, cam.height * ss - 1])
        idx = (np.arange(lo[1], hi[1] + 1)[:, None] * Ws + np.arange(lo[0], hi[0] + 1)[None, :]).ravel()
        d = rays[idx]
        n = np.cross(x, y)
        with np.errstate(divide="ignore", invalid="ignore"):
            s_ = ((o - C) @ n) / (d @ n)
        hit = C + s_[:, None] * d
        a, b = (hit - o) @ x, (hit - o) @ y
        ok = (s_ > 0) & (s_ < best[idx]) & (a >= 0) & (a <= W) & (b >= 0) & (b <= H)
        n_ok = int(ok.sum())
        cols = 4096
        pad = (-n_ok) % cols
        mx = np.concatenate([a[ok] * ppm - 0.5, np.zeros(pad)]).astype(np.float32).reshape(-1, cols)
        my = np.concatenate([b[ok] * ppm - 0.5, np.zeros(pad)]).astype(np.float32).reshape(-1, cols)
        out[idx[ok]] = cv2.remap(tex, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE).reshape(-1)[:n_ok]
        best[idx[ok]] = s_[ok]
    img = out.reshape(cam.height, ss, cam.width, ss).mean(axis=(1, 3))
    return np.clip(np.round(img), 0, 255).astype(np.uint8)


def board_plane(T: np.ndarray, squares=(9, 7), square=30.0) -> dict:
    """The board in pose ``T`` (world_from_board) as a plane dict."""
    return {"name": "board", "squares": list(squares), "square_mm": square, "marker_mm": 22.0, "first_id": 0,
            "origin": T[:3, 3].tolist(), "x_axis": T[:3, 0].tolist(), "y_axis": T[:3, 1].tolist()}


def image_rig(model: str = "OPENCV", size=(640, 480), f: float = 700.0) -> list[Camera]:
    """Three cameras ~800 mm away, above the object (so that they see the floor plane)."""
    w, h = size
    out = []
    for i, (ang, dist) in enumerate([(-25, (-0.10, 0.06, 0.001, -0.0005)), (0, (0.05, -0.02, 0.0, 0.0008)), (25, (-0.08, 0.05, -0.0007, 0.0))]):
        a = np.radians(ang)
        R, t = look_at([700 * np.sin(a), 300.0, 700 * np.cos(a)], np.array([0.0, 0.0, -20.0]))
        K = np.array([[f + 8 * i, 0, w / 2 - 0.5 + 4 * (i - 1)], [0, f + 8 * i + 1, h / 2 - 0.5 - 3 * (i - 1)], [0, 0, 1]])
        out.append(Camera(f"cam{i}", w, h, K, R, t, np.array(dist) if model == "OPENCV" else np.zeros(0), model))
    return out


def image_board_poses(n: int = 5, seed: int = 0) -> np.ndarray:
    """(n, 4, 4) board poses facing the image_rig cameras (board +z pointing away from them)."""
    rng = np.random.default_rng(seed)
    out = np.zeros((n, 4, 4))
    for k in range(n):
        R = Rotation.from_euler("xyz", [180 - 20 + rng.uniform(-20, 20), rng.uniform(-25, 25), rng.uniform(-15, 15)], degrees=True).as_matrix()
        centre = rng.uniform([-80, -50, -40], [80, 50, 60])
        out[k] = np.eye(4)
        out[k, :3, :3] = R
        out[k, :3, 3] = centre - R @ np.array([135.0, 105.0, 0.0])
    return out


def write_image_rig(folder, model: str = "OPENCV", n_boards: int = 5, with_object: bool = True, ss: int = 2) -> list[Camera]:
    """Write a synthetic rig folder (rig.yaml, calib images, ground_truth/rig.yaml); returns the true cameras."""
    from pathlib import Path

    from workbench.io.images import write_png
    from workbench.rig.rigfile import camera_entry, write_rig

    folder = Path(folder)
    (folder / "calib").mkdir(parents=True, exist_ok=True)
    (folder / "ground_truth").mkdir(exist_ok=True)
    cams = image_rig(model)
    poses = image_board_poses(n_boards)
    obj_images, board_images = {}, {}
    for c in cams:
        if with_object:
            write_png(folder / f"calib/object_{c.name}.png", render_planes(c, object_planes(), ss=ss))
            obj_images[c.name] = f"calib/object_{c.name}.png"
        board_images[c.name] = []
        for k, T in enumerate(poses):
            write_png(folder / f"calib/board_{c.name}_{k:02d}.png", render_planes(c, [board_plane(T)], ss=ss))
            board_images[c.name].append(f"calib/board_{c.name}_{k:02d}.png")
    cal = {"board": {"type": "charuco", "dictionary": "DICT_5X5_1000", "squares": [9, 7], "square_mm": 30.0, "marker_mm": 22.0, "images": board_images}}
    if with_object:
        cal["object"] = {"dictionary": "DICT_5X5_1000", "planes": object_planes(), "images": obj_images}
    write_rig(folder / "rig.yaml", {"units": "mm", "cameras": [{"name": c.name, "width": c.width, "height": c.height, "model": c.model} for c in cams],
                                    "calibration": cal, "ground_truth": "ground_truth"})
    write_rig(folder / "ground_truth/rig.yaml", {"units": "mm", "cameras": [camera_entry(c) for c in cams]})
    return cams
