"""Dense refinement: the fitted card's skin moved along its normals until the calibrated views agree.

The landmark fit places the generic head by a few dozen points; between them the surface is the
generic shape. The capture images hold the rest: a point of the true surface looks the same
(up to shading) in every camera that sees it. This package measures, per skin vertex, the
offset along the fitted normal at which small tangent-plane patches agree between the views
(zero-mean NCC), solves for a smooth field of offsets that follows the confident measurements,
and carries the card's other parts along (docs/method.md#dense-refinement).

Modules: :mod:`~workbench.refine.views` (grey pyramids, masks, bilinear lookup),
:mod:`~workbench.refine.visibility` (which camera sees which point),
:mod:`~workbench.refine.photometric` (the NCC data term), :mod:`~workbench.refine.prior`
(the regularised solve), :mod:`~workbench.refine.extend` (the other parts, flips),
:mod:`~workbench.refine.surface` (the rounds: :func:`refine_surface`) and
:mod:`~workbench.refine.card` (a whole model card: :func:`refine_model`).
"""
