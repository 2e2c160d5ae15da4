"""workbench targets: true-scale print files that the calibrate stage's detector reads back."""

from __future__ import annotations

import re
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml
from PIL import Image

from workbench.calib.targets import detect_board
from workbench.capture.targets import MM_PER_INCH, PT_PER_INCH, default_targets, object_planes, sheet_size_mm
from workbench.cli import main
from workbench.rig.rigfile import CalibrationCaptures, load_rig

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def printed(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("targets")
    assert main(["-q", "targets", str(out)]) == 0
    return out


def _media_box(pdf: Path) -> list[float]:
    boxes = re.findall(rb"/MediaBox\s*\[([^\]]*)\]", pdf.read_bytes())
    assert len(boxes) == 1
    return [float(v) for v in boxes[0].split()]


def test_pdf_pages_have_the_physical_size(printed):
    t = default_targets()
    for stem, board, margin in [("board", t.board, t.margin_mm), ("object_upper", t.plate, t.gap_mm), ("object_lower", t.plate, t.gap_mm)]:
        w_mm, h_mm = sheet_size_mm(board, margin)
        x0, y0, x1, y1 = _media_box(printed / f"{stem}.pdf")
        assert (x0, y0) == (0, 0)
        assert abs(x1 - w_mm / MM_PER_INCH * PT_PER_INCH) < 0.1 and abs(y1 - h_mm / MM_PER_INCH * PT_PER_INCH) < 0.1, stem
        png = Image.open(printed / f"{stem}.png")
        raster = re.findall(rb"/Width (\d+)\s*/Height (\d+)|/Height (\d+)\s*/Width (\d+)", (printed / f"{stem}.pdf").read_bytes())
        assert png.size in {(int(a or d), int(b or c)) for a, b, c, d in raster}, stem  # the raster is embedded as printed
        assert png.info["dpi"] == pytest.approx((300, 300), abs=1e-2)  # pHYs is whole pixels per metre
        assert png.size == pytest.approx((w_mm / MM_PER_INCH * 300, h_mm / MM_PER_INCH * 300), abs=1)
    assert (printed / "object_assembly.pdf").is_file() and (printed / "object_assembly.png").is_file()


def test_printed_board_is_detected_in_a_photo_and_its_square_size_recovered(printed):
    doc = yaml.safe_load((printed / "rig_calibration.yaml").read_text())["calibration"]
    cal = CalibrationCaptures.model_validate(doc)
    png = cv2.imread(str(printed / "board.png"), cv2.IMREAD_GRAYSCALE)
    h, w = png.shape
    src = np.float32([[0, 0], [w, 0], [w, h], [0, h]])
    dst = np.float32([[130, 190], [905, 120], [960, 870], [70, 800]])  # a tilted, perspective view
    H = cv2.getPerspectiveTransform(src, dst)
    photo = cv2.warpPerspective(png, H, (1024, 1024), flags=cv2.INTER_AREA, borderValue=110)
    photo = cv2.GaussianBlur(photo, (0, 0), 1.0)
    det = detect_board(photo, cal.board)
    sx, sy = cal.board.squares
    assert len(det) > 0.8 * (sx - 1) * (sy - 1)
    back = cv2.perspectiveTransform(det.uv.reshape(-1, 1, 2), np.linalg.inv(H)).reshape(-1, 2)  # PNG px
    grid = np.column_stack([det.ids % (sx - 1), det.ids // (sx - 1)]).astype(np.float64)
    A = np.column_stack([grid, np.ones(len(grid))])
    step = [np.linalg.lstsq(A, back[:, k], rcond=None)[0][k] for k in (0, 1)]  # px per square along x, y
    square_mm = np.array(step) / 300 * MM_PER_INCH
    assert np.all(np.abs(square_mm / cal.board.square_mm - 1) < 0.005), square_mm


def test_defaults_are_the_sample_rigs_targets(printed):
    rig = load_rig(REPO / "sample_rigs" / "synthetic_3cam" / "rig.yaml").doc.calibration
    mine = CalibrationCaptures.model_validate(yaml.safe_load((printed / "rig_calibration.yaml").read_text())["calibration"])
    keys = ("type", "dictionary", "squares", "square_mm", "marker_mm")
    assert {k: getattr(mine.board, k) for k in keys} == {k: getattr(rig.board, k) for k in keys}
    assert mine.object.dictionary == rig.object.dictionary
    shift = np.subtract(rig.object.planes[0].origin, mine.object.planes[0].origin)
    for a, b in zip(mine.object.planes, rig.object.planes, strict=True):
        for k in ("name", "squares", "square_mm", "marker_mm", "first_id", "x_axis", "y_axis"):
            assert getattr(a, k) == getattr(b, k), k
        np.testing.assert_allclose(np.add(a.origin, shift), b.origin, atol=1e-9)  # the same object, world origin on the ridge
    ridge = object_planes(default_targets())
    assert ridge[1]["origin"][1] < 0 < ridge[0]["origin"][1]


@pytest.mark.parametrize("argv, says", [
    (["--marker-mm", "15"], "must be smaller than the square"),
    (["--dictionary", "DICT_NOPE"], "unknown ArUco dictionary"),
    (["--board", "40x30"], "need 600 markers"),
    (["--object", "12x10", "--object-dictionary", "DICT_4X4_50"], "need 120 markers (two plates)"),
    (["--board", "9by7"], "expected COLSxROWS"),
])
def test_bad_arguments_give_one_line(tmp_path, capsys, argv, says):
    assert main(["targets", str(tmp_path / "out"), *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and says in err, err
    assert not (tmp_path / "out").exists()
