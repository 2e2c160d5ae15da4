"""A whole rig calibration over arrays: initial intrinsics, extrinsics, joint refinement.

``method`` chooses the intrinsics: ``dlt`` — per camera the normalized DLT of the 3D object
(:mod:`workbench.calib.dlt`), RQ into K, [R|t], then that camera's reprojection error refined
alone (the DLT starts from zero distortion); ``zhang``
— ``cv2.calibrateCamera`` on the board views (:mod:`workbench.calib.zhang`).
``extrinsics`` chooses the poses (:mod:`workbench.calib.poses`): ``from_target`` or
``epipolar``. ``refine`` runs the joint bundle adjustment over *all* observations (object and
board views together; :mod:`workbench.calib.refine`), then once more with every view weighted
by its corner noise estimated from the residuals (:mod:`workbench.calib.weights`). Every refinement of OPENCV cameras picks
its distortion terms per camera (k1, k2, p1 p2) by Wald tests on the joint problem unless told
otherwise (:mod:`workbench.calib.distortion`); the DLT's single-view
refinement of ``auto`` estimates k1 only (the joint refinement chooses the rest). :func:`opencv_route` is the reference a
user gets from OpenCV alone (per-camera calibrateCamera + pairwise stereoCalibrate).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from workbench.calib import poses
from workbench.calib.determination import Adjusted, camera_sigmas
from workbench.calib.distortion import adjust_distortion_model
from workbench.calib.dlt import decompose_projection, dlt_projection, zero_skew
from workbench.calib.observations import OBJECT, Observations
from workbench.calib.refine import Freedom, bundle_adjust, project_observations
from workbench.calib.weights import view_sigmas
from workbench.calib.zhang import calibrate_camera, stereo_calibrate
from workbench.core.camera import Camera
from workbench.core.errors import FieldError


@dataclass
class Solution:
    """Calibrated rig: cameras, board poses (world_from_board, (K, 4, 4)), per-camera RMS (px),
    and per camera the standard deviations of its intrinsics and pose (``sigma``:
    :func:`workbench.calib.determination.camera_sigmas`; empty when not computed)."""

    cameras: list[Camera]
    world_from_board: np.ndarray
    rms_px: dict[str, float]
    info: dict = field(default_factory=dict)
    sigma: dict[str, dict[str, float]] = field(default_factory=dict)


def per_camera_rms(cams: list[Camera], world_from_board: np.ndarray, obs: Observations) -> dict[str, float]:
    """{camera name: RMS reprojection error (px)} plus ``"overall"``."""
    r = project_observations(cams, world_from_board, obs) - obs.uv
    e2 = np.sum(r**2, axis=1)
    out = {c.name: float(np.sqrt(e2[obs.cam == i].mean())) for i, c in enumerate(cams) if np.any(obs.cam == i)}
    out["overall"] = float(np.sqrt(e2.mean()))
    return out


def dlt_camera(template: Camera, X: np.ndarray, uv: np.ndarray, field: str = "points", distortion: str = "auto") -> Camera:
    """One camera from its view of the 3D object: normalized DLT, RQ, then its own reprojection
    refinement (degenerate points: :class:`~workbench.core.errors.FieldError` naming ``field``)."""
    K, R, t = decompose_projection(dlt_projection(X, uv, field))
    dist = np.zeros(4) if template.model == "OPENCV" else np.zeros(0)
    c = Camera(template.name, template.width, template.height, zero_skew(K), R, t, dist, template.model)
    one = Observations.of(0, OBJECT, np.arange(len(X)), X, uv)
    # one view of the object cannot separate tangential terms from the principal point (its
    # pp is uncertain by tens of px): under "auto" this start estimates k1 only, the joint refinement decides
    return adjust_distortion_model([c], np.zeros((0, 4, 4)), one, "k1" if distortion == "auto" else distortion)[0].cameras[0]


def calibrate(
    templates: list[Camera], obs: Observations, n_boards: int, method: str = "dlt", extrinsics: str = "from_target", refine: bool = True, distortion: str = "auto",
    reweight: bool = True,
) -> Solution:
    """Calibrate every camera of a rig from its target observations.

    Parameters
    ----------
    templates : one per camera: name, image size, model (K, R, t ignored).
    obs : all observations (frame -1 = the 3D object in world mm, k >= 0 = board pose k).
    n_boards : number of board poses.
    method : ``"dlt"`` (needs object observations in every camera) or ``"zhang"`` (board views).
    extrinsics : ``"from_target"`` or ``"epipolar"``.
    refine : joint bundle adjustment of everything at the end.
    distortion : distortion terms the refinements estimate: ``"auto"`` (chosen per camera by
        Wald tests) or a name of :data:`workbench.calib.distortion.DISTORTION_MODELS`.
    reweight : after the refinement, repeat it once weighting every view by its estimated
        corner noise (:mod:`workbench.calib.weights`); False = unweighted least squares.

    Returns
    -------
    :class:`Solution`.
    """
    info: dict = {}
    if method == "dlt":
        cams = []
        for i, t in enumerate(templates):
            o = obs.view(i, OBJECT)
            cams.append(dlt_camera(t, o.X, o.uv, "calibration.object", distortion))
        cam_from_frame = None
    elif method == "zhang":
        cams, cam_from_frame = [], {}
        for i, t in enumerate(templates):
            c, views, rms = calibrate_camera(t, obs, i)
            cams.append(c)
            cam_from_frame.update({(i, k): T for k, T in views.items()})
            info.setdefault("opencv_rms_px", {})[t.name] = rms
    else:
        raise ValueError(f"unknown method {method!r}")
    anchor = poses.anchor_frame(obs)
    if method == "zhang" or anchor != OBJECT:
        vp = poses.view_poses(cams, obs)
        cams, _ = poses.chain_poses(cams, vp, anchor, n_boards)
    if extrinsics == "epipolar":
        cams = poses.epipolar_rig(cams, obs, cams[0])
    elif extrinsics != "from_target":
        raise ValueError(f"unknown extrinsics {extrinsics!r}")
    boards = poses.board_poses_from_cameras(cams, obs, n_boards)
    info["rms_initial_px"] = per_camera_rms(cams, boards, obs)
    if refine:
        res, info["distortion_model"] = adjust_distortion_model(cams, boards, obs, distortion, reweight=reweight)
        if reweight:
            s = view_sigmas(res.residuals, obs)
            info["view_sigma_px"] = {"min": float(s.min()), "max": float(s.max())}
        cams, boards = res.cameras, res.world_from_board
        adjusted = Adjusted(cams, boards, obs, res.residuals, _per_camera(res.free.distortion_terms, len(cams)), res.weights)
    else:  # no final adjustment: the joint problem linearised at the initial solution, its nonzero distortion terms free
        r = project_observations(cams, boards, obs) - obs.uv
        adjusted = Adjusted(cams, boards, obs, r, [tuple(np.flatnonzero(c.dist).tolist()) for c in cams])
    return Solution(cams, boards, per_camera_rms(cams, boards, obs), info, camera_sigmas(adjusted))


def _per_camera(terms: tuple[int, ...] | list[tuple[int, ...]], n: int) -> list[tuple[int, ...]]:
    """:attr:`Freedom.distortion_terms` as one tuple per camera."""
    return list(terms) if isinstance(terms, list) else [tuple(terms)] * n


def opencv_route(templates: list[Camera], obs: Observations, n_boards: int) -> Solution:
    """What OpenCV alone gives: calibrateCamera per camera, stereoCalibrate of each camera with camera 0.

    The world is placed like ours: camera 0's pose from the object by PnP when there is one,
    else from board pose 0; camera j = stereoCalibrate(0, j) composed with camera 0. Its
    ``rms_px`` is measured with the board poses re-fitted to the frozen cameras (so that it
    scores the cameras, not our initial board poses); OpenCV's own stereo RMS is in
    ``info["stereo_rms_px"]``.
    """
    cams, views, info = [], {}, {"stereo_rms_px": {}}
    for i, t in enumerate(templates):
        c, v, _ = calibrate_camera(t, obs, i)
        cams.append(c)
        views.update({(i, k): T for k, T in v.items()})
    anchor = poses.anchor_frame(obs)
    if anchor == OBJECT:
        o = obs.view(0, OBJECT)
        if len(o) < 6:
            raise FieldError("calibration.object", f"camera {templates[0].name!r} does not see the object")
        T0 = poses.solve_pnp(cams[0], o.X, o.uv)
    else:
        T0 = views[(0, anchor)]
    c0 = cams[0]
    out = [Camera(c0.name, c0.width, c0.height, c0.K, T0[:3, :3], T0[:3, 3], c0.dist, c0.model)]
    for j in range(1, len(cams)):
        R, t, rms = stereo_calibrate(cams[0], cams[j], obs, 0, j)
        info["stereo_rms_px"][f"{cams[0].name}-{cams[j].name}"] = rms
        c = cams[j]
        out.append(Camera(c.name, c.width, c.height, c.K, R @ T0[:3, :3], R @ T0[:3, 3] + t, c.dist, c.model))
    boards = poses.board_poses_from_cameras(out, obs, n_boards)
    # the board poses that fit these cameras best (cameras frozen): the fair RMS of this route
    boards = bundle_adjust(out, boards, obs, Freedom(intrinsics=False, poses=False)).world_from_board
    return Solution(out, boards, per_camera_rms(out, boards, obs), info)
