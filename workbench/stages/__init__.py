"""The registry of pipeline stages: the one place a stage is registered.

Each stage module defines ``NAME``, ``NEEDS`` (upstream stages it requires), optionally
``USES`` (upstream stages it reads when the pipeline has them), ``Config`` (its YAML section, a
:class:`workbench.config.StageConfig`), ``run(ctx, cfg) -> figures`` and optionally
``check(ctx, cfg)`` (up-front validation before any stage runs), ``evaluate(ctx, cfg) ->
figures`` (scores against ground truth, after ``run``), ``load(dir)`` (the one reader of its
output files; a downstream stage gets it through ``ctx.input(NAME)``) and ``PUBLISH`` (files
also copied to the run root).

:data:`STAGES` is in the stable topological order of the declarations
(:func:`workbench.config.stage_order`); the runner gets the modules from here and imports none.
"""

from workbench.config import stage_order
from workbench.pipeline import StageContext
from workbench.stages import blendshapes, calibrate, export, expressions, fit, landmarks, masks, refine, report, texture, triangulate

STAGES: tuple = tuple(stage_order((calibrate, landmarks, masks, triangulate, fit, refine, texture, expressions, blendshapes, export, report)))

READERS: dict = {m.NAME: m.load for m in STAGES if hasattr(m, "load")}
"""Stage name -> its ``load``: the readers a :class:`~workbench.pipeline.StageContext` hands out."""


def context(**fields) -> StageContext:
    """A :class:`~workbench.pipeline.StageContext` with the registry's readers (for running a
    stage outside the runner, e.g. in tests)."""
    return StageContext(**({"readers": READERS} | fields))
