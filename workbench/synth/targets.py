"""Calibration targets as renderable surfaces: ChArUco planes, the 3D object, planar board poses.

A ChArUco board (``cv2.aruco.CharucoBoard``) lives in its own frame, OpenCV's: the corner of
the first square at (0, 0, 0), x along the columns, y along the rows (down the printed image),
z = 0, millimetres. Placed in the world by ``origin + bx * x_axis + by * y_axis`` (the rig
file's :class:`~workbench.rig.rigfile.TargetPlane`); its printed side faces ``y_axis x x_axis``.
It is rendered as one textured quad: the board image from ``board.generateImage`` padded with a
white quiet zone.

Choices: the 3D calibration object is two perpendicular boards meeting in a horizontal ridge
pointed at the cameras (faces tilted +-45 degrees up and down), so cameras spread in yaw all see
both faces at about 50 degrees; a vertical third face would be seen edge-on by the centre camera.
The planar board shows ``n`` poses, each drawn at random (tilts up to ~30 degrees, shifts of a
few cm) and redrawn until every capture camera sees the whole board.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from workbench.render.raycast import Surface
from workbench.rig.camera import Camera

PX_PER_MM = 8
"""Texture resolution of the printed boards (a 30 mm square is 240 texels)."""


@dataclass(frozen=True)
class Board:
    """A ChArUco board design: squares (cols, rows), square and marker size (mm), first marker id."""

    squares: tuple[int, int]
    square_mm: float
    marker_mm: float
    first_id: int = 0
    dictionary: str = "DICT_5X5_1000"

    @property
    def size_mm(self) -> tuple[float, float]:
        return self.squares[0] * self.square_mm, self.squares[1] * self.square_mm

    @property
    def n_markers(self) -> int:
        return (self.squares[0] * self.squares[1]) // 2

    def cv(self) -> "cv2.aruco.CharucoBoard":
        """The OpenCV board (markers ``first_id .. first_id + n_markers - 1``)."""
        d = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, self.dictionary))
        ids = np.arange(self.first_id, self.first_id + self.n_markers, dtype=np.int32)
        return cv2.aruco.CharucoBoard(tuple(self.squares), float(self.square_mm), float(self.marker_mm), d, ids)

    def image(self) -> np.ndarray:
        """(h, w) uint8 printed board, ``PX_PER_MM`` texels per mm, no margin."""
        w, h = (int(round(s * PX_PER_MM)) for s in self.size_mm)
        return self.cv().generateImage((w, h), marginSize=0, borderBits=1)


def board_surface(board: Board, origin: np.ndarray, x_axis: np.ndarray, y_axis: np.ndarray,
                  margin_mm: tuple[float, float, float, float] = (15, 15, 15, 15)) -> Surface:
    """The board as a textured quad in the world.

    Parameters
    ----------
    origin : (3,) world position of board point (0, 0), mm. x_axis, y_axis : (3,) unit directions.
    margin_mm : white quiet zone (left, top, right, bottom) around the squares, mm.

    Returns
    -------
    :class:`Surface` with 4 vertices, 2 triangles and the board texture (grey as RGB).
    """
    left, top, right, bottom = margin_mm
    W, H = board.size_mm
    img = board.image()
    pad = [int(round(m * PX_PER_MM)) for m in margin_mm]
    tex = np.pad(img, ((pad[1], pad[3]), (pad[0], pad[2])), constant_values=255)
    bx = np.array([-left, W + right, W + right, -left])
    by = np.array([-top, -top, H + bottom, H + bottom])
    o, x, y = (np.asarray(a, dtype=np.float64) for a in (origin, x_axis, y_axis))
    V = o + bx[:, None] * x + by[:, None] * y
    UV = np.column_stack([(bx + left) / (W + left + right), 1.0 - (by + top) / (H + top + bottom)])
    F = np.array([[0, 1, 2], [0, 2, 3]])
    return Surface(V, F, texture=np.repeat(tex[:, :, None], 3, axis=2), UV=UV, FUV=F)


def ridge_object(center: np.ndarray, board: Board, gap_mm: float = 15.0) -> list[dict]:
    """Two perpendicular ChArUco planes meeting in a horizontal ridge through ``center``.

    The upper face is tilted 45 degrees up, the lower 45 degrees down; both face +z (the
    cameras). The second plane's markers continue after the first's (distinct ids).

    Returns
    -------
    list of plane dicts in the rig file's ``TargetPlane`` schema (name, squares, square_mm,
    marker_mm, first_id, origin, x_axis, y_axis).
    """
    c = np.asarray(center, dtype=np.float64)
    W, H = board.size_mm
    a = np.sqrt(0.5)
    x = np.array([1.0, 0.0, 0.0])
    up_y = np.array([0.0, -a, a])  # down the upper face's image = towards the ridge
    lo_y = np.array([0.0, -a, -a])  # down the lower face's image = away from the ridge
    planes = []
    for k, (name, y_axis, origin) in enumerate(
        (
            ("upper", up_y, c - 0.5 * W * x - (gap_mm + H) * up_y),
            ("lower", lo_y, c - 0.5 * W * x + gap_mm * lo_y),
        )
    ):
        planes.append({
            "name": name,
            "squares": [int(s) for s in board.squares],
            "square_mm": float(board.square_mm),
            "marker_mm": float(board.marker_mm),
            "first_id": int(board.first_id + k * board.n_markers),
            "origin": [float(v) for v in origin],
            "x_axis": [float(v) for v in x],
            "y_axis": [float(v) for v in y_axis],
        })
    return planes


def plane_surfaces(planes: list[dict], gap_mm: float = 15.0, margin_mm: float = 15.0) -> list[Surface]:
    """Renderable quads of the object planes (quiet zones clipped at the shared ridge)."""
    out = []
    for p in planes:
        b = Board(tuple(p["squares"]), p["square_mm"], p["marker_mm"], p["first_id"])
        m = (margin_mm, margin_mm, margin_mm, gap_mm) if p["name"] == "upper" else (margin_mm, gap_mm, margin_mm, margin_mm)
        out.append(board_surface(b, np.array(p["origin"]), np.array(p["x_axis"]), np.array(p["y_axis"]), m))
    return out


def board_poses(board: Board, center: np.ndarray, cameras: list[Camera], n: int, rng: np.random.Generator,
                max_tilt_deg: float = 30.0, shift_mm: float = 40.0, margin_px: float = 20.0) -> list[tuple[np.ndarray, np.ndarray]]:
    """``n`` random board poses, each fully visible in every camera.

    Returns
    -------
    list of (R (3, 3), t (3,)) world_from_board: ``X_world = R @ X_board + t`` (board frame as above).
    """
    W, H = board.size_mm
    corners = np.array([[0, 0, 0], [W, 0, 0], [W, H, 0], [0, H, 0]], dtype=np.float64)
    mid = np.array([W / 2, H / 2, 0.0])
    base = np.diag([1.0, -1.0, -1.0])  # board x -> world x, board y (down) -> world -y, printed side -> +z
    poses = []
    for _ in range(1000 * n):
        if len(poses) == n:
            break
        yaw, pitch, roll = np.radians(rng.uniform(-max_tilt_deg, max_tilt_deg, 3) * np.array([1, 1, 0.7]))
        R = _rot_y(yaw) @ _rot_x(pitch) @ _rot_z(roll) @ base
        t = np.asarray(center) + rng.uniform(-shift_mm, shift_mm, 3) * np.array([1, 1, 2]) - R @ mid
        X = corners @ R.T + t
        ok = True
        for cam in cameras:
            uv, z = cam.project(X)
            normal = R @ np.array([0.0, 0.0, -1.0])  # printed side
            ok &= bool(np.all(z > 0) and np.all(cam.in_image(uv, margin_px)) and normal @ (cam.center - X.mean(0)) > 0)
        if ok:
            poses.append((R, t))
    if len(poses) < n:
        raise RuntimeError(f"could only place {len(poses)} of {n} board poses in view of all cameras")
    return poses


def posed_board_surface(board: Board, R: np.ndarray, t: np.ndarray, margin_mm: float = 15.0) -> Surface:
    """The board at pose ``X_world = R @ X_board + t`` as a renderable quad."""
    return board_surface(board, t, R[:, 0], R[:, 1], (margin_mm,) * 4)


def _rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _rot_y(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rot_z(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
