"""The landmark chart of the shipped generic head: the annotation page's SVG and the README's picture.

    python -m workbench.commands.annotate.chart docs/landmark_chart.png

The layout is :func:`workbench.landmarks.chart.chart_layout` of the generic head's vertices and
landmark vertices (workbench/data/generic_head), so the chart shows the numbering the pipeline uses.
"""

from __future__ import annotations

import functools
import sys
from pathlib import Path

from workbench.landmarks.chart import Chart, chart_layout, chart_picture, chart_svg


@functools.lru_cache(maxsize=1)
def generic_chart() -> Chart:
    """The chart of the shipped generic head (built once per process)."""
    from workbench.generic.model import default_card_path, load_model

    model = load_model(default_card_path())
    names, X = model.landmark_positions()
    return chart_layout(model.V, dict(zip(names, X)))


def generic_chart_svg() -> str:
    """:func:`~workbench.landmarks.chart.chart_svg` of :func:`generic_chart`."""
    return chart_svg(generic_chart())


def write_chart_png(path: str | Path) -> None:
    """Write the generic head's chart picture (PNG) to ``path``."""
    from workbench.io.images import write_png

    write_png(path, chart_picture(generic_chart()))


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: python -m workbench.commands.annotate.chart OUT.png")
    write_chart_png(sys.argv[1])
