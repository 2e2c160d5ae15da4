"""The rig file (``rig.yaml``): cameras, their images, masks, landmark files and calibration captures.

Example::

    units: mm
    cameras:
      - name: left
        width: 1024
        height: 1024
        model: OPENCV                  # COLMAP's model names: PINHOLE or OPENCV
        image: images/left.png
        mask: masks/left.png           # optional head mask (white = head)
        landmarks: landmarks/left.json # optional {name: [x, y]} in pixels
        # K, dist, R, t: optional prior calibration (the calibrate stage writes them)
      - name: heldout
        role: heldout                  # never used by the pipeline; for evaluation
        ...
    calibration:
      object: {dictionary: DICT_5X5_1000, planes: [...], images: {left: calib/object_left.png}}
      board:  {type: charuco, dictionary: ..., squares: [9, 7], square_mm: 30, marker_mm: 22,
               images: {left: [calib/board_left_00.png, ...]}}
    ground_truth: ground_truth         # optional folder (synthetic rigs)

Paths are relative to the rig file's folder.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from workbench.core.camera import Camera
from workbench.core.errors import FieldError
from workbench.errors import InputError, not_a_file
from workbench.io.yamlfile import parse, read_yaml, write_yaml


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class CameraEntry(_Strict):
    """One camera of the rig file."""

    name: str = Field(description="unique camera name")
    width: int = Field(gt=0, description="image width, px")
    height: int = Field(gt=0, description="image height, px")
    model: Literal["PINHOLE", "OPENCV"] = Field("PINHOLE", description="COLMAP camera model name")
    role: Literal["capture", "heldout"] = Field("capture", description="heldout cameras are only used for evaluation")
    image: str | None = Field(None, description="the capture image")
    mask: str | None = Field(None, description="head mask image (white = head)")
    landmarks: str | None = Field(None, description="per-view landmark JSON {name: [x, y]}")
    K: list[list[float]] | None = Field(None, description="prior intrinsics 3x3, px")
    dist: list[float] | None = Field(None, description="prior distortion (k1, k2, p1, p2)")
    R: list[list[float]] | None = Field(None, description="prior rotation world->camera")
    t: list[float] | None = Field(None, description="prior translation world->camera, mm")


class TargetPlane(_Strict):
    """One ChArUco plane of a 3D calibration object, placed in world coordinates."""

    name: str
    squares: tuple[int, int] = Field(description="squares along the board's x and y")
    square_mm: float = Field(gt=0)
    marker_mm: float = Field(gt=0)
    first_id: int = Field(0, ge=0, description="id of the plane's first ArUco marker")
    origin: tuple[float, float, float] = Field(description="world position of the board's corner (0, 0), mm")
    x_axis: tuple[float, float, float] = Field(description="world direction of the board's x axis (unit)")
    y_axis: tuple[float, float, float] = Field(description="world direction of the board's y axis (unit)")


class CalibrationObject(_Strict):
    """A non-coplanar target seen by all cameras at once (DLT calibration)."""

    dictionary: str = "DICT_5X5_1000"
    planes: list[TargetPlane]
    images: dict[str, str] = Field(description="camera name -> image of the object")


class CalibrationBoard(_Strict):
    """A planar board shown to all cameras simultaneously in several poses (Zhang calibration)."""

    type: Literal["charuco", "chessboard"] = "charuco"
    dictionary: str = "DICT_5X5_1000"
    squares: tuple[int, int] = Field(description="squares along x and y (chessboard: inner corners + 1)")
    square_mm: float = Field(gt=0)
    marker_mm: float | None = Field(None, gt=0)
    images: dict[str, list[str]] = Field(description="camera name -> images; index k is simultaneous in all cameras")


class CalibrationCaptures(_Strict):
    object: CalibrationObject | None = None
    board: CalibrationBoard | None = None


class RigFile(_Strict):
    units: Literal["mm"] = "mm"
    cameras: list[CameraEntry] = Field(min_length=1)
    calibration: CalibrationCaptures = CalibrationCaptures()
    ground_truth: str | None = None


@dataclass
class Rig:
    """A loaded rig file: the parsed document plus its folder (for resolving paths)."""

    path: Path
    doc: RigFile

    @property
    def root(self) -> Path:
        return self.path.parent

    def resolve(self, rel: str | None) -> Path | None:
        return None if rel is None else (self.root / rel)

    def entries(self, role: str = "capture") -> list[CameraEntry]:
        return [c for c in self.doc.cameras if c.role == role]

    def entry(self, name: str) -> CameraEntry:
        for c in self.doc.cameras:
            if c.name == name:
                return c
        raise InputError(self.path, "cameras", f"no camera named {name!r}")

    def camera(self, name: str) -> Camera:
        """The prior calibration of one camera; missing or invalid values raise :class:`InputError`."""
        i, e = next((i, c) for i, c in enumerate(self.doc.cameras) if c.name == name)
        if e.K is None or e.R is None or e.t is None:
            raise InputError(self.path, f"cameras[{i}]", f"camera {name!r} has no calibration (K, R, t); add a calibrate stage")
        return camera_from_entry(e.model_dump(), self.path, f"cameras[{i}]")

    def cameras(self, role: str = "capture") -> list[Camera]:
        return [self.camera(e.name) for e in self.entries(role)]


def camera_from_entry(entry: dict, source: str | Path, where: str) -> Camera:
    """:meth:`Camera.from_dict` of one camera entry of ``source``; a bad value raises :class:`InputError`
    naming the file and the field (``source: where.key: what``)."""
    try:
        return Camera.from_dict(entry, where)
    except FieldError as e:
        raise InputError(source, e.field, e.message) from None


def load_rig(path: str | Path) -> Rig:
    """Read and validate ``rig.yaml`` (schema, unique names, referenced files exist)."""
    path = Path(path)
    doc = parse(RigFile, read_yaml(path), path)
    names = [c.name for c in doc.cameras]
    for i, n in enumerate(names):
        if names.index(n) != i:
            raise InputError(path, f"cameras[{i}].name", f"duplicate camera name {n!r}")
    rig = Rig(path, doc)
    for i, c in enumerate(doc.cameras):
        for key in ("image", "mask", "landmarks"):
            rel = getattr(c, key)
            if rel is not None and not rig.resolve(rel).is_file():
                raise InputError(path, f"cameras[{i}].{key}", not_a_file(rig.resolve(rel)))
        if c.K is not None:
            rig.camera(c.name)  # validates the prior calibration
    if doc.calibration.object is not None:
        for i, plane in enumerate(doc.calibration.object.planes):
            _check_plane(plane, path, f"calibration.object.planes[{i}]")
    return rig


def _check_plane(plane: TargetPlane, path: Path, where: str) -> None:
    """A target plane's axes must be finite, unit and orthogonal (else the object's corners are wrong)."""
    x, y, o = (np.asarray(v, dtype=np.float64) for v in (plane.x_axis, plane.y_axis, plane.origin))
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y)) and np.all(np.isfinite(o))):
        raise InputError(path, where, "origin and axes must be finite")
    if abs(np.linalg.norm(x) - 1) > 1e-6 or abs(np.linalg.norm(y) - 1) > 1e-6 or abs(x @ y) > 1e-6:
        raise InputError(path, where, f"x_axis and y_axis must be orthogonal unit vectors, got {x.tolist()}, {y.tolist()}")


def camera_entry(cam: Camera, **paths: str | None) -> dict:
    """Rig-file entry of a calibrated camera, with its file paths (``image=...``, ``mask=...``)."""
    d = cam.to_dict()
    return {k: d[k] for k in ("name", "width", "height", "model")} | {k: v for k, v in paths.items() if v is not None} | {
        k: d[k] for k in ("K", "dist", "R", "t")
    }


def write_rig(path: str | Path, doc: dict) -> None:
    """Write a rig document (a plain dict in the :class:`RigFile` schema), validating it first."""
    parse(RigFile, doc, path)
    write_yaml(path, doc)

