"""Multi-view triangulation of landmarks with uncertainty (paper Sec. 2.1; docs/method.md#triangulation).

Pipeline per landmark, vectorized over all landmarks at once (arrays of shape (V, N, ...) for V
views and N points; NaN marks an observation a view does not have):

1. **Normalized linear triangulation** (:func:`triangulate_linear`): the homogeneous DLT
   ``x_v × (P_v X) = 0`` stacked over views and solved by one batched SVD. Normalization (the
   paper leaves it open): image points enter as undistorted *normalized camera coordinates*
   ``K^-1 x`` (unit scale, centred), the world is shifted to the centroid of the camera centres
   and scaled so their mean distance is sqrt(3), and every DLT row is scaled to unit length.
2. **Non-linear refinement** (:func:`refine_points`): Levenberg-Marquardt per point (3
   unknowns, batched 3x3 normal equations) of the reprojection error in *distorted* pixels, the
   objective COLMAP's bundle adjuster minimises with the cameras held fixed (squared loss, no
   robustifier; see :mod:`workbench.reconstruct.reprojection`).
3. **Outliers** (:func:`triangulate`): a point whose largest per-view residual exceeds
   ``outlier_px`` and that has >= 3 views is re-solved leaving each view out in turn. A view is
   dropped when it is the *only* one whose removal leaves the others consistent (largest
   residual <= ``outlier_px / 2``); repeated while the point keeps >= 3 views. When two or more
   removals leave consistent views the point is left whole and marked ``inconsistent``: a
   misplacement along the epipolar lines cannot be attributed to a view by geometry (with
   cameras in a horizontal arc a purely horizontal misplacement in one of three views is
   explained equally well by dropping any of them, each giving a different point).
4. **Uncertainty**: first-order covariance ``Sigma = sigma^2 (J^T J)^-1`` with ``J`` the
   (2V x 3) Jacobian at the optimum; ``sigma`` is a given pixel noise, or the pooled estimate
   ``sum r^2 / (2 n_obs - 3 n_points)`` over all points not marked inconsistent. The reported 1-sigma in mm is
   ``sqrt(trace Sigma)``: the expected RMS of the 3D (Euclidean) error, directly comparable to
   an RMSE against ground truth.
5. **Triangulation angle**: the largest angle, over pairs of used views, between the rays from
   the camera centres to the point (degrees).

A point with non-positive depth in a view it is seen in raises :class:`InputError`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from workbench.errors import InputError
from workbench.reconstruct.reprojection import project_jacobian
from workbench.rig.camera import Camera


@dataclass
class Triangulation:
    """The result of :func:`triangulate` for N points seen by V views.

    Attributes
    ----------
    X : (N, 3) world points, mm (NaN where ``valid`` is False).
    valid : (N,) bool, the point had >= 2 usable views.
    used : (V, N) bool, the observation took part in the final solution.
    residuals : (V, N, 2) ``project(X) - observed``, px, for every observation (used or dropped;
        NaN where not observed).
    cov : (N, 3, 3) covariance, mm^2.
    sigma_mm : (N,) ``sqrt(trace cov)``, mm.
    angle_deg : (N,) triangulation angle, degrees.
    sigma_px : the pixel noise the covariance was scaled with.
    inconsistent : (N,) bool, residual still above ``outlier_px`` after outlier handling.
    dropped : list of (point index, view index, residual px) for observations removed as outliers.
    """

    X: np.ndarray
    valid: np.ndarray
    used: np.ndarray
    residuals: np.ndarray
    cov: np.ndarray
    sigma_mm: np.ndarray
    angle_deg: np.ndarray
    sigma_px: float
    inconsistent: np.ndarray
    dropped: list[tuple[int, int, float]] = field(default_factory=list)

    @property
    def residual_norms(self) -> np.ndarray:
        """(V, N) residual lengths, px (NaN where not observed)."""
        return np.linalg.norm(self.residuals, axis=2)

    def reproj_rms_px(self) -> float:
        """RMS residual length over the used observations, px."""
        r = self.residual_norms[self.used]
        return float(np.sqrt(np.mean(r**2))) if r.size else float("nan")


def triangulate_linear(cameras: list[Camera], xu: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Normalized linear (DLT) multi-view triangulation, batched over points.

    Parameters
    ----------
    cameras : V cameras.
    xu : (V, N, 2) **undistorted** pixel coordinates.
    mask : (V, N) bool, the observations to use (at least 2 per point for a finite answer).

    Returns
    -------
    (N, 3) world points, mm (inf/NaN where the rays are parallel or fewer than 2 views).
    """
    V, N = mask.shape
    centres = np.array([c.center for c in cameras])
    c0 = centres.mean(axis=0)
    s = max(np.mean(np.linalg.norm(centres - c0, axis=1)) / np.sqrt(3.0), 1e-12)
    T = np.diag([s, s, s, 1.0])
    T[:3, 3] = c0  # normalized world -> world
    A = np.zeros((N, 2 * V, 4))
    for v, cam in enumerate(cameras):
        P = np.hstack([cam.R, cam.t[:, None]]) @ T  # normalized camera from normalized world
        xn = cam.pixels_to_normalized(np.where(mask[v, :, None], xu[v], 0.0))
        rows = np.stack([xn[:, :1] * P[2] - P[0], xn[:, 1:] * P[2] - P[1]], axis=1)  # (N, 2, 4)
        rows /= np.linalg.norm(rows, axis=2, keepdims=True)
        A[:, 2 * v : 2 * v + 2] = np.where(mask[v, :, None, None], rows, 0.0)
    Xh = np.linalg.svd(A)[2][:, -1, :]  # (N, 4) right singular vector of the smallest value
    with np.errstate(divide="ignore", invalid="ignore"):
        Xn = Xh[:, :3] / Xh[:, 3:]
    return Xn * s + c0


