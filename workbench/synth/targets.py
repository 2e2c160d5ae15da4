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
The planar board poses are captured the way a careful practitioner would for narrow-angle
cameras (f ~ 3000 px at 1024 px, ~20 degrees of field): a quarter of them are *shared* (facing
the rig, tilts up to 25 degrees, wholly seen by every camera: they link the extrinsics), the
rest are *targeted* at one camera in turn, slid into one cell of a 3 x 3 grid over its image
(corners first, the board's image reaching into the image corner) and tilted 20-50 degrees
about a random in-plane axis; the other cameras may see part of such a pose or nothing
(the calibrate stage skips views with too few corners). With a board that fills a large part
of the frame this reaches the image periphery, where the principal point, the rotation and
the distortion terms differ (near the centre they are interchangeable).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from workbench.core.camera import Camera
from workbench.render.raycast import Surface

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
    :class:`Surface` with 4 vertices, 2 triangles and the board texture (grey).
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
    return Surface(V, F, texture=tex, UV=UV, FUV=F)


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


@dataclass(frozen=True)
class PoseSchedule:
    """How :func:`board_poses` places the board (angles in degrees, shifts in mm, margins in px)."""

    shared_fraction: float = 0.25
    """Fraction of the poses that every camera sees (at least one when there are several cameras)."""
    shared_tilt_deg: float = 25.0
    """Largest yaw and pitch of a shared pose (roll up to 0.7 of it)."""
    min_tilt_deg: float = 20.0
    """Smallest tilt of a targeted pose about its random in-plane axis."""
    max_tilt_deg: float = 50.0
    """Largest tilt of a targeted pose."""
    shift_mm: float = 40.0
    """Largest shift of a shared pose from the centre (x, y; twice that in depth)."""
    margin_px: float = 12.0
    """Every corner of a pose at least this far inside the image of a camera that must see it."""


def board_poses(board: Board, center: np.ndarray, cameras: list[Camera], n: int, rng: np.random.Generator,
                schedule: PoseSchedule = PoseSchedule()) -> list[tuple[np.ndarray, np.ndarray]]:
    """``n`` board poses as a calibration practitioner captures them.

    Two kinds, interleaved: *shared* poses (``schedule.shared_fraction`` of them, at least one
    with several cameras) face the rig with tilts up to ``shared_tilt_deg`` and are fully seen
    by every camera (they link the extrinsics); *targeted* poses are assigned to the cameras in
    turn, each placed so the board lies in one cell of a 3 x 3 grid over that camera's image
    (corners and edges included, cycling through the cells) and tilted by ``min_tilt_deg`` ..
    ``max_tilt_deg`` about a random in-plane axis; it must be fully seen by its camera only
    (other cameras may see part of it or nothing). Every pose is redrawn until it qualifies.

    Returns
    -------
    list of (R (3, 3), t (3,)) world_from_board: ``X_world = R @ X_board + t`` (board frame as above).
    """
    W, H = board.size_mm
    corners = np.array([[0, 0, 0], [W, 0, 0], [W, H, 0], [0, H, 0]], dtype=np.float64)
    mid = np.array([W / 2, H / 2, 0.0])
    n_shared = 0 if len(cameras) < 2 else max(1, int(round(schedule.shared_fraction * n)))
    kinds = _interleave(n, n_shared)
    poses, visits = [], {i: 0 for i in range(len(cameras))}
    targeted = 0
    for shared in kinds:
        if shared:
            pose = _shared_pose(corners, mid, center, cameras, rng, schedule)
        else:
            i = targeted % len(cameras)
            targeted += 1
            pose = _targeted_pose(corners, mid, center, cameras[i], rng, visits[i], schedule)
            visits[i] += 1
        if pose is None:
            raise RuntimeError(f"could not place board pose {len(poses)} ({'shared' if shared else 'targeted'})")
        poses.append(pose)
    return poses


def _interleave(n: int, n_shared: int) -> list[bool]:
    """``n`` flags, ``n_shared`` of them True, spread evenly (the first pose is shared)."""
    if n_shared == 0:
        return [False] * n
    at = {int(np.floor(j * n / n_shared)) for j in range(n_shared)}
    return [k in at for k in range(n)]


def _sees(cam: Camera, X: np.ndarray, R: np.ndarray, margin_px: float) -> bool:
    """True when ``cam`` sees the printed side of the board with corners ``X`` (4, 3) wholly."""
    uv, z = cam.project(X)
    normal = R @ np.array([0.0, 0.0, -1.0])  # printed side
    return bool(np.all(z > 0) and np.all(cam.in_image(uv, margin_px)) and normal @ (cam.center - X.mean(0)) > 0)


def _shared_pose(corners, mid, center, cameras, rng, schedule: PoseSchedule, tries: int = 2000):
    """A board facing the rig near ``center``, wholly seen by every camera (board ``corners`` (4, 3), centre ``mid``)."""
    tilt_deg, shift_mm, margin_px = schedule.shared_tilt_deg, schedule.shift_mm, schedule.margin_px
    base = np.diag([1.0, -1.0, -1.0])  # board x -> world x, board y (down) -> world -y, printed side -> +z
    for k in range(tries):
        shrink = 1.0 - 0.7 * min(1.0, k / (0.5 * tries))  # smaller tilts and shifts when the board does not fit
        yaw, pitch, roll = np.radians(rng.uniform(-tilt_deg, tilt_deg, 3) * np.array([1, 1, 0.7]) * shrink)
        R = _rot_y(yaw) @ _rot_x(pitch) @ _rot_z(roll) @ base
        t = np.asarray(center) + rng.uniform(-shift_mm, shift_mm, 3) * np.array([1, 1, 2]) * shrink - R @ mid
        X = corners @ R.T + t
        if all(_sees(cam, X, R, margin_px) for cam in cameras):
            return R, t
    return None


_CELLS = [(0, 0), (2, 2), (2, 0), (0, 2), (1, 0), (1, 2), (0, 1), (2, 1), (1, 1)]
"""Grid cells (column, row) of the targeted poses, corners first."""


def _targeted_pose(corners, mid, center, cam: Camera, rng, visit: int, schedule: PoseSchedule, tries: int = 400):
    """A tilted board pushed into grid cell ``_CELLS[visit]`` of ``cam``'s image (touching its edges)."""
    min_tilt_deg, max_tilt_deg, margin_px = schedule.min_tilt_deg, schedule.max_tilt_deg, schedule.margin_px
    cx, cy = _CELLS[visit % len(_CELLS)]
    dist = float(np.linalg.norm(np.asarray(center) - cam.center))
    size = np.array([cam.width - 1, cam.height - 1], dtype=np.float64)
    for _ in range(tries):
        depth = dist * rng.uniform(0.92, 1.05)
        c_world = cam.center + depth * cam.rays((0.5 * size)[None])[0]
        axis = rng.uniform(0, 2 * np.pi)
        tilt = np.radians(rng.uniform(min_tilt_deg, max_tilt_deg))
        a = np.array([np.cos(axis), np.sin(axis), 0.0])
        R_cam = _rot_axis(a, tilt) @ _rot_z(np.radians(rng.uniform(-20, 20)))  # frontal = identity (printed side -> camera)
        R = cam.R.T @ R_cam
        t = c_world - R @ mid
        slack = rng.uniform(0, 25, 2)
        for _ in range(3):  # slide the board across the view until its image reaches the cell's edges
            uv, _ = cam.project(corners @ R.T + t)
            lo, hi = uv.min(0), uv.max(0)
            want = np.empty(2)
            for j, cell in enumerate((cx, cy)):
                if cell == 0:
                    want[j] = (margin_px + slack[j]) - lo[j]
                elif cell == 2:
                    want[j] = (size[j] - margin_px - slack[j]) - hi[j]
                else:
                    want[j] = 0.5 * size[j] + rng.uniform(-0.1, 0.1) * size[j] - 0.5 * (lo[j] + hi[j])
            t = t + (depth / cam.K[0, 0]) * (cam.R.T[:, 0] * want[0] + cam.R.T[:, 1] * want[1])
        X = corners @ R.T + t
        if _sees(cam, X, R, margin_px) and _covers_cell_corner(cam, X, cx, cy):
            return R, t
    return None


def _covers_cell_corner(cam: Camera, X: np.ndarray, cx: int, cy: int, inset: float = 0.07) -> bool:
    """For a corner cell: the board's image contains the point ``inset`` of the size from that image corner."""
    if cx == 1 or cy == 1:
        return True
    p = ((inset if cx == 0 else 1 - inset) * cam.width, (inset if cy == 0 else 1 - inset) * cam.height)
    uv, _ = cam.project(X)
    return cv2.pointPolygonTest(uv.astype(np.float32).reshape(-1, 1, 2), p, False) > 0


def _rot_axis(a: np.ndarray, angle: float) -> np.ndarray:
    """Rotation by ``angle`` (rad) about the unit axis ``a`` (Rodrigues)."""
    Kx = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * Kx + (1 - np.cos(angle)) * Kx @ Kx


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
