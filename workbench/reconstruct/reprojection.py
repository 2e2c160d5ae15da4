"""Reprojection of world points into distorted pixels, with the analytic Jacobian d(uv)/d(X).

The residual every refinement in the workbench minimises is the one COLMAP's bundle adjuster
minimises: ``r = project(X) - x_observed`` in **distorted** pixel coordinates, where
``project`` is ``K * distort(X_c[:2] / X_c[2])`` and ``distort`` is OpenCV's (and COLMAP's
``OPENCV`` model's) radial-tangential ``(k1, k2, p1, p2)``. Refining in undistorted pixels
instead would weight each observation by the local lens scale and would not be the same
least-squares problem; the projection of the point is cheap to differentiate, so we keep the
observed pixels as they are.
"""

from __future__ import annotations

import numpy as np

from workbench.rig.camera import Camera


def project_jacobian(cam: Camera, X: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Project world points and differentiate the pixel position with respect to the point.

    Parameters
    ----------
    cam : the camera (K, distortion, R, t).
    X : (N, 3) world points, mm.

    Returns
    -------
    uv : (N, 2) distorted pixel coordinates ((0, 0) = centre of the top-left pixel).
    J : (N, 2, 3) d(uv)/d(X), px per mm.
    depth : (N,) camera-frame z, mm (<= 0: behind the camera; uv and J are then meaningless).
    """
    Xc = cam.to_camera(X)
    z = Xc[:, 2]
    zs = np.where(np.abs(z) > 1e-300, z, 1e-300)
    x, y = Xc[:, 0] / zs, Xc[:, 1] / zs
    # d(x, y)/d(Xc): (N, 2, 3)
    Jp = np.zeros((len(X), 2, 3))
    Jp[:, 0, 0] = 1 / zs
    Jp[:, 0, 2] = -x / zs
    Jp[:, 1, 1] = 1 / zs
    Jp[:, 1, 2] = -y / zs
    if cam.dist.size:
        k1, k2, p1, p2 = cam.dist
        r2 = x * x + y * y
        radial = 1 + k1 * r2 + k2 * r2 * r2
        dr = 2 * k1 + 4 * k2 * r2
        xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
        yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
        Jd = np.empty((len(X), 2, 2))
        Jd[:, 0, 0] = radial + x * dr * x + 2 * p1 * y + 6 * p2 * x
        Jd[:, 0, 1] = x * dr * y + 2 * p1 * x + 2 * p2 * y
        Jd[:, 1, 0] = y * dr * x + 2 * p1 * x + 2 * p2 * y
        Jd[:, 1, 1] = radial + y * dr * y + 6 * p1 * y + 2 * p2 * x
        Jn = Jd @ Jp
    else:
        xd, yd = x, y
        Jn = Jp
    K2 = cam.K[:2, :2]
    uv = np.column_stack([K2[0, 0] * xd + K2[0, 1] * yd + cam.K[0, 2], K2[1, 1] * yd + cam.K[1, 2]])
    J = K2 @ Jn @ cam.R  # (2,2) @ (N,2,3) @ (3,3)
    return uv, J, z
