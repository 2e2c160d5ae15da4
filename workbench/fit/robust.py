"""Robust landmark fit: landmarks that the others contradict are dropped (leave-one-out test).

Detected landmarks (``landmarks: {source: detect}``) carry a few badly wrong points (jaw
points a centimetre or more off the true contour); an interpolating or lightly smoothed RBF (Eq. 2-5)
follows them and dents the surface.  The paper marks landmarks by hand and leaves outliers
(and regularisation) open; our rule is a leave-one-out residual test:

1. fit ``f = rbf o S`` to the kept landmarks (:func:`workbench.fit.model_fit.fit_landmarks`,
   with the configured weights and smoothing; ``auto`` is re-chosen on the kept set);
2. for every kept landmark k take the leave-one-out residual ``e_k = q_k - f^(-k)(S(p_k))``
   (closed form, :func:`workbench.fit.smoothing.loo_residuals`: how well all the *other*
   landmarks predict it), ``|e_k|`` in mm;
3. the scale is robust and relative: ``z_k = |e_k| / median_j |e_j|``.  The LOO error is mostly
   the generic shape's failure to predict an individual landmark, which the landmark sigmas do
   not describe (clean LOO errors are about ten times the triangulation sigmas), so an absolute
   ``k sigma`` gate would drop every landmark of a ground-truth run; the median adapts to it.
   The test is *not* in units of each landmark's sigma: the detected points that are badly
   wrong are the low-confidence ones (sigmas larger than their errors), so in sigma units they
   pass, while the weights alone do not neutralise them (``smoothing: auto`` picks a small
   lambda), and a sigma-unit test drops well-placed confident points instead.  The weights
   still act on the similarity and the smoothing;
4. a landmark fails when ``z_k >`` :data:`K_LOO` (4: for 3D Gaussian errors the median of
   ``|e|`` is 1.54 sigma, so the gate is ~6 sigma) **and** ``|e_k| >`` :data:`FLOOR_MM` (5 mm):
   on true landmarks the generic shape predicts every landmark to a few mm but the LOO errors
   are heavy-tailed (ears and jaw corners reach several times their median), so the relative
   gate alone drops true landmarks and worsens the surface; the floor keeps them, while the
   gross errors are a centimetre or more;
5. the worst failing landmark is dropped and we go to 1; stop when none fails, when
   :data:`MAX_DROP_FRACTION` (10 %) of the landmarks are dropped, or at :data:`MIN_KEPT`.

One landmark at a time (the worst first) so that one gross error does not inflate its
neighbours' LOO residuals and take them with it.  Dropped landmarks take no part in the
similarity or the RBF; their residual to the final fit is reported.  The similarity is refitted
on the kept set each round (a gross error biases it too).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from workbench.fit.model_fit import RBFOptions, fit_landmarks
from workbench.fit.smoothing import loo_residuals

K_LOO = 4.0
"""Gate on the leave-one-out residual relative to its median over the landmarks (dimensionless)."""

FLOOR_MM = 5.0
"""A landmark is only dropped when all the others mispredict it by more than this, mm."""

MAX_DROP_FRACTION = 0.10
"""At most this fraction of the landmarks is dropped (rounded down)."""

MIN_KEPT = 8
"""Never keep fewer landmarks than this (the affine term needs 4; the LOO test needs slack)."""


class RobustOptions(BaseModel):
    """The gates of the leave-one-out test (module docstring)."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    k: float = Field(K_LOO, gt=0, description="gate on the LOO residual relative to its median over the landmarks")
    floor_mm: float = Field(FLOOR_MM, ge=0, description="a landmark is only dropped when the others mispredict it by more than this, mm")
    max_drop_fraction: float = Field(MAX_DROP_FRACTION, ge=0, le=1, description="at most this fraction of the landmarks is dropped (rounded down)")


@dataclass(frozen=True)
class RobustReport:
    """What the robust fit dropped.

    Attributes
    ----------
    dropped : names of the dropped landmarks, in the order they were dropped.
    z : (len(dropped),) their relative LOO residual ``|e_k| / median |e|`` when dropped.
    loo_mm : (len(dropped),) their LOO residual ``|e_k|`` when dropped, mm.
    """

    dropped: tuple[str, ...]
    z: tuple[float, ...]
    loo_mm: tuple[float, ...]


def loo_scores(fit) -> tuple[np.ndarray, np.ndarray]:
    """Relative leave-one-out scores of a :class:`~workbench.fit.model_fit.LandmarkFit`.

    Parameters
    ----------
    fit : LandmarkFit (its similarity, kernel, epsilon, smoothing and weights are used).

    Returns
    -------
    z : (n,) ``|e_k| / median |e|``, dimensionless; e : (n,) ``|e_k|``, mm.
    """
    P = fit.similarity(fit.source)
    e = np.linalg.norm(loo_residuals(P, fit.target, fit.rbf.kernel, fit.rbf.epsilon, fit.rbf.smoothing, fit.weights), axis=1)
    med = float(np.median(e))
    return (e / med if med > 0 else np.zeros_like(e)), e


def robust_fit(source: np.ndarray, target: np.ndarray, names: tuple[str, ...], rbf=None,
               weights: np.ndarray | None = None, options: RobustOptions = RobustOptions()):
    """Fit ``f = rbf o S`` dropping landmarks that fail the leave-one-out test (module docstring).

    Parameters
    ----------
    source, target : (n, 3) generic landmark vertices and measured landmarks, mm.
    names : n landmark names; rbf (:class:`~workbench.fit.model_fit.RBFOptions`, None: its
        defaults), weights : as :func:`workbench.fit.model_fit.fit_landmarks`.
    options : the gates (:class:`RobustOptions`).

    Returns
    -------
    (LandmarkFit on the kept landmarks, RobustReport).
    """
    rbf = rbf if rbf is not None else RBFOptions()
    source = np.asarray(source, dtype=np.float64)
    target = np.asarray(target, dtype=np.float64)
    w_all = None if weights is None else np.asarray(weights, dtype=np.float64)
    keep = np.ones(len(source), dtype=bool)
    max_drop = min(int(options.max_drop_fraction * len(source)), max(len(source) - MIN_KEPT, 0))
    dropped, zs, es = [], [], []
    while True:
        idx = np.flatnonzero(keep)
        w = None if w_all is None else w_all[idx]
        fit = fit_landmarks(source[idx], target[idx], tuple(names[i] for i in idx), rbf, w)
        if len(dropped) >= max_drop:
            break
        z, e = loo_scores(fit)
        fails = (z > options.k) & (e > options.floor_mm)
        if not fails.any():
            break
        j = int(np.argmax(np.where(fails, z, -np.inf)))
        keep[idx[j]] = False
        dropped.append(names[idx[j]])
        zs.append(float(z[j]))
        es.append(float(e[j]))
    return fit, RobustReport(tuple(dropped), tuple(zs), tuple(es))
