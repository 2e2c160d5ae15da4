"""The one test :class:`~workbench.pipeline.StageContext` factory: run a stage alone, no runner.

It builds the context with the registry's stage readers (:func:`workbench.stages.context`), as the
runner does.

A stage function gets a context (output folder, upstream folders, rig, generic card); the tests
build it here and nowhere else, so a change of the context's fields touches one function.
"""

from __future__ import annotations

from pathlib import Path

from workbench.pipeline import StageContext
from workbench.stages import READERS, context


def stage_context(out: Path, rig=None, inputs: dict[str, Path] | None = None, *, generic_card: Path | None = None,
                  pipeline=None, cameras: list | None = None, readers: dict | None = None) -> StageContext:
    """A context writing into ``out`` (created), with ``inputs`` (stage name -> finished folder).

    Parameters
    ----------
    out : the stage's output folder; created if missing.
    rig : a loaded :class:`~workbench.rig.rigfile.Rig` (None for stages that use none).
    inputs : upstream stage folders by stage name (default none).
    generic_card : the generic model card (default: the shipped card).
    pipeline : the resolved pipeline, for stages that read another stage's settings (default None).
    cameras : if given, ``ctx.cameras()`` returns these instead of the rig's (e.g. the true cameras).
    readers : stage name -> reader replacing the registry's (e.g. a fake upstream output).
    """
    from workbench.generic.model import default_card_path

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    ctx = context(out=out, inputs=dict(inputs or {}), rig=rig,
                  generic_card=default_card_path() if generic_card is None else Path(generic_card), pipeline=pipeline,
                  readers={**READERS, **(readers or {})})
    if cameras is not None:
        ctx.cameras = lambda role="capture": list(cameras)
    return ctx


def run_calibrate(rig_path: Path, out: Path, **cfg):
    """Run the calibrate stage (run, then evaluate with ground truth) on a rig file into ``out``;
    returns (metrics, cameras loaded back). The test rigs are small (few board poses, small
    images), so their cameras are weakly determined: ``allow_weak`` is true unless ``cfg`` says."""
    from workbench.pipeline import produce
    from workbench.rig.rigfile import load_rig
    from workbench.stages import calibrate

    ctx = stage_context(out, load_rig(rig_path))
    c = calibrate.Config(**({"allow_weak": True} | cfg))
    calibrate.check(ctx, c)
    metrics = produce(calibrate, ctx, c, has_ground_truth=bool(ctx.rig.doc.ground_truth))
    return metrics, calibrate.load(out)
