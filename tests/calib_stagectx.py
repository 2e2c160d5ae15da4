"""A minimal StageContext for running the calibrate stage before/without the pipeline runner."""

from __future__ import annotations

import logging
import sys
import types
from dataclasses import dataclass
from pathlib import Path

from pydantic import BaseModel, ConfigDict


def ensure_pipeline_module() -> None:
    """Install a stand-in ``workbench.pipeline`` (StageConfig, StageContext) when the real one is absent."""
    try:
        import workbench.pipeline  # noqa: F401
    except ImportError:
        m = types.ModuleType("workbench.pipeline")

        class StageConfig(BaseModel):
            model_config = ConfigDict(extra="forbid")

        m.StageConfig = StageConfig
        m.StageContext = object
        sys.modules["workbench.pipeline"] = m


@dataclass
class Ctx:
    """Only what the calibrate stage uses: out, rig, log."""

    out: Path
    rig: object
    log: logging.Logger = logging.getLogger("test")


def run_stage(rig_path: Path, out: Path, **cfg):
    """Run the calibrate stage on a rig file into ``out``; returns (metrics, cameras loaded back)."""
    ensure_pipeline_module()
    from workbench.rig.rigfile import load_rig
    from workbench.stages import calibrate

    out.mkdir(parents=True, exist_ok=True)
    metrics = calibrate.run(Ctx(out, load_rig(rig_path)), calibrate.Config(**cfg))
    return metrics, calibrate.load(out)
