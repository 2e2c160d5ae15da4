"""Initial poses: every camera and board pose in one world frame, from the targets or epipolar geometry.

World frame (the paper leaves it open): the 3D calibration object defines the world when the
rig has one (its planes' origins and axes are given in world mm in the rig file); a rig with
only a planar board uses the board's frame in its first usable pose (the lowest board index
seen by some camera), i.e. world = board 0, +z into the board.

Two extrinsic routes:

- ``from_target``: each camera's pose from the target by PnP (``cv2.solvePnP``) with its
  intrinsics, chained through the board poses (camera -> board -> camera ...) from the anchor.
- ``epipolar`` (the paper's): the reference camera (the first) is placed from the target; every
  other camera j gets (R, t) relative to an already placed camera i from the normalized 8-point
  F of their common corners (Eq.: E = K_j^T F K_i, cheirality), with the metric scale from the
  known distances between the target's corners (:func:`workbench.calib.epipolar.metric_scale`).
  The pairs form a maximum spanning tree over the shared-corner counts rooted at the reference
  (:func:`epipolar_tree`), so a camera that shares no view with the reference is chained
  through one that does.
"""

from __future__ import annotations

from collections import deque

import cv2
import numpy as np

from workbench.calib.epipolar import essential_from_fundamental, fundamental_8point, metric_scale, pose_from_essential, triangulate_pair
from workbench.calib.observations import OBJECT, Observations
from workbench.core.camera import Camera
from workbench.core.errors import FieldError


