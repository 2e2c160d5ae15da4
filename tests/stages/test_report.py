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
        return {"rms_px": 0.25, "per_landmark_err_mm": [0.1, 0.2, 0.15, 0.3, 0.22, 0.18], "cam": {"left": {"rms": 0.2}}}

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


def test_report_is_self_contained(run_dir):
    page = (run_dir / "report.html").read_text()
    assert page == (run_dir / "report" / "report.html").read_text()
    assert "rms_px" in page and "cam.left.rms" in page and "overlay.png" in page
    assert "histogram: per_landmark_err_mm" in page
    srcs = re.findall(r"src='([^']*)'", page)
    assert len(srcs) == 2 and all(s.startswith("data:image/png;base64,") for s in srcs)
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
           "--virtual-time-budget=5000", "--dump-dom", (run_dir / "report.html").as_uri()]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    m = re.search(r'data-images-ok="(\d+)" data-images-bad="(\d+)"', r.stdout)
    assert m, r.stdout[:500]
    assert (int(m.group(1)), int(m.group(2))) == (2, 0)
    console = [ln for ln in r.stderr.splitlines() if "CONSOLE" in ln]
    assert console == [], console
