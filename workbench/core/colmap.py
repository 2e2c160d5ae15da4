"""The one conversion of workbench cameras and observations into COLMAP (pycolmap) models.

Pixel convention: the workbench (like OpenCV) puts (0, 0) at the centre of the top-left pixel,
COLMAP at its corner, so COLMAP pixel = workbench pixel + 0.5.  The offset is applied in this
module and nowhere else: to the principal point (:func:`colmap_camera`) and to every keypoint or
observation handed to COLMAP (:func:`to_colmap_pixels`).

Camera models map one to one: ``PINHOLE`` params ``(fx, fy, cx, cy)``, ``OPENCV`` params
``(fx, fy, cx, cy, k1, k2, p1, p2)``; the pose is COLMAP's ``cam_from_world``, the same
``X_cam = R X_world + t`` as :class:`~workbench.core.camera.Camera`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np
import pycolmap

from workbench.core.camera import Camera

COLMAP_OFFSET = 0.5
"""COLMAP pixel coordinate minus workbench pixel coordinate (px)."""


def to_colmap_pixels(uv: np.ndarray) -> np.ndarray:
    """(N, 2) workbench pixel coordinates -> (N, 2) COLMAP pixel coordinates (+0.5)."""
    return np.asarray(uv, dtype=np.float64) + COLMAP_OFFSET


def colmap_camera(cam: Camera, camera_id: int) -> pycolmap.Camera:
    """The pycolmap camera (``PINHOLE`` or ``OPENCV``) of a workbench camera, principal point + 0.5."""
    K = cam.K
    c = pycolmap.Camera.create_from_model_name(camera_id, cam.model, float(K[0, 0]), cam.width, cam.height)
    c.params = np.concatenate([[K[0, 0], K[1, 1], K[0, 2] + COLMAP_OFFSET, K[1, 2] + COLMAP_OFFSET], cam.dist])
    return c


def colmap_pose(cam: Camera) -> pycolmap.Rigid3d:
    """The camera's pose as a pycolmap ``Rigid3d`` (``cam_from_world``)."""
    return pycolmap.Rigid3d(pycolmap.Rotation3d(cam.R), cam.t)


@dataclass(frozen=True)
class ImageKeypoints:
    """The keypoints of one image of a COLMAP model.

    Attributes
    ----------
    camera : int
        Index of the image's camera in the model's camera list.
    name : str
        Image file name.
    uv : (k, 2) float64
        Keypoints in workbench pixels (the +0.5 is added when the model is built).
    point : (k,) int
        Index of each keypoint's 3D point (row of the model's points), -1 for a keypoint in no track.
    """

    camera: int
    name: str
    uv: np.ndarray
    point: np.ndarray


def colmap_model(
    cameras: Sequence[Camera],
    images: Sequence[ImageKeypoints],
    X: np.ndarray,
    min_track: int = 1,
    color: tuple[int, int, int] = (0, 0, 0),
) -> tuple[pycolmap.Reconstruction, np.ndarray]:
    """A pycolmap Reconstruction of cameras, images with keypoints, and 3D points.

    Camera ``i`` gets camera id ``i + 1`` (trivial rig), image ``j`` image id ``j + 1`` (trivial
    frame, the pose of its camera). A point's track lists its keypoints in image order; points
    that are not finite or have fewer than ``min_track`` keypoints are left out.

    Parameters
    ----------
    cameras : the model's cameras.
    images : the images, in id order.
    X : (M, 3) points, mm.
    min_track : smallest track length of a point in the model.
    color : RGB colour of every point.

    Returns
    -------
    rec : the reconstruction.
    point_ids : (M,) int64 point3D id of each point (-1 where left out).
    """
    rec = pycolmap.Reconstruction()
    for i, cam in enumerate(cameras):
        rec.add_camera_with_trivial_rig(colmap_camera(cam, i + 1))
    X = np.asarray(X, dtype=np.float64)
    tracks: list[list[tuple[int, int]]] = [[] for _ in range(len(X))]
    for j, im in enumerate(images):
        img = pycolmap.Image(name=im.name, keypoints=to_colmap_pixels(im.uv), camera_id=im.camera + 1, image_id=j + 1)
        rec.add_image_with_trivial_frame(img, colmap_pose(cameras[im.camera]))
        for p2d, m in enumerate(np.asarray(im.point)):
            if m >= 0:
                tracks[m].append((j + 1, p2d))
    point_ids = np.full(len(X), -1, dtype=np.int64)
    rgb = np.asarray(color, dtype=np.uint8)
    for m, elements in enumerate(tracks):
        if len(elements) < min_track or not np.all(np.isfinite(X[m])):
            continue
        track = pycolmap.Track()
        for image_id, p2d in elements:
            track.add_element(int(image_id), int(p2d))
        point_ids[m] = rec.add_point3D(X[m], track, rgb)
    return rec, point_ids


def write_model(rec: pycolmap.Reconstruction, binary_dir: str | Path | None, text_dir: str | Path | None) -> None:
    """Write COLMAP binary (``cameras.bin`` ...) and/or text (``cameras.txt`` ...) files; None skips one."""
    for d, writer in ((binary_dir, rec.write_binary), (text_dir, rec.write_text)):
        if d is not None:
            Path(d).mkdir(parents=True, exist_ok=True)
            writer(str(d))


def read_model(folder: str | Path) -> pycolmap.Reconstruction:
    """Read a COLMAP model folder (binary or text)."""
    return pycolmap.Reconstruction(str(folder))
