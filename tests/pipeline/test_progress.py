"""Progress: a bar on a terminal, one line per phase otherwise, nothing with -q; named steps in order."""

from __future__ import annotations

import io

import pytest
from rich.console import Console

from workbench import progress as progress_mod
from workbench.progress import Steps, progress_for


def _lines(caplog) -> list[str]:
    return [r.getMessage() for r in caplog.records if r.name == "workbench"]


def test_off_a_terminal_one_line_per_phase_or_per_named_step(caplog, monkeypatch):
    monkeypatch.setattr(progress_mod, "console", Console(file=io.StringIO(), force_terminal=False))
    with caplog.at_level("INFO", logger="workbench"):
        assert list(progress_for(False)(range(4), description="fit: silhouette rounds")) == [0, 1, 2, 3]
        step = Steps(progress_for(False), "export", ["read", "glTF"])
        step("read")
        step("glTF")
        step.done()
    assert _lines(caplog) == ["fit: silhouette rounds (4 steps)", "export: read", "export: glTF"]


def test_quiet_shows_nothing(caplog, monkeypatch):
    monkeypatch.setattr(progress_mod, "console", Console(file=io.StringIO(), force_terminal=True))
    with caplog.at_level("INFO", logger="workbench"):
        assert list(progress_for(True)(["a", "b"], description="x", announce=True)) == ["a", "b"]
    assert _lines(caplog) == []


def test_on_a_terminal_a_bar_with_eta_and_no_log_lines(caplog, monkeypatch):
    buf = io.StringIO()
    monkeypatch.setattr(progress_mod, "console", Console(file=buf, force_terminal=True, width=100))
    with caplog.at_level("INFO", logger="workbench"):
        assert list(progress_for(False)(range(3), description="refine: rounds")) == [0, 1, 2]
    assert _lines(caplog) == [] and "refine: rounds" in buf.getvalue()


def test_steps_must_come_in_order():
    step = Steps(progress_for(True), "texture", ["bake", "write"])
    step("bake")
    with pytest.raises(RuntimeError, match="out of order"):
        step("bake")