def refine_points(
    cameras: list[Camera], obs: np.ndarray, mask: np.ndarray, X0: np.ndarray, max_iter: int = 50, tol: float = 1e-12
) -> tuple[np.ndarray, np.ndarray]:
    """Minimise each point's reprojection error in distorted pixels (Levenberg-Marquardt, batched).

    Parameters
    ----------
    cameras : V cameras (held fixed).
    obs : (V, N, 2) observed distorted pixels.
    mask : (V, N) bool, observations to use.
    X0 : (N, 3) initial points, mm.
    max_iter : iteration cap; tol : relative step size at which a point counts as converged.

    Returns
    -------
    X : (N, 3) refined points, mm.
    H : (N, 3, 3) ``J^T J`` at the optimum (px^2 / mm^2), for the covariance.
    """
    X = np.array(X0, dtype=np.float64)
    N = len(X)
    lam = np.full(N, 1e-6)
    active = np.all(np.isfinite(X), axis=1) & (mask.sum(axis=0) >= 2)
    cost, H, g = _normal_equations(cameras, obs, mask, X)
    for _ in range(max_iter):
        if not active.any():
            break
        idx = np.flatnonzero(active)
        Hd = H[idx] + lam[idx, None, None] * np.einsum("nii->ni", H[idx])[:, :, None] * np.eye(3)
        step = -np.einsum("nij,nj->ni", inv3(Hd), g[idx])
        Xt = X[idx] + step
        ct, Ht, gt = _normal_equations(cameras, obs[:, idx], mask[:, idx], Xt)
        # accept when not worse up to rounding: near the optimum the cost change of a step is
        # below float resolution and a strict test would reject good Gauss-Newton steps
        better = ct <= cost[idx] * (1 + 1e-12) + 1e-300
        acc = idx[better]
        X[acc], cost[acc], H[acc], g[acc] = Xt[better], ct[better], Ht[better], gt[better]
        lam[acc] = np.maximum(lam[acc] / 10, 1e-12)
        lam[idx[~better]] *= 10
        small = np.linalg.norm(step, axis=1) <= tol * (1 + np.linalg.norm(X[idx], axis=1))
        active[idx[small | (lam[idx] > 1e12)]] = False
    return X, H


