"""Rendered heat maps of a per-vertex quantity on a mesh: front and both sides, with their key.

The views are ray-cast with :func:`workbench.render.render` through orbit cameras
(:func:`workbench.render.views.orbit_camera`) about the mesh's bounding-box centre; the colour
bar and the scale bar come from :mod:`workbench.render.legend`.
"""

from __future__ import annotations

import numpy as np

from workbench.render import contact_sheet, render
from workbench.render.legend import ColourScale, scale_bar, with_key
from workbench.render.views import bounding_sphere, orbit_camera, px_per_mm

VIEW_NAMES = {0.0: "front", 60.0: "subject's left", -60.0: "subject's right"}
"""Panel titles of the usual azimuths (degrees; + turns towards the subject's left)."""


def heatmap_views(V: np.ndarray, F: np.ndarray, values: np.ndarray, scale: ColourScale, size_px: int = 480,
                  azimuths_deg: tuple[float, ...] = (0.0, 60.0, -60.0)) -> np.ndarray:
    """(h, w, 3) uint8: the mesh coloured by ``values (#V,)`` under ``scale``, seen from each azimuth.

    Each view is titled with its direction; the first carries a scale bar in mm (true at the
    depth of the mesh's centre); the colour bar of ``scale`` is on the right.
    """
    V = np.asarray(V, dtype=np.float64)
    colors = scale.colours(values)
    center, radius = bounding_sphere(V[np.unique(np.asarray(F))])
    views, labels = [], []
    for k, a in enumerate(azimuths_deg):
        cam = orbit_camera(center, radius, a, size=size_px)
        rgb = render(V, F, cam, vertex_colors=colors, ambient=0.5, supersample=1, background=(255, 255, 255)).rgb
        if k == 0:
            rgb = scale_bar(rgb, px_per_mm(cam, center), note="at the head's centre")
        views.append(rgb)
        labels.append(f"{VIEW_NAMES.get(float(a), 'view')} (azimuth {a:+.0f} deg)")
    return with_key(contact_sheet(views, labels, cols=len(views), tile=size_px), scale)
