"""The camera model every stage projects with: pinhole K, OpenCV distortion, cam_from_world [R|t].

Conventions (the same everywhere in the workbench):

- World units are millimetres; the world is right-handed.
- Camera axes follow OpenCV/COLMAP: x right, y down, z forward (the viewing direction).
- ``R, t`` map world to camera: ``X_cam = R @ X_world + t`` (COLMAP's ``cam_from_world``).
- Pixel coordinates put (0, 0) at the **centre** of the top-left pixel (OpenCV's convention).
  COLMAP puts the centre of the top-left pixel at (0.5, 0.5); the COLMAP writers add 0.5 to
  cx, cy and to every keypoint, and nothing else needs to know.
- Distortion is OpenCV's radial-tangential model ``(k1, k2, p1, p2)`` (COLMAP's ``OPENCV``);
  ``PINHOLE`` cameras have none.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from workbench.core.errors import FieldError

MODELS = {"PINHOLE": 0, "OPENCV": 4}
"""Camera model name (COLMAP's) -> number of distortion coefficients."""


@dataclass(frozen=True, eq=False)
class Camera:
    """A calibrated camera.

    Attributes
    ----------
    name : str
        Unique name in the rig.
    width, height : int
        Image size in pixels.
    K : (3, 3) float64
        Intrinsics ``[[fx, 0, cx], [0, fy, cy], [0, 0, 1]]`` in pixels (zero skew).
    R : (3, 3) float64
        Rotation world -> camera (orthonormal, det +1).
    t : (3,) float64
        Translation world -> camera in mm.
    dist : (0,) or (4,) float64
        Distortion ``(k1, k2, p1, p2)`` for ``OPENCV``, empty for ``PINHOLE``.
    model : str
        ``"PINHOLE"`` or ``"OPENCV"``.
    """

    name: str
    width: int
    height: int
    K: np.ndarray
    R: np.ndarray
    t: np.ndarray
    dist: np.ndarray = field(default_factory=lambda: np.zeros(0))
    model: str = "PINHOLE"

    def __post_init__(self) -> None:
        for attr, shape in (("K", (3, 3)), ("R", (3, 3)), ("t", (3,))):
            a = np.asarray(getattr(self, attr), dtype=np.float64)
            if a.shape != shape:
                raise ValueError(f"camera {self.name}: {attr} must have shape {shape}, got {a.shape}")
            object.__setattr__(self, attr, a)
        d = np.asarray(self.dist, dtype=np.float64).reshape(-1)
        if self.model not in MODELS:
            raise ValueError(f"camera {self.name}: unknown model {self.model!r} (expected one of {sorted(MODELS)})")
        if self.model == "PINHOLE" and not np.any(d):
            d = np.zeros(0)
        if d.size != MODELS[self.model]:
            raise ValueError(f"camera {self.name}: model {self.model} takes {MODELS[self.model]} distortion coefficients, got {d.size}")
        object.__setattr__(self, "dist", d)

    # ------------------------------------------------------------------ geometry
    @property
    def center(self) -> np.ndarray:
        """(3,) camera centre in world coordinates (mm): ``-R^T t``."""
        return -self.R.T @ self.t

    @property
    def P(self) -> np.ndarray:
        """(3, 4) projection matrix ``K [R | t]`` of the undistorted camera."""
        return self.K @ np.hstack([self.R, self.t[:, None]])

    @property
    def cam_from_world(self) -> np.ndarray:
        """(4, 4) homogeneous world -> camera transform."""
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = self.R, self.t
        return T

    def to_camera(self, X: np.ndarray) -> np.ndarray:
        """World points (N, 3) -> camera-frame points (N, 3), mm."""
        return np.asarray(X, dtype=np.float64) @ self.R.T + self.t

    def project(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Project world points.

        Parameters
        ----------
        X : (N, 3) world points, mm.

        Returns
        -------
        uv : (N, 2) pixel coordinates (distortion applied); NaN where depth <= 0.
        depth : (N,) z in the camera frame, mm (<= 0 means behind the camera).
        """
        Xc = self.to_camera(X)
        z = Xc[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            xn = Xc[:, :2] / z[:, None]
        xn[z <= 0] = np.nan
        return self.normalized_to_pixels(self.distort(xn)), z

    def normalized_to_pixels(self, xn: np.ndarray) -> np.ndarray:
        """Normalized image coordinates (N, 2) -> pixels (N, 2) through K (no distortion)."""
        K = self.K
        return np.column_stack([K[0, 0] * xn[:, 0] + K[0, 1] * xn[:, 1] + K[0, 2], K[1, 1] * xn[:, 1] + K[1, 2]])

    def pixels_to_normalized(self, uv: np.ndarray) -> np.ndarray:
        """Pixels (N, 2) -> normalized coordinates (N, 2) through K^-1 (no distortion)."""
        uv = np.asarray(uv, dtype=np.float64)
        K = self.K
        y = (uv[:, 1] - K[1, 2]) / K[1, 1]
        x = (uv[:, 0] - K[0, 2] - K[0, 1] * y) / K[0, 0]
        return np.column_stack([x, y])

    def distort(self, xn: np.ndarray) -> np.ndarray:
        """Apply the OpenCV radial-tangential distortion to normalized coordinates (N, 2)."""
        return distort_normalized(xn, self.dist)

    def undistort(self, xd: np.ndarray) -> np.ndarray:
        """Invert :meth:`distort` (Gauss-Newton, to machine precision) for (N, 2) coordinates."""
        return undistort_normalized(xd, self.dist)

    def undistort_pixels(self, uv: np.ndarray) -> np.ndarray:
        """Observed pixels (N, 2) -> pixels of the ideal (undistorted) pinhole camera (N, 2)."""
        if self.dist.size == 0 or not np.any(self.dist):
            return np.asarray(uv, dtype=np.float64).copy()
        return self.normalized_to_pixels(self.undistort(self.pixels_to_normalized(uv)))

    def rays(self, uv: np.ndarray) -> np.ndarray:
        """Unit viewing directions in world coordinates (N, 3) through pixels (N, 2).

        The rays start at :attr:`center`; distortion is undone first.
        """
        xn = self.undistort(self.pixels_to_normalized(uv))
        d = np.column_stack([xn, np.ones(len(xn))]) @ self.R  # R^T applied to row vectors
        return d / np.linalg.norm(d, axis=1, keepdims=True)

    def pixel_grid(self, supersample: int = 1, box: tuple[int, int, int, int] | None = None) -> np.ndarray:
        """(H*s*W*s, 2) pixel coordinates of a regular sub-pixel grid, row-major.

        With ``supersample = s`` each pixel gets s x s samples at offsets
        ``(k + 0.5) / s - 0.5`` around its centre. ``box = (x0, y0, x1, y1)``: only pixel
        columns x0..x1-1 and rows y0..y1-1 (default: the whole image).
        """
        s = int(supersample)
        x0, y0, x1, y1 = box or (0, 0, self.width, self.height)
        off = (np.arange(s) + 0.5) / s - 0.5
        u = (np.arange(x0, x1)[:, None] + off[None, :]).reshape(-1)
        v = (np.arange(y0, y1)[:, None] + off[None, :]).reshape(-1)
        uu, vv = np.meshgrid(u, v)
        return np.column_stack([uu.ravel(), vv.ravel()])

    def in_image(self, uv: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """(N,) bool: pixel coordinates inside the image (pixel centres -0.5 .. W-0.5)."""
        u, v = uv[:, 0], uv[:, 1]
        with np.errstate(invalid="ignore"):
            return (u >= -0.5 + margin) & (u <= self.width - 0.5 - margin) & (v >= -0.5 + margin) & (v <= self.height - 0.5 - margin)

    # ------------------------------------------------------------------ files
    def to_dict(self) -> dict[str, Any]:
        """Plain-YAML form (the rig file's camera entry, without image paths)."""
        return {
            "name": self.name,
            "width": int(self.width),
            "height": int(self.height),
            "model": self.model,
            "K": _rows(self.K),
            "dist": [float(x) for x in self.dist],
            "R": _rows(self.R),
            "t": [float(x) for x in self.t],
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any], where: str = "camera") -> "Camera":
        """Build and validate a camera from its rig-file entry.

        Bad values raise :class:`~workbench.core.errors.FieldError` naming ``where.key``; the reader
        of the file adds the file name (:func:`workbench.rig.rigfile.camera_from_entry`).
        """
        name = d.get("name", where)
        for key in ("width", "height", "K", "R", "t"):
            if key not in d:
                raise FieldError(f"{where}.{key}", "missing")
        w, h = d["width"], d["height"]
        for key, v in (("width", w), ("height", h)):
            if not isinstance(v, int) or isinstance(v, bool) or v <= 0:
                raise FieldError(f"{where}.{key}", f"expected a positive integer, got {v!r}")
        model = d.get("model", "PINHOLE")
        if model not in MODELS:
            raise FieldError(f"{where}.model", f"expected one of {sorted(MODELS)}, got {model!r}")
        K = _matrix(d["K"], (3, 3), f"{where}.K")
        R = _matrix(d["R"], (3, 3), f"{where}.R")
        t = _matrix(d["t"], (3,), f"{where}.t")
        dist = _matrix(d.get("dist", []) or [0.0] * MODELS[model], (MODELS[model],), f"{where}.dist")
        if K[0, 0] <= 0 or K[1, 1] <= 0:
            raise FieldError(f"{where}.K", f"focal lengths must be positive, got fx={K[0, 0]}, fy={K[1, 1]}")
        if not np.allclose(K[2], [0, 0, 1]) or abs(K[1, 0]) > 0 or abs(K[0, 1]) > 1e-9 * K[0, 0]:
            raise FieldError(f"{where}.K", "expected [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]")
        if np.abs(R.T @ R - np.eye(3)).max() > 1e-6 or np.linalg.det(R) < 0:
            raise FieldError(f"{where}.R", "not a rotation (R^T R != I or det(R) != +1)")
        return cls(name=str(name), width=w, height=h, K=K, R=R, t=t, dist=dist, model=model)


def projected_box(uv: np.ndarray, camera: Camera, margin: int = 2) -> tuple[int, int, int, int]:
    """Pixel box ``(x0, y0, x1, y1)`` holding the finite points ``uv`` (N, 2) plus ``margin``,
    clipped to the image."""
    ok = np.all(np.isfinite(uv), axis=1)
    if not ok.any():
        return (0, 0, 0, 0)
    lo = np.floor(uv[ok].min(axis=0)).astype(int) - margin
    hi = np.ceil(uv[ok].max(axis=0)).astype(int) + margin + 1
    return (max(lo[0], 0), max(lo[1], 0), min(hi[0], camera.width), min(hi[1], camera.height))


def distort_normalized(xn: np.ndarray, dist: np.ndarray) -> np.ndarray:
    """OpenCV radial-tangential distortion of normalized coordinates.

    Parameters
    ----------
    xn : (N, 2) undistorted normalized coordinates.
    dist : (0,) or (4,) ``(k1, k2, p1, p2)``.

    Returns
    -------
    (N, 2) distorted normalized coordinates.
    """
    xn = np.asarray(xn, dtype=np.float64)
    if len(dist) == 0:
        return xn.copy()
    k1, k2, p1, p2 = dist
    x, y = xn[:, 0], xn[:, 1]
    r2 = x * x + y * y
    radial = 1 + k1 * r2 + k2 * r2 * r2
    xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
    yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
    return np.column_stack([xd, yd])


def undistort_normalized(xd: np.ndarray, dist: np.ndarray, iterations: int = 20) -> np.ndarray:
    """Invert :func:`distort_normalized` by vectorized Gauss-Newton.

    Parameters
    ----------
    xd : (N, 2) distorted normalized coordinates.
    dist : (0,) or (4,) ``(k1, k2, p1, p2)``.

    Returns
    -------
    (N, 2) undistorted normalized coordinates (residual below 1e-15 for ordinary lenses).
    """
    xd = np.asarray(xd, dtype=np.float64)
    if len(dist) == 0 or not np.any(dist):
        return xd.copy()
    k1, k2, p1, p2 = dist
    x = xd.copy()
    for _ in range(iterations):
        u, v = x[:, 0], x[:, 1]
        r2 = u * u + v * v
        radial = 1 + k1 * r2 + k2 * r2 * r2
        dr = 2 * k1 + 4 * k2 * r2  # d radial / d r2 * 2
        f = distort_normalized(x, dist) - xd
        j00 = radial + u * dr * u + 2 * p1 * v + 6 * p2 * u
        j01 = u * dr * v + 2 * p1 * u + 2 * p2 * v
        j10 = v * dr * u + 2 * p1 * u + 2 * p2 * v
        j11 = radial + v * dr * v + 6 * p1 * v + 2 * p2 * u
        det = j00 * j11 - j01 * j10
        dx = (j11 * f[:, 0] - j01 * f[:, 1]) / det
        dy = (-j10 * f[:, 0] + j00 * f[:, 1]) / det
        x = x - np.column_stack([dx, dy])
        if np.nanmax(np.abs(f), initial=0.0) < 1e-16:
            break
    return x


def _rows(M: np.ndarray) -> list[list[float]]:
    return [[float(x) for x in row] for row in M]


def _matrix(value: Any, shape: tuple[int, ...], where: str) -> np.ndarray:
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise FieldError(where, f"expected numbers of shape {shape}") from None
    if a.shape != shape:
        raise FieldError(where, f"expected shape {shape}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise FieldError(where, "contains NaN or inf")
    return a