def solve_pnp(cam: Camera, X: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """(4, 4) frame -> camera transform from corners X (N, 3) in the frame and pixels uv (N, 2)."""
    d = np.zeros(5)
    d[: cam.dist.size] = cam.dist
    ok, rv, tv = cv2.solvePnP(X.astype(np.float64), uv.astype(np.float64), cam.K, d, flags=cv2.SOLVEPNP_ITERATIVE if len(X) >= 6 else cv2.SOLVEPNP_EPNP)
    if not ok:
        raise ValueError("solvePnP failed")
    T = np.eye(4)
    T[:3, :3] = cv2.Rodrigues(rv)[0]
    T[:3, 3] = tv.reshape(3)
    return T


def view_poses(cams: list[Camera], obs: Observations, min_points: int = 6) -> dict[tuple[int, int], np.ndarray]:
    """{(camera, frame): (4, 4) cam_from_frame} for every view with >= ``min_points`` corners (PnP)."""
    out = {}
    for ci, cam in enumerate(cams):
        for k in obs.frames:
            v = obs.view(ci, int(k))
            if len(v) >= min_points:
                out[(ci, int(k))] = solve_pnp(cam, v.X, v.uv)
    return out


def anchor_frame(obs: Observations) -> int:
    """The frame that defines the world: the object if observed, else the lowest board index."""
    fr = obs.frames
    return OBJECT if OBJECT in fr else int(fr.min())


def chain_poses(cams: list[Camera], cam_from_frame: dict[tuple[int, int], np.ndarray], anchor: int, n_boards: int) -> tuple[list[Camera], np.ndarray]:
    """Place every camera and board pose in the anchor's frame by breadth-first chaining.

    Parameters
    ----------
    cams : cameras with intrinsics.
    cam_from_frame : {(camera, frame): (4, 4)} view poses (:func:`view_poses`).
    anchor : the frame that is the world (:func:`anchor_frame`).
    n_boards : number of board poses (frames 0 .. n_boards-1).

    Returns
    -------
    cameras with R, t set; world_from_board (n_boards, 4, 4) (identity where never seen).

    Raises
    ------
    FieldError : a camera not connected to the anchor by shared target views.
    """
    world_from = {anchor: np.eye(4)}
    cam_T: dict[int, np.ndarray] = {}
    queue = deque([("f", anchor)])
    while queue:
        kind, k = queue.popleft()
        if kind == "f":
            for (c, f), T in sorted(cam_from_frame.items()):
                if f == k and c not in cam_T:
                    cam_T[c] = T @ np.linalg.inv(world_from[k])
                    queue.append(("c", c))
        else:
            for (c, f), T in sorted(cam_from_frame.items()):
                if c == k and f not in world_from:
                    world_from[f] = np.linalg.inv(cam_T[c]) @ T
                    queue.append(("f", f))
    out = []
    for ci, cam in enumerate(cams):
        if ci not in cam_T:
            raise FieldError("calibration", f"camera {cam.name!r} shares no target view with the others; it cannot be placed in the world frame")
        T = cam_T[ci]
        out.append(Camera(cam.name, cam.width, cam.height, cam.K, T[:3, :3], T[:3, 3], cam.dist, cam.model))
    boards = np.stack([world_from.get(k, np.eye(4)) for k in range(n_boards)]) if n_boards else np.zeros((0, 4, 4))
    return out, boards


def relative_pose_epipolar(c1: Camera, c2: Camera, obs: Observations, i1: int, i2: int) -> tuple[np.ndarray, np.ndarray, dict]:
    """Camera 2 from camera 1 by the paper's route: 8-point F, E = K2^T F K1, cheirality, metric scale.

    Returns
    -------
    R (3, 3), t (3,) mm with ``X2 = R X1 + t``; info {"n": correspondences, "scale": mm per unit}.
    """
    uv1, uv2, X, frame = obs.common(i1, i2)
    where = f"cameras {c1.name!r} and {c2.name!r}"
    if len(uv1) < 8:
        raise FieldError("calibration", f"{where} share {len(uv1)} target corners; the 8-point algorithm needs at least 8")
    p1, p2 = c1.undistort_pixels(uv1), c2.undistort_pixels(uv2)
    F = fundamental_8point(p1, p2)
    E = essential_from_fundamental(F, c1.K, c2.K)
    xn1, xn2 = c1.pixels_to_normalized(p1), c2.pixels_to_normalized(p2)
    R, t, _ = pose_from_essential(E, xn1, xn2)
    Xr = triangulate_pair(R, t, xn1, xn2)
    s = metric_scale(Xr, X, frame)
    return R, s * t, {"n": int(len(uv1)), "scale": float(s)}


def epipolar_tree(obs: Observations, names: list[str], min_shared: int = 8) -> list[tuple[int, int]]:
    """Camera pairs to chain the epipolar poses along: a maximum spanning tree rooted at camera 0.

    Parameters
    ----------
    obs : observations; a pair's weight is its number of common corners (:meth:`Observations.common`).
    names : the cameras' names (their number is the number of cameras; named in the error).
    min_shared : fewest common corners of a usable pair (the 8-point algorithm's minimum).

    Returns
    -------
    (parent, child) pairs in the order they are placed (Prim's algorithm from camera 0: every
    step adds the unplaced camera sharing the most corners with a placed one; ties -> lowest indices).

    Raises
    ------
    FieldError : a camera that shares >= ``min_shared`` corners with no placed camera.
    """
    n_cams = len(names)
    shared = np.zeros((n_cams, n_cams), dtype=int)
    for i in range(n_cams):
        for j in range(i + 1, n_cams):
            shared[i, j] = shared[j, i] = len(obs.common(i, j)[0])
    placed, edges = [0], []
    while len(placed) < n_cams:
        rest = [j for j in range(n_cams) if j not in placed]
        w, i, j = max((shared[i, j], -i, -j) for i in placed for j in rest)
        i, j = -i, -j
        if w < min_shared:
            raise FieldError("calibration", f"camera {names[rest[0]]!r} shares fewer than {min_shared} target corners with every placed camera; the epipolar route cannot place it")
        edges.append((i, j))
        placed.append(j)
    return edges


def epipolar_rig(cams: list[Camera], obs: Observations, reference: Camera) -> list[Camera]:
    """All cameras from the reference camera 0 (already posed) by :func:`relative_pose_epipolar`.

    Every other camera is placed from the camera it shares the most corners with along
    :func:`epipolar_tree` (a camera that never sees a board pose with camera 0 is chained
    through one that does), composing the relative poses.
    """
    out: list[Camera | None] = [reference] + [None] * (len(cams) - 1)
    for i, j in epipolar_tree(obs, [c.name for c in cams]):
        p = out[i]
        R, t, _ = relative_pose_epipolar(p, cams[j], obs, i, j)
        c = cams[j]
        out[j] = Camera(c.name, c.width, c.height, c.K, R @ p.R, R @ p.t + t, c.dist, c.model)
    return out


def board_poses_from_cameras(cams: list[Camera], obs: Observations, n_boards: int) -> np.ndarray:
    """(n_boards, 4, 4) world_from_board: each board pose by PnP in the first camera that sees it well."""
    out = np.tile(np.eye(4), (n_boards, 1, 1))
    for k in range(n_boards):
        best = max(range(len(cams)), key=lambda c: len(obs.view(c, k)))
        v = obs.view(best, k)
        if len(v) >= 4:
            out[k] = np.linalg.inv(cams[best].cam_from_world) @ solve_pnp(cams[best], v.X, v.uv)
    return out
