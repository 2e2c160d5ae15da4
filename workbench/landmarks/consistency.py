"""Multi-view consistency of detected landmarks: RANSAC over views, per-view outliers, confidence.

A detector errs per view (a jaw point sliding along the silhouette of a turned head, a brow
point on a shadow), so before triangulation every landmark's views are tested against each
other. The geometry is the workbench's one triangulation
(:func:`workbench.reconstruct.triangulate.triangulate_linear` and
:func:`~workbench.reconstruct.triangulate.refine_points`); this module only decides which
observations to keep.

Per landmark, vectorised over all landmarks (choices the paper leaves open, ours):

1. **Hypotheses**: every pair of views that observe the point is triangulated (normalized DLT).
   With at most a handful of views the pairs are few (3 views: 3, 8 views: 28), so the search is
   exhaustive and deterministic, not random.
2. **Scoring**: a hypothesis' inliers are the observing views whose reprojection residual is
   below that view's threshold ``thr_v = max(min_px, frac * box_v)``, ``box_v`` the detector's
   face-box size in view v (px), so the test scales with the face's size in the image. A point
   behind a camera is an outlier there. Most inliers wins; ties go to the smallest sum of
   clipped residuals (MSAC).
3. **Refinement**: the winner is re-triangulated from its inliers (DLT + Levenberg-Marquardt of
   the distorted-pixel residual) and the inlier set re-evaluated once.
4. **Rejection**: a point left with fewer than 2 inlier views is rejected in every view (two
   disagreeing views cannot tell which one is wrong).
5. **Shape prior** (optional, ``prior``): with 3 views a jaw point seen near the silhouette by two
   cameras often gets two views that agree with each other and not with the truth (a two-view
   triangulation always "agrees"), and the MSAC cost cannot tell the pairs apart. Given a prior
   position per landmark (the generic head's landmarks aligned to the confidently triangulated
   points: :func:`workbench.landmarks.autodetect.detect_views`), ties in the inlier count go to
   the hypothesis closest to the prior, and a hypothesis or final point farther than
   ``prior_mm`` from it is rejected.
6. **Confidence** in [0, 1]: ``(n_inliers / n_observed) * exp(-0.5 * mean_v (r_v / s_v)^2)``
   over the inlier views, with ``s_v = thr_v / 3`` (the threshold is a 3-sigma gate). A point
   every view agrees on to a fraction of the gate scores near 1; a rejected point scores 0.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations

import numpy as np

from workbench.core.camera import Camera
from workbench.reconstruct.triangulate import refine_points, triangulate_linear


@dataclass
class ViewCheck:
    """Result of :func:`check_views` for V views and N landmarks.

    Attributes
    ----------
    X : (N, 3) consistent 3D position, mm (NaN where rejected).
    inlier : (V, N) bool, the observation is kept.
    observed : (V, N) bool, the detector reported the point in the view.
    residuals : (V, N) reprojection residual of every observation against ``X``, px (NaN where
        not observed or the point is rejected).
    threshold : (V,) inlier gate per view, px.
    confidence : (N,) in [0, 1].
    """

    X: np.ndarray
    inlier: np.ndarray
    observed: np.ndarray
    residuals: np.ndarray
    threshold: np.ndarray
    confidence: np.ndarray

    @property
    def rejected(self) -> np.ndarray:
        """(V, N) bool: observed but not kept."""
        return self.observed & ~self.inlier

    @property
    def valid(self) -> np.ndarray:
        """(N,) bool: the point kept >= 2 views."""
        return self.inlier.sum(axis=0) >= 2


def view_thresholds(box_sizes: np.ndarray, frac: float = 0.03, min_px: float = 3.0) -> np.ndarray:
    """(V,) inlier gates ``max(min_px, frac * box)`` from the (V,) face-box sizes (px; NaN = no face)."""
    b = np.nan_to_num(np.asarray(box_sizes, dtype=np.float64), nan=0.0)
    return np.maximum(min_px, frac * b)


def residuals(cameras: list[Camera], obs: np.ndarray, X: np.ndarray) -> np.ndarray:
    """(V, N) reprojection residual lengths of (V, N, 2) observations against (N, 3) points, px.

    ``inf`` where the point lies behind the camera, NaN where not observed or X is not finite.
    """
    out = np.full(obs.shape[:2], np.nan)
    for v, cam in enumerate(cameras):
        uv, z = cam.project(np.nan_to_num(X))
        r = np.linalg.norm(uv - obs[v], axis=1)
        r[z <= 0] = np.inf
        out[v] = np.where(np.all(np.isfinite(X), axis=1), r, np.nan)
    return out


def check_views(cameras: list[Camera], obs: np.ndarray, threshold: np.ndarray, undistorted: np.ndarray | None = None,
                prior: np.ndarray | None = None, prior_mm: float = 20.0) -> ViewCheck:
    """Keep the views of each landmark that agree with a common 3D point (see the module docstring).

    Parameters
    ----------
    cameras : V calibrated cameras.
    obs : (V, N, 2) detected (distorted) pixels, NaN where a view has no detection.
    threshold : (V,) inlier gate per view, px (:func:`view_thresholds`).
    undistorted : optional (V, N, 2) the same points undistorted (computed when not given).
    prior : optional (N, 3) expected position of each point, mm (NaN rows: no prior); see step 5.
    prior_mm : gate around the prior, mm.

    Returns
    -------
    :class:`ViewCheck`.
    """
    obs = np.asarray(obs, dtype=np.float64)
    V, N, _ = obs.shape
    thr = np.asarray(threshold, dtype=np.float64).reshape(V, 1)
    observed = np.all(np.isfinite(obs), axis=2)
    if undistorted is None:
        undistorted = np.full_like(obs, np.nan)
        for v, cam in enumerate(cameras):
            if observed[v].any():
                undistorted[v, observed[v]] = cam.undistort_pixels(obs[v, observed[v]])
    best_n = np.zeros(N, dtype=np.int64)
    best_cost = np.full(N, np.inf)
    best_X = np.full((N, 3), np.nan)
    for a, b in combinations(range(V), 2):
        pair = np.zeros((V, N), dtype=bool)
        pair[a], pair[b] = observed[a] & observed[b], observed[a] & observed[b]
        cols = np.flatnonzero(pair[a])
        if cols.size == 0:
            continue
        Xh = triangulate_linear(cameras, undistorted[:, cols], pair[:, cols])
        r = residuals(cameras, obs[:, cols], Xh)
        n_in, cost = _score(r, observed[:, cols], thr)
        if prior is not None:
            d = np.linalg.norm(Xh - prior[cols], axis=1)
            has = np.isfinite(d)
            n_in = np.where(has & (d > prior_mm), 0, n_in)
            cost = np.where(has, d, cost)
        better = (n_in > best_n[cols]) | ((n_in == best_n[cols]) & (cost < best_cost[cols]))
        upd = cols[better]
        best_n[upd], best_cost[upd], best_X[upd] = n_in[better], cost[better], Xh[better]
    inlier = np.zeros((V, N), dtype=bool)
    X = best_X
    ok = best_n >= 2
    for _ in range(2):  # refine on the inliers, then re-gate once against the refined point
        r = residuals(cameras, obs, X)
        inlier = observed & ok[None, :] & (np.nan_to_num(r, nan=np.inf) < thr)
        ok = inlier.sum(axis=0) >= 2
        cols = np.flatnonzero(ok)
        if cols.size:
            X0 = triangulate_linear(cameras, undistorted[:, cols], inlier[:, cols])
            X[cols] = refine_points(cameras, obs[:, cols], inlier[:, cols], X0)[0]
        X[~ok] = np.nan
    if prior is not None:
        far = np.linalg.norm(X - prior, axis=1) > prior_mm  # NaN compares False: no prior, no test
        ok &= ~far
        X[far] = np.nan
    r = residuals(cameras, obs, X)
    inlier = observed & ok[None, :] & (np.nan_to_num(r, nan=np.inf) < thr)
    ok = inlier.sum(axis=0) >= 2
    inlier[:, ~ok] = False
    X[~ok] = np.nan
    r = np.where(observed & ok[None, :], r, np.nan)
    return ViewCheck(X=X, inlier=inlier, observed=observed, residuals=r, threshold=thr[:, 0], confidence=_confidence(r, inlier, observed, thr))


def _score(r: np.ndarray, observed: np.ndarray, thr: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inlier count (N,) and MSAC cost (N,) of residuals (V, N) under gates (V, 1)."""
    rr = np.where(observed, np.nan_to_num(r, nan=np.inf), np.inf)
    inl = rr < thr
    cost = np.sum(np.where(observed, np.minimum(rr, thr) ** 2 / thr**2, 0.0), axis=0)
    return inl.sum(axis=0), cost


def _confidence(r: np.ndarray, inlier: np.ndarray, observed: np.ndarray, thr: np.ndarray) -> np.ndarray:
    n_obs = observed.sum(axis=0)
    n_in = inlier.sum(axis=0)
    z2 = np.where(inlier, (np.nan_to_num(r) / (thr / 3.0)) ** 2, 0.0)
    mean_z2 = np.divide(z2.sum(axis=0), n_in, out=np.zeros(len(n_in)), where=n_in > 0)
    frac = np.divide(n_in, n_obs, out=np.zeros(len(n_in)), where=n_obs > 0)
    return np.where(n_in >= 2, frac * np.exp(-0.5 * mean_z2), 0.0)
