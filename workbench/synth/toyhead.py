"""A toy head: an ellipsoid with a nose bump and iBUG-68 landmarks on its surface.

For tests and for a rig without any head model at hand: it is cheap to build and to render, and
its landmarks sit exactly on the surface (placed by casting rays from the front). It does not
look like a person; the generic head and its subjects do.
"""

from __future__ import annotations

import numpy as np
import open3d as o3d

from workbench.core.rayscene import RayScene

RADII = np.array([75.0, 100.0, 92.0])
"""Semi-axes of the skull ellipsoid (x, y, z), mm."""


def toy_head(resolution: int = 40) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    """Build the toy head.

    Returns
    -------
    V : (#V, 3) mm (head frame: +y up, +z forward, origin at the ellipsoid centre),
    F : (#F, 3) int32 outward-wound triangles,
    landmarks : name -> (3,) point on the surface ("0".."67").
    """
    s = o3d.geometry.TriangleMesh.create_sphere(radius=1.0, resolution=resolution)
    V = np.asarray(s.vertices) * RADII
    F = np.asarray(s.triangles).astype(np.int32)
    # Nose: a ridge along the midline in front, widest at its base.
    nose = 22.0 * np.exp(-(V[:, 0] / 9.0) ** 2 - ((V[:, 1] + 5.0) / 22.0) ** 2) * (V[:, 2] > 0)
    V = V + nose[:, None] * np.array([0.0, 0.0, 1.0])
    scene = RayScene(V, F)
    xy = _layout()
    origins = np.column_stack([xy, np.full(len(xy), 400.0)])
    hits = scene.cast(origins, np.tile([0.0, 0.0, -1.0], (len(xy), 1)))
    P = origins + hits.t[:, None] * np.array([0.0, 0.0, -1.0])
    return V, F, {str(i): P[i] for i in range(68)}


def _layout() -> np.ndarray:
    """(68, 2) frontal (x, y) positions of the iBUG-68 points on the toy face, mm (x to the subject's left)."""
    def arc(n, cx, cy, rx, ry, a0, a1):
        a = np.radians(np.linspace(a0, a1, n))
        return np.column_stack([cx + rx * np.cos(a), cy + ry * np.sin(a)])

    jaw = arc(17, 0, 0, 62, 78, 180, 360)  # subject's right (-x) to left, through the chin
    brow_r = arc(5, -32, 30, 18, 5, 180, 0)[::1]
    brow_l = arc(5, 32, 30, 18, 5, 180, 0)
    nose_ridge = np.column_stack([np.zeros(4), np.linspace(18, -12, 4)])
    nose_base = np.column_stack([np.linspace(-10, 10, 5), [-18, -20, -21, -20, -18]])
    eye = lambda cx: np.vstack([arc(4, cx, 15, 13, 5, 180, 0), arc(4, cx, 15, 13, 4, 0, -180)[1:3]])
    eye_r, eye_l = eye(-32), eye(32)
    lips_outer = np.vstack([arc(7, 0, -42, 24, 9, 180, 0), arc(7, 0, -42, 24, 10, 0, -180)[1:6]])
    lips_inner = np.vstack([arc(5, 0, -42, 18, 3, 180, 0), arc(5, 0, -42, 18, 3, 0, -180)[1:4]])
    return np.vstack([jaw, brow_r, brow_l, nose_ridge, nose_base, eye_r, eye_l, lips_outer, lips_inner])
