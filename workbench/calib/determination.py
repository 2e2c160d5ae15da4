"""How well the calibration determines each camera: standard deviations of its intrinsics and pose.

Rule (first-order propagation of the corner noise through the joint adjustment,
:mod:`workbench.calib.refine`): at the adjustment's optimum, with ``J`` the (weighted) Jacobian
of the reprojection residuals with respect to all free unknowns (every camera's fx, fy, cx,
cy, its free distortion terms and pose, every free board pose) and ``r`` the weighted residuals,
the unknowns' covariance is

    C = s^2 (J^T J)^-1,   s^2 = sum r^2 / (2M - F)

(M observations, F free unknowns; :func:`workbench.calib.refine.parameter_covariance`), and a
camera's standard deviations are read from its block of ``C``:

- ``fx, fy, cx, cy`` (px): ``sqrt(C_ii)``;
- ``rot_deg``: the root mean square angle of the camera's rotation error. The rotation
  vector's perturbation ``dw`` turns the rotation by the small angle vector ``e = J_l(w) dw``
  (``J_l`` the left Jacobian of SO(3)), so ``sigma = sqrt(trace(J_l C_ww J_l^T))``;
- ``center_mm``: the root mean square distance of the camera centre ``c = -R^T t`` from its
  estimate: ``dc = -R^T [t]x e - R^T dt``, ``sigma = sqrt(trace(G C_(w,t) G^T))``.

Assumptions: the corner noise is zero-mean Gaussian, independent between corners, with the
per-view standard deviations the weights model (known up to the one common factor ``s^2``
estimates); the model is right (the residuals are noise, not lens or target error); the
problem is linear enough over one standard deviation (true for sub-pixel corners); the
covariance is that of the adjustment's own distortion terms (the terms
``distortion: auto`` chose are taken as known to be the right ones). The pose is relative to
the world frame the adjustment fixes (the calibration object; without one, the first board
pose). An unknown the data leave entirely undetermined makes ``J^T J`` singular; the
pseudo-inverse then gives that direction no variance, so a rig must first pass the
detection's checks (corners seen, the object not flat in a view, enough board views).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from workbench.calib.observations import Observations
from workbench.calib.refine import CAM_BLOCK, left_jacobian, parameter_covariance
from workbench.core.camera import Camera

SIGMA_KEYS = ("fx", "fy", "cx", "cy", "rot_deg", "center_mm")
"""The standard deviations of one camera, in this order (px, px, px, px, deg, mm)."""


@dataclass(frozen=True)
class Adjusted:
    """A solved adjustment, the input of :func:`camera_sigmas`.

    Attributes
    ----------
    cameras : the adjusted cameras.
    world_from_board : (K, 4, 4) the adjusted board poses.
    obs : the M observations adjusted.
    residuals : (M, 2) unweighted reprojection residuals at the solution, px.
    distortion_terms : per camera, the indices of (k1, k2, p1, p2) the adjustment freed.
    weights : (M,) the adjustment's observation weights (None = unweighted).
    """

    cameras: list[Camera]
    world_from_board: np.ndarray
    obs: Observations
    residuals: np.ndarray
    distortion_terms: list[tuple[int, ...]]
    weights: np.ndarray | None = None


def camera_sigmas(a: Adjusted) -> dict[str, dict[str, float]]:
    """{camera name: {key of :data:`SIGMA_KEYS`: standard deviation}} of every observed camera.

    The rule, its formula and its assumptions: the module docstring.
    """
    x, col, C = parameter_covariance(a.cameras, a.world_from_board, a.obs, a.residuals, a.distortion_terms, a.weights)
    used = set(np.unique(a.obs.cam).tolist())
    out: dict[str, dict[str, float]] = {}
    for i, cam in enumerate(a.cameras):
        if i not in used:
            continue
        b = i * CAM_BLOCK
        k = col[b + np.r_[0:4, 8:14]]  # fx fy cx cy, rx ry rz, tx ty tz
        Ck = C[np.ix_(k, k)]
        sig = dict(zip(SIGMA_KEYS[:4], np.sqrt(np.maximum(np.diag(Ck)[:4], 0.0)).tolist()))
        w, t = x[b + 8 : b + 11], x[b + 11 : b + 14]
        Jl = left_jacobian(w[None])[0]
        R = Rotation.from_rotvec(w).as_matrix()
        Ce = Jl @ Ck[4:7, 4:7] @ Jl.T
        sig["rot_deg"] = float(np.degrees(np.sqrt(max(np.trace(Ce), 0.0))))
        G = np.hstack([-R.T @ _cross(t) @ Jl, -R.T])
        sig["center_mm"] = float(np.sqrt(max(np.trace(G @ Ck[4:10, 4:10] @ G.T), 0.0)))
        out[cam.name] = {key: float(sig[key]) for key in SIGMA_KEYS}
    return out


def principal_point_sigma(sig: dict[str, float]) -> float:
    """Root mean square distance (px) of the principal point from its estimate: ``hypot(sigma_cx, sigma_cy)``
    (the sigma of the ``pp_err_px`` the stage measures against ground truth)."""
    return float(np.hypot(sig["cx"], sig["cy"]))


def _cross(v: np.ndarray) -> np.ndarray:
    """(3,) -> (3, 3) cross-product matrix ``[v]x``."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
