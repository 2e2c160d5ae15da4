"""The report's targets and the README's table agree, and the units come from the key names."""

from __future__ import annotations

from pathlib import Path

import pytest

from workbench.report.tables import figure_blocks, unit_of
from workbench.report.targets import load_targets

README = Path(__file__).resolve().parents[2] / "README.md"


def _table_rows() -> list[list[str]]:
    text = README.read_text(encoding="utf-8")
    table = text.split("## Where it stands against its targets", 1)[1].split("\n## ", 1)[0]
    return [[c.strip() for c in line.strip().strip("|").split("|")] for line in table.splitlines() if line.startswith("| ")]


@pytest.mark.parametrize("target", list(load_targets().values()), ids=lambda t: t.figure)
def test_every_target_is_the_readmes(target):
    rows = [r for r in _table_rows() if r[0].startswith(target.readme)]
    assert rows, f"no README target row starts with {target.readme!r}"
    assert any(target.stated in r[1].split() or target.stated in r[1] for r in rows), (target.stated, [r[1] for r in rows])


def test_rules():
    t = load_targets()
    assert t["texture.heldout_psnr_db"].met(36.0) and not t["texture.heldout_psnr_db"].met(35.9)
    assert t["fit.surface_err_mm.p95"].met(2.0) and not t["fit.surface_err_mm.p95"].met(2.01)
    band = t["triangulate.sigma_pred_over_rmse"]
    assert band.met(1.1) and not band.met(0.7) and not band.met(1.3) and band.text() == "0.75 .. 1.25"


def test_units_and_tables():
    assert unit_of("fit.surface_err_mm.median") == "mm" and unit_of("texture.heldout_psnr_db") == "dB"
    assert unit_of("calibrate.reproj_px.left.n") == "" and unit_of("calibrate.reproj_px.left.rms") == "px" and unit_of("report.size_kb") == "KB" and unit_of("n_points") == ""
    single, tables = figure_blocks({"n": 3, "err_mm": {"median": 1.0, "p95": 2.0},
                                    "per_cam": {"left": {"rms": 1, "n": 2}, "right": {"rms": 3}},
                                    "views": [{"camera": "a", "x": 1}, {"camera": "b", "x": 2}], "deep": {"k": {"v": 1}}})
    assert single == [("n", 3)]
    by = {t.key: t for t in tables}
    assert by["err_mm"].columns == ["median", "p95"] and by["err_mm"].rows == [("", [1.0, 2.0])]
    assert by["per_cam"].rows == [("left", [1, 2]), ("right", [3, None])]
    assert by["views"].columns == ["x"] and [r[0] for r in by["views"].rows] == ["a", "b"]
    assert by["deep"].rows == [("k", [1])]
