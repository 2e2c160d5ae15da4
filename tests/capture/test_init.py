"""workbench init: a rig folder from a folder of captures; bad folders give one line."""

from __future__ import annotations

import hashlib
import re
import shutil
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml
from PIL import Image

from workbench.cli import main
from workbench.rig.rigfile import load_rig

REPO = Path(__file__).resolve().parents[2]
SAMPLE = REPO / "sample_rigs" / "synthetic_3cam"
CAMERAS = ("right", "center", "left")


def sample_captures(root: Path) -> tuple[Path, Path]:
    """A user's folders made from the shipped sample rig: captures with landmarks and masks, and calibration shots."""
    images, calib = root / "captures", root / "calibration"
    images.mkdir()
    for cam in CAMERAS:
        shutil.copy(SAMPLE / "images" / f"{cam}.png", images / f"{cam}.png")
        shutil.copy(SAMPLE / "landmarks" / f"{cam}.json", images / f"{cam}.json")
        shutil.copy(SAMPLE / "masks" / f"{cam}.png", images / f"mask_{cam}.png")
    shutil.copytree(SAMPLE / "calib", calib)
    return images, calib


@pytest.fixture(scope="module")
def sample_rig(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("init")
    images, calib = sample_captures(root)
    assert main(["-q", "init", str(root / "rig"), "--images", str(images), "--calib", str(calib)]) == 0
    return root / "rig"


def _png(path: Path, w: int = 64, h: int = 48, value: int = 128) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(path), np.full((h, w), value, np.uint8))
    return path


def _small(root: Path) -> Path:
    """Two cameras a and b with two board poses each, all in one folder."""
    d = root / "shots"
    for cam in "ab":
        _png(d / f"{cam}.png")
        for k in ("0", "1"):
            _png(d / f"board_{cam}_{k}.png", value=200)
    return d


def _digest(folder: Path) -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_sample_rig_folder(sample_rig):
    rig = load_rig(sample_rig / "rig.yaml")
    assert [c.name for c in rig.doc.cameras] == sorted(CAMERAS)
    assert all((c.width, c.height, c.model) == (1024, 1024, "OPENCV") for c in rig.doc.cameras)
    assert all(c.landmarks and c.mask for c in rig.doc.cameras)
    cal = rig.doc.calibration
    assert len(cal.board.images["left"]) == 24 and set(cal.object.images) == set(CAMERAS)
    for cam in CAMERAS:  # entry k is pose k in every camera
        assert [Path(p).name for p in cal.board.images[cam]] == [f"board_{cam}_{k:02d}.png" for k in range(24)]
    assert "source: files" in (sample_rig / "pipeline.yaml").read_text()


