"""Joint bundle adjustment of all cameras over all target observations (Levenberg-Marquardt).

Unknowns: per camera fx, fy, cx, cy, distortion (k1, k2, p1, p2; OPENCV cameras only) and the
pose cam_from_world (rotation vector, translation mm); per board pose world_from_board
(rotation vector, translation mm). The calibration object's points are fixed in world
coordinates, so the object fixes the gauge (the world frame); without object observations
the first board pose is held fixed and defines the world.

Choices: residuals are pixel reprojection errors, optionally weighted per observation by
1 / its noise standard deviation (the per-view noise model of :mod:`workbench.calib.weights`),
least squares with no robust loss (the targets' corners are detected by their markers, not
matched, so there are no outliers to down-weight); the Jacobian is analytic (rotation vectors through the SO(3) left Jacobian) and
sparse (each residual depends on one camera block and one board block); for rigs of a few
cameras (<= 1500 unknowns) Levenberg-Marquardt runs on the normal equations ``J^T J`` formed
from the sparse Jacobian (:func:`workbench.core.lm.levenberg_marquardt` with :data:`SCHEDULE`; MINPACK's dense QR costs O(m n^2) per
iteration, where the normal equations cost O(nnz(J) n + n^3)); larger problems use
scipy's ``trf`` with LSMR on the sparse Jacobian. Zero skew; intrinsics, distortion and camera
poses can each be frozen.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import least_squares
from scipy.sparse import csr_matrix
from scipy.spatial.transform import Rotation

from workbench.calib.observations import OBJECT, Observations
from workbench.core.camera import Camera
from workbench.core.lm import Schedule, jacobi_scaled_step, levenberg_marquardt

CAM_BLOCK = 14  # fx fy cx cy k1 k2 p1 p2 rx ry rz tx ty tz
FRAME_BLOCK = 6  # rx ry rz tx ty tz
LAMBDA0 = 1e-7
"""Initial damping of the dense adjustment (Jacobi-scaled unknowns: unit diagonal). The
principal point, rotation and tangential terms of a narrow-angle camera make directions whose
scaled curvature is ~1e-6 .. 1e-8; a large start (1e-3) throttles them for several iterations
even from the optimum; a start too small for a far initial guess only costs rejected steps (one
residual evaluation each, x4 per rejection)."""
DENSE_MAX = 1500
"""Most unknowns solved by the dense normal equations; more go to sparse trf + LSMR."""


@dataclass(frozen=True)
class AdjustResult:
    """Result of :func:`bundle_adjust`.

    Attributes
    ----------
    cameras : refined cameras (same order).
    world_from_board : (K, 4, 4) refined board poses (index = frame).
    rms_before, rms_after : reprojection RMS over all observations, px.
    residuals : (M, 2) final reprojection residuals (projected - observed), px.
    weights : (M,) the observations' weights (None = unweighted).
    free : the unknowns the adjustment freed.
    """

    cameras: list[Camera]
    world_from_board: np.ndarray
    rms_before: float
    rms_after: float
    residuals: np.ndarray
    weights: np.ndarray | None = None
    free: Freedom | None = None


def project_observations(cameras: list[Camera], world_from_board: np.ndarray, obs: Observations) -> np.ndarray:
    """(M, 2) pixels of every observation's corner projected by its camera."""
    x = _pack(cameras, world_from_board)
    return _project(x, cameras, len(world_from_board), obs)


@dataclass(frozen=True)
class Freedom:
    """Which unknowns :func:`bundle_adjust` frees.

    Attributes
    ----------
    intrinsics : free fx, fy, cx, cy (and distortion when ``distortion``).
    distortion : free the distortion terms ``distortion_terms`` of OPENCV cameras.
    poses : free the camera poses (False + intrinsics False: only the board poses move).
    distortion_terms : which of (k1, k2, p1, p2) are free (indices), for every camera, or a list
        with one such tuple per camera; the others keep their value.
    """

    intrinsics: bool = True
    distortion: bool = True
    poses: bool = True
    distortion_terms: tuple[int, ...] | list[tuple[int, ...]] = (0, 1, 2, 3)


