"""The generic head's outer skin and its inner face: the vertex sets surface errors are measured on.

The card's interior regions (eyeballs, mouth cavity and slit, teeth, eye sockets) have no counterpart on
a true skin surface (a scan, a synthetic subject's skin), so a distance from them to that surface
measures nothing: they are left out of every error set. The inner face is the skin within a
radius of the face landmarks (iBUG-68): the shape between the landmarks, where the fit is judged.
It is taken on the generic model itself, so the set is the same whatever the fit's settings.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from workbench.landmarks.scheme import IBUG68

INTERIOR_REGIONS = ("eyeballs", "mouth_cavity", "mouth_slit", "teeth", "eye_sockets")
"""Card regions without a counterpart on a true skin surface."""
MOVED_WITH_SKIN = ("mouth_slit",)
"""Interior regions the dense refinement moves as skin: the lips' inner faces in the slit lie
against the lips (a crease at the mouth corners), and moved apart from them the crease folds."""


def skin_mask(model, keep_regions: tuple[str, ...] = ()) -> np.ndarray:
    """(#V,) bool: the model's vertices outside every :data:`INTERIOR_REGIONS` region it has,
    but those of ``keep_regions`` (e.g. :data:`MOVED_WITH_SKIN`)."""
    keep = np.ones(len(model.V), dtype=bool)
    for name in (r for r in INTERIOR_REGIONS if r not in keep_regions):
        idx = model.regions.get(name) if getattr(model, "regions", None) else None
        if idx is not None:
            keep[np.asarray(idx, dtype=np.int64)] = False
    return keep


def near_landmarks(V: np.ndarray, L: np.ndarray, radius_mm: float = 25.0) -> np.ndarray:
    """(#V,) bool: vertex lies within ``radius_mm`` of one of the points ``L (k, 3)`` (mm)."""
    d, _ = cKDTree(np.asarray(L, dtype=np.float64)).query(np.asarray(V, dtype=np.float64), k=1)
    return d <= radius_mm


def inner_face(model, radius_mm: float = 25.0, names=IBUG68) -> np.ndarray:
    """(#V,) bool: the skin vertices (:func:`skin_mask`) within ``radius_mm`` of the model's landmarks ``names``.

    Names the model lacks are skipped; with none of them the set is empty.
    """
    skin = skin_mask(model)
    face = [model.landmarks[k] for k in names if k in model.landmarks]
    if not face:
        return np.zeros_like(skin)
    return skin & near_landmarks(model.V, model.V[face], radius_mm)
