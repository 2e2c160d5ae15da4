"""Zhang's planar-board calibration through OpenCV: per-camera intrinsics and pairwise stereo.

``cv2.calibrateCamera`` on all board views of one camera gives K, distortion and the board's
pose in every view; ``cv2.stereoCalibrate`` (intrinsics fixed) gives one camera pair's
relative pose. The latter is only used as the *OpenCV-alone* reference route (the benchmark's
peer): the workbench's own extrinsics come from :mod:`workbench.calib.poses` and the joint
bundle adjustment. Flags: OPENCV cameras estimate (k1, k2, p1, p2) with k3 fixed at 0 (the
Camera model has no k3); PINHOLE cameras fix all distortion at 0.
"""

from __future__ import annotations

import cv2
import numpy as np

from workbench.calib.observations import Observations
from workbench.core.camera import Camera

_CRIT = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 100, 1e-12)


def _flags(model: str) -> int:
    f = cv2.CALIB_FIX_K3
    if model == "PINHOLE":
        f |= cv2.CALIB_FIX_K1 | cv2.CALIB_FIX_K2 | cv2.CALIB_ZERO_TANGENT_DIST
    return f


def calibrate_camera(template: Camera, obs: Observations, cam: int) -> tuple[Camera, dict[int, np.ndarray], float]:
    """Intrinsics of one camera from its board views (``cv2.calibrateCamera``).

    Parameters
    ----------
    template : the camera's name, size and model (its K, R, t are ignored).
    obs : observations; the board frames (>= 0) of camera ``cam`` are used.

    Returns
    -------
    camera : K and dist filled in, R = I, t = 0 (no pose yet).
    cam_from_board : {frame: (4, 4)} the board pose in every view.
    rms : OpenCV's RMS reprojection error, px.
    """
    mine = obs.select((obs.cam == cam) & (obs.frame >= 0))
    frames = [int(k) for k in mine.frames]
    objp = [mine.X[mine.frame == k].astype(np.float32) for k in frames]
    imgp = [mine.uv[mine.frame == k].astype(np.float32) for k in frames]
    rms, K, d, rv, tv = cv2.calibrateCamera(objp, imgp, (template.width, template.height), None, None, flags=_flags(template.model), criteria=_CRIT)
    dist = d.reshape(-1)[:4] if template.model == "OPENCV" else np.zeros(0)
    K = np.array(K, dtype=np.float64)
    K[0, 1] = 0.0
    c = Camera(template.name, template.width, template.height, K, np.eye(3), np.zeros(3), dist, template.model)
    return c, {k: _T(r, t) for k, r, t in zip(frames, rv, tv)}, float(rms)


def stereo_calibrate(c1: Camera, c2: Camera, obs: Observations, i1: int, i2: int) -> tuple[np.ndarray, np.ndarray, float]:
    """Relative pose of camera 2 from camera 1 (``cv2.stereoCalibrate``, intrinsics fixed).

    Uses the board corners both cameras saw in the same board pose.

    Returns
    -------
    R (3, 3), t (3,) mm with ``X2 = R X1 + t``; OpenCV's stereo RMS, px.
    """
    objp, p1, p2 = [], [], []
    for k in np.intersect1d(obs.frame[(obs.cam == i1) & (obs.frame >= 0)], obs.frame[(obs.cam == i2) & (obs.frame >= 0)]):
        a, b = obs.view(i1, k), obs.view(i2, k)
        common, ia, ib = np.intersect1d(a.point, b.point, return_indices=True)
        if len(common) < 6:
            continue
        objp.append(a.X[ia].astype(np.float32))
        p1.append(a.uv[ia].astype(np.float32))
        p2.append(b.uv[ib].astype(np.float32))
    d1 = _cvdist(c1)
    d2 = _cvdist(c2)
    rms, _, _, _, _, R, T, _, _ = cv2.stereoCalibrate(objp, p1, p2, c1.K, d1, c2.K, d2, (c1.width, c1.height), flags=cv2.CALIB_FIX_INTRINSIC, criteria=_CRIT)
    return np.asarray(R, dtype=np.float64), np.asarray(T, dtype=np.float64).reshape(3), float(rms)


def _cvdist(c: Camera) -> np.ndarray:
    d = np.zeros(5)
    d[: c.dist.size] = c.dist
    return d


def _T(rvec, tvec) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = cv2.Rodrigues(np.asarray(rvec, dtype=np.float64))[0]
    T[:3, 3] = np.asarray(tvec, dtype=np.float64).reshape(3)
    return T