def bundle_adjust(
    cameras: list[Camera],
    world_from_board: np.ndarray,
    obs: Observations,
    free: Freedom = Freedom(),
    weights: np.ndarray | None = None,
    max_nfev: int = 200,
    tol: float = 1e-10,
) -> AdjustResult:
    """Minimise the reprojection error of all observations over cameras and board poses.

    Parameters
    ----------
    cameras : initial cameras (K, dist, R, t); the model decides whether distortion is free.
    world_from_board : (K, 4, 4) initial board poses (K may be 0).
    obs : the observations (camera indices into ``cameras``).
    free : the unknowns to refine (:class:`Freedom`).
    weights : (M,) optional weight of every observation (1 / its noise standard deviation, any
        common scale): the weighted least squares of ``weights * (projected - observed)``; the
        returned residuals and RMS are unweighted (px).
    max_nfev : most Jacobian evaluations.
    tol : stop when the relative decrease of the cost (or the step) falls below it.

    Returns
    -------
    :class:`AdjustResult`.
    """
    nb = len(world_from_board)
    w = np.ones(len(obs)) if weights is None else np.asarray(weights, dtype=np.float64)
    w2 = np.repeat(w, 2)
    x0 = _pack(cameras, world_from_board)
    idx = np.flatnonzero(_free_mask(cameras, nb, obs, free))

    dense = idx.size <= DENSE_MAX
    col_of = -np.ones(x0.size, dtype=int)
    col_of[idx] = np.arange(idx.size)

    def fun(xf: np.ndarray) -> np.ndarray:
        x = x0.copy()
        x[idx] = xf
        return w2 * (_project(x, cameras, nb, obs) - obs.uv).ravel()

    def jac(xf: np.ndarray):
        x = x0.copy()
        x[idx] = xf
        return _row_scaled(_jacobian(x, cameras, nb, obs, col_of, idx.size), w2)

    r0 = fun(x0[idx]) / w2
    rms0 = float(np.sqrt(np.mean(r0.reshape(-1, 2) ** 2 @ np.ones(2)))) if len(obs) else 0.0
    if idx.size == 0 or len(obs) == 0:
        return AdjustResult(list(cameras), np.array(world_from_board), rms0, rms0, r0.reshape(-1, 2), weights, free)
    if dense:
        schedule = replace(SCHEDULE, cost_rtol=tol, step_rtol=tol, step_atol=tol, max_iter=max_nfev, count_linearizations=True)
        sol = levenberg_marquardt(_Adjustment(fun, jac), x0[idx][None], schedule)
        xf, rf = sol.x[0], sol.aux[0][0]
    else:
        sol = least_squares(fun, x0[idx], jac=jac, method="trf", x_scale="jac", tr_solver="lsmr", max_nfev=max_nfev, xtol=tol, ftol=tol, gtol=tol)
        xf, rf = sol.x, sol.fun
    x = x0.copy()
    x[idx] = xf
    cams, boards = _unpack(x, cameras, nb)
    r = (rf / w2).reshape(-1, 2)
    return AdjustResult(cams, boards, rms0, float(np.sqrt(np.mean(np.sum(r**2, axis=1)))), r, weights, free)


SCHEDULE = Schedule(lam0=LAMBDA0, up=4.0, down=10.0, lam_min=1e-12, lam_max=1e16)
"""Damping schedule of the dense adjustment (Jacobi-scaled unknowns): start at :data:`LAMBDA0`,
x4 after a rejected step, /10 after an accepted one; :func:`bundle_adjust` adds its tolerances."""


class _Adjustment:
    """The adjustment's least-squares problem for :func:`workbench.core.lm.levenberg_marquardt`
    (one problem; ``J^T J`` formed from the sparse Jacobian)."""

    def __init__(self, fun, jac):
        self.fun, self.jac = fun, jac

    def evaluate(self, x, idx):
        r = self.fun(x[0])
        return np.array([float(r @ r)]), (r[None],)

    def linearize(self, x, idx, aux):
        J = self.jac(x[0])
        return (J.T @ J).toarray()[None], (J.T @ aux[0][0])[None]

    damped_step = staticmethod(jacobi_scaled_step)


