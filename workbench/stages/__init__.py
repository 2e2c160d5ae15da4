"""The registry of pipeline stages, in data-flow order: the one place a stage is registered.

Each stage module defines ``NAME``, ``NEEDS`` (upstream stages it reads), ``Config`` (its
YAML section, a :class:`workbench.config.StageConfig`), ``run(ctx, cfg) -> figures`` and
optionally ``check(ctx, cfg)`` (up-front validation before any stage runs), ``load(dir)``
(the one reader of its output files) and ``PUBLISH`` (files also copied to the run root).
"""

from workbench.stages import calibrate, export, expressions, fit, landmarks, masks, report, texture, triangulate

STAGES: tuple = (calibrate, landmarks, triangulate, masks, fit, texture, expressions, export, report)
