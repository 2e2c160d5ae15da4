"""The annotation page's multi-view geometry: epipolar curves and live re-triangulation errors.

Both go through the workbench's camera model (:class:`~workbench.core.camera.Camera`, distortion
included) and triangulation (:func:`workbench.reconstruct.triangulate.triangulate`), so what the
page shows is what the triangulate stage will compute from the same marks.
"""

from __future__ import annotations

import numpy as np

from workbench.core.camera import Camera
from workbench.core.errors import FieldError
from workbench.reconstruct.triangulate import triangulate

EPIPOLAR_SAMPLES = 256
"""Vertices of an epipolar curve inside the image."""
IMAGE_MARGIN = 0.05
"""The curve runs this fraction of the image size past each edge (so it visibly leaves the frame)."""


def epipolar_curve(src: Camera, uv: np.ndarray, dst: Camera, samples: int = EPIPOLAR_SAMPLES) -> np.ndarray:
    """The image in ``dst`` of the viewing ray through pixel ``uv`` of ``src``: the epipolar line,
    bent by ``dst``'s lens distortion (exact at its vertices, no straight-line simplification).

    Parameters
    ----------
    src, dst : the two cameras.
    uv : (2,) observed (distorted) pixel in ``src``.
    samples : vertices of the returned polyline.

    Returns
    -------
    (k, 2) float64 pixels in ``dst``, ordered from near to far along the ray; empty (0, 2) when
    no part of the ray in front of ``dst`` lies in its image (with the margin).

    The ray ``C + s d`` is sampled uniformly in inverse depth ``1/s`` (uniform steps along a
    pinhole image's line), first coarsely to find the stretch that projects into the image, then
    densely over that stretch.
    """
    C = src.center
    d = src.rays(np.asarray(uv, dtype=np.float64).reshape(1, 2))[0]
    coarse = np.linspace(1.0 / 1e7, 1.0, 4096)  # inverse depth, 1/mm: from 10 km to 1 mm in front of src
    k = np.flatnonzero(_ray_in_frame(C, d, dst, coarse)[1])
    if not k.size:
        return np.zeros((0, 2))
    fine = np.linspace(coarse[max(k[0] - 1, 0)], coarse[min(k[-1] + 1, len(coarse) - 1)], samples)
    px, inside = _ray_in_frame(C, d, dst, fine)
    return px[inside][::-1]


def _ray_in_frame(C: np.ndarray, d: np.ndarray, dst: Camera, inverse_depth: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(n, 2) px in ``dst`` of the ray points ``C + d / w`` and (n,) bool: in front of ``dst`` and in its frame."""
    px, z = dst.project(C + d * (1.0 / inverse_depth)[:, None])
    return px, (z > 0) & _in_frame(dst, px)


def _in_frame(cam: Camera, px: np.ndarray) -> np.ndarray:
    mx, my = IMAGE_MARGIN * cam.width, IMAGE_MARGIN * cam.height
    with np.errstate(invalid="ignore"):
        return (px[:, 0] >= -mx) & (px[:, 0] <= cam.width + mx) & (px[:, 1] >= -my) & (px[:, 1] <= cam.height + my)


def projected_points(camera: Camera, names: list[str], X: np.ndarray) -> dict[str, np.ndarray]:
    """name -> (2,) px of the 3D points ``X`` (N, 3) mm projected by ``camera`` (distortion applied),
    for the finite points in front of the camera whose projection lies inside the image."""
    X = np.asarray(X, dtype=np.float64).reshape(-1, 3)
    ok = np.all(np.isfinite(X), axis=1)
    uv, z = camera.project(np.where(ok[:, None], X, 0.0))
    keep = ok & (z > 0) & camera.in_image(uv)
    return {n: uv[i] for i, n in enumerate(names) if keep[i]}


def reprojection_errors(cameras: list[Camera], obs: np.ndarray, names: list[str]) -> tuple[np.ndarray, str | None]:
    """Triangulate the marks of every point seen twice or more and measure each mark's error.

    Parameters
    ----------
    cameras : V cameras.
    obs : (V, N, 2) marked pixels, NaN where a view has no mark.
    names : (N,) point names (for the message of a point behind a camera).

    Returns
    -------
    errors : (V, N) px, ``|project(X) - mark|`` for every mark of a triangulated point, NaN elsewhere
        (fewer than two marks, or a point that lands behind a camera).
    message : None, or which points were left out because their marks' rays meet behind a camera
        (each such point is dropped and the others triangulated again).

    The triangulation is the triangulate stage's (DLT, then refinement of the distorted-pixel
    error) without outlier removal: every mark counts, so a wrong one shows as a large error.
    """
    obs = np.asarray(obs, dtype=np.float64)
    V, N, _ = obs.shape
    errors = np.full((V, N), np.nan)
    obs, behind = obs.copy(), []
    while N:
        try:
            tri = triangulate(cameras, obs, pixel_sigma=1.0, outlier_px=None, names=list(names),
                              sources=[c.name for c in cameras])
        except FieldError as e:  # a point behind a camera: leave it out, triangulate the others
            if e.field not in names or e.field in behind:
                return errors, f"{e.where}: {e.field}: {e.message}" if e.where else f"{e.field}: {e.message}"
            behind.append(e.field)
            obs[:, list(names).index(e.field)] = np.nan
            continue
        errors[:, tri.valid] = tri.residual_norms[:, tri.valid]
        break
    return errors, (f"not triangulated, the marks' rays meet behind a camera: {', '.join(behind)}" if behind else None)