def _free_mask(cameras, nb, obs, freedom: Freedom) -> np.ndarray:
    """(n_params,) bool: the unknowns :func:`bundle_adjust` frees (see :class:`Freedom`)."""
    refine_intrinsics, refine_distortion, refine_poses = freedom.intrinsics, freedom.distortion, freedom.poses
    terms = freedom.distortion_terms
    per_cam = terms if isinstance(terms, list) else [terms] * len(cameras)
    free = np.zeros(len(cameras) * CAM_BLOCK + nb * FRAME_BLOCK, dtype=bool)
    used_cams = set(np.unique(obs.cam).tolist())
    for i, cam in enumerate(cameras):
        if i not in used_cams:
            continue
        b = i * CAM_BLOCK
        free[b + 8 : b + 14] = refine_poses
        if refine_intrinsics:
            free[b : b + 4] = True
            if cam.model == "OPENCV" and refine_distortion:
                free[[b + 4 + j for j in per_cam[i]]] = True
    used_frames = set(np.unique(obs.frame).tolist())
    gauge_free = OBJECT in used_frames or not refine_poses  # else board 0 must fix the world
    fixed_board = None if gauge_free else (min(used_frames) if used_frames else None)
    for k in range(nb):
        if k in used_frames and k != fixed_board:
            b = len(cameras) * CAM_BLOCK + k * FRAME_BLOCK
            free[b : b + FRAME_BLOCK] = True
    return free


def parameter_covariance(cameras: list[Camera], world_from_board: np.ndarray, obs: Observations, residuals: np.ndarray,
                         distortion_terms: tuple[int, ...] | list[tuple[int, ...]] = (0, 1, 2, 3),
                         weights: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """First-order covariance of the free unknowns of :func:`bundle_adjust` at its optimum.

    ``residuals`` (M, 2) unweighted px; ``weights`` (M,) those of the adjustment (None = 1):
    ``J`` and ``r`` are the weighted ones.

    Returns
    -------
    x : (P,) all unknowns packed (camera blocks of :data:`CAM_BLOCK`, then board blocks);
    col : (P,) each unknown's index among the free ones (-1 = frozen);
    C : (F, F) ``s^2 (J^T J)^-1`` with ``s^2 = sum r^2 / (2M - F)`` (pseudo-inverse).
    """
    nb = len(world_from_board)
    free = _free_mask(cameras, nb, obs, Freedom(distortion_terms=distortion_terms))
    idx = np.flatnonzero(free)
    col = -np.ones(free.size, dtype=int)
    col[idx] = np.arange(idx.size)
    x = _pack(cameras, world_from_board)
    w2 = np.ones(2 * len(obs)) if weights is None else np.repeat(np.asarray(weights, dtype=np.float64), 2)
    J = _row_scaled(_jacobian(x, cameras, nb, obs, col, idx.size), w2)
    s2 = float(np.sum((w2 * np.asarray(residuals).ravel()) ** 2)) / max(2 * len(obs) - idx.size, 1)
    return x, col, np.linalg.pinv((J.T @ J).toarray()) * s2


def rms(residuals: np.ndarray) -> float:
    """Root mean square of (M, 2) pixel residuals (per observation Euclidean), px."""
    r = np.asarray(residuals).reshape(-1, 2)
    return float(np.sqrt(np.mean(np.sum(r**2, axis=1)))) if len(r) else float("nan")


# ---------------------------------------------------------------------------- internals
def _pack(cameras: list[Camera], world_from_board: np.ndarray) -> np.ndarray:
    parts = []
    for c in cameras:
        d = np.zeros(4)
        d[: c.dist.size] = c.dist
        parts += [[c.K[0, 0], c.K[1, 1], c.K[0, 2], c.K[1, 2]], d, Rotation.from_matrix(c.R).as_rotvec(), c.t]
    for T in world_from_board:
        parts += [Rotation.from_matrix(T[:3, :3]).as_rotvec(), T[:3, 3]]
    return np.concatenate([np.asarray(p, dtype=np.float64) for p in parts]) if parts else np.zeros(0)


def _unpack(x: np.ndarray, cameras: list[Camera], nb: int) -> tuple[list[Camera], np.ndarray]:
    out = []
    for i, c in enumerate(cameras):
        p = x[i * CAM_BLOCK : (i + 1) * CAM_BLOCK]
        K = np.array([[p[0], 0.0, p[2]], [0.0, p[1], p[3]], [0.0, 0.0, 1.0]])
        dist = p[4:8].copy() if c.model == "OPENCV" else np.zeros(0)
        out.append(Camera(c.name, c.width, c.height, K, Rotation.from_rotvec(p[8:11]).as_matrix(), p[11:14].copy(), dist, c.model))
    boards = np.zeros((nb, 4, 4))
    for k in range(nb):
        p = x[len(cameras) * CAM_BLOCK + k * FRAME_BLOCK :][:FRAME_BLOCK]
        boards[k] = np.eye(4)
        boards[k, :3, :3] = Rotation.from_rotvec(p[:3]).as_matrix()
        boards[k, :3, 3] = p[3:]
    return out, boards


def _project(x: np.ndarray, cameras: list[Camera], nb: int, obs: Observations) -> np.ndarray:
    nc = len(cameras)
    C = x[: nc * CAM_BLOCK].reshape(nc, CAM_BLOCK)
    Rc = Rotation.from_rotvec(C[:, 8:11]).as_matrix()
    Xw = obs.X.copy()
    if nb:
        B = x[nc * CAM_BLOCK :].reshape(nb, FRAME_BLOCK)
        Rb = Rotation.from_rotvec(B[:, :3]).as_matrix()
        on_board = obs.frame >= 0
        f = obs.frame[on_board]
        Xw[on_board] = np.einsum("nij,nj->ni", Rb[f], obs.X[on_board]) + B[f, 3:]
    ci = obs.cam
    Xc = np.einsum("nij,nj->ni", Rc[ci], Xw) + C[ci, 11:14]
    xn = Xc[:, :2] / Xc[:, 2:3]
    P = C[ci]
    has_dist = np.array([c.model == "OPENCV" for c in cameras])[ci]
    xd = xn.copy()
    if np.any(has_dist):
        xd[has_dist] = _distort_rows(xn[has_dist], P[has_dist, 4:8])
    return np.column_stack([P[:, 0] * xd[:, 0] + P[:, 2], P[:, 1] * xd[:, 1] + P[:, 3]])


def _row_scaled(J: csr_matrix, w: np.ndarray) -> csr_matrix:
    """``diag(w) @ J`` for a CSR matrix (rows scaled in place of a copy)."""
    J = J.copy()
    J.data *= np.repeat(w, np.diff(J.indptr))
    return J


def _distort_rows(xn: np.ndarray, d: np.ndarray) -> np.ndarray:
    """distort_normalized with per-row coefficients d (N, 4)."""
    x, y = xn[:, 0], xn[:, 1]
    k1, k2, p1, p2 = d.T
    r2 = x * x + y * y
    radial = 1 + k1 * r2 + k2 * r2 * r2
    return np.column_stack([x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x), y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y])


