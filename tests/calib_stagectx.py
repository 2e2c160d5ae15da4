"""A minimal StageContext for running the calibrate stage alone (no pipeline file, no runner)."""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path


@dataclass
class Ctx:
    """Only what the calibrate stage uses: out, rig, log, progress."""

    out: Path
    rig: object
    log: logging.Logger = logging.getLogger("test")

    def progress(self, iterable, total=None, description=""):
        return iterable


def run_stage(rig_path: Path, out: Path, **cfg):
    """Run the calibrate stage (run, then evaluate with ground truth) on a rig file into ``out``; returns (metrics, cameras loaded back)."""
    from workbench.pipeline import produce
    from workbench.rig.rigfile import load_rig
    from workbench.stages import calibrate

    out.mkdir(parents=True, exist_ok=True)
    ctx = Ctx(out, load_rig(rig_path))
    c = calibrate.Config(**cfg)
    calibrate.check(ctx, c)
    metrics = produce(calibrate, ctx, c, has_ground_truth=bool(ctx.rig.doc.ground_truth))
    return metrics, calibrate.load(out)
