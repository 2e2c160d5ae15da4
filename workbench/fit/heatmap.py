"""Rendered error heat maps of a fitted mesh: front, left and right views side by side.

The per-vertex colours come from :func:`workbench.fit.surface_error.error_colors`; the views
are ray-cast with :func:`workbench.render.render` through look-at pinhole cameras placed on a
circle around the mesh's bounding-box centre in the head frame (+y up, +z out of the face).
"""

from __future__ import annotations

import numpy as np

from workbench.render import contact_sheet, render
from workbench.rig.camera import Camera


def look_at_camera(center: np.ndarray, radius_mm: float, azimuth_deg: float, size_px: int = 480,
                   name: str = "view") -> Camera:
    """A pinhole camera ``3 * radius_mm`` from ``center`` at ``azimuth_deg`` about +y (0 = front, +z).

    The camera frames a sphere of ``radius_mm`` about ``center`` (mm) in a square image.
    """
    a = np.deg2rad(azimuth_deg)
    fwd = -np.array([np.sin(a), 0.0, np.cos(a)])  # camera z: towards the centre
    down = np.array([0.0, -1.0, 0.0])  # camera y
    right = np.cross(down, fwd)  # camera x
    R = np.vstack([right, down, fwd])
    dist = 3.0 * radius_mm
    c = np.asarray(center, dtype=np.float64) - dist * fwd
    f = 0.5 * size_px * dist / (1.1 * radius_mm)
    K = np.array([[f, 0, (size_px - 1) / 2], [0, f, (size_px - 1) / 2], [0, 0, 1.0]])
    return Camera(name=name, width=size_px, height=size_px, K=K, R=R, t=-R @ c)


def heatmap_views(V: np.ndarray, F: np.ndarray, colors: np.ndarray, size_px: int = 480,
                  azimuths_deg: tuple[float, ...] = (0.0, 60.0, -60.0), caption: str = "") -> np.ndarray:
    """(h, w, 3) uint8: the mesh with per-vertex ``colors (#V, 3) uint8`` seen from each azimuth.

    ``caption`` (e.g. the colour scale) is appended to every view's label.
    """
    V = np.asarray(V, dtype=np.float64)
    used = np.unique(np.asarray(F))
    lo, hi = V[used].min(axis=0), V[used].max(axis=0)
    center, radius = 0.5 * (lo + hi), 0.5 * float(np.max(hi - lo))
    views = [render(V, F, look_at_camera(center, radius, a, size_px), vertex_colors=colors,
                    ambient=0.5, supersample=1, background=(255, 255, 255)).rgb for a in azimuths_deg]
    labels = [f"azimuth {a:+.0f} deg {caption}".strip() for a in azimuths_deg]
    return contact_sheet(views, labels, cols=len(views), tile=size_px)
