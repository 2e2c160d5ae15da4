"""Two-view geometry: normalized 8-point F, E = K2^T F K1, its decomposition, Sampson error (paper Sec. 2.1).

The paper relates the cameras through the fundamental matrix from the normalized 8-point
algorithm (Hartley & Zisserman, Alg. 11.1), then E = K2^T F K1 and R, t from E with the
four-fold ambiguity resolved by cheirality. Choices the paper leaves open:

- Convention: ``x2^T F x1 = 0`` for pixels x1 in camera 1 and x2 in camera 2 (OpenCV's).
  F is returned with ||F||_F = 1 and rank 2 (the smallest singular value zeroed).
- The pixels must be undistorted first (:meth:`Camera.undistort_pixels`): F models pinholes.
- Before decomposition E is projected onto the essential manifold (singular values (1, 1, 0)).
- Cheirality picks, of the four (R, t), the one that puts the most triangulated
  correspondences in front of both cameras (a count, so a few noisy points cannot flip it).
- The points the cheirality test and the metric scale need are triangulated by the project's
  one linear triangulation (:func:`workbench.reconstruct.triangulate.triangulate_linear`, via
  :func:`triangulate_pair`), not a copy of it.
- ``t`` from E has unit length; :func:`metric_scale` fixes it from known 3D distances
  between the observed target points (the board's square size / the object's geometry).
"""

from __future__ import annotations

import numpy as np

from workbench.calib.dlt import normalize_points
from workbench.core.camera import Camera
from workbench.core.errors import FieldError
from workbench.reconstruct.triangulate import triangulate_linear


def fundamental_8point(x1: np.ndarray, x2: np.ndarray) -> np.ndarray:
    """Fundamental matrix by the normalized 8-point algorithm.

    Parameters
    ----------
    x1, x2 : (N, 2) corresponding undistorted pixels in cameras 1 and 2, N >= 8.

    Returns
    -------
    F : (3, 3) rank 2, ||F||_F = 1, with ``[x2, 1] F [x1, 1]^T = 0``.

    Raises
    ------
    FieldError : (field ``points``) fewer than 8 correspondences.
    """
    x1 = np.asarray(x1, dtype=np.float64)
    x2 = np.asarray(x2, dtype=np.float64)
    if len(x1) != len(x2):
        raise ValueError(f"x1 and x2 differ in length: {len(x1)} vs {len(x2)}")
    if len(x1) < 8:
        raise FieldError("points", f"the 8-point algorithm needs at least 8 correspondences, got {len(x1)}")
    n1, T1 = normalize_points(x1)
    n2, T2 = normalize_points(x2)
    A = np.column_stack(
        [n2[:, 0] * n1[:, 0], n2[:, 0] * n1[:, 1], n2[:, 0], n2[:, 1] * n1[:, 0], n2[:, 1] * n1[:, 1], n2[:, 1], n1[:, 0], n1[:, 1], np.ones(len(n1))]
    )
    _, _, Vt = np.linalg.svd(A, full_matrices=False)
    Fn = Vt[-1].reshape(3, 3)
    U, s, Vt = np.linalg.svd(Fn)
    Fn = U @ np.diag([s[0], s[1], 0.0]) @ Vt
    F = T2.T @ Fn @ T1
    return F / np.linalg.norm(F)


def essential_from_fundamental(F: np.ndarray, K1: np.ndarray, K2: np.ndarray) -> np.ndarray:
    """E = K2^T F K1, projected onto the essential manifold (singular values 1, 1, 0)."""
    E = K2.T @ F @ K1
    U, _, Vt = np.linalg.svd(E)
    return U @ np.diag([1.0, 1.0, 0.0]) @ Vt


def fundamental_from_cameras(K1, R1, t1, K2, R2, t2) -> np.ndarray:
    """F (3, 3), ||F|| = 1, of two calibrated pinholes (cam_from_world R, t each)."""
    R = R2 @ R1.T
    t = t2 - R @ t1
    tx = np.array([[0, -t[2], t[1]], [t[2], 0, -t[0]], [-t[1], t[0], 0]])
    F = np.linalg.inv(K2).T @ tx @ R @ np.linalg.inv(K1)
    return F / np.linalg.norm(F)


