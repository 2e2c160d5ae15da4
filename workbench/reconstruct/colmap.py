"""COLMAP models of a triangulation, and pycolmap as an independent check of it.

- :func:`build_reconstruction`: cameras + per-view observations + 3D points -> a
  ``pycolmap.Reconstruction`` (one camera, trivial rig and frame per view; every observed
  landmark is a keypoint; the used observations form each point's track).
- :func:`write_model` / :func:`read_model`: COLMAP's binary and text formats.
- :func:`compare_reconstructions`: largest differences between two models (round-trip check).
- :func:`colmap_triangulate`: pycolmap's own multi-view triangulation of the same observations.
- :func:`colmap_bundle_adjust`: pycolmap/Ceres bundle adjustment of the points with every
  camera (intrinsics, distortion, pose) held constant: squared loss of the reprojection error
  in distorted pixels, the same objective as :func:`workbench.reconstruct.triangulate.refine_points`
  (stopping tolerances tightened to machine precision; the defaults already agree to ~1e-8 mm).

Each of these breaks the agreement by far more than its 1e-4 mm tolerance: refining in
undistorted pixels instead of distorted ones, a robust (Cauchy) loss instead of squared, and
forgetting the +0.5 pixel offset on the keypoints.

Pixel convention: the workbench puts (0, 0) at the centre of the top-left pixel, COLMAP at its
corner, so cx, cy and every keypoint get +0.5 here and nowhere else.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pycolmap

from workbench.rig.camera import Camera

COLMAP_OFFSET = 0.5
"""COLMAP pixel coordinate minus workbench pixel coordinate."""


def to_colmap_camera(cam: Camera, camera_id: int) -> pycolmap.Camera:
    """A workbench camera's intrinsics as a pycolmap camera (PINHOLE or OPENCV)."""
    K = cam.K
    pc = pycolmap.Camera.create_from_model_name(camera_id, cam.model, float(K[0, 0]), cam.width, cam.height)
    pc.params = [K[0, 0], K[1, 1], K[0, 2] + COLMAP_OFFSET, K[1, 2] + COLMAP_OFFSET, *cam.dist]
    return pc


def cam_from_world(cam: Camera) -> pycolmap.Rigid3d:
    """The camera's pose as a pycolmap ``Rigid3d`` (world -> camera)."""
    return pycolmap.Rigid3d(pycolmap.Rotation3d(cam.R), cam.t)


def build_reconstruction(
    cameras: list[Camera],
    obs: np.ndarray,
    used: np.ndarray,
    X: np.ndarray,
    image_names: list[str] | None = None,
) -> tuple[pycolmap.Reconstruction, np.ndarray]:
    """A COLMAP model of a triangulation.

    Parameters
    ----------
    cameras : V cameras; camera and image ids are ``1..V`` in this order.
    obs : (V, N, 2) observed pixels (workbench convention), NaN where not seen.
    used : (V, N) bool, observations that belong to the points' tracks.
    X : (N, 3) points, mm; points with fewer than 2 used views (or non-finite) are left out.
    image_names : V image file names (default ``<camera name>.png``).

    Returns
    -------
    rec : the reconstruction.
    point_ids : (N,) int64 point3D id of each point (-1 where left out).
    """
    V, N, _ = obs.shape
    names = image_names or [f"{c.name}.png" for c in cameras]
    observed = np.all(np.isfinite(obs), axis=2)
    rec = pycolmap.Reconstruction()
    kp_index = np.full((V, N), -1, dtype=np.int64)
    for v, cam in enumerate(cameras):
        rec.add_camera_with_trivial_rig(to_colmap_camera(cam, v + 1))
        cols = np.flatnonzero(observed[v])
        kp_index[v, cols] = np.arange(cols.size)
        img = pycolmap.Image(name=names[v], keypoints=obs[v, cols] + COLMAP_OFFSET, camera_id=v + 1, image_id=v + 1)
        rec.add_image_with_trivial_frame(img, cam_from_world(cam))
    point_ids = np.full(N, -1, dtype=np.int64)
    keep = (used & observed).sum(axis=0) >= 2
    keep &= np.all(np.isfinite(X), axis=1)
    for n in np.flatnonzero(keep):
        track = pycolmap.Track()
        for v in np.flatnonzero(used[:, n] & observed[:, n]):
            track.add_element(int(v + 1), int(kp_index[v, n]))
        point_ids[n] = rec.add_point3D(np.asarray(X[n], dtype=np.float64), track, np.array([255, 64, 0], np.uint8))
    return rec, point_ids


def points_of(rec: pycolmap.Reconstruction, point_ids: np.ndarray) -> np.ndarray:
    """(N, 3) coordinates of the given point3D ids (NaN for id -1)."""
    out = np.full((len(point_ids), 3), np.nan)
    for n, pid in enumerate(point_ids):
        if pid >= 0:
            out[n] = rec.point3D(int(pid)).xyz
    return out


def write_model(rec: pycolmap.Reconstruction, binary_dir: str | Path | None, text_dir: str | Path | None) -> None:
    """Write COLMAP binary (``cameras.bin`` ...) and/or text (``cameras.txt`` ...) files."""
    for d, writer in ((binary_dir, rec.write_binary), (text_dir, rec.write_text)):
        if d is not None:
            Path(d).mkdir(parents=True, exist_ok=True)
            writer(str(d))