@pytest.mark.slow
def test_sample_rig_folder_calibrates(sample_rig, tmp_path):
    pipe = tmp_path / "calibrate_only.yaml"
    pipe.write_text(f"name: init_calibrate\nrig: {sample_rig / 'rig.yaml'}\nstages: [calibrate]\n")
    out = tmp_path / "run"
    r = subprocess.run([sys.executable, "-m", "workbench", "-q", "run", str(pipe), "--out", str(out)], cwd=REPO,
                       capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr
    metrics = yaml.safe_load((out / "metrics.json").read_text())["calibrate"]
    assert metrics["rms_px"]["overall"] < 0.3
    calibrated = load_rig(out / "calibrate" / "rig.yaml")
    assert all(c.K is not None for c in calibrated.doc.cameras)


def test_copies_without_touching_the_users_files_and_prints_the_next_command(tmp_path, capsys):
    d = _small(tmp_path)
    before = _digest(d)
    assert main(["init", str(tmp_path / "rig"), "--images", str(d)]) == 0
    out = capsys.readouterr().out
    assert f"next: workbench run {tmp_path / 'rig'}/pipeline.yaml" in out
    assert _digest(d) == before
    rig = load_rig(tmp_path / "rig" / "rig.yaml")
    assert rig.doc.calibration.board.images == {"a": ["calib/board_a_0.png", "calib/board_a_1.png"],
                                                "b": ["calib/board_b_0.png", "calib/board_b_1.png"]}
    assert rig.doc.calibration.object is None
    assert not any(p.name.startswith(".") for p in tmp_path.iterdir())  # no temporary folder left
    assert main(["init", str(tmp_path / "linked"), "--images", str(d), "--link"]) == 0
    assert (tmp_path / "linked" / "images" / "a.png").is_symlink()


def test_exif_focal_length_becomes_a_hint(tmp_path, capsys):
    d = tmp_path / "shots"
    d.mkdir()
    for cam in "ab":
        ex = Image.Exif()
        ex.get_ifd(0x8769).update({0x920A: 4.25, 0xA405: 26})
        Image.fromarray(np.full((300, 400, 3), 128, np.uint8)).save(d / f"{cam}.jpg", exif=ex)
    assert main(["init", str(tmp_path / "rig"), "--images", str(d)]) == 0
    text = (tmp_path / "rig" / "rig.yaml").read_text()
    f_px = 26 * np.hypot(400, 300) / np.hypot(36, 24)
    assert f"# EXIF: focal length 4.25 mm, 26 mm in 35 mm terms: f ~ {f_px:.0f} px" in text
    assert "source: detect" in (tmp_path / "rig" / "pipeline.yaml").read_text()
    assert "26 mm in 35 mm terms" in capsys.readouterr().out


def _bad_no_images(d: Path) -> str:
    d.mkdir()
    (d / "notes.txt").write_text("x")
    return "no capture images"


def _bad_one_camera(d: Path) -> str:
    _png(d / "a.png")
    return "only one camera (a.png)"


def _bad_unreadable(d: Path) -> str:
    _png(d / "a.png")
    d.joinpath("b.png").write_bytes(b"not a png at all")
    return "b.png: not a readable JPEG or PNG image"


def _bad_camera_name(d: Path) -> str:
    _png(d / "a.png"), _png(d / "cam 2.png")
    return "cam 2.png: a camera name (the file name) may hold letters, digits"


def _bad_mixed_sizes(d: Path) -> str:
    _png(d / "a.png"), _png(d / "b.png"), _png(d / "board_a_0.png"), _png(d / "board_b_0.png", w=80)
    return "board_b_0.png: 80x48 px, but the capture of camera 'b' (b.png) is 64x48 px"


def _bad_missing_pose(d: Path) -> str:
    _png(d / "a.png"), _png(d / "b.png"), _png(d / "board_a_0.png"), _png(d / "board_b_0.png"), _png(d / "board_a_1.png")
    return "board_a_1.png: board pose '1' has no shot by camera 'b'"


def _bad_unknown_camera(d: Path) -> str:
    _png(d / "a.png"), _png(d / "b.png"), _png(d / "object_a.png"), _png(d / "object_b.png"), _png(d / "object_c.png")
    return "object_c.png: no capture for camera 'c'"


def _bad_camera_without_calibration(d: Path) -> str:
    _png(d / "a.png"), _png(d / "b.png"), _png(d / "object_a.png")
    return "camera 'b' has no calibration shots"


@pytest.mark.parametrize("make", [_bad_no_images, _bad_one_camera, _bad_unreadable, _bad_camera_name, _bad_mixed_sizes, _bad_missing_pose,
                                  _bad_unknown_camera, _bad_camera_without_calibration], ids=lambda f: f.__name__[5:])
def test_bad_folder_gives_one_line(tmp_path, capsys, make):
    says = make(tmp_path / "shots")
    assert main(["init", str(tmp_path / "rig"), "--images", str(tmp_path / "shots")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and says in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["shots"]  # nothing written


def test_refuses_a_non_empty_rig_folder(tmp_path, capsys):
    d = _small(tmp_path)
    (tmp_path / "rig").mkdir()
    (tmp_path / "rig" / "keep.txt").write_text("mine")
    assert main(["init", str(tmp_path / "rig"), "--images", str(d)]) == 2
    assert "exists and is not empty" in capsys.readouterr().err
    assert sorted(p.name for p in (tmp_path / "rig").iterdir()) == ["keep.txt"]


def readme_rig_block() -> str:
    """The yaml block of the README's "Your own capture" section."""
    text = (REPO / "README.md").read_text(encoding="utf-8")
    section = text[text.index("## Your own capture\n"):]
    start = section.index("```yaml\n") + len("```yaml\n")
    return section[start:section.index("```\n", start)]


def test_readme_example_is_inits_output_and_loads(sample_rig, tmp_path):
    block = readme_rig_block()
    assert block == (sample_rig / "rig.yaml").read_text(encoding="utf-8")
    copy = tmp_path / "rig"
    shutil.copytree(sample_rig, copy)
    (copy / "rig.yaml").write_text(block, encoding="utf-8")
    rig = load_rig(copy / "rig.yaml")
    assert len(rig.entries()) == 3 and rig.doc.calibration.object is not None
    first_lines = {}
    for line in block.splitlines():
        m = re.match(r"^\s*(?:- )?([a-z_]+):", line)
        if m and m[1] not in CAMERAS:  # under images: camera names, not keys
            first_lines.setdefault(m[1], line)
    assert len(first_lines) >= 20
    for key, line in first_lines.items():
        assert "#" in line, f"key {key!r} is not explained: {line}"


def test_printed_targets_file_beside_the_shots_is_used(tmp_path, capsys):
    d = _small(tmp_path)
    assert main(["-q", "targets", str(tmp_path / "prints"), "--board", "9x7", "--square-mm", "20", "--marker-mm", "15"]) == 0
    shutil.copy(tmp_path / "prints" / "rig_calibration.yaml", d / "rig_calibration.yaml")
    assert main(["init", str(tmp_path / "rig"), "--images", str(d)]) == 0
    assert f"targets: {d / 'rig_calibration.yaml'}" in capsys.readouterr().out
    board = load_rig(tmp_path / "rig" / "rig.yaml").doc.calibration.board
    assert (board.squares, board.square_mm, board.marker_mm) == ((9, 7), 20.0, 15.0)
