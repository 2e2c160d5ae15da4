"""report: one self-contained HTML page: the run, and every earlier stage's figures and pictures.

The header names the run, its date (UTC), the workbench version and the command; a first
section lists each stage's time and whether it was skipped as unchanged, the run's warnings in
words, and the resolved config (collapsed). For each stage that ran before it, the report shows
the stage's figures (from its manifest: single values with their units, per-item figures as
tables), with the README's targets beside them and met / not met when the rig has ground truth
(:mod:`workbench.report.targets`), every PNG the stage wrote (downscaled for embedding) and a
histogram of every list of >= 5 numbers among its figures. The page is also published as
``runs/<name>/report.html``.

The report describes the invocation (``DESCRIBES_RUN``): it is made again on every run, so its
times and skipped stages are this run's.
"""

from __future__ import annotations

import json
from pathlib import Path

from pydantic import Field

from workbench.config import EVERY_STAGE, StageConfig
from workbench.pipeline import MANIFEST, StageContext
import workbench
from workbench.report.html import Page, Section, numeric_lists, render_html
from workbench.report.targets import load_targets

NAME = "report"
NEEDS = ()
USES = EVERY_STAGE  # a section for each
PUBLISH = ("report.html",)
DESCRIBES_RUN = True


class Config(StageConfig):
    title: str | None = Field(None, description="page title (default: 'Face Rig Workbench: <run name>')")
    max_image_px: int = Field(1024, ge=64, le=8192, description="embedded pictures are downscaled to this longer side, px")
    histograms: bool = Field(True, description="draw a histogram for every list of >= 5 numbers among the figures")


def sections(inputs: dict[str, Path], histograms: bool = True) -> list[Section]:
    """One report section per finished stage folder, in pipeline order."""
    out = []
    for name, folder in inputs.items():
        manifest = json.loads((folder / MANIFEST).read_text(encoding="utf-8"))
        figures = manifest.get("figures", {})
        images = [(rel, folder / rel) for rel in manifest["files"] if rel.lower().endswith(".png")]
        out.append(Section(name, figures, images, numeric_lists(figures) if histograms else []))
    return out


def run(ctx: StageContext, cfg: Config) -> dict:
    secs = sections(ctx.inputs, cfg.histograms)
    title = cfg.title or f"Face Rig Workbench: {ctx.pipeline.name}"
    page = render_html(Page(title, secs, ctx.run_record | {"name": ctx.pipeline.name}, workbench.__version__,
                            ctx.pipeline.dump(), load_targets(), bool(getattr(ctx.rig.doc, "ground_truth", None)),
                            cfg.max_image_px))
    (ctx.out / "report.html").write_text(page, encoding="utf-8")
    # No page size among the figures: the run record makes it differ between runs, and figures must not.
    return {"sections": len(secs), "images": sum(len(s.images) + len(s.histograms) for s in secs)}
