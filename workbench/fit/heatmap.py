"""Rendered error heat maps of a fitted mesh: front, left and right views side by side.

The per-vertex colours come from :func:`workbench.fit.surface_error.error_colors`; the views
are ray-cast with :func:`workbench.render.render` through orbit cameras
(:func:`workbench.render.views.orbit_camera`) about the mesh's bounding-box centre.
"""

from __future__ import annotations

import numpy as np

from workbench.render import contact_sheet, render
from workbench.render.views import bounding_sphere, orbit_camera


def heatmap_views(V: np.ndarray, F: np.ndarray, colors: np.ndarray, size_px: int = 480,
                  azimuths_deg: tuple[float, ...] = (0.0, 60.0, -60.0), caption: str = "") -> np.ndarray:
    """(h, w, 3) uint8: the mesh with per-vertex ``colors (#V, 3) uint8`` seen from each azimuth.

    ``caption`` (e.g. the colour scale) is appended to every view's label.
    """
    V = np.asarray(V, dtype=np.float64)
    center, radius = bounding_sphere(V[np.unique(np.asarray(F))])
    views = [render(V, F, orbit_camera(center, radius, a, size=size_px), vertex_colors=colors,
                    ambient=0.5, supersample=1, background=(255, 255, 255)).rgb for a in azimuths_deg]
    labels = [f"azimuth {a:+.0f} deg {caption}".strip() for a in azimuths_deg]
    return contact_sheet(views, labels, cols=len(views), tile=size_px)
