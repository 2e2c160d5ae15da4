"""report: one self-contained HTML page with every earlier stage's figures and pictures.

For each stage that ran before it, the report shows the stage's figures (from its manifest),
every PNG the stage wrote (overlays, heat maps, texture atlas, held-out comparison, contact
sheets; downscaled for embedding) and a histogram of every list of >= 5 numbers among its
figures (per-landmark errors, per-camera residuals). The page is also published as
``runs/<name>/report.html``.
"""

from __future__ import annotations

import json
from pathlib import Path

from pydantic import Field

from workbench.config import EVERY_STAGE, StageConfig
from workbench.core.figures import round_figure
from workbench.pipeline import MANIFEST, StageContext
from workbench.report.html import Section, numeric_lists, render_html

NAME = "report"
NEEDS = ()
USES = EVERY_STAGE  # a section for each
PUBLISH = ("report.html",)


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
    page = render_html(title, secs, cfg.max_image_px)
    (ctx.out / "report.html").write_text(page, encoding="utf-8")
    return {"sections": len(secs), "images": sum(len(s.images) + len(s.histograms) for s in secs),
            "size_kb": round_figure(len(page.encode()) / 1024, 1)}