def read_model(folder: str | Path) -> pycolmap.Reconstruction:
    """Read a COLMAP model folder (binary or text)."""
    return pycolmap.Reconstruction(str(folder))


def compare_reconstructions(a: pycolmap.Reconstruction, b: pycolmap.Reconstruction) -> dict[str, float]:
    """Largest differences between two models with the same ids.

    Returns
    -------
    dict with ``camera_params``, ``pose`` (rotation matrix and translation entries),
    ``keypoints_px``, ``points_mm`` and ``tracks`` (number of points whose track differs);
    a structural mismatch (ids, models, sizes) is reported as ``inf``.
    """
    inf = float("inf")
    d = {"camera_params": 0.0, "pose": 0.0, "keypoints_px": 0.0, "points_mm": 0.0, "tracks": 0.0}
    if set(a.cameras) != set(b.cameras) or set(a.images) != set(b.images) or set(a.point3D_ids()) != set(b.point3D_ids()):
        return {k: inf for k in d}
    for i, ca in a.cameras.items():
        cb = b.cameras[i]
        if ca.model != cb.model or (ca.width, ca.height) != (cb.width, cb.height):
            d["camera_params"] = inf
        else:
            d["camera_params"] = max(d["camera_params"], float(np.abs(np.asarray(ca.params) - cb.params).max()))
    for i, ia in a.images.items():
        ib = b.images[i]
        pa, pb = ia.cam_from_world(), ib.cam_from_world()
        dp = max(np.abs(pa.rotation.matrix() - pb.rotation.matrix()).max(), np.abs(pa.translation - pb.translation).max())
        d["pose"] = max(d["pose"], float(dp))
        ka = np.array([p.xy for p in ia.points2D]).reshape(-1, 2)
        kb = np.array([p.xy for p in ib.points2D]).reshape(-1, 2)
        if ka.shape != kb.shape or ia.name != ib.name or ia.camera_id != ib.camera_id:
            d["keypoints_px"] = inf
        elif ka.size:
            d["keypoints_px"] = max(d["keypoints_px"], float(np.abs(ka - kb).max()))
    for pid in a.point3D_ids():
        pa, pb = a.point3D(pid), b.point3D(pid)
        d["points_mm"] = max(d["points_mm"], float(np.abs(pa.xyz - pb.xyz).max()))
        ta = sorted((e.image_id, e.point2D_idx) for e in pa.track.elements)
        tb = sorted((e.image_id, e.point2D_idx) for e in pb.track.elements)
        d["tracks"] += float(ta != tb)
    return d


def colmap_triangulate(cameras: list[Camera], obs: np.ndarray, used: np.ndarray, seed: int = 0) -> np.ndarray:
    """pycolmap's multi-view triangulation (``estimate_triangulation``) of every point.

    All used observations are kept as inliers (the RANSAC threshold is a wide 20 degrees):
    this triangulates exactly the observations our solver used.

    Returns
    -------
    (N, 3) points, mm (NaN where fewer than 2 used views or pycolmap fails).
    """
    opts = pycolmap.EstimateTriangulationOptions()
    opts.ransac.random_seed = seed
    opts.ransac.max_error = np.radians(20.0)
    pcs = [to_colmap_camera(c, v + 1) for v, c in enumerate(cameras)]
    poses = [cam_from_world(c) for c in cameras]
    out = np.full((obs.shape[1], 3), np.nan)
    for n in range(obs.shape[1]):
        views = np.flatnonzero(used[:, n])
        if views.size < 2:
            continue
        r = pycolmap.estimate_triangulation(
            obs[views, n] + COLMAP_OFFSET, [poses[v] for v in views], [pcs[v] for v in views], opts
        )
        if r is not None:
            out[n] = r["xyz"]
    return out


def colmap_bundle_adjust(rec: pycolmap.Reconstruction, max_iterations: int = 200) -> pycolmap.Reconstruction:
    """Refine the points of ``rec`` in place with pycolmap BA, every camera held constant.

    Squared (``TRIVIAL``) loss, tolerances at machine precision. Returns ``rec``.
    """
    cfg = pycolmap.BundleAdjustmentConfig()
    for i in rec.images:
        cfg.add_image(i)
    for i in rec.cameras:
        cfg.set_constant_cam_intrinsics(i)
    for f in rec.frames:
        cfg.set_constant_rig_from_world_pose(f)
    opts = pycolmap.BundleAdjustmentOptions(
        refine_focal_length=False,
        refine_principal_point=False,
        refine_extra_params=False,
        refine_rig_from_world=False,
        refine_sensor_from_rig=False,
        print_summary=False,
    )
    opts.ceres.loss_function_type = pycolmap.LossFunctionType.TRIVIAL
    so = opts.ceres.solver_options
    so.function_tolerance = 0.0
    so.gradient_tolerance = 1e-14
    so.parameter_tolerance = 1e-14
    so.max_num_iterations = max_iterations
    so.num_threads = 1
    pycolmap.create_default_bundle_adjuster(opts, cfg, rec).solve()
    return rec
