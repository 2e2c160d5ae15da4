"""Target observations shared by every calibration algorithm: one flat set of arrays.

An observation is one detected target corner in one camera. The corner belongs to a rigid
*frame*: frame -1 is the 3D calibration object, whose points are given in world coordinates
(the object defines the world); frame k >= 0 is pose k of the planar board, whose points are
given in board coordinates (z = 0) and which sits at an unknown pose ``world_from_board[k]``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

OBJECT = -1
"""Frame index of the calibration object (points already in world coordinates)."""


@dataclass(frozen=True)
class Observations:
    """Corner observations of all cameras.

    Attributes
    ----------
    cam : (M,) int — camera index (into the rig's capture cameras).
    frame : (M,) int — :data:`OBJECT` or the board pose index.
    point : (M,) int — corner id, unique within its frame.
    X : (M, 3) float64 — the corner in its frame's coordinates, mm.
    uv : (M, 2) float64 — detected pixel (OpenCV convention, distorted).
    """

    cam: np.ndarray
    frame: np.ndarray
    point: np.ndarray
    X: np.ndarray
    uv: np.ndarray

    @staticmethod
    def concat(parts: list["Observations"]) -> "Observations":
        parts = [p for p in parts if len(p.cam)]
        if not parts:
            return Observations.empty()
        return Observations(*(np.concatenate([getattr(p, k) for p in parts]) for k in ("cam", "frame", "point", "X", "uv")))

    @staticmethod
    def empty() -> "Observations":
        return Observations(np.zeros(0, int), np.zeros(0, int), np.zeros(0, int), np.zeros((0, 3)), np.zeros((0, 2)))

    @staticmethod
    def of(cam: int, frame: int, point: np.ndarray, X: np.ndarray, uv: np.ndarray) -> "Observations":
        n = len(point)
        return Observations(
            np.full(n, cam, dtype=int), np.full(n, frame, dtype=int), np.asarray(point, dtype=int),
            np.asarray(X, dtype=np.float64).reshape(n, 3), np.asarray(uv, dtype=np.float64).reshape(n, 2),
        )

    def __len__(self) -> int:
        return len(self.cam)

    def select(self, mask: np.ndarray) -> "Observations":
        return Observations(self.cam[mask], self.frame[mask], self.point[mask], self.X[mask], self.uv[mask])

    def view(self, cam: int, frame: int) -> "Observations":
        """The observations of one camera in one frame."""
        return self.select((self.cam == cam) & (self.frame == frame))

    @property
    def frames(self) -> np.ndarray:
        """Sorted distinct frame indices."""
        return np.unique(self.frame)

    def common(self, cam1: int, cam2: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Corners seen by both cameras in the same frame.

        Returns
        -------
        uv1, uv2 : (N, 2) pixels in camera 1 and 2; X : (N, 3) frame coordinates; frame : (N,).
        """
        a, b = self.select(self.cam == cam1), self.select(self.cam == cam2)
        ka = a.frame.astype(np.int64) * (1 << 32) + a.point
        kb = b.frame.astype(np.int64) * (1 << 32) + b.point
        _, ia, ib = np.intersect1d(ka, kb, assume_unique=True, return_indices=True)
        return a.uv[ia], b.uv[ib], a.X[ia], a.frame[ia]
