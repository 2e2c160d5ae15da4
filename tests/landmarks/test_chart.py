"""The landmark chart: every name of the scheme once in the SVG, labels apart, and the README's picture current."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np

from tests.support.paths import REPO
from tests.support.regen import compare_file
from workbench.commands.annotate.chart import generic_chart, generic_chart_svg, write_chart_png
from workbench.landmarks.scheme import NAMES

SVG = "{http://www.w3.org/2000/svg}"


def test_the_svg_has_one_point_and_one_label_per_name():
    root = ET.fromstring(generic_chart_svg())
    dots = [e.get("data-name") for e in root.iter(f"{SVG}circle") if e.get("class") == "lm"]
    labels = [e.get("data-name") for e in root.iter(f"{SVG}text") if e.get("class") == "lm-label"]
    assert dots == list(NAMES) and labels == list(NAMES)


def test_the_layout_keeps_the_numbering_readable():
    chart = generic_chart()
    w, h = chart.size
    assert np.all((chart.xy >= 0) & (chart.xy <= [w, h])) and np.all((chart.label_xy >= 0) & (chart.label_xy <= [w, h]))
    i = {n: k for k, n in enumerate(chart.names)}
    assert chart.xy[i["0"], 0] < chart.xy[i["16"], 0]  # the subject's right on the left, as in a frontal photo
    assert chart.xy[i["ear_r_tragus"], 0] < w / 2 < chart.xy[i["ear_l_tragus"], 0]
    gaps = np.linalg.norm(chart.label_xy[:, None] - chart.label_xy[None], axis=2) + np.eye(len(chart.names)) * 1e9
    assert gaps.min() > 6.0  # no two labels on top of each other (px, at a 10 px font)


def test_the_readme_picture_is_the_generators(tmp_path):
    """docs/landmark_chart.png against a regeneration, with the tolerance of every regenerated picture
    (tests/support/regen.py: a pixel within one grey level, at most 0.1 % of them different)."""
    write_chart_png(tmp_path / "chart.png")
    assert compare_file(tmp_path / "chart.png", REPO / "docs" / "landmark_chart.png") == [], \
        "regenerate: python -m workbench.commands.annotate.chart docs/landmark_chart.png"
