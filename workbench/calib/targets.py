"""Calibration targets: OpenCV ChArUco / chessboard detection and the targets' 3D corner points.

Choices the paper leaves open:

- ChArUco corners come from ``cv2.aruco.CharucoDetector.detectBoard`` (marker detection, then
  corners interpolated by the local homography of the adjacent markers and refined by
  ``cornerSubPix`` inside the detector, which stops at 0.1 px steps), followed by a second
  ``cornerSubPix`` pass to 1e-3 px (:func:`refine_charuco_corners`) whose window is sized per
  corner: half size = 0.7 x the white margin between the corner and the nearest marker,
  ``(square - marker) / 2`` scaled by the corner's shortest image distance to an adjacent
  corner (so the window never reaches a marker edge, also in tilted views); corners whose
  half window would be below 4 px keep the detector's position. A fixed window is worse: a
  small one uses less of the corner's saddle, a large one reaches the markers' edges and is
  pulled by them; so is the detector's own refinement run to convergence (its window is not
  sized per corner). The gain is largest on boards with wide white margins between corner and
  marker; ``benchmarks/bench_calibrate.py`` reports the detection RMS against the true
  projections.
  A corner id is OpenCV's: corner i of
  a board with ``(sx, sy)`` squares sits at ``((i mod (sx-1)) + 1, (i div (sx-1)) + 1)`` squares
  from the board's outer corner (0, 0), in the board's x/y axes.
- A 3D calibration object is several ChArUco planes with disjoint marker ids (``first_id``);
  each plane is detected with its own board, and corner j of plane p gets the object-wide
  id ``offset_p + j`` (offset = corners of the planes before it).
- Chessboards (no markers) use ``cv2.findChessboardCorners`` + ``cv2.cornerSubPix`` (11x11
  window, as OpenCV's stereo_calib sample); their corner order has OpenCV's usual 180-degree ambiguity for symmetric boards, so use a
  ChArUco board wherever views of different cameras must agree on the corner ids.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from workbench.errors import InputError
from workbench.rig.rigfile import CalibrationBoard, TargetPlane


SUBPIX_MARGIN_FRACTION = 0.7
"""Half window of the second ``cornerSubPix`` pass, as a fraction of the corner-to-marker margin in px."""
SUBPIX_MIN_HALF = 4
"""Smallest half window (px) of that pass; corners with less room keep the detector's position."""
_SUBPIX_CRITERIA = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 100, 1e-3)


@dataclass(frozen=True)
class Detection:
    """Corners found in one image: ``ids (N,) int`` and ``uv (N, 2) float64`` px (OpenCV convention)."""

    ids: np.ndarray
    uv: np.ndarray

    def __len__(self) -> int:
        return len(self.ids)


def aruco_dictionary(name: str, source: str = "<rig>", field: str = "dictionary"):
    """The predefined ArUco dictionary named ``name`` (e.g. ``DICT_5X5_1000``)."""
    if not name.startswith("DICT_") or not hasattr(cv2.aruco, name):
        raise InputError(source, field, f"unknown ArUco dictionary {name!r}")
    return cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, name))


def charuco_board(squares, square_mm: float, marker_mm: float, dictionary: str, first_id: int = 0, source: str = "<rig>", field: str = ""):
    """A ``cv2.aruco.CharucoBoard`` with marker ids ``first_id ..``."""
    sx, sy = (int(v) for v in squares)
    if sx < 2 or sy < 2:
        raise InputError(source, f"{field}.squares", f"a ChArUco board needs at least 2x2 squares, got {sx}x{sy}")
    if marker_mm >= square_mm:
        raise InputError(source, f"{field}.marker_mm", f"marker ({marker_mm} mm) must be smaller than the square ({square_mm} mm)")
    d = aruco_dictionary(dictionary, source, f"{field}.dictionary")
    n_markers = (sx * sy) // 2
    if first_id + n_markers > d.bytesList.shape[0]:
        raise InputError(source, f"{field}.first_id", f"marker ids {first_id}..{first_id + n_markers - 1} exceed dictionary {dictionary}")
    return cv2.aruco.CharucoBoard((sx, sy), float(square_mm), float(marker_mm), d, np.arange(first_id, first_id + n_markers))


