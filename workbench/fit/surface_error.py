"""Accuracy of a fitted mesh against a true surface: point-to-surface distances and a heat map.

The fitted mesh's vertices are measured against the true subject surface with Open3D's
RaycastingScene distance query (:meth:`workbench.core.rayscene.RayScene.distance`): for every
vertex the unsigned distance to the closest point of the true triangle mesh, mm.

Choices (the paper has no quantitative evaluation)
--------------------------------------------------
* **Inner face**: the generic vertices within ``radius_mm`` (25 mm) of one of the face
  landmarks (iBUG-68), measured on the *generic model* (so the set depends neither on the
  RBF settings nor on the landmark subset used for the fit, and the same vertices are compared
  for the similarity-only and the RBF fit).
* **Whole head**: every skin vertex; interior parts of the card (eyeballs, mouth cavity, teeth)
  are excluded from both sets, since the true surface has no counterpart for them.
* Statistics: median, 95th percentile (linear interpolation) and maximum, mm.
* Heat map: per-vertex colours from matplotlib's ``inferno`` colour map over
  ``[0, vmax_mm]`` (clipped), so two runs with the same ``vmax_mm`` are comparable.
"""

from __future__ import annotations

import numpy as np

from workbench.core.figures import summary
from workbench.core.rayscene import RayScene
from workbench.render.legend import ColourScale, data_scale


def surface_distances(points: np.ndarray, scene: RayScene) -> np.ndarray:
    """(m,) unsigned distance of each point ``(m, 3)`` to the surface in ``scene``, mm."""
    return scene.distance(points)


def error_scale(d: np.ndarray, vmax_mm: float | None = None) -> ColourScale:
    """The heat-map scale of distances ``d (m,)`` mm: 0 to ``vmax_mm`` when given, else 0 to the
    95th percentile of ``d`` (:func:`workbench.render.legend.data_scale`): the fit's key figure is
    the p95, and the worst 5 % (neck cut, ears) would otherwise leave the face in the darkest colour."""
    if vmax_mm is not None:
        return ColourScale("surface error", float(vmax_mm), unit="mm", note="top: heatmap_vmax_mm")
    return data_scale(d, "surface error", "mm", q=95.0)


def error_report(V_fit: np.ndarray, scene: RayScene, masks: dict[str, np.ndarray]) -> tuple[np.ndarray, dict]:
    """Distances of the fitted vertices and their statistics over each vertex set.

    Parameters
    ----------
    V_fit : (#V, 3) fitted vertex positions, mm.
    scene : RayScene of the true surface.
    masks : set name -> (#V,) bool (e.g. ``{"inner_face": ..., "head": ...}``).

    Returns
    -------
    d : (#V,) distances (mm; NaN outside every set), figures : set name -> :func:`workbench.core.figures.summary`.
    """
    use = np.zeros(len(V_fit), dtype=bool)
    for m in masks.values():
        use |= m
    d = np.full(len(V_fit), np.nan)
    d[use] = surface_distances(np.asarray(V_fit)[use], scene)
    return d, {name: summary(d[m]) for name, m in masks.items()}