def decompose_essential(E: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """The four (R, t) of an essential matrix (camera 2 from camera 1; ||t|| = 1).

    Returns
    -------
    list of 4 (R (3, 3) det +1, t (3,)): (Ra, t), (Ra, -t), (Rb, t), (Rb, -t).
    """
    U, _, Vt = np.linalg.svd(E)
    if np.linalg.det(U) < 0:
        U = -U
    if np.linalg.det(Vt) < 0:
        Vt = -Vt
    W = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    Ra, Rb = U @ W @ Vt, U @ W.T @ Vt
    t = U[:, 2]
    return [(Ra, t), (Ra, -t), (Rb, t), (Rb, -t)]


def triangulate_pair(R: np.ndarray, t: np.ndarray, xn1: np.ndarray, xn2: np.ndarray) -> np.ndarray:
    """Linear triangulation of N correspondences between camera 1 = [I | 0] and camera 2 = [R | t].

    Parameters
    ----------
    R : (3, 3), t : (3,) camera 2 from camera 1.
    xn1, xn2 : (N, 2) normalized (K^-1, undistorted) coordinates in cameras 1 and 2.

    Returns
    -------
    (N, 3) points in camera 1's frame (units of t), by the project's one linear triangulation
    (:func:`workbench.reconstruct.triangulate.triangulate_linear`) on two unit-K pinholes.
    """
    cams = [Camera(f"c{k}", 2, 2, np.eye(3), Rk, tk, np.zeros(0), "PINHOLE") for k, (Rk, tk) in enumerate(((np.eye(3), np.zeros(3)), (R, t)))]
    x = np.stack([np.asarray(xn1, dtype=np.float64), np.asarray(xn2, dtype=np.float64)])
    return triangulate_linear(cams, x, np.ones(x.shape[:2], dtype=bool))


def pose_from_essential(E: np.ndarray, xn1: np.ndarray, xn2: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """Resolve the four-fold ambiguity of E by cheirality.

    Parameters
    ----------
    E : (3, 3) essential matrix, ``[xn2, 1] E [xn1, 1]^T = 0``.
    xn1, xn2 : (N, 2) normalized (K^-1, undistorted) coordinates in cameras 1 and 2.

    Returns
    -------
    R : (3, 3), t : (3,) unit — camera 2 from camera 1 (``X2 = R X1 + t``).
    n_front : number of points in front of both cameras for the chosen pose.
    """
    best = None
    for R, t in decompose_essential(E):
        X = triangulate_pair(R, t, xn1, xn2)
        z1 = X[:, 2]
        z2 = X @ R[2] + t[2]
        n = int(np.sum((z1 > 0) & (z2 > 0)))
        if best is None or n > best[2]:
            best = (R, t, n)
    return best


def metric_scale(X_rec: np.ndarray, X_known: np.ndarray, group: np.ndarray | None = None) -> float:
    """Scale s minimising sum |s d_rec - d_known|^2 over point-pair distances.

    Parameters
    ----------
    X_rec : (N, 3) points triangulated with a unit baseline.
    X_known : (N, 3) the same points in a metric frame (mm); only distances within one
        group are compared (a board's points are rigid only within one pose).
    group : (N,) int, the rigid body (board pose / object) of each point; None = one body.

    Returns
    -------
    s : float, mm per unit of the reconstruction.
    """
    group = np.zeros(len(X_rec), dtype=int) if group is None else np.asarray(group)
    num = den = 0.0
    for g in np.unique(group):
        idx = np.flatnonzero(group == g)
        if len(idx) < 2:
            continue
        i, j = np.triu_indices(len(idx), 1)
        d_rec = np.linalg.norm(X_rec[idx[i]] - X_rec[idx[j]], axis=1)
        d_kn = np.linalg.norm(X_known[idx[i]] - X_known[idx[j]], axis=1)
        num += float(d_rec @ d_kn)
        den += float(d_rec @ d_rec)
    if den == 0:
        raise ValueError("metric_scale needs at least two points of one rigid body")
    return num / den


def sampson_distance(F: np.ndarray, x1: np.ndarray, x2: np.ndarray) -> np.ndarray:
    """First-order geometric distance to the epipolar constraint.

    Parameters
    ----------
    F : (3, 3), ``x2^T F x1 = 0``.
    x1, x2 : (N, 2) undistorted pixels.

    Returns
    -------
    (N,) Sampson distance in pixels: sqrt((x2^T F x1)^2 / ((F x1)_1^2 + (F x1)_2^2 + (F^T x2)_1^2 + (F^T x2)_2^2)).
    """
    h1 = np.column_stack([x1, np.ones(len(x1))])
    h2 = np.column_stack([x2, np.ones(len(x2))])
    Fx1 = h1 @ F.T
    Ftx2 = h2 @ F
    num = np.sum(h2 * Fx1, axis=1) ** 2
    den = Fx1[:, 0] ** 2 + Fx1[:, 1] ** 2 + Ftx2[:, 0] ** 2 + Ftx2[:, 1] ** 2
    return np.sqrt(num / den)
