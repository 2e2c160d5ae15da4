"""Corner noise model of the joint refinement: one standard deviation per view, from its residuals.

The paper leaves the noise model open. Detected corners are not equally precise: the
reprojection RMS of one (camera, target view) after the joint refinement differs severalfold
between sharp fronto-parallel views and strongly tilted or foreshortened ones; plain least
squares weights them all alike, which is not the maximum-likelihood estimate. Choice: Gaussian corner noise, isotropic, with one standard
deviation per view ``sigma_v^2 = sum r^2 / (2 n_v)`` estimated from the residuals of a first
(unweighted) adjustment; the refinement is then repeated once with weights ``1 / sigma_v``
(once is enough: a second re-estimation barely moves the estimates). ``sigma_v`` is
floored at :data:`FLOOR` x the median so that a view with few corners cannot dominate.
``benchmarks/bench_calibrate.py`` measures the effect.
"""

from __future__ import annotations

import numpy as np

from workbench.calib.observations import Observations

FLOOR = 0.25
"""Smallest per-view standard deviation, as a fraction of the median over views."""


def view_sigmas(residuals: np.ndarray, obs: Observations, floor: float = FLOOR) -> np.ndarray:
    """(M,) per-axis noise standard deviation (px) of every observation's view.

    Parameters
    ----------
    residuals : (M, 2) reprojection residuals (px) of an adjustment over ``obs``.
    obs : the observations; a view is one (camera, frame) pair.
    floor : the smallest sigma, as a fraction of the median over views.

    Returns
    -------
    (M,) ``sigma_v = sqrt(sum_v r^2 / (2 n_v))`` of the observation's view, floored.
    """
    r = np.asarray(residuals, dtype=np.float64).reshape(-1, 2)
    if len(r) == 0:
        return np.zeros(0)
    key = obs.cam.astype(np.int64) * (1 << 32) + (obs.frame.astype(np.int64) + 1)
    _, inv = np.unique(key, return_inverse=True)
    sig = np.sqrt(np.bincount(inv, np.sum(r**2, axis=1)) / (2.0 * np.bincount(inv)))
    med = float(np.median(sig))
    return np.maximum(sig, floor * med)[inv] if med > 0 else np.ones(len(r))


def view_weights(residuals: np.ndarray, obs: Observations, floor: float = FLOOR) -> np.ndarray:
    """(M,) least-squares weights ``1 / sigma_v`` (:func:`view_sigmas`) scaled to mean 1."""
    w = 1.0 / view_sigmas(residuals, obs, floor)
    return w / w.mean() if w.size else w
