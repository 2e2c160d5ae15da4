"""Choosing the smoothing lambda of the RBF fit by leave-one-out cross-validation.

With noisy landmarks (triangulated from marked pixels) exact interpolation carries the noise
into the mesh; ``lambda > 0`` in ``Phi + lambda W^-1`` (Eq. 3) trades interpolation for
smoothness.  The paper does not choose lambda; we offer ``smoothing: auto``: the lambda on a
log grid that minimises the leave-one-out error, i.e. how well each landmark is predicted by
the fit to all the others.

Leave-one-out residuals in closed form (Rippa 1999, "An algorithm for selecting a good value
for the parameter c in radial basis function interpolation", Adv. Comput. Math. 11): with
``C`` the top-left n x n block of the inverse of the saddle matrix A (Eq. 3) -- in the
null-space form ``C = Q2 (Q2^T (Phi + lambda W^-1) Q2)^-1 Q2^T`` -- and ``c = C Q`` the kernel
weights, the residual at landmark k of the fit without landmark k is ``e_k = c_k / C_kk``.
The identity holds for every lambda (the smoothed fit's own residual is ``lambda / w_k * c_k``
and its leverage ``1 - lambda / w_k * C_kk``), so one factorisation per lambda gives all n
leave-one-out errors.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from workbench.core.errors import FieldError
from workbench.core.rbf import kernel_matrix, rbf_fit

RELATIVE_GRID = np.concatenate([[0.0], np.logspace(-8, 0, 33)])
"""Default lambda grid as fractions of ``max |Phi|`` (so it suits every kernel's units)."""


def loo_residuals(P: np.ndarray, Q: np.ndarray, kernel: str = "linear", epsilon: float | None = None,
                  smoothing: float = 0.0, weights: np.ndarray | None = None) -> np.ndarray:
    """Leave-one-out residuals ``q_k - f^(-k)(p_k)`` of the RBF with affine term.

    Parameters
    ----------
    P, Q : (n, d) centres and targets; kernel, epsilon, smoothing, weights : as
        :func:`workbench.core.rbf.rbf_fit` (validated by it).

    Returns
    -------
    (n, d) float64 residual vectors (input units).
    """
    eps = rbf_fit(P, Q, kernel, epsilon, smoothing, weights).epsilon  # validates the input
    return _loo(np.asarray(P, dtype=np.float64), np.asarray(Q, dtype=np.float64), kernel, eps, smoothing, weights)


def _loo(P: np.ndarray, Q: np.ndarray, kernel: str, eps: float, smoothing: float, weights: np.ndarray | None) -> np.ndarray:
    n, d = P.shape
    Phi = kernel_matrix(P, P, kernel, eps)
    if smoothing:
        Phi[np.diag_indices(n)] += smoothing / (np.asarray(weights, dtype=np.float64) if weights is not None else 1.0)
    Phi /= np.max(np.abs(Phi)) or 1.0  # C and c scale alike: e_k is unchanged
    mean = P.mean(axis=0)
    P1 = np.hstack([np.ones((n, 1)), (P - mean) / np.sqrt(np.mean(np.sum((P - mean) ** 2, axis=1)))])
    Q2 = np.linalg.qr(P1, mode="complete")[0][:, d + 1 :]
    if Q2.shape[1] == 0:
        raise FieldError("centers", f"leave-one-out needs more than {d + 1} centres")
    G = Q2.T @ Phi @ Q2
    C = Q2 @ sla.cho_solve(sla.cho_factor(0.5 * (G + G.T), lower=True), Q2.T)
    return (C @ Q) / np.diag(C)[:, None]


def choose_smoothing(P: np.ndarray, Q: np.ndarray, kernel: str = "linear", epsilon: float | None = None,
                     weights: np.ndarray | None = None, grid: np.ndarray | None = None) -> tuple[float, dict]:
    """The lambda minimising the mean squared leave-one-out error over a grid.

    Parameters
    ----------
    P, Q, kernel, epsilon, weights : as :func:`loo_residuals`.
    grid : candidate lambdas (input kernel units); default :data:`RELATIVE_GRID` times
        ``max |Phi|`` of the centres.

    Returns
    -------
    lam : the chosen lambda (the smallest on ties), table : ``{"lambda": [...], "loo_rms": [...]}``.
    """
    eps = rbf_fit(P, Q, kernel, epsilon, 0.0, weights).epsilon  # validates the input once
    P = np.asarray(P, dtype=np.float64)
    Q = np.asarray(Q, dtype=np.float64)
    if grid is None:
        grid = RELATIVE_GRID * float(np.max(np.abs(kernel_matrix(P, P, kernel, eps))))
    grid = np.asarray(grid, dtype=np.float64)
    if grid.ndim != 1 or grid.size == 0 or not np.all(np.isfinite(grid)) or np.any(grid < 0):
        raise FieldError("smoothing", "the lambda grid must be finite values >= 0")
    rms = []
    for lam in grid:
        try:
            e = _loo(P, Q, kernel, eps, float(lam), weights)
            rms.append(float(np.sqrt(np.mean(np.sum(e * e, axis=1)))))
        except np.linalg.LinAlgError:
            rms.append(np.inf)
    rms = np.asarray(rms)
    k = int(np.argmin(rms))
    return float(grid[k]), {"lambda": grid.tolist(), "loo_rms": rms.tolist()}
