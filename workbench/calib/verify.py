"""Verification of a calibrated rig with pycolmap, and errors against ground-truth cameras.

The calibrated cameras and the target observations become a ``pycolmap.Reconstruction``
(:func:`calibration_model`, through the one conversion :mod:`workbench.core.colmap`):
one COLMAP camera per rig camera, one image per (camera, target view), one 3D
point per target corner (object corners at their world positions, board corners moved by their
refined board pose). pycolmap then projects every corner (``Image.project_point``) — an
implementation independent of ours — and gives each camera's mean and max reprojection error;
every camera pair's Sampson error comes from ``pycolmap.compute_squared_sampson_error`` with
the F of the two calibrated cameras on the undistorted common corners.
"""

from __future__ import annotations

from itertools import combinations

import numpy as np
import pycolmap
from scipy.spatial.transform import Rotation

from workbench.calib.epipolar import fundamental_from_cameras
from workbench.calib.observations import Observations
from workbench.core.camera import Camera
from workbench.core.colmap import ImageKeypoints, colmap_model
from workbench.core.similarity import umeyama


def world_points(obs: Observations, world_from_board: np.ndarray) -> np.ndarray:
    """(M, 3) world position of every observation's corner."""
    Xw = obs.X.copy()
    b = obs.frame >= 0
    if np.any(b):
        T = world_from_board[obs.frame[b]]
        Xw[b] = np.einsum("nij,nj->ni", T[:, :3, :3], obs.X[b]) + T[:, :3, 3]
    return Xw


def calibration_model(cams: list[Camera], obs: Observations, world_from_board: np.ndarray, names: dict[tuple[int, int], str]) -> pycolmap.Reconstruction:
    """A pycolmap Reconstruction of the calibrated rig and its target observations, with point errors.

    Parameters
    ----------
    cams : calibrated cameras.
    obs : observations (camera indices into ``cams``).
    world_from_board : (K, 4, 4) board poses.
    names : {(camera, frame): image name} (the calibration image's file name).
    """
    Xw = world_points(obs, world_from_board)
    key = (obs.frame.astype(np.int64) + 1) * (1 << 32) + obs.point
    _, first, inverse = np.unique(key, return_index=True, return_inverse=True)
    images = []
    for ci in range(len(cams)):
        for k in np.unique(obs.frame[obs.cam == ci]):
            sel = np.flatnonzero((obs.cam == ci) & (obs.frame == k))
            images.append(ImageKeypoints(ci, names.get((ci, int(k)), f"{cams[ci].name}_{int(k)}"), obs.uv[sel], inverse[sel]))
    rec, _ = colmap_model(cams, images, Xw[first])
    rec.update_point_3d_errors()
    return rec


def reprojection_errors(rec: pycolmap.Reconstruction, cams: list[Camera]) -> dict[str, dict[str, float]]:
    """{camera name: {"mean", "max", "rms", "n"}} reprojection errors (px) computed by pycolmap."""
    errs: dict[int, list[float]] = {i + 1: [] for i in range(len(cams))}
    for image_id in sorted(rec.images):
        img = rec.images[image_id]
        for p in img.points2D:
            if not p.has_point3D():
                continue
            uv = img.project_point(rec.points3D[p.point3D_id].xyz)
            errs[img.camera_id].append(float(np.linalg.norm(np.asarray(uv).reshape(2) - np.asarray(p.xy).reshape(2))) if uv is not None else float("inf"))
    out = {}
    for i, cam in enumerate(cams):
        e = np.asarray(errs[i + 1])
        out[cam.name] = {"mean": float(e.mean()), "max": float(e.max()), "rms": float(np.sqrt(np.mean(e**2))), "n": int(e.size)} if e.size else {"mean": None, "max": None, "rms": None, "n": 0}
    return out


def sampson_errors(cams: list[Camera], obs: Observations) -> dict[str, dict[str, float]]:
    """{"a-b": {"mean", "max", "n"}} Sampson distance (px) of every camera pair's common corners."""
    out = {}
    for i, j in combinations(range(len(cams)), 2):
        uv1, uv2, _, _ = obs.common(i, j)
        if len(uv1) == 0:
            continue
        a, b = cams[i], cams[j]
        F = fundamental_from_cameras(a.K, a.R, a.t, b.K, b.R, b.t)
        d = np.sqrt(np.asarray(pycolmap.compute_squared_sampson_error(a.undistort_pixels(uv1), b.undistort_pixels(uv2), F)))
        out[f"{a.name}-{b.name}"] = {"mean": float(d.mean()), "max": float(d.max()), "n": int(d.size)}
    return out


def rigid_alignment(est: list[Camera], ref: list[Camera]) -> np.ndarray:
    """(4, 4) rigid transform ref_world_from_est_world best aligning the cameras (centres + 100 mm along each axis)."""
    P = np.vstack([np.vstack([c.center, c.center + 100 * c.R]) for c in est])
    Q = np.vstack([np.vstack([c.center, c.center + 100 * c.R]) for c in ref])
    S = umeyama(P, Q, with_scale=False)
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = S.R, S.t
    return T


def transform_cameras(cams: list[Camera], new_from_old: np.ndarray) -> list[Camera]:
    """Cameras re-expressed in a new world frame (``X_new = T X_old``)."""
    Ti = np.linalg.inv(new_from_old)
    out = []
    for c in cams:
        M = c.cam_from_world @ Ti
        out.append(Camera(c.name, c.width, c.height, c.K, M[:3, :3], M[:3, 3], c.dist, c.model))
    return out


def errors_vs_truth(est: Camera, gt: Camera) -> dict[str, float]:
    """Per-camera errors: focal (% of the true mean focal), principal point (px), rotation (deg), centre (mm)."""
    f_est, f_gt = est.K[[0, 1], [0, 1]], gt.K[[0, 1], [0, 1]]
    return {
        "focal_err_pct": float(100 * np.max(np.abs(f_est - f_gt)) / f_gt.mean()),
        "pp_err_px": float(np.linalg.norm(est.K[:2, 2] - gt.K[:2, 2])),
        "rot_err_deg": float(np.degrees(np.linalg.norm(Rotation.from_matrix(est.R @ gt.R.T).as_rotvec()))),
        "center_err_mm": float(np.linalg.norm(est.center - gt.center)),
    }
