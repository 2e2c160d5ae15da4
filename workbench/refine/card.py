"""Dense refinement of a whole model card: the skin refined, every other geometric part carried along.

A fitted card is more than its vertices: the expressions need its muscle attachments and
insertions, sphincter centres and jaw axis where the refined skin puts them.
:func:`refine_model` refines the card's skin (:func:`workbench.generic.skin.skin_mask`: every
vertex outside the eyeballs, mouth cavity, teeth and sockets, the slit's walls included (they lie
against the lips: :data:`~workbench.generic.skin.MOVED_WITH_SKIN`), less the lids next to the eyeballs
(:func:`near_eyeballs`); :func:`~workbench.refine.surface.refine_surface`,
the landmark vertices as anchors) and moves the rest with the card's own
:meth:`~workbench.generic.model.GenericModel.warp`: the vertices take the refined positions
exactly, every other point the smooth skin field (:func:`~workbench.refine.extend.skin_field`),
the same field that carries the eyeballs and the mouth.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Callable

import numpy as np
from scipy.spatial import cKDTree

from workbench.generic.model import GenericModel
from workbench.generic.skin import MOVED_WITH_SKIN, skin_mask
from workbench.progress import no_progress
from workbench.refine.extend import skin_field
from workbench.refine.surface import OffsetTargets, Refined, RefineOptions, refine_surface
from workbench.refine.views import Views


def near_eyeballs(model: GenericModel, margin_mm: float) -> np.ndarray:
    """(#V,) bool: vertices within ``margin_mm`` of the card's ``eyeballs`` region (none without one).

    The lids stay with the eyeballs: the lid rig (:mod:`workbench.expression.lids`) finds the lid
    margins where the skin meets the eyeball and turns the lids about its centre, so lid skin
    refined on its own while the eyeball follows the smooth extension opens a gap a blink does
    not close (on the sample rig: 3.8 mm refining every skin vertex, 0.5 mm with a 6 mm margin,
    closed with 10 mm). Within the margin both move by the same field.
    """
    eyes = model.regions.get("eyeballs") if getattr(model, "regions", None) else None
    if eyes is None or len(eyes) == 0 or margin_mm <= 0:
        return np.zeros(len(model.V), dtype=bool)
    d, _ = cKDTree(model.V[np.asarray(eyes, dtype=np.int64)]).query(model.V, k=1)
    return d <= margin_mm


def refine_model(model: GenericModel, views: Views, options: RefineOptions = RefineOptions(),
                 extra: Callable[[np.ndarray], OffsetTargets] | None = None, progress=no_progress) -> tuple[GenericModel, Refined]:
    """Refine a fitted card against the views.

    Parameters
    ----------
    model : the fitted card (world frame, mm), e.g. the fit stage's model.
    views : the capture views (:func:`~workbench.refine.views.make_views`).
    options : the refinement's parameters.
    extra : optional extra offset targets per round (e.g. silhouettes), see :func:`refine_surface`.
    progress : shown over the rounds, see :func:`refine_surface`.

    Returns
    -------
    The refined card (same topology, UVs, landmarks, regions; moved muscles and jaw axis) and the
    :class:`~workbench.refine.surface.Refined` record (confidence, views, info).
    """
    skin = skin_mask(model, MOVED_WITH_SKIN) & ~near_eyeballs(model, options.eyelid_margin_mm)
    anchors = np.unique(np.fromiter(model.landmarks.values(), dtype=np.int64, count=len(model.landmarks)))
    r = refine_surface(model.V, model.F, skin, views, anchors, options, extra, progress)
    field = skin_field(model.V, r.displacement, skin, options.rbf_spacing_mm)
    moved = model.warp(lambda X: np.asarray(X, dtype=np.float64) + field(X))
    return replace(moved, V=r.V), r