def inv3(A: np.ndarray) -> np.ndarray:
    """Inverses of a stack of 3x3 matrices (N, 3, 3) by the adjugate (inf/NaN where singular).

    Closed form: for thousands of tiny systems it is several times faster than a LAPACK call
    per matrix, and exact enough for the well-conditioned normal equations of triangulation.
    """
    a, b, c = A[:, 0, 0], A[:, 0, 1], A[:, 0, 2]
    d, e, f = A[:, 1, 0], A[:, 1, 1], A[:, 1, 2]
    g, h, i = A[:, 2, 0], A[:, 2, 1], A[:, 2, 2]
    adj = np.stack(
        [
            np.stack([e * i - f * h, c * h - b * i, b * f - c * e], axis=1),
            np.stack([f * g - d * i, a * i - c * g, c * d - a * f], axis=1),
            np.stack([d * h - e * g, b * g - a * h, a * e - b * d], axis=1),
        ],
        axis=1,
    )
    det = a * adj[:, 0, 0] + b * adj[:, 1, 0] + c * adj[:, 2, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        return adj / det[:, None, None]


def _normal_equations(cameras, obs, mask, X):
    """Cost (N,), J^T J (N, 3, 3) and J^T r (N, 3) of the used observations."""
    N = len(X)
    cost, H, g = np.zeros(N), np.zeros((N, 3, 3)), np.zeros((N, 3))
    for v, cam in enumerate(cameras):
        m = mask[v]
        if not m.any():
            continue
        uv, J, z = project_jacobian(cam, X[m])
        r = uv - obs[v, m]
        r[z <= 0] = 1e6  # never accept a step through a camera
        cost[m] += np.sum(r * r, axis=1)
        H[m] += np.einsum("nki,nkj->nij", J, J)
        g[m] += np.einsum("nki,nk->ni", J, r)
    return cost, H, g


def triangulation_angles(cameras: list[Camera], X: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """(N,) largest pairwise angle between the rays of the used views to each point, degrees."""
    rays = np.stack([X - c.center for c in cameras])  # (V, N, 3)
    rays /= np.linalg.norm(rays, axis=2, keepdims=True)
    best = np.zeros(len(X))
    V = len(cameras)
    for a in range(V):
        for b in range(a + 1, V):
            cos = np.clip(np.sum(rays[a] * rays[b], axis=1), -1, 1)
            ang = np.where(mask[a] & mask[b], np.degrees(np.arccos(cos)), 0.0)
            best = np.maximum(best, ang)
    return best


def triangulate(
    cameras: list[Camera],
    obs: np.ndarray,
    undistorted: np.ndarray | None = None,
    pixel_sigma: float | None = None,
    outlier_px: float | None = 4.0,
    names: list[str] | None = None,
    sources: list[str] | None = None,
    camera_sources: list[tuple[str, str]] | None = None,
) -> Triangulation:
    """Triangulate N landmarks from V views: DLT, refinement, outlier views, covariance.

    Parameters
    ----------
    cameras : V calibrated cameras.
    obs : (V, N, 2) observed (distorted) pixels, NaN where a view does not see a point.
    undistorted : optional (V, N, 2) the same points undistorted (computed when not given).
    pixel_sigma : pixel noise (px) for the covariance; None estimates it from the residuals.
    outlier_px : residual length above which a view of a >= 3-view point is tested as an
        outlier; None disables outlier handling.
    names, sources : point names and per-view source names (e.g. landmark files), for messages.
    camera_sources : optional per-view (file, field) of the camera's calibration: when most
        points of a view lie behind its camera, the error names the camera, not a landmark.

    Returns
    -------
    :class:`Triangulation`.

    Raises
    ------
    InputError
        A point lies behind (or on the plane of) a camera that sees it.
    """
    obs = np.asarray(obs, dtype=np.float64)
    V, N, _ = obs.shape
    if len(cameras) != V:
        raise ValueError(f"{len(cameras)} cameras for {V} views")
    names = names if names is not None else [str(i) for i in range(N)]
    sources = sources if sources is not None else [c.name for c in cameras]
    observed = np.all(np.isfinite(obs), axis=2)
    if undistorted is None:
        undistorted = np.full_like(obs, np.nan)
        for v, cam in enumerate(cameras):
            undistorted[v, observed[v]] = cam.undistort_pixels(obs[v, observed[v]])
    valid = observed.sum(axis=0) >= 2
    used = observed & valid[None, :]
    X0 = triangulate_linear(cameras, undistorted, used)
    _check_cheirality(cameras, X0, used, names, sources, camera_sources)
    X = refine_points(cameras, obs, used, X0)[0]
    dropped: list[tuple[int, int, float]] = []
    if outlier_px is not None:
        X, used, dropped = _drop_outlier_views(cameras, obs, undistorted, used, X, outlier_px)
    Xr = X  # every point is at its optimum for its final views (outlier re-solves included)
    H = _normal_equations(cameras, obs, used, Xr)[1]
    _check_cheirality(cameras, Xr, used, names, sources, camera_sources)
    res = np.full_like(obs, np.nan)
    for v, cam in enumerate(cameras):
        uv, _ = cam.project(Xr)
        res[v] = np.where(observed[v, :, None], uv - obs[v], np.nan)
    inconsistent = valid & (_max_residual(cameras, obs, used, np.nan_to_num(Xr)) > (outlier_px or np.inf))
    if pixel_sigma is None:  # pooled over the consistent points
        pool = used & ~inconsistent[None, :]
        dof = 2 * pool.sum() - 3 * (valid & ~inconsistent).sum()
        r2 = np.nansum(np.where(pool[:, :, None], res, 0.0) ** 2)
        pixel_sigma = float(np.sqrt(r2 / dof)) if dof > 0 else float("nan")
    Hinv = inv3(H)
    cond = np.linalg.norm(H, axis=(1, 2)) * np.linalg.norm(Hinv, axis=(1, 2))  # Frobenius condition number
    ok = valid & np.isfinite(cond) & (cond < 1e15)
    cov = np.full((N, 3, 3), np.nan)
    cov[ok] = pixel_sigma**2 * 0.5 * (Hinv[ok] + Hinv[ok].transpose(0, 2, 1))
    Xr[~valid] = np.nan
    return Triangulation(
        X=Xr,
        valid=valid,
        used=used,
        residuals=res,
        cov=cov,
        sigma_mm=np.sqrt(np.trace(cov, axis1=1, axis2=2)),
        angle_deg=triangulation_angles(cameras, Xr, used),
        sigma_px=pixel_sigma,
        inconsistent=inconsistent,
        dropped=dropped,
    )


def _solve(cameras, obs, undistorted, mask):
    """DLT then refinement for the points with >= 2 views in ``mask``."""
    return refine_points(cameras, obs, mask, triangulate_linear(cameras, undistorted, mask))[0]


def _max_residual(cameras, obs, mask, X):
    """(N,) largest residual length over the views in ``mask`` (0 where none)."""
    worst = np.zeros(len(X))
    for v, cam in enumerate(cameras):
        uv, z = cam.project(X)
        r = np.linalg.norm(uv - obs[v], axis=1)
        r[z <= 0] = np.inf
        worst = np.where(mask[v], np.fmax(worst, r), worst)
    return worst


def _drop_outlier_views(cameras, obs, undistorted, used, X, outlier_px):
    """Leave-one-out over views for points whose worst residual exceeds ``outlier_px``."""
    used = used.copy()
    X = X.copy()
    dropped = []
    V = len(cameras)
    while True:
        worst = _max_residual(cameras, obs, used, X)
        cand = np.flatnonzero((worst > outlier_px) & (used.sum(axis=0) >= 3))
        if cand.size == 0:
            return X, used, dropped
        scores = np.full((V, cand.size), np.inf)
        sols = np.full((V, cand.size, 3), np.nan)
        for v in range(V):
            m = used[:, cand].copy()
            has = m[v].copy()
            m[v] = False
            sel = np.flatnonzero(has)
            if sel.size == 0:
                continue
            Xv = _solve(cameras, obs[:, cand[sel]], undistorted[:, cand[sel]], m[:, sel])
            sols[v, sel] = Xv
            scores[v, sel] = _max_residual(cameras, obs[:, cand[sel]], m[:, sel], Xv)
        consistent = scores <= outlier_px / 2
        best = np.argmin(scores, axis=0)
        ok = consistent.sum(axis=0) == 1  # exactly one view explains the disagreement
        if not ok.any():
            return X, used, dropped
        for k in np.flatnonzero(ok):
            n, v = int(cand[k]), int(best[k])
            uv, _ = cameras[v].project(sols[v, k][None])
            dropped.append((n, v, float(np.linalg.norm(uv[0] - obs[v, n]))))
            used[v, n] = False
            X[n] = sols[v, k]


def _check_cheirality(cameras, X, used, names, sources, camera_sources=None):
    for v, cam in enumerate(cameras):
        z = cam.to_camera(np.nan_to_num(X))[:, 2]
        bad = np.flatnonzero(used[v] & (z <= 0))
        if camera_sources is not None and bad.size and 2 * bad.size > used[v].sum():
            src, field = camera_sources[v]
            raise InputError(
                src, field,
                f"{bad.size} of the {int(used[v].sum())} landmarks seen by camera {cam.name!r} triangulate behind it: "
                "its calibration (R, t) is wrong or it does not look at the head",
            )
        if bad.size:
            n = int(bad[0])
            raise InputError(
                sources[v],
                names[n],
                f"landmark triangulates behind camera {cam.name!r} (depth {z[n]:.1f} mm): "
                "the views disagree about this point or the calibration is wrong",
            )
