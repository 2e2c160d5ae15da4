"""Which distortion terms each camera's refinement estimates: Wald tests on the joint problem.

The paper leaves the lens model open. Every OPENCV camera has (k1, k2, p1, p2)
(:func:`workbench.core.camera.distort_normalized`, the same terms, order and normalized
coordinates as :mod:`workbench.calib.refine` estimates and the synthetic rig renders); a
refinement may free all of them (``"full"``), a fixed subset for every camera
(:data:`DISTORTION_MODELS`), or, by default (``"auto"``), per camera the groups the data show:

- Rule: adjust with all four terms over all cameras and observations jointly, starting
  directly from the initial cameras (a k1-only adjustment first as a safer start reaches the
  same optimum at more cost); in that joint fit test, per camera, the radial pair (k1, k2), k2 alone
  and the tangential pair (p1, p2) by their Wald statistic ``d^T C^-1 d`` (``C`` the pair's
  covariance at the optimum, ``s^2 (J^T J)^-1`` with the residual variance ``s^2``) against
  chi^2 at level :data:`ALPHA` = 0.05 (a pair is kept when W > 6.0, k2 when W > 3.8: about 2
  standard errors from zero); the final adjustment frees only the kept groups, per camera.
- Why on the joint problem, and why per camera: in a narrow-angle camera the principal point,
  the rotation and (p1, p2) are nearly interchangeable. A rotation about the centre (a pure
  image homography, whatever the scene depth or the board's tilt) moves a normalized point by
  ``d (1 + x^2, x y)``, a principal-point shift by ``d (1, 0)``, p2 by ``p2 (3 x^2 + y^2, 2 x y)``:
  only corners in the image periphery tell them apart. Dropping tangential terms the data show
  moves the principal point by several pixels; estimating absent ones inflates its variance
  severalfold. One choice shared by all cameras cannot serve both: the cameras of one rig
  differ in how much tangential distortion their data show, so the test is per camera. A
  penalised-likelihood rule over nested models (BIC, penalty ln(#residuals) per term) is too
  strict at the corner counts of a calibration and drops terms the data show.
- Why this level: dropping a group whose Wald noncentrality is lambda biases the principal
  point by ~sqrt(lambda) x the standard-deviation increase that estimating it would cost, so
  keeping it pays once lambda exceeds its degrees of freedom (the AIC / Mallows argument, a
  ~14 % test for a pair); a 5 % test is close to that and still keeps absent terms out of 19
  cameras in 20, so that the principal point stays put on data without them
  (tests/calib/test_refine.py). A stricter level (e.g. 1e-3) drops terms a camera's data
  clearly show and moves its principal point by pixels.
- With ``reweight`` (the whole-rig solver's default) the tests run on the adjustment weighted by
  the per-view corner noise (:mod:`workbench.calib.weights`): the first, unweighted adjustment
  only estimates that noise.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from scipy.stats import chi2

from workbench.calib.observations import Observations
from workbench.calib.refine import CAM_BLOCK, AdjustResult, Freedom, bundle_adjust, parameter_covariance
from workbench.calib.weights import view_weights
from workbench.core.camera import Camera

ALPHA = 0.05
"""Level of the Wald tests of ``"auto"`` (module notes)."""

DISTORTION_MODELS = {"none": (), "k1": (0,), "k1k2": (0, 1), "full": (0, 1, 2, 3)}
"""Distortion models (free terms of k1, k2, p1, p2) a refinement can be told to use for every camera."""

PRE_TOL = 1e-5
"""Stopping tolerance (relative cost decrease) of the unweighted adjustment that only serves to
estimate the per-view noise of ``reweight``: its residuals are final to ~1e-3 px there."""

TERM_NAMES = ("k1", "k2", "p1", "p2")
WALD_TESTS = (("radial", (0, 1)), ("k2", (1,)), ("tangential", (2, 3)))
"""The groups of distortion terms :func:`select_distortion_terms` tests in every camera."""


def terms_name(terms: tuple[int, ...]) -> str:
    """``(0, 2, 3)`` -> ``"k1+p1+p2"``; ``()`` -> ``"none"``."""
    return "+".join(TERM_NAMES[j] for j in sorted(terms)) or "none"


def wald_statistics(res: AdjustResult, world_from_board: np.ndarray, obs: Observations, terms: list[tuple[int, ...]],
                    weights: np.ndarray | None = None) -> list[dict[str, float]]:
    """Per camera, the Wald statistic of every group of :data:`WALD_TESTS` at the adjustment ``res``.

    ``W_g = d_g^T C_gg^-1 d_g`` with ``d_g`` the group's estimated coefficients and ``C`` their
    covariance ``s^2 (J^T J)^-1`` (``J`` the Jacobian of all free unknowns at the optimum,
    ``s^2 = sum r^2 / (2M - n_free)``). Under "the group is zero" W_g ~ chi^2(dof = group size).

    Returns
    -------
    one dict per camera {group name: W} (empty for cameras without distortion).
    """
    cams = res.cameras
    x, col, C = parameter_covariance(cams, world_from_board, obs, res.residuals, terms, weights)
    used = set(np.unique(obs.cam).tolist())
    out = []
    for i, c in enumerate(cams):
        stats = {}
        for name, group in WALD_TESTS:
            if c.model != "OPENCV" or i not in used or not set(group) <= set(terms[i]):
                continue
            k = col[[i * CAM_BLOCK + 4 + j for j in group]]
            d = x[[i * CAM_BLOCK + 4 + j for j in group]]
            stats[name] = float(d @ np.linalg.solve(C[np.ix_(k, k)], d))
        out.append(stats)
    return out


def select_distortion_terms(stats: list[dict[str, float]], alpha: float = ALPHA) -> list[tuple[int, ...]]:
    """Per camera, the distortion terms whose Wald test rejects "zero" at level ``alpha``.

    k1 is kept when the radial pair (k1, k2) is significant, k2 when k2 alone is, (p1, p2)
    when the tangential pair is; a camera with no statistics keeps none.
    """
    out = []
    for st in stats:
        keep: list[int] = []
        if st.get("radial", 0.0) > chi2.isf(alpha, 2):
            keep.append(0)
            if st.get("k2", 0.0) > chi2.isf(alpha, 1):
                keep.append(1)
        if st.get("tangential", 0.0) > chi2.isf(alpha, 2):
            keep += [2, 3]
        out.append(tuple(keep))
    return out


def adjust_distortion_model(cameras: list[Camera], world_from_board: np.ndarray, obs: Observations, model: str = "auto", alpha: float = ALPHA,
                            reweight: bool = False, **kw) -> tuple[AdjustResult, str]:
    """:func:`bundle_adjust` with the distortion terms of every OPENCV camera chosen by Wald tests.

    Parameters
    ----------
    model : ``"auto"`` (terms chosen per camera, see Notes) or a key of :data:`DISTORTION_MODELS` (all cameras).
    alpha : level of the Wald tests of ``"auto"``.
    reweight : after the first adjustment (all four terms under ``"auto"``), estimate every view's
        corner noise from its residuals and repeat it weighted (:mod:`workbench.calib.weights`);
        the Wald tests and the final adjustment then use those weights.

    Returns
    -------
    the chosen adjustment; its model: the name for a fixed model, else
    ``"auto: <camera>=<terms> ..."`` (e.g. ``"auto: right=k1+p1+p2 left=k1"``).

    Notes
    -----
    The rule of ``"auto"`` and why: the module docstring.
    """
    n_dist_cams = sum(c.model == "OPENCV" for c in cameras)
    free = kw.pop("free", Freedom())
    if model != "auto" or n_dist_cams == 0:
        terms = DISTORTION_MODELS["full" if model == "auto" else model]
        start = [_with_dist(c, terms) for c in cameras]
        first = bundle_adjust(start, world_from_board, obs, replace(free, distortion_terms=terms), **(kw | ({"tol": PRE_TOL} if reweight else {})))
        return _reweighted(first, obs, reweight, free=replace(free, distortion_terms=terms), **kw), model
    if not free.intrinsics or not free.distortion:
        return _reweighted(bundle_adjust(cameras, world_from_board, obs, free, **kw), obs, reweight, free=free, **kw), model
    free = replace(free, distortion_terms=(0, 1, 2, 3))
    first = bundle_adjust(cameras, world_from_board, obs, free, **(kw | ({"tol": PRE_TOL} if reweight else {})))
    full = _reweighted(first, obs, reweight, free=free, **kw)
    kw["weights"] = full.weights
    chosen = select_distortion_terms(wald_statistics(full, full.world_from_board, obs, [(0, 1, 2, 3)] * len(cameras), kw.get("weights")), alpha)
    chosen = [t if c.model == "OPENCV" else () for t, c in zip(chosen, cameras)]
    if all(t == (0, 1, 2, 3) for t, c in zip(chosen, cameras) if c.model == "OPENCV"):
        res = full
    else:
        start = [_with_dist(c, t) for c, t in zip(full.cameras, chosen)]
        res = bundle_adjust(start, full.world_from_board, obs, replace(free, distortion_terms=chosen), **kw)
    used = set(np.unique(obs.cam).tolist())
    return res, "auto: " + " ".join(f"{c.name}={terms_name(t)}" for i, (c, t) in enumerate(zip(cameras, chosen)) if c.model == "OPENCV" and i in used)


def _reweighted(res: AdjustResult, obs: Observations, reweight: bool, **kw) -> AdjustResult:
    """``res`` re-adjusted from its optimum with per-view weights from its residuals (or ``res`` itself)."""
    if not reweight or len(obs) == 0:
        return res
    kw["weights"] = view_weights(res.residuals, obs)
    return bundle_adjust(res.cameras, res.world_from_board, obs, **kw)


def _with_dist(c: Camera, terms: tuple[int, ...]) -> Camera:
    """The camera with the distortion terms not in ``terms`` set to zero."""
    if c.model != "OPENCV":
        return c
    d = np.zeros(4)
    d[list(terms)] = c.dist[list(terms)]
    return Camera(c.name, c.width, c.height, c.K, c.R, c.t, d, c.model)
