"""Camera resection by the normalized DLT and RQ decomposition of the projection matrix (paper Sec. 2.1).

The paper computes each camera's 3x4 projection matrix P from 3D-2D correspondences of a
calibration object and decomposes it into K and [R|t]. Choices the paper leaves open:

- Normalization (Hartley & Zisserman, Alg. 7.1): 2D points are moved to their centroid and
  scaled to mean distance sqrt(2); 3D points to mean distance sqrt(3). Without it the
  2N x 12 system is badly conditioned at pixel and millimetre magnitudes.
- The solution is the right singular vector of the smallest singular value (||p|| = 1); it
  minimises the algebraic error only, so the calibrate stage refines it afterwards
  (reprojection error, distortion included: :mod:`workbench.calib.refine`).
- Degenerate input is refused up front: fewer than 6 points, or points (nearly) on one
  plane (the smallest principal axis below 1e-4 of the largest), since a planar target
  leaves P undetermined (a one-parameter family of solutions).
- The RQ decomposition returns K with a positive diagonal and R with det +1 (the sign of P is
  chosen so that det(M) > 0, M = P[:, :3]); K is scaled to K[2, 2] = 1. The skew K[0, 1] of
  the DLT is returned as is; :func:`zero_skew` drops it for the Camera model (zero skew).
"""

from __future__ import annotations

import numpy as np

from workbench.core.errors import FieldError

MIN_POINTS = 6


def normalize_points(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Similarity normalization of points (Hartley & Zisserman).

    Parameters
    ----------
    x : (N, d) points, d = 2 or 3.

    Returns
    -------
    xn : (N, d) normalized points: centroid 0, mean distance sqrt(d).
    T : (d+1, d+1) the similarity with ``[xn, 1]^T = T [x, 1]^T``.
    """
    x = np.asarray(x, dtype=np.float64)
    d = x.shape[1]
    c = x.mean(axis=0)
    mean_dist = np.linalg.norm(x - c, axis=1).mean()
    s = np.sqrt(d) / mean_dist if mean_dist > 0 else 1.0
    T = np.eye(d + 1)
    T[:d, :d] *= s
    T[:d, d] = -s * c
    return (x - c) * s, T


def check_non_coplanar(X: np.ndarray, field: str = "points") -> None:
    """Raise :class:`~workbench.core.errors.FieldError` (its ``field`` the one given) when the 3D
    points (N, 3) are too few or (nearly) coplanar."""
    X = np.asarray(X, dtype=np.float64)
    if len(X) < MIN_POINTS:
        raise FieldError(field, f"DLT needs at least {MIN_POINTS} 3D-2D correspondences, got {len(X)}")
    sv = np.linalg.svd(X - X.mean(axis=0), compute_uv=False)
    if sv[0] == 0 or sv[2] < 1e-4 * sv[0]:
        raise FieldError(field, "the 3D points are coplanar (or collinear); DLT needs a non-planar calibration object")


def dlt_projection(X: np.ndarray, uv: np.ndarray, field: str = "points") -> np.ndarray:
    """Projection matrix from 3D-2D correspondences by the normalized DLT.

    Parameters
    ----------
    X : (N, 3) world points, mm (N >= 6, not coplanar).
    uv : (N, 2) their pixels (undistorted; OpenCV convention).
    field : named in the :class:`~workbench.core.errors.FieldError` of degenerate input.

    Returns
    -------
    P : (3, 4) with ``[uv, 1]^T ~ P [X, 1]^T``, ||P||_F = 1.

    Raises
    ------
    FieldError : fewer than 6 points, or coplanar points.
    """
    X = np.asarray(X, dtype=np.float64)
    uv = np.asarray(uv, dtype=np.float64)
    if X.shape != (len(uv), 3) or uv.shape[1:] != (2,):
        raise ValueError(f"expected X (N, 3) and uv (N, 2), got {X.shape} and {uv.shape}")
    check_non_coplanar(X, field)
    Xn, T3 = normalize_points(X)
    xn, T2 = normalize_points(uv)
    n = len(X)
    Xh = np.column_stack([Xn, np.ones(n)])
    A = np.zeros((2 * n, 12))
    A[0::2, 0:4] = Xh
    A[0::2, 8:12] = -xn[:, :1] * Xh
    A[1::2, 4:8] = Xh
    A[1::2, 8:12] = -xn[:, 1:] * Xh
    _, _, Vt = np.linalg.svd(A, full_matrices=False)
    Pn = Vt[-1].reshape(3, 4)
    P = np.linalg.solve(T2, Pn @ T3)
    return P / np.linalg.norm(P)


def rq3(M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """RQ decomposition of a 3x3 matrix: ``M = K @ R``.

    Parameters
    ----------
    M : (3, 3) with det(M) > 0.

    Returns
    -------
    K : (3, 3) upper triangular with a positive diagonal.
    R : (3, 3) orthonormal with det(R) = +1.
    """
    M = np.asarray(M, dtype=np.float64)
    if np.linalg.det(M) <= 0:
        raise ValueError("rq3 needs det(M) > 0 (negate the projection matrix first)")
    # QR of the row-reversed transpose gives RQ of M (E reverses rows / columns).
    E = np.eye(3)[::-1]
    Q, U = np.linalg.qr((E @ M).T)
    K = E @ U.T @ E
    R = E @ Q.T
    S = np.diag(np.sign(np.diag(K)))
    K, R = K @ S, S @ R
    return K, R


def decompose_projection(P: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Split a projection matrix into intrinsics and pose: ``P ~ K [R | t]``.

    Parameters
    ----------
    P : (3, 4) projection matrix (any scale and sign).

    Returns
    -------
    K : (3, 3) upper triangular, positive diagonal, K[2, 2] = 1 (skew kept).
    R : (3, 3) rotation world -> camera, det +1.
    t : (3,) translation world -> camera (in the units of the points P was made from).
    """
    P = np.asarray(P, dtype=np.float64)
    if np.linalg.det(P[:, :3]) < 0:
        P = -P
    K, R = rq3(P[:, :3])
    t = np.linalg.solve(K, P[:, 3])
    return K / K[2, 2], R, t


def zero_skew(K: np.ndarray) -> np.ndarray:
    """(3, 3) copy of K with the skew K[0, 1] set to zero (the Camera model has none)."""
    K = np.array(K, dtype=np.float64)
    K[0, 1] = 0.0
    return K
