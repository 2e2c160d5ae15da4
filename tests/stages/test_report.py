"""The report stage: one self-contained HTML file that renders in headless Chromium."""

from __future__ import annotations

import re
import shutil
import subprocess
import types

import numpy as np
import pytest
from pydantic import Field

from workbench.config import StageConfig, load_pipeline
from workbench.io.images import write_png
from workbench.pipeline import run_pipeline
from workbench.report.html import Page, Section, render_html, without_run_record
from workbench.report.targets import load_targets
from workbench.stages import report


def picture_stage():
    mod = types.ModuleType("stage_pictures")
    mod.__doc__ = "A stage that writes a picture and per-item errors."

    class Config(StageConfig):
        n: int = Field(3, description="count")

    def run(ctx, cfg):
        img = np.zeros((40, 60, 3), np.uint8)
        img[10:30, 20:40] = (255, 0, 0)
        write_png(ctx.out / "overlay.png", img)
        write_png(ctx.out / "a_wide_picture_with_a_long_name_that_has_no_spaces_at_all.png", np.zeros((200, 1400, 3), np.uint8))
        ctx.log.warning("not triangulated (fewer than 2 views): ear_l, ear_r")
        return {"rms_px": 0.25, "per_landmark_err_mm": [0.1, 0.2, 0.15, 0.3, 0.22, 0.18],
                "cam": {"left": {"rms": 0.2, "n": 4}, "right": {"rms": 0.3, "n": 5}},
                "views": [{"camera": "left", "visible_texels": 1075364, "warp_source_vertices": 2712}],
                "distortion_model_per_camera_and_everything_else": "auto: right=k1+p1+p2 center=k1+p1+p2 left=k1+k2+p1+p2",
                "inverted_triangles": {f"preset_number_{k}": 0 for k in range(12)}}

    mod.NAME, mod.NEEDS, mod.Config, mod.run = "pictures", (), Config, run
    return mod


@pytest.fixture
def run_dir(tmp_path):
    (tmp_path / "rig.yaml").write_text("cameras:\n  - {name: c0, width: 64, height: 48}\n")
    (tmp_path / "card.yaml").write_text("mesh: none\n")
    (tmp_path / "p.yaml").write_text("name: rep\nrig: rig.yaml\ngeneric: card.yaml\nstages: [pictures, report]\n")
    reg = (picture_stage(), report)
    out = tmp_path / "runs" / "rep"
    run_pipeline(load_pipeline(tmp_path / "p.yaml", reg), reg, out)
    return out


def _text(page: str) -> str:
    return re.sub(r"<[^>]+>", " ", page.replace("<wbr>", ""))


def test_report_is_self_contained(run_dir):
    page = (run_dir / "report.html").read_text()
    assert page == (run_dir / "report" / "report.html").read_text()
    text = _text(page)
    assert "rms_px" in text and "overlay.png" in page and "histogram: per_landmark_err_mm" in page
    assert re.search(r"<caption>cam</caption><tr><th></th><th>rms</th><th>n</th></tr><tr><td class='key'>left</td>", page)
    assert re.search(r"<caption>views</caption>.*<td class='key'>left</td><td class='num'>1075364</td>", page)
    shown = _text(re.sub(r"<(style|script|details)>.*?</\1>", "", page, flags=re.S))
    assert "{" not in shown and "'camera'" not in shown  # no figure printed as dict text
    srcs = re.findall(r"src='([^']*)'", page)
    assert len(srcs) == 3 and all(s.startswith("data:image/png;base64,") for s in srcs)
    assert "http://" not in page and "https://" not in page


def chromium() -> str:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        if shutil.which(name):
            return shutil.which(name)
    pytest.skip("no Chromium installed (make test installs Debian's chromium package when it can)")


def test_report_renders_in_chromium(run_dir, tmp_path):
    exe = chromium()
    cmd = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           f"--user-data-dir={tmp_path / 'profile'}", "--enable-logging=stderr", "--v=0",
           "--virtual-time-budget=5000", "--window-size=1280,900", "--dump-dom", (run_dir / "report.html").as_uri()]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    m = re.search(r'data-images-ok="(\d+)" data-images-bad="(\d+)"', r.stdout)
    assert m, r.stdout[:500]
    assert (int(m.group(1)), int(m.group(2))) == (3, 0)
    over = re.search(r'data-overflow="(\d+)" data-overflow-what="([^"]*)"', r.stdout)
    assert over and over.group(1) == "0", over and over.group(2)  # nothing wider than its box at 1280 px
    console = [ln for ln in r.stderr.splitlines() if "CONSOLE" in ln]
    assert console == [], console


def test_report_shows_the_run_its_times_and_warnings(run_dir):
    page = (run_dir / "report.html").read_text()
    text = _text(page)
    assert "run rep" in " ".join(text.split()) and "(UTC)" in text and "workbench run" not in text  # run_pipeline got no command
    times = re.search(r"<table id='stage-times'>(.*?)</table>", page).group(1)
    assert re.search(r"<td>pictures</td><td>ran</td><td class='num'>[0-9.]+</td><td class='num'>1</td>", times)
    assert "pictures</b>: not triangulated (fewer than 2 views): ear_l, ear_r" in page
    assert "<details><summary>resolved config</summary>" in page and "stages:" in page


def test_a_rerun_reports_skipped_stages_and_keeps_warnings(run_dir, tmp_path):
    first = (run_dir / "report.html").read_text()
    reg = (picture_stage(), report)
    run_pipeline(load_pipeline(tmp_path / "p.yaml", reg), reg, run_dir, command="workbench run p.yaml")
    again = (run_dir / "report.html").read_text()
    assert re.search(r"<td>pictures</td><td>skipped: unchanged</td>", again)
    assert "pictures</b>: not triangulated" in again  # the warning of the run that made the folder
    assert "command: <code>workbench run p.yaml</code>" in again
    assert without_run_record(again) == without_run_record(first) and again != first


def test_targets_are_judged_beside_the_figures():
    targets = load_targets()
    page = render_html(Page("t", [Section("fit", {"surface_err_mm": {"median": 0.3, "p95": 2.5}})], targets=targets, judge=True))
    rows = re.search(r"<table class='targets'>(.*?)</table>", page).group(1)
    assert re.search(r"median</td><td class='num'>0.3</td><td>mm</td><td>&lt;= 0.5</td><td class='met'>met", rows)
    assert re.search(r"p95</td><td class='num'>2.5</td><td>mm</td><td>&lt;= 2</td><td class='unmet'>not met", rows)
    assert "1 of 2 of the README's targets met" in page
    blind = render_html(Page("t", [Section("fit", {"surface_err_mm": {"median": 0.3}})], targets=targets, judge=False))
    assert "class='targets'" not in blind  # no ground truth: nothing to judge
