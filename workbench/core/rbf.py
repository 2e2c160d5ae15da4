"""Radial basis function interpolation with an affine term, Eq. (2)-(5), in any dimension.

The deformation of the generic model (3D, paper Sec. 2.2; docs/method.md#rbf-warp) and the silhouette warp of the
texture stage (2D, Sec. 2.3; docs/method.md#silhouette-warp) are the same object: centres ``P (n, d)`` mapped to targets
``Q (n, d)`` by

    f(x) = sum_i c_i phi(eps |x - p_i|) + M x + t                            (2)

with ``c`` (n, d), ``M`` (d, d), ``t`` (d,) solving the saddle-point system ``A X = B`` of
Eq. (3)-(5), ``A = [[Phi + lambda W^-1, P1], [P1^T, 0]]``, ``P1 = [p_i^T 1]``.

Choices the paper leaves open (documented here, tested in tests/core/test_core_rbf.py)
---------------------------------------------------------------------------------
* **Kernel sign.** Every kernel is signed so that ``Phi`` is conditionally positive definite
  of order <= 2 (``linear`` is ``-r``, ``multiquadric`` ``-sqrt(1 + (eps r)^2)``), the same
  convention as ``scipy.interpolate.RBFInterpolator``.  The interpolant (``smoothing = 0``) is
  the same for either sign; with smoothing, this sign makes ``lambda`` a true penalty
  (the projected matrix stays positive definite) and our results equal SciPy's.
* **Shape parameter.** The kernel is evaluated at ``eps * r`` (r in input units, mm).  For
  ``linear``, ``cubic`` and ``thin_plate`` ``eps`` defaults to 1 (it only rescales ``lambda``);
  for ``gaussian``, ``multiquadric``, ``inverse_multiquadric`` and ``inverse_quadratic`` it
  defaults to ``1 / mean nearest-neighbour distance of the centres`` (Hardy's rule of thumb:
  kernel width comparable to the landmark spacing).
* **Smoothing.** ``lambda`` is added to the diagonal of ``Phi`` (``Phi + lambda I``, a ridge
  penalty on the kernel part: the affine part is never penalised); optional per-centre weights
  ``w_i`` (e.g. ``1 / sigma_i^2`` from triangulation) make it ``lambda / w_i``.
* **Solver: null-space method with Cholesky** (instead of the paper's pseudo-inverse).
  With a QR factorisation ``P1 = [Q1 Q2] [R; 0]``, every ``c = Q2 z`` satisfies the side
  condition ``P1^T c = 0``, so the saddle system reduces to the symmetric positive definite
  ``(Q2^T Phi Q2) z = Q2^T Q`` (definite for these kernels and distinct centres), solved by
  Cholesky, then ``R a = Q1^T (Q - Phi c)``.  This is backward stable, costs ``O(n^3)`` like LU,
  never forms the indefinite saddle matrix, and turns degeneracy into two separate, explainable
  tests: the affine block (``R``) and the kernel block (Cholesky).  The pseudo-inverse
  (``lstsq``) is the fallback when Cholesky fails (ill-conditioned kernel), recorded in
  ``RBF.solver``.
* **Conditioning.**  The polynomial columns use centred coordinates scaled to unit RMS radius
  (the column space and therefore ``f`` are unchanged); ``Phi`` is divided by its largest
  entry.  ``RBF.cond`` is the 2-norm condition number of the projected matrix actually
  factorised; ``RBF.cond_saddle`` that of the full (scaled) saddle matrix ``A`` of Eq. (3),
  which is what a pseudo-inverse of ``A`` would face.  Values above ``COND_WARN`` are reported
  through ``RBF.ill_conditioned``.
* **Degenerate input** raises :class:`~workbench.core.errors.FieldError`: NaN/inf, fewer than
  ``d + 1`` affinely independent centres (coplanar in 3D, collinear in 2D), duplicated centres
  (closer than ``1e-9`` of the point-cloud radius).
* **Evaluation** uses exact coordinate differences (``scipy.spatial.distance.cdist``, no
  ``|x|^2 - 2 x.p + |p|^2`` cancellation near the centres) in chunks of rows.

See also: :func:`workbench.core.similarity.umeyama` (similarity), :mod:`workbench.fit.model_fit`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import scipy.linalg as sla
from scipy.spatial import cKDTree
from scipy.spatial.distance import cdist

from workbench.core.errors import FieldError

COND_WARN = 1e12
"""A condition number above this is flagged as ill-conditioned."""

DUPLICATE_TOL = 1e-9
"""Centres closer than this fraction of the RMS radius of the centres are duplicates."""

AFFINE_TOL = 1e-9
"""Smallest/largest singular value of the centred centres below this: affinely dependent."""


def _neg_sqrt(s: np.ndarray) -> np.ndarray:
    np.sqrt(s, out=s)
    return np.negative(s, out=s)


def _cubic(s: np.ndarray) -> np.ndarray:
    r = np.sqrt(s)
    return np.multiply(s, r, out=s)


def _thin_plate(s: np.ndarray) -> np.ndarray:
    # r^2 log r = s log(s) / 2, with the limit 0 at s = 0.
    out = np.log(s, out=np.zeros_like(s), where=s > 0)
    out *= s
    out *= 0.5
    return out


def _gaussian(s: np.ndarray) -> np.ndarray:
    np.negative(s, out=s)
    return np.exp(s, out=s)


def _multiquadric(s: np.ndarray) -> np.ndarray:
    s += 1.0
    return _neg_sqrt(s)


def _inverse_multiquadric(s: np.ndarray) -> np.ndarray:
    s += 1.0
    np.sqrt(s, out=s)
    return np.reciprocal(s, out=s)


def _inverse_quadratic(s: np.ndarray) -> np.ndarray:
    s += 1.0
    return np.reciprocal(s, out=s)


KERNELS: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "linear": _neg_sqrt,
    "cubic": _cubic,
    "thin_plate": _thin_plate,
    "gaussian": _gaussian,
    "multiquadric": _multiquadric,
    "inverse_multiquadric": _inverse_multiquadric,
    "inverse_quadratic": _inverse_quadratic,
}
"""Kernel name -> phi as a function of ``s = (eps r)^2`` (may work in place on ``s``)."""

SCALE_FREE = ("linear", "cubic", "thin_plate")
"""Kernels whose ``epsilon`` defaults to 1 (no intrinsic length scale)."""

SCIPY_NAMES = {
    "linear": "linear",
    "cubic": "cubic",
    "thin_plate": "thin_plate_spline",
    "gaussian": "gaussian",
    "multiquadric": "multiquadric",
    "inverse_multiquadric": "inverse_multiquadric",
    "inverse_quadratic": "inverse_quadratic",
}
"""Our kernel names -> ``scipy.interpolate.RBFInterpolator`` kernel names (same sign and eps)."""

_CHUNK_ENTRIES = 1 << 17
"""Evaluation works on blocks of about this many (row, centre) kernel entries."""


def kernel_matrix(X: np.ndarray, P: np.ndarray, kernel: str, epsilon: float) -> np.ndarray:
    """Kernel matrix ``phi(eps |x_i - p_j|)``.

    Parameters
    ----------
    X : (m, d) float points.
    P : (n, d) float centres.
    kernel : str, a key of :data:`KERNELS`.
    epsilon : float shape parameter (1 / input units).

    Returns
    -------
    (m, n) float64.
    """
    s = cdist(X, P, "sqeuclidean")
    if epsilon != 1.0:
        s *= epsilon * epsilon
    return KERNELS[kernel](s)


@dataclass(frozen=True)
class RBF:
    """A fitted RBF with affine term, Eq. (2): ``f(x) = sum_i c_i phi(eps|x - p_i|) + M x + t``.

    Attributes
    ----------
    centers : (n, d) float64 centres p_i (input units).
    coeffs : (n, d) float64 kernel weights c_i.
    M : (d, d) float64 linear part; t : (d,) float64 translation (``x @ M.T + t``).
    kernel : str; epsilon : float; smoothing : float; weights : (n,) float64 or None.
    cond : float 2-norm condition number of the projected kernel matrix that was factorised.
    cond_saddle : float 2-norm condition number of the scaled saddle matrix A of Eq. (3).
    solver : str ``"cholesky"`` (null-space method) or ``"lstsq"`` (pseudo-inverse fallback).
    """

    centers: np.ndarray
    coeffs: np.ndarray
    M: np.ndarray
    t: np.ndarray
    kernel: str
    epsilon: float
    smoothing: float
    weights: np.ndarray | None
    cond: float
    cond_saddle: float
    solver: str

    @property
    def dim(self) -> int:
        """Dimension d of the domain and range."""
        return self.centers.shape[1]

    @property
    def ill_conditioned(self) -> bool:
        """True when ``cond`` or ``cond_saddle`` exceeds :data:`COND_WARN`."""
        return max(self.cond, self.cond_saddle) > COND_WARN

    def affine(self, X: np.ndarray) -> np.ndarray:
        """(m, d) the affine part ``M x + t`` alone."""
        return np.asarray(X, dtype=np.float64) @ self.M.T + self.t

    def __call__(self, X: np.ndarray, chunk: int | None = None) -> np.ndarray:
        """Evaluate f at ``X (m, d)`` -> ``(m, d)`` float64, in row chunks (``chunk`` rows)."""
        X = np.asarray(X, dtype=np.float64)
        if X.ndim != 2 or X.shape[1] != self.dim:
            raise ValueError(f"RBF of dimension {self.dim} evaluated at an array of shape {X.shape}")
        n = len(self.centers)
        rows = chunk or max(1, _CHUNK_ENTRIES // max(n, 1))
        out = self.affine(X)
        if self.kernel == "linear":  # phi(eps r) = -eps r: fold -eps into the weights, skip a pass
            coeffs = -self.epsilon * self.coeffs
            for s in range(0, len(X), rows):
                out[s : s + rows] += cdist(X[s : s + rows], self.centers) @ coeffs
            return out
        for s in range(0, len(X), rows):
            K = kernel_matrix(X[s : s + rows], self.centers, self.kernel, self.epsilon)
            out[s : s + rows] += K @ self.coeffs
        return out


def default_epsilon(P: np.ndarray, kernel: str) -> float:
    """Default shape parameter: 1 for scale-free kernels, else 1 / mean nearest-neighbour distance."""
    if kernel in SCALE_FREE:
        return 1.0
    d, _ = cKDTree(P).query(P, k=2)
    return float(1.0 / np.mean(d[:, 1]))


def check_centers(P: np.ndarray, Q: np.ndarray | None = None) -> None:
    """Raise :class:`~workbench.core.errors.FieldError` (field ``centers`` or ``targets``) for
    NaN/inf, duplicated or affinely dependent centres.

    Parameters
    ----------
    P : (n, d) centres; Q : (n, d) targets or None.
    """
    P = np.asarray(P, dtype=np.float64)
    if P.ndim != 2 or P.shape[0] == 0 or P.shape[1] == 0:
        raise FieldError("centers", f"expected an (n, d) array of centres, got shape {P.shape}")
    n, d = P.shape
    if Q is not None:
        Q = np.asarray(Q, dtype=np.float64)
        if Q.shape != P.shape:
            raise FieldError("targets", f"expected shape {P.shape} like the centres, got {Q.shape}")
        if not np.all(np.isfinite(Q)):
            rows = np.flatnonzero(~np.all(np.isfinite(Q), axis=1))
            raise FieldError("targets", f"NaN or inf in target rows {rows[:10].tolist()}")
    if not np.all(np.isfinite(P)):
        rows = np.flatnonzero(~np.all(np.isfinite(P), axis=1))
        raise FieldError("centers", f"NaN or inf in centre rows {rows[:10].tolist()}")
    if n < d + 1:
        raise FieldError("centers", f"{n} centres; the affine term in {d}D needs at least {d + 1}")
    C = P - P.mean(axis=0)
    radius = float(np.sqrt(np.mean(np.sum(C * C, axis=1))))
    pairs = cKDTree(P).query_pairs(max(DUPLICATE_TOL * radius, 1e-300), output_type="ndarray")
    if radius == 0 or len(pairs):
        shown = pairs[:5].tolist() if len(pairs) else [[0, 1]]
        raise FieldError("centers", f"duplicated centres (index pairs {shown}); remove or merge them")
    sv = np.linalg.svd(C, compute_uv=False)
    if sv[-1] <= AFFINE_TOL * sv[0]:
        what = {2: "collinear", 3: "coplanar"}.get(d, "affinely dependent")
        raise FieldError(
            "centers",
            f"the {n} centres are {what} (singular values {sv[-1]:.3g} / {sv[0]:.3g}); "
            f"the affine term needs {d + 1} affinely independent centres",
        )


def rbf_fit(
    P: np.ndarray,
    Q: np.ndarray,
    kernel: str = "linear",
    epsilon: float | None = None,
    smoothing: float = 0.0,
    weights: np.ndarray | None = None,
) -> RBF:
    """Fit the RBF with affine term of Eq. (2)-(5) mapping centres ``P`` to targets ``Q``.

    Parameters
    ----------
    P : (n, d) float centres p_i (e.g. generic-model landmark vertices, mm).
    Q : (n, d) float targets q_i (e.g. triangulated landmarks, mm).
    kernel : one of :data:`KERNELS` (default ``"linear"``: phi(r) = -r, biharmonic in 3D).
    epsilon : shape parameter (1/mm); None -> :func:`default_epsilon`.
    smoothing : lambda >= 0 added to the diagonal of Phi (0: exact interpolation).
    weights : (n,) positive per-centre weights or None; the diagonal becomes ``lambda / w_i``.

    Returns
    -------
    RBF with ``f(P) == Q`` when ``smoothing == 0``.

    Raises
    ------
    FieldError
        (a ``ValueError``, ``field`` the parameter) Unknown kernel, bad epsilon/smoothing/weights,
        NaN, duplicated or affinely dependent centres (see :func:`check_centers`).

    Notes
    -----
    Eq. (3)-(5) solved by the null-space method (module docstring). Cost ``O(n^3 + n^2 d)``.
    """
    P, Q, eps, w = _checked(P, Q, kernel, epsilon, smoothing, weights)
    n, d = P.shape
    # Polynomial block in centred, unit-RMS coordinates (same column space as [p 1]).
    mean = P.mean(axis=0)
    scale = float(np.sqrt(np.mean(np.sum((P - mean) ** 2, axis=1))))
    P1 = np.hstack([np.ones((n, 1)), (P - mean) / scale])
    Phi = kernel_matrix(P, P, kernel, eps)
    if smoothing:
        Phi[np.diag_indices(n)] += smoothing / w if w is not None else smoothing
    kscale = float(np.max(np.abs(Phi))) or 1.0
    Phi /= kscale
    c, a, cond, solver = _null_space_solve(Phi, P1, Q)

    A = np.block([[Phi, P1], [P1.T, np.zeros((d + 1, d + 1))]])
    ev = np.abs(np.linalg.eigvalsh(A))  # A is symmetric: |eigenvalues| are its singular values
    cond_saddle = float(ev.max() / ev.min()) if ev.min() > 0 else np.inf

    # Back to input units: f(x) = phi(x) @ (c / kscale) + a0 + ((x - mean) / scale) @ a1.
    a0, a1 = a[0], a[1:]
    M = (a1 / scale).T
    t = a0 - mean @ (a1 / scale)
    return RBF(
        centers=P, coeffs=c / kscale, M=M, t=t, kernel=kernel, epsilon=eps, smoothing=float(smoothing),
        weights=w, cond=cond, cond_saddle=cond_saddle, solver=solver,
    )


def _checked(P, Q, kernel: str, epsilon: float | None, smoothing: float, weights):
    """Validated (P (n, d) float64 C-contiguous, Q (n, d) float64, epsilon, weights (n,) or None)
    of :func:`rbf_fit`; raises :class:`~workbench.core.errors.FieldError`."""
    if kernel not in KERNELS:
        raise FieldError("kernel", f"unknown kernel {kernel!r}; expected one of {sorted(KERNELS)}")
    check_centers(P, Q)
    P = np.ascontiguousarray(P, dtype=np.float64)
    Q = np.asarray(Q, dtype=np.float64)
    n = len(P)
    if not (np.isfinite(smoothing) and smoothing >= 0):
        raise FieldError("smoothing", f"expected a finite value >= 0, got {smoothing}")
    eps = default_epsilon(P, kernel) if epsilon is None else float(epsilon)
    if not (np.isfinite(eps) and eps > 0):
        raise FieldError("epsilon", f"expected a finite value > 0, got {epsilon}")
    w = None
    if weights is not None:
        w = np.asarray(weights, dtype=np.float64).reshape(-1)
        if w.shape != (n,) or not np.all(np.isfinite(w)) or np.any(w <= 0):
            raise FieldError("weights", f"expected {n} finite positive weights")
    return P, Q, eps, w


def _null_space_solve(Phi: np.ndarray, P1: np.ndarray, Q: np.ndarray):
    """Solve the saddle system of Eq. (3) by the null-space method.

    ``Phi`` (n, n) scaled kernel matrix, ``P1`` (n, d + 1) polynomial block, ``Q`` (n, d)
    targets. Returns kernel weights c (n, d), affine coefficients a (d + 1, d), the condition
    number of the projected matrix and the solver used (``"cholesky"``, or ``"lstsq"`` when
    the projected matrix is not positive definite).
    """
    d = P1.shape[1] - 1
    Qf, R = np.linalg.qr(P1, mode="complete")
    Q1, Q2, R = Qf[:, : d + 1], Qf[:, d + 1 :], R[: d + 1]
    G = Q2.T @ Phi @ Q2
    G = 0.5 * (G + G.T)
    solver = "cholesky"
    if G.size:
        ev = np.linalg.eigvalsh(G)
        cond = float(abs(ev[-1]) / abs(ev[0])) if ev[0] > 0 else np.inf
        try:
            z = sla.cho_solve(sla.cho_factor(G, lower=True, check_finite=False), Q2.T @ Q, check_finite=False)
        except np.linalg.LinAlgError:
            z = np.linalg.lstsq(G, Q2.T @ Q, rcond=None)[0]
            solver = "lstsq"
    else:  # n == d + 1: the affine map alone interpolates.
        cond, z = 1.0, np.zeros((0, d))
    c = Q2 @ z
    a = np.linalg.solve(R, Q1.T @ (Q - Phi @ c))  # (d+1)x(d+1) upper triangular
    return c, a, cond, solver
