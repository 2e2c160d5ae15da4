"""Fit the generic model to 3D landmarks: a similarity, then the RBF of Eq. (2)-(5) (Sec. 2.2).

Each triangulated landmark q_i corresponds to one landmark vertex p_i of the generic model.
The fit is the composition ``f = rbf o S``:

1. ``S``: the least-squares similarity (Umeyama) taking the generic landmark vertices onto the
   landmarks, so the generic head is put into the subject's frame and size;
2. ``rbf``: the RBF with affine term fitted from ``S(p_i)`` to ``q_i`` (exact interpolation,
   or smoothed with per-landmark weights), which carries the individual shape.

Choices the paper leaves open
-----------------------------
* The similarity is fitted first (the paper goes straight to the RBF).  For ``phi(r) = -r`` and
  no smoothing the composed map equals the RBF fitted from the raw generic landmarks (the
  kernel is homogeneous and the affine term absorbs S), but the similarity gives the
  "similarity only" baseline reported by the fit stage, and puts the length-scale of the shape
  kernels (``epsilon``) and of ``smoothing`` (mm) into the subject's units.
* Per-landmark weights (``1 / sigma_i^2``, normalised to median 1) weight both the similarity
  and the smoothing (``lambda / w_i``): trusted landmarks are followed more closely.  For
  detected landmarks the sigma is the total ``sqrt(sigma_tri^2 + sigma_det^2)``
  (:func:`combined_sigma`).
* ``robust``: landmarks the others contradict are dropped by a leave-one-out test
  (:mod:`workbench.fit.robust`, rule and constants there).
* The same map ``f`` moves every geometric part of the model card through
  ``GenericModel.warp(f)`` (vertices, eyeballs, mouth, muscles, jaw axis), so the fitted model
  is a valid card with the generic topology.

See also: :mod:`workbench.core.rbf`, :mod:`workbench.core.similarity`, :mod:`workbench.fit.surface_error`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Annotated, Literal, Mapping

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from workbench.core.similarity import Similarity, umeyama
from workbench.core.errors import FieldError
from workbench.core.rbf import KERNELS, RBF, rbf_fit
from workbench.fit.smoothing import choose_smoothing

Kernel = Literal[tuple(KERNELS)]  # type: ignore[valid-type]


class RBFOptions(BaseModel):
    """The RBF of the landmark fit (the fit stage's ``rbf`` section); see :func:`workbench.core.rbf.rbf_fit`."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    kernel: Kernel = Field("linear", description="RBF kernel phi (linear = -r, biharmonic in 3D)")
    epsilon: float | None = Field(None, gt=0, description="kernel shape parameter, 1/mm (default: 1 for linear/cubic/thin_plate, 1/mean landmark spacing otherwise)")
    smoothing: Annotated[float, Field(ge=0)] | Literal["auto"] = Field(
        0.0, description="smoothing lambda added to the kernel diagonal (0 = exact interpolation; auto = leave-one-out choice)")


@dataclass(frozen=True)
class LandmarkFit:
    """The fitted map ``f = rbf o similarity`` and what it was fitted from.

    Attributes
    ----------
    names : tuple of n landmark names (order of the rows below).
    source : (n, 3) generic landmark vertex positions, mm.
    target : (n, 3) landmark positions to fit, mm.
    similarity : Similarity; rbf : RBF (fitted in the similarity-aligned frame).
    weights : (n,) the per-landmark weights used, or None.
    robust : :class:`workbench.fit.robust.RobustReport` of a robust fit (the dropped landmarks
        are not among ``names``), or None.
    """

    names: tuple[str, ...]
    source: np.ndarray
    target: np.ndarray
    similarity: Similarity
    rbf: RBF
    weights: np.ndarray | None = None
    robust: object | None = None

    def __call__(self, X: np.ndarray) -> np.ndarray:
        """(m, 3) generic-model points -> (m, 3) fitted points, mm."""
        return self.rbf(self.similarity(X))

    def residuals(self) -> np.ndarray:
        """(n,) |f(p_i) - q_i| of the full fit, mm (zero up to round-off without smoothing)."""
        return np.linalg.norm(self(self.source) - self.target, axis=1)

    def similarity_residuals(self) -> np.ndarray:
        """(n,) |S(p_i) - q_i| of the similarity alone, mm."""
        return np.linalg.norm(self.similarity(self.source) - self.target, axis=1)


def fit_landmarks(
    source: np.ndarray,
    target: np.ndarray,
    names: tuple[str, ...] | None = None,
    rbf: RBFOptions = RBFOptions(),
    weights: np.ndarray | None = None,
) -> LandmarkFit:
    """Fit ``f = rbf o S`` with ``f(source_i) ~= target_i``.

    Parameters
    ----------
    source : (n, 3) generic landmark vertex positions, mm.
    target : (n, 3) triangulated landmarks, mm.
    names : n landmark names (default "0".."n-1").
    rbf : kernel, epsilon, smoothing (see :func:`workbench.core.rbf.rbf_fit`); ``smoothing="auto"``
        picks lambda by leave-one-out cross-validation (:func:`workbench.fit.smoothing.choose_smoothing`).
    weights : (n,) positive per-landmark weights or None.

    Returns
    -------
    LandmarkFit.

    Raises
    ------
    FieldError
        (field ``landmarks`` or the RBF's) names and points disagree, or the RBF cannot be fitted.
    """
    source = np.asarray(source, dtype=np.float64)
    target = np.asarray(target, dtype=np.float64)
    names = tuple(names) if names is not None else tuple(str(i) for i in range(len(source)))
    if len(names) != len(source):
        raise FieldError("landmarks", f"{len(names)} names for {len(source)} points")
    S = umeyama(source, target, weights)
    smoothing = rbf.smoothing
    if smoothing == "auto":
        smoothing, _ = choose_smoothing(S(source), target, rbf.kernel, rbf.epsilon, weights)
    f = rbf_fit(S(source), target, rbf.kernel, rbf.epsilon, smoothing, weights)
    return LandmarkFit(names, source, target, S, f, None if weights is None else np.asarray(weights, dtype=np.float64))


def combined_sigma(sigma_triangulation_mm: np.ndarray, sigma_detection_mm: np.ndarray | None) -> np.ndarray:
    """(n,) total per-landmark uncertainty ``sqrt(sigma_tri^2 + sigma_det^2)``, mm.

    The triangulation sigma (pixel noise through the cameras) and the detection sigma (the
    detector-convention spread over the multi-view confidence,
    :func:`workbench.landmarks.convention.landmark_sigma`) are independent errors of the same
    point, so their variances add.  ``sigma_detection_mm`` None (hand-marked or ground-truth
    landmarks) or NaN entries leave the triangulation sigma unchanged.
    """
    s = np.asarray(sigma_triangulation_mm, dtype=np.float64)
    if sigma_detection_mm is None:
        return s.copy()
    d = np.nan_to_num(np.asarray(sigma_detection_mm, dtype=np.float64), nan=0.0)
    return np.hypot(s, d)


def landmark_weights(sigma_mm: np.ndarray, floor_mm: float = 1e-3) -> np.ndarray:
    """Per-landmark weights ``w_i = (median sigma / sigma_i)^2`` (inverse variance, median 1).

    Parameters
    ----------
    sigma_mm : (n,) positional uncertainty of each landmark, mm (clipped below at ``floor_mm``).
    """
    s = np.maximum(np.asarray(sigma_mm, dtype=np.float64), floor_mm)
    return (np.median(s) / s) ** 2


def correspondences(
    model_landmarks: Mapping[str, int],
    V: np.ndarray,
    points: Mapping[str, np.ndarray],
    subset: list[str] | None = None,
) -> tuple[tuple[str, ...], np.ndarray, np.ndarray]:
    """Pair the model's landmark vertices with the measured 3D landmarks by name.

    Parameters
    ----------
    model_landmarks : name -> vertex index of the generic model.
    V : (#V, 3) generic vertices, mm.
    points : name -> (3,) measured landmark, mm.
    subset : restrict to these names (every one must be present in both), or None for all
        names present in both.

    Returns
    -------
    names (n,) in the model's order, source (n, 3), target (n, 3).

    Raises
    ------
    FieldError
        (field ``landmarks``) a requested name is missing, or no name is shared.
    """
    if subset is not None:
        missing = [k for k in subset if k not in model_landmarks or k not in points]
        if missing:
            raise FieldError("landmarks", f"requested landmarks not in both the model and the data: {missing[:10]}")
        wanted = set(subset)
        names = tuple(k for k in model_landmarks if k in wanted)
    else:
        names = tuple(k for k in model_landmarks if k in points)
    if not names:
        raise FieldError("landmarks", "no landmark name is shared by the generic model and the data")
    src = np.asarray(V, dtype=np.float64)[[model_landmarks[k] for k in names]]
    dst = np.array([np.asarray(points[k], dtype=np.float64).reshape(3) for k in names])
    return names, src, dst


def fit_model(model, points: Mapping[str, np.ndarray], subset: list[str] | None = None,
              sigma_mm: Mapping[str, float] | None = None, rbf: RBFOptions = RBFOptions(), robust=None):
    """Fit a generic model (``.V``, ``.landmarks``, ``.warp(f)``) to named 3D landmarks.

    Parameters
    ----------
    model : GenericModel (see ``workbench.generic.model``).
    points : name -> (3,) landmark, mm.
    subset : landmark names to use (None: every shared name).
    sigma_mm : name -> uncertainty, mm; given -> per-landmark weights :func:`landmark_weights`.
    rbf : :class:`RBFOptions` (kernel, epsilon, smoothing).
    robust : a :class:`workbench.fit.robust.RobustOptions` to drop the landmarks that fail the
        leave-one-out test, or None to keep them all.

    Returns
    -------
    (fitted model with every part moved by f, LandmarkFit).

    Raises
    ------
    FieldError
        Degenerate correspondences (see :func:`correspondences`, :func:`fit_landmarks`).
    """
    names, src, dst = correspondences(model.landmarks, model.V, points, subset)
    w = None
    if sigma_mm is not None:
        w = landmark_weights(np.array([sigma_mm[k] for k in names]))
    if robust is not None:
        from workbench.fit.robust import robust_fit  # robust refits through this module: circular at module level

        fit, report = robust_fit(src, dst, names, rbf, w, robust)
        fit = replace(fit, robust=report)
    else:
        fit = fit_landmarks(src, dst, names, rbf, w)
    return model.warp(fit), fit
