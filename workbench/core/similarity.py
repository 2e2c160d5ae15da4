"""Similarity alignment of two point sets (Umeyama 1991).

A similarity ``x -> s R x + t`` (uniform scale, rotation, translation) brings one point set
into the frame and size of another: the model fit aligns the generic landmarks to the
triangulated ones with it before the RBF carries the individual shape, and the landmark
convention and the anthropometric check align heads with it.  The least-squares
similarity has a closed form (S. Umeyama, "Least-squares estimation of transformation
parameters between two point patterns", IEEE PAMI 13(4), 1991): SVD of the cross-covariance,
with the reflection fix ``det(R) = +1``.  Optional per-point weights (e.g. ``1 / sigma^2`` of
the triangulation) give the weighted version.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.core.errors import FieldError


@dataclass(frozen=True)
class Similarity:
    """``x -> scale * R x + t``.

    Attributes
    ----------
    scale : float > 0; R : (d, d) rotation (det +1); t : (d,) translation (input units).
    """

    scale: float
    R: np.ndarray
    t: np.ndarray

    def __call__(self, X: np.ndarray) -> np.ndarray:
        """(m, d) points -> (m, d) transformed points."""
        return self.scale * (np.asarray(X, dtype=np.float64) @ self.R.T) + self.t

    def inverse(self) -> "Similarity":
        """The inverse similarity."""
        Rt = self.R.T
        return Similarity(1.0 / self.scale, Rt, -(Rt @ self.t) / self.scale)


def umeyama(src: np.ndarray, dst: np.ndarray, weights: np.ndarray | None = None,
            with_scale: bool = True) -> Similarity:
    """Least-squares similarity mapping ``src`` onto ``dst`` (Umeyama 1991).

    Minimises ``sum_i w_i |dst_i - (s R src_i + t)|^2``.

    Parameters
    ----------
    src, dst : (n, d) float corresponding points (n >= d, not all collinear for d = 3).
    weights : (n,) positive weights or None (uniform).
    with_scale : False fixes ``s = 1`` (rigid alignment).

    Returns
    -------
    Similarity.

    Raises
    ------
    FieldError
        (a ValueError naming the field ``points`` or ``weights``) Shape mismatch, NaN, non-positive weights, or points too degenerate to fix a rotation
        (all coincident, or collinear so that the rotation about the line is undetermined).
    """
    X = np.asarray(src, dtype=np.float64)
    Y = np.asarray(dst, dtype=np.float64)
    if X.ndim != 2 or X.shape != Y.shape:
        raise FieldError("points", f"expected two (n, d) arrays of the same shape, got {X.shape}, {Y.shape}")
    if not (np.all(np.isfinite(X)) and np.all(np.isfinite(Y))):
        raise FieldError("points", "NaN or inf in the points to align")
    n, d = X.shape
    w = np.ones(n) if weights is None else np.asarray(weights, dtype=np.float64).reshape(-1)
    if w.shape != (n,) or not np.all(np.isfinite(w)) or np.any(w <= 0):
        raise FieldError("weights", f"expected {n} finite positive weights")
    w = w / w.sum()
    mx, my = w @ X, w @ Y
    Xc, Yc = X - mx, Y - my
    var_x = float(w @ np.sum(Xc * Xc, axis=1))
    Sigma = (Yc * w[:, None]).T @ Xc
    U, D, Vt = np.linalg.svd(Sigma)
    if var_x == 0 or D[0] == 0 or (d > 1 and D[d - 2] <= 1e-12 * D[0]):
        raise FieldError("points", f"{n} points are too degenerate (coincident or collinear) to fix a rotation")
    S = np.ones(d)
    if np.linalg.det(U) * np.linalg.det(Vt) < 0:
        S[-1] = -1.0
    R = (U * S) @ Vt
    scale = float(np.sum(D * S) / var_x) if with_scale else 1.0
    t = my - scale * (R @ mx)
    return Similarity(scale, R, t)