def _skew(v: np.ndarray) -> np.ndarray:
    """(N, 3) -> (N, 3, 3) cross-product matrices."""
    S = np.zeros(v.shape[:-1] + (3, 3))
    S[..., 0, 1], S[..., 0, 2], S[..., 1, 2] = -v[..., 2], v[..., 1], -v[..., 0]
    S[..., 1, 0], S[..., 2, 0], S[..., 2, 1] = v[..., 2], -v[..., 1], v[..., 0]
    return S


def left_jacobian(w: np.ndarray) -> np.ndarray:
    """(N, 3) rotation vectors -> (N, 3, 3) left Jacobians of SO(3): d exp(w) X / dw = -[exp(w) X]x J_l(w)."""
    th = np.linalg.norm(w, axis=1)[:, None, None]
    W = _skew(w)
    small = th < 1e-8
    ths = np.where(small, 1.0, th)
    a = np.where(small, 0.5, (1 - np.cos(ths)) / ths**2)
    b = np.where(small, 1.0 / 6.0, (ths - np.sin(ths)) / ths**3)
    return np.eye(3) + a * W + b * (W @ W)


def _jacobian(x: np.ndarray, cameras: list[Camera], nb: int, obs: Observations, col_of: np.ndarray, nfree: int) -> csr_matrix:
    """Analytic (2M, nfree) Jacobian of the residuals of :func:`_project` w.r.t. the free parameters."""
    nc, m = len(cameras), len(obs)
    C = x[: nc * CAM_BLOCK].reshape(nc, CAM_BLOCK)
    Rc = Rotation.from_rotvec(C[:, 8:11]).as_matrix()
    Jc_rot = left_jacobian(C[:, 8:11])
    ci = obs.cam
    Xw = obs.X.copy()
    on_board = obs.frame >= 0
    f = obs.frame[on_board]
    if nb:
        B = x[nc * CAM_BLOCK :].reshape(nb, FRAME_BLOCK)
        Rb = Rotation.from_rotvec(B[:, :3]).as_matrix()
        RbX = np.einsum("nij,nj->ni", Rb[f], obs.X[on_board])
        Xw[on_board] = RbX + B[f, 3:]
    RcXw = np.einsum("nij,nj->ni", Rc[ci], Xw)
    Xc = RcXw + C[ci, 11:14]
    z = Xc[:, 2]
    xn = Xc[:, :2] / z[:, None]
    dxn_dXc = np.zeros((m, 2, 3))
    dxn_dXc[:, 0, 0] = dxn_dXc[:, 1, 1] = 1 / z
    dxn_dXc[:, :, 2] = -xn / z[:, None]
    P = C[ci]
    has_dist = np.array([c.model == "OPENCV" for c in cameras])[ci]
    k1, k2, p1, p2 = (P[:, 4:8] * has_dist[:, None]).T
    u, v = xn[:, 0], xn[:, 1]
    r2 = u * u + v * v
    radial = 1 + k1 * r2 + k2 * r2 * r2
    g = 2 * (k1 + 2 * k2 * r2)
    xd = np.column_stack([u * radial + 2 * p1 * u * v + p2 * (r2 + 2 * u * u), v * radial + p1 * (r2 + 2 * v * v) + 2 * p2 * u * v])
    dxd_dxn = np.empty((m, 2, 2))
    dxd_dxn[:, 0, 0] = radial + u * u * g + 2 * p1 * v + 6 * p2 * u
    dxd_dxn[:, 0, 1] = u * v * g + 2 * p1 * u + 2 * p2 * v
    dxd_dxn[:, 1, 0] = u * v * g + 2 * p1 * u + 2 * p2 * v
    dxd_dxn[:, 1, 1] = radial + v * v * g + 6 * p1 * v + 2 * p2 * u
    dxd_dk = np.stack([np.column_stack([u * r2, u * r2 * r2, 2 * u * v, r2 + 2 * u * u]), np.column_stack([v * r2, v * r2 * r2, r2 + 2 * v * v, 2 * u * v])], axis=1)
    F = np.zeros((m, 2, 2))
    F[:, 0, 0], F[:, 1, 1] = P[:, 0], P[:, 1]
    duv_dXc = F @ dxd_dxn @ dxn_dXc  # (m, 2, 3)
    Jcam = np.zeros((m, 2, CAM_BLOCK))
    Jcam[:, 0, 0], Jcam[:, 1, 1] = xd[:, 0], xd[:, 1]
    Jcam[:, 0, 2] = Jcam[:, 1, 3] = 1.0
    Jcam[:, :, 4:8] = F @ dxd_dk
    Jcam[:, :, 8:11] = duv_dXc @ (-_skew(RcXw) @ Jc_rot[ci])
    Jcam[:, :, 11:14] = duv_dXc
    rows = np.repeat(np.arange(2 * m).reshape(m, 2, 1), CAM_BLOCK, axis=2)
    cols = col_of[(ci * CAM_BLOCK)[:, None, None] + np.arange(CAM_BLOCK)[None, None, :]].repeat(2, axis=1)
    R_, C_, V_ = [rows.ravel()], [cols.ravel()], [Jcam.ravel()]
    if nb and np.any(on_board):
        duv_dXw = duv_dXc[on_board] @ Rc[ci[on_board]]
        Jb = np.zeros((int(on_board.sum()), 2, FRAME_BLOCK))
        Jb[:, :, :3] = duv_dXw @ (-_skew(RbX) @ left_jacobian(B[:, :3])[f])
        Jb[:, :, 3:] = duv_dXw
        rb = np.repeat(np.flatnonzero(on_board)[:, None, None] * 2 + np.arange(2)[None, :, None], FRAME_BLOCK, axis=2)
        cb = col_of[(nc * CAM_BLOCK + f * FRAME_BLOCK)[:, None, None] + np.arange(FRAME_BLOCK)[None, None, :]].repeat(2, axis=1)
        R_.append(rb.ravel()); C_.append(cb.ravel()); V_.append(Jb.ravel())
    r, c, val = np.concatenate(R_), np.concatenate(C_), np.concatenate(V_)
    keep = c >= 0
    return csr_matrix((val[keep], (r[keep], c[keep])), shape=(2 * m, nfree))