def board_corners(squares, square_mm: float) -> np.ndarray:
    """(N, 3) inner corners of a board in its own frame (z = 0), mm, in OpenCV's id order."""
    sx, sy = (int(v) for v in squares)
    i = np.arange((sx - 1) * (sy - 1))
    return np.column_stack([(i % (sx - 1) + 1) * square_mm, (i // (sx - 1) + 1) * square_mm, np.zeros(len(i))])


def plane_corners_world(plane: TargetPlane) -> np.ndarray:
    """(N, 3) world coordinates (mm) of the inner corners of one plane of the calibration object."""
    B = board_corners(plane.squares, plane.square_mm)
    o, x, y = (np.asarray(v, dtype=np.float64) for v in (plane.origin, plane.x_axis, plane.y_axis))
    return o + B[:, :1] * x + B[:, 1:2] * y


def object_corners_world(planes: list[TargetPlane]) -> np.ndarray:
    """(N, 3) world coordinates of all the object's corners, indexed by the object-wide id."""
    return np.vstack([plane_corners_world(p) for p in planes])


def detect_charuco(gray: np.ndarray, board) -> Detection:
    """Detect a ChArUco board's inner corners with sub-pixel refinement.

    Parameters
    ----------
    gray : (H, W) uint8 image.
    board : ``cv2.aruco.CharucoBoard``.

    Returns
    -------
    :class:`Detection` sorted by id (empty when the board is not seen).
    """
    detector = cv2.aruco.CharucoDetector(board)
    corners, ids, _, _ = detector.detectBoard(gray)
    if ids is None or len(ids) == 0:
        return Detection(np.zeros(0, int), np.zeros((0, 2)))
    ids = ids.reshape(-1).astype(int)
    uv = refine_charuco_corners(gray, ids, corners.reshape(-1, 2).astype(np.float64), board)
    order = np.argsort(ids)
    return Detection(ids[order], uv.reshape(-1, 2).astype(np.float64)[order])


def refine_charuco_corners(gray: np.ndarray, ids: np.ndarray, uv: np.ndarray, board) -> np.ndarray:
    """Second ``cornerSubPix`` pass over ChArUco corners with a per-corner window (module notes).

    Parameters
    ----------
    gray : (H, W) uint8 image. ids : (N,) corner ids. uv : (N, 2) detector positions, px.
    board : the ``cv2.aruco.CharucoBoard`` they belong to.

    Returns
    -------
    (N, 2) float64 refined positions (unchanged where the half window would be < :data:`SUBPIX_MIN_HALF`).
    """
    sx, sy = board.getChessboardSize()
    margin = (board.getSquareLength() - board.getMarkerLength()) / (2 * board.getSquareLength())
    grid = np.full(((sy - 1) + 2, (sx - 1) + 2, 2), np.nan)  # corner positions, one NaN ring around
    r, c = np.divmod(np.asarray(ids, dtype=int), sx - 1)
    grid[r + 1, c + 1] = uv
    with np.errstate(invalid="ignore"):
        near = [np.linalg.norm(grid[r + 1 + dr, c + 1 + dc] - uv, axis=1) for dr, dc in ((0, -1), (0, 1), (-1, 0), (1, 0))]
        square = np.fmin.reduce(near)  # shortest image distance to an adjacent corner, px (NaN: none)
    half = np.floor(SUBPIX_MARGIN_FRACTION * margin * square)
    out = np.array(uv, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        ok = np.isfinite(half) & (half >= SUBPIX_MIN_HALF)
    for h in np.unique(half[ok]):
        sel = half == h
        w = int(h)
        out[sel] = cv2.cornerSubPix(gray, out[sel].reshape(-1, 1, 2).astype(np.float32), (w, w), (-1, -1), _SUBPIX_CRITERIA).reshape(-1, 2)
    return out


def detect_chessboard(gray: np.ndarray, squares) -> Detection:
    """Detect a chessboard with ``squares`` = (sx, sy) squares, i.e. (sx-1, sy-1) inner corners."""
    sx, sy = (int(v) for v in squares)
    flags = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
    ok, corners = cv2.findChessboardCorners(gray, (sx - 1, sy - 1), flags)
    if not ok:
        return Detection(np.zeros(0, int), np.zeros((0, 2)))
    corners = cv2.cornerSubPix(gray, corners, (11, 11), (-1, -1), (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 30, 0.01))
    uv = corners.reshape(-1, 2).astype(np.float64)
    return Detection(np.arange(len(uv)), uv)


def detect_object(gray: np.ndarray, planes: list[TargetPlane], dictionary: str, source: str = "<rig>") -> Detection:
    """Detect every plane of a 3D calibration object; ids are object-wide (see module notes)."""
    ids, uv, offset = [], [], 0
    for p, plane in enumerate(planes):
        board = charuco_board(plane.squares, plane.square_mm, plane.marker_mm, dictionary, plane.first_id, source, f"calibration.object.planes[{p}]")
        d = detect_charuco(gray, board)
        ids.append(d.ids + offset)
        uv.append(d.uv)
        offset += (plane.squares[0] - 1) * (plane.squares[1] - 1)
    return Detection(np.concatenate(ids).astype(int), np.vstack(uv))


def detect_board(gray: np.ndarray, board: CalibrationBoard, source: str = "<rig>") -> Detection:
    """Detect the planar calibration board (ChArUco or chessboard) of the rig file."""
    if board.type == "chessboard":
        return detect_chessboard(gray, board.squares)
    if board.marker_mm is None:
        raise InputError(source, "calibration.board.marker_mm", "a ChArUco board needs marker_mm")
    cb = charuco_board(board.squares, board.square_mm, board.marker_mm, board.dictionary, 0, source, "calibration.board")
    return detect_charuco(gray, cb)
