"""Printable calibration targets at true scale: the ChArUco board, the object's plates, the assembly.

The targets are the ones the calibrate stage detects (:mod:`workbench.calib.targets`) and the
synthetic rig renders (:mod:`workbench.synth.targets`):

- the planar **board**: one ChArUco board (``calibration.board``), shown to all cameras at once
  in many poses;
- the **object**: two ChArUco plates (``calibration.object.planes``) on the two faces of a
  right-angled wedge whose ridge is horizontal and points at the cameras
  (:func:`workbench.synth.targets.ridge_object`); the lower plate's markers continue after the
  upper's, so every marker of the object is unique.

Print geometry. Each sheet is the board's squares plus a white quiet zone of ``margin_mm`` on
every side (ArUco detection needs a light border around the outer markers). A plate's quiet
zone is the object's ``gap_mm``: a plate trimmed along its sheet edge and laid on the wedge with
that edge on the ridge puts its squares exactly where the rig file says. The raster is drawn by
OpenCV (``CharucoBoard.generateImage``) at ``dpi`` pixels per inch; each square's edges are
rounded to whole pixels independently, so an edge is within half a pixel (0.04 mm at 300 dpi) of
its true place and the error does not accumulate across the board. The PDF page is the sheet's
exact physical size (``W x H`` mm, MediaBox ``W / 25.4 * 72`` points) with the raster filling it;
print it at 100 % ("actual size", no "fit to page").

World frame of the object (the calibrated rig's frame): origin at the middle of the ridge, x
along the ridge (to the right as the cameras see it), y up, z towards the cameras, millimetres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from workbench.calib.targets import charuco_board
from workbench.errors import InputError
from workbench.rig.rigfile import CalibrationCaptures
from workbench.synth.targets import Board, ridge_object

MM_PER_INCH = 25.4
PT_PER_INCH = 72.0


@dataclass(frozen=True)
class TargetSet:
    """The printed targets of one rig: the planar board and the object's plate design.

    Attributes
    ----------
    board : the planar ChArUco board (``first_id`` 0).
    plate : the design of each object plate (the upper plate has its ``first_id``; the lower
        plate's markers follow).
    gap_mm : distance from the ridge to each plate's squares, mm (also the plates' quiet zone).
    margin_mm : the board sheet's white quiet zone on every side, mm.
    dpi : pixels per inch of the PNG rasters (and of the PDFs' embedded rasters).
    """

    board: Board
    plate: Board
    gap_mm: float = 15.0
    margin_mm: float = 10.0
    dpi: int = 300


def default_targets() -> TargetSet:
    """The shipped sample rig's targets: the board and plate designs ``workbench synth`` renders.

    They come from :mod:`workbench.synth.rig` (``PLANAR_BOARD``, ``OBJECT_BOARD``), the code that
    wrote ``sample_rigs/synthetic_3cam/rig.yaml``, so a print of the defaults is the sample rig's
    targets.
    """
    from workbench.synth.rig import OBJECT_BOARD, PLANAR_BOARD

    return TargetSet(board=PLANAR_BOARD, plate=OBJECT_BOARD)


def check_targets(t: TargetSet) -> None:
    """Validate a target set with the detector's own board constructor; bad values raise :class:`InputError`.

    Checks (one line each): at least 2 x 2 squares, marker smaller than the square, a known
    dictionary, and enough markers in the dictionary (both plates together for the object).
    """
    from workbench.calib.targets import aruco_dictionary

    for flag, b, n in (("--board", t.board, t.board.n_markers), ("--object", t.plate, 2 * t.plate.n_markers)):
        size = aruco_dictionary(b.dictionary, "workbench targets", f"{flag} dictionary").bytesList.shape[0]
        if b.first_id + n > size:
            raise InputError("workbench targets", flag, f"{b.squares[0]}x{b.squares[1]} squares need {n} markers"
                             f"{' (two plates)' if flag == '--object' else ''}, dictionary {b.dictionary} has {size}")
    charuco_board(t.board.squares, t.board.square_mm, t.board.marker_mm, t.board.dictionary, 0, "workbench targets", "--board")
    for plane in object_planes(t):
        charuco_board(plane["squares"], plane["square_mm"], plane["marker_mm"], t.plate.dictionary, plane["first_id"],
                      "workbench targets", f"--object ({plane['name']} plate)")
    if t.dpi < 72 or t.dpi > 2400:
        raise InputError("workbench targets", "--dpi", f"expected 72 .. 2400, got {t.dpi}")
    if t.margin_mm < 0 or t.gap_mm < 0:
        raise InputError("workbench targets", "--margin-mm/--gap-mm", "quiet zones must be >= 0 mm")


def object_planes(t: TargetSet) -> list[dict]:
    """The object's two plates in the world frame (module notes), in the rig file's ``TargetPlane`` schema."""
    return ridge_object(np.zeros(3), t.plate, gap_mm=t.gap_mm)


def plane_board(plane: dict, dictionary: str) -> Board:
    """The :class:`Board` of one object plane dict (its own ``first_id``)."""
    return Board(tuple(plane["squares"]), float(plane["square_mm"]), float(plane["marker_mm"]), int(plane["first_id"]), dictionary)


def sheet_size_mm(board: Board, margin_mm: float) -> tuple[float, float]:
    """(width, height) of a printed sheet: the squares plus ``margin_mm`` on every side, mm."""
    w, h = board.size_mm
    return w + 2 * margin_mm, h + 2 * margin_mm


def sheet_image(board: Board, margin_mm: float, dpi: int) -> np.ndarray:
    """(H, W) uint8 raster of a printed sheet at ``dpi`` (black squares and markers on white).

    The squares span ``round(size_mm * dpi / 25.4)`` pixels and the quiet zone
    ``round(margin_mm * dpi / 25.4)`` on each side, so the squares are at true scale to half
    a pixel whatever the margin's rounding.
    """
    px = dpi / MM_PER_INCH
    w, h = (int(round(s * px)) for s in board.size_mm)
    m = int(round(margin_mm * px))
    img = board.cv().generateImage((w, h), marginSize=0, borderBits=1)
    return np.pad(img, ((m, m), (m, m)), constant_values=255)


def write_sheet(img: np.ndarray, size_mm: tuple[float, float], dpi: int, png: Path, pdf: Path) -> None:
    """Write a raster as PNG (``dpi`` in its pHYs chunk) and as a PDF page of exactly ``size_mm``.

    The PDF is a matplotlib figure of ``size_mm / 25.4`` inches with one axes filling it and the
    raster shown without interpolation (PDF backends embed it as is), saved without
    ``bbox_inches`` so the page keeps the figure's size.
    """
    from PIL import Image

    Image.fromarray(img).save(png, dpi=(dpi, dpi))
    fig = _figure(size_mm)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_axis_off()
    ax.imshow(img, cmap="gray", vmin=0, vmax=255, interpolation="none", aspect="auto", extent=(0, 1, 0, 1))
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    fig.savefig(pdf, dpi=dpi)


def _figure(size_mm: tuple[float, float]):
    from matplotlib.figure import Figure

    return Figure(figsize=(size_mm[0] / MM_PER_INCH, size_mm[1] / MM_PER_INCH))


def calibration_section(t: TargetSet) -> dict:
    """The ``calibration:`` section of ``rig.yaml`` for these targets (no images yet), validated."""
    b = t.board
    doc = {
        "object": {"dictionary": t.plate.dictionary, "planes": object_planes(t), "images": {}},
        "board": {"type": "charuco", "dictionary": b.dictionary, "squares": [int(s) for s in b.squares],
                  "square_mm": float(b.square_mm), "marker_mm": float(b.marker_mm), "images": {}},
    }
    CalibrationCaptures.model_validate(doc)
    return doc


def ruler_check(board: Board) -> str:
    """What to measure on a print: the span of the most squares along the sheet's long side."""
    n = max(board.squares)
    return f"{n} squares = {n * board.square_mm:g} mm"


def assembly_drawing(t: TargetSet, png: Path, pdf: Path) -> None:
    """The object's assembly drawing: a side view (plate angles, ridge, origin, y/z axes) and a
    front view (plate extents, marker ids, origin, x/y axes), in world millimetres."""
    planes = object_planes(t)
    fig = _figure((297.0, 210.0))
    side = fig.add_axes((0.05, 0.1, 0.4, 0.75))
    front = fig.add_axes((0.53, 0.1, 0.44, 0.75))
    fig.text(0.5, 0.95, "Calibration object: two plates on a right-angled wedge, ridge towards the cameras",
             ha="center", fontsize=11, weight="bold")
    fig.text(0.5, 0.91, f"plate: {t.plate.squares[0]}x{t.plate.squares[1]} squares of {t.plate.square_mm:g} mm, "
             f"markers {t.plate.marker_mm:g} mm ({t.plate.dictionary}); squares start {t.gap_mm:g} mm from the ridge",
             ha="center", fontsize=8)
    _side_view(side, planes, t)
    _front_view(front, planes, t)
    fig.savefig(png, dpi=150)
    fig.savefig(pdf)


def _plane_outline(p: dict) -> np.ndarray:
    """(5, 3) world corners (closed loop) of a plane's squares."""
    w, h = p["squares"][0] * p["square_mm"], p["squares"][1] * p["square_mm"]
    o, x, y = (np.asarray(p[k], dtype=np.float64) for k in ("origin", "x_axis", "y_axis"))
    uv = np.array([[0, 0], [w, 0], [w, h], [0, h], [0, 0]], dtype=np.float64)
    return o + uv[:, :1] * x + uv[:, 1:] * y


def _side_view(ax, planes: list[dict], t: TargetSet) -> None:
    """Section across the ridge (world z to the right, y up): the two plates at +-45 degrees."""
    ext = max(t.plate.size_mm[1] + t.gap_mm, 1.0)
    for p, colour in zip(planes, ("tab:blue", "tab:orange")):
        edge = _plane_outline(p)[:, 1:]  # (y, z)
        ridge_end = edge[np.argmax(edge[:, 1])]
        far = edge[np.argmin(edge[:, 1])]
        ax.plot([0, far[1]], [0, far[0]], color="0.6", lw=6, solid_capstyle="butt")  # the plate with its margin
        ax.plot([ridge_end[1], far[1]], [ridge_end[0], far[0]], color=colour, lw=3, label=f"{p['name']} plate squares")
        normal = np.cross(np.asarray(p["y_axis"]), np.asarray(p["x_axis"]))
        mid = 0.5 * (ridge_end + far)
        ax.annotate("", xy=(mid[1] + 25 * normal[2], mid[0] + 25 * normal[1]), xytext=(mid[1], mid[0]),
                    arrowprops={"arrowstyle": "->", "color": colour})
        ang = math.degrees(math.atan2(far[0], -far[1]))
        ax.text(far[1] - 5, far[0], f"{p['name']}: {abs(ang):.0f} deg {'up' if ang > 0 else 'down'}\nfrom the ridge",
                ha="right", va="center", fontsize=8)
    ax.plot([0], [0], "ko")
    ax.annotate("", xy=(40, 0), xytext=(0, 0), arrowprops={"arrowstyle": "->", "color": "tab:blue", "lw": 1.5})
    ax.annotate("", xy=(0, 40), xytext=(0, 0), arrowprops={"arrowstyle": "->", "color": "tab:green", "lw": 1.5})
    ax.text(42, 0, "z (to the cameras)", va="center", fontsize=8)
    ax.text(0, 43, "y (up)", ha="center", fontsize=8)
    ax.text(3, -8, "origin: middle of the ridge", fontsize=8)
    ax.text(0.02, 0.02, "90 deg between the plates; printed sides face the cameras (arrows)", transform=ax.transAxes, fontsize=7)
    ax.set_xlim(-ext - 40, 150)
    ax.set_ylim(-ext - 20, ext + 20)
    ax.set_aspect("equal")
    ax.set_title("side view (world x into the page)", fontsize=9)
    ax.set_xlabel("z, mm")
    ax.set_ylabel("y, mm")
    ax.grid(alpha=0.3)


def _front_view(ax, planes: list[dict], t: TargetSet) -> None:
    """The object as the cameras see it (world x right, y up): plate extents and marker ids."""
    for p, colour in zip(planes, ("tab:blue", "tab:orange")):
        loop = _plane_outline(p)
        ax.fill(loop[:, 0], loop[:, 1], color=colour, alpha=0.25)
        ax.plot(loop[:, 0], loop[:, 1], color=colour)
        n = (p["squares"][0] * p["squares"][1]) // 2
        c = loop[:4].mean(0)
        ax.text(c[0], c[1], f"{p['name']} plate\nmarkers {p['first_id']}..{p['first_id'] + n - 1}\n"
                f"printed top edge {'away from' if p['name'] == 'upper' else 'on'} the ridge", ha="center", va="center", fontsize=8)
    ax.axhline(0, color="k", lw=1, ls="--")
    ax.text(max(_plane_outline(p)[:, 0].max() for p in planes) + 5, 2, "ridge", fontsize=8)
    ax.plot([0], [0], "ko")
    ax.annotate("", xy=(40, 0), xytext=(0, 0), arrowprops={"arrowstyle": "->", "color": "tab:red", "lw": 1.5})
    ax.annotate("", xy=(0, 40), xytext=(0, 0), arrowprops={"arrowstyle": "->", "color": "tab:green", "lw": 1.5})
    ax.text(42, -6, "x", fontsize=8)
    ax.text(3, 42, "y", fontsize=8)
    ax.set_aspect("equal")
    ax.set_title("front view (as the cameras see it; heights foreshortened by cos 45)", fontsize=9)
    ax.set_xlabel("x, mm")
    ax.set_ylabel("y, mm")
    ax.grid(alpha=0.3)


def write_targets(out_dir: Path, t: TargetSet) -> list[Path]:
    """Write every print file, the assembly drawing and ``rig_calibration.yaml`` into ``out_dir``.

    Files: ``board.pdf`` / ``board.png``, ``object_<plate>.pdf`` / ``.png`` per plate,
    ``object_assembly.pdf`` / ``.png``, ``rig_calibration.yaml``.

    Returns
    -------
    The written paths, in that order.
    """
    from workbench.io.yamlfile import dump_yaml

    check_targets(t)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    sheets = [("board", t.board, t.margin_mm)] + [(f"object_{p['name']}", plane_board(p, t.plate.dictionary), t.gap_mm)
                                                  for p in object_planes(t)]
    for stem, board, margin in sheets:
        png, pdf = out_dir / f"{stem}.png", out_dir / f"{stem}.pdf"
        write_sheet(sheet_image(board, margin, t.dpi), sheet_size_mm(board, margin), t.dpi, png, pdf)
        written += [pdf, png]
    png, pdf = out_dir / "object_assembly.png", out_dir / "object_assembly.pdf"
    assembly_drawing(t, png, pdf)
    written += [pdf, png]
    yml = out_dir / "rig_calibration.yaml"
    head = ("# The calibration section of rig.yaml for the targets printed beside this file (workbench targets).\n"
            "# workbench init reads it from the calibration folder; the images lists are filled in from the shots.\n"
            "# World frame: origin at the middle of the object's ridge, x along it, y up, z towards the cameras, mm.\n")
    yml.write_text(head + dump_yaml({"calibration": calibration_section(t)}), encoding="utf-8")
    written.append(yml)
    return written


def with_options(t: TargetSet, **changes) -> TargetSet:
    """``t`` with some board / plate fields or sheet options replaced (``board_squares=(9, 7)``, ``dpi=600``, ...)."""
    board = {k[6:]: v for k, v in changes.items() if k.startswith("board_") and v is not None}
    plate = {k[6:]: v for k, v in changes.items() if k.startswith("plate_") and v is not None}
    rest = {k: v for k, v in changes.items() if not k.startswith(("board_", "plate_")) and v is not None}
    return replace(t, board=replace(t.board, **board), plate=replace(t.plate, **plate), **rest)
