"""core.figures: rounding keeps the stated digits, NaN/inf become None, summaries of finite values."""

import math

import numpy as np
import pytest

from workbench.core.figures import json_figures, round_figure, significant, summary


def test_round_figure_keeps_the_stated_decimals():
    assert round_figure(31.48449, 3) == 31.484 and round_figure(np.float64(0.9496049), 5) == 0.9496
    assert isinstance(round_figure(np.float32(0.5), 2), float)
    assert round_figure(2.675, 2) == round(2.675, 2)  # Python's correctly rounded decimal rounding
    assert repr(round_figure(8.1116290000001, 6)) == "8.111629"


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -np.inf, None])
def test_non_finite_becomes_none(bad):
    assert round_figure(bad, 3) is None and significant(bad, 9) is None


def test_significant_and_json_figures():
    assert significant(1234.56789, 4) == 1235.0 and significant(1.23456789e-7, 3) == 1.23e-7
    doc = {"a": np.float64(1.0 / 3), "b": [np.int64(2), np.bool_(True), (0.1 + 0.2,)], "c": np.array([math.pi, np.nan]), "d": "x"}
    out = json_figures(doc, 9)
    assert out == {"a": 0.333333333, "b": [2, True, [0.3]], "c": [3.14159265, None], "d": "x"}
    assert type(out["b"][0]) is int and type(out["b"][1]) is bool


def test_summary_of_finite_values():
    v = np.array([3.0, 1.0, np.nan, 2.0, np.inf, 4.0, 5.0])
    s = summary(v)
    assert s["median"] == 3.0 and s["max"] == 5.0 and s["p95"] == pytest.approx(np.percentile([1, 2, 3, 4, 5], 95))
    assert summary(np.array([1.0 / 3, 2.0 / 3]), 4) == {"median": 0.5, "p95": 0.6500, "max": 0.6667}
    assert summary(np.array([])) == {"median": None, "p95": None, "max": None}
    assert summary(np.array([np.nan])) == {"median": None, "p95": None, "max": None}
