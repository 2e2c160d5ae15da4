"""Joint refinement vs OpenCV alone over seeded noise draws of the true corners (bench_calibrate.py).

A rig here is its true cameras, board poses and target corners; every draw projects the
object's and the boards' corners into every camera that sees their printed side (>= 12
corners per view, 5 px inside the image) and adds Gaussian noise with one standard deviation
per view drawn uniformly in ``SIGMA_PX`` (per axis): the sample rig's detected views have a
reprojection RMS of 0.045 .. 0.20 px, i.e. 0.03 .. 0.14 px per axis. Errors are measured as
the calibrate stage does (``verify.errors_vs_truth``, in the world of the 3D object, which
both routes use), plus the rig's own geometry after the rigid alignment of the estimated
cameras onto the true ones (``verify.rigid_alignment``), which removes the error of the
rig's placement relative to the object.
"""

from __future__ import annotations

import numpy as np

SIGMA_PX = (0.03, 0.14)
FOCAL_PX, IMAGE_PX, N_POSES = 3600.0, 1024, 12
KEYS = ("focal_err_pct", "pp_err_px", "rot_err_deg", "center_err_mm")


def comparable_rig(seed: int = 0) -> dict:
    """The issue's comparable rig with the project's synth code: 3 cameras at 1 m, f = 3600 px, 12 board poses."""
    from workbench.synth.cameras import rig_cameras
    from workbench.synth.rig import OBJECT_BOARD, PLANAR_BOARD
    from workbench.synth.targets import board_poses, ridge_object

    target = np.zeros(3)
    cams, _ = rig_cameras(3, target, np.random.default_rng([seed, 1]), image_size=IMAGE_PX, focal_fraction=FOCAL_PX / IMAGE_PX)
    planes = ridge_object(target, OBJECT_BOARD)
    poses = board_poses(PLANAR_BOARD, target, cams, N_POSES, np.random.default_rng([seed, 2]))
    return _rig(cams, planes, PLANAR_BOARD.squares, PLANAR_BOARD.square_mm, poses)


def sample_rig(rig) -> dict:
    """The true cameras, targets and board poses of a rig with ground truth (e.g. the sample rig)."""
    from workbench.io.yamlfile import read_yaml
    from workbench.rig.rigfile import load_rig

    gt = rig.resolve(rig.doc.ground_truth)
    cams = list(load_rig(gt / "rig.yaml").cameras("capture"))
    poses = [(np.array(p["R"], float), np.array(p["t"], float)) for p in read_yaml(gt / "board_poses.yaml")["poses"]]
    cal = rig.doc.calibration
    planes = [p.model_dump() for p in cal.object.planes]
    return _rig(cams, planes, cal.board.squares, cal.board.square_mm, poses)


def _rig(cams, planes, squares, square_mm, poses) -> dict:
    from workbench.calib.targets import board_corners

    Xo, No = [], []
    for p in planes:
        B = board_corners(p["squares"], p["square_mm"])
        o, x, y = (np.asarray(p[k], float) for k in ("origin", "x_axis", "y_axis"))
        Xo.append(o + B[:, :1] * x + B[:, 1:2] * y)
        No.append(np.tile(np.cross(y, x), (len(B), 1)))  # the printed side faces y x x
    W = np.stack([np.block([[R, np.asarray(t, float)[:, None]], [np.zeros((1, 3)), np.ones((1, 1))]]) for R, t in poses])
    return {"cams": cams, "Xo": np.vstack(Xo), "No": np.vstack(No), "Xb": board_corners(squares, square_mm), "boards": W}


def draw(rig: dict, rng: np.random.Generator, sigma=SIGMA_PX):
    """Observations of the true corners with per-view Gaussian noise; returns (obs, per-observation sigma)."""
    from workbench.calib.observations import OBJECT, Observations

    parts, sig = [], []
    for ci, c in enumerate(rig["cams"]):
        views = [(OBJECT, rig["Xo"], rig["Xo"], rig["No"])]
        for k, T in enumerate(rig["boards"]):
            Xw = rig["Xb"] @ T[:3, :3].T + T[:3, 3]
            views.append((k, rig["Xb"], Xw, np.tile(-T[:3, 2], (len(Xw), 1))))
        for k, X, Xw, N in views:
            uv, z = c.project(Xw)
            ok = (z > 0) & c.in_image(uv, 5.0) & (np.sum(N * (c.center - Xw), axis=1) > 0)
            if ok.sum() < 12:
                continue
            s = rng.uniform(*sigma)
            parts.append(Observations.of(ci, k, np.flatnonzero(ok), X[ok], uv[ok] + rng.normal(0, s, (ok.sum(), 2))))
            sig.append(np.full(ok.sum(), s))
    return Observations.concat(parts), np.concatenate(sig)


def errors(est, ref) -> dict:
    """{key: max over cameras} in the object's world, plus ``rig_rot_err_deg`` / ``rig_center_err_mm`` after rigid alignment."""
    from workbench.calib import verify

    e = [verify.errors_vs_truth(a, b) for a, b in zip(est, ref)]
    out = {k: max(d[k] for d in e) for k in KEYS}
    al = verify.transform_cameras(est, verify.rigid_alignment(est, ref))
    ea = [verify.errors_vs_truth(a, b) for a, b in zip(al, ref)]
    out["rig_rot_err_deg"] = max(d["rot_err_deg"] for d in ea)
    out["rig_center_err_mm"] = max(d["center_err_mm"] for d in ea)
    return out


def pp_bound(rig: dict, obs, sigma: np.ndarray) -> float:
    """Largest Cramer-Rao standard deviation (px) of a camera's principal point, joint problem, full distortion, known noise."""
    from workbench.calib.refine import CAM_BLOCK, parameter_covariance

    n = len(rig["cams"])
    r = np.column_stack([sigma, sigma])  # s^2 then = sum (w r)^2 / dof: rescaled to 1 below
    x, col, C = parameter_covariance(rig["cams"], rig["boards"], obs, r, [(0, 1, 2, 3)] * n, 1.0 / sigma)
    C *= (2 * len(obs) - int(np.sum(col >= 0))) / (2.0 * len(obs))
    return max(float(np.sqrt(np.trace(C[np.ix_(col[[i * CAM_BLOCK + 2, i * CAM_BLOCK + 3]], col[[i * CAM_BLOCK + 2, i * CAM_BLOCK + 3]])]))) for i in range(n))


def compare(rig: dict, n_draws: int, seed: int = 0) -> dict:
    """{route: {key: (mean, max) over draws of the max over cameras}} for joint (weighted / unweighted) and OpenCV alone."""
    from workbench.calib.solve import calibrate, opencv_route
    from workbench.core.camera import Camera

    cams = rig["cams"]
    tmpl = [Camera(c.name, c.width, c.height, np.eye(3), np.eye(3), np.zeros(3), np.zeros(4) if c.model == "OPENCV" else np.zeros(0), c.model) for c in cams]
    nb = len(rig["boards"])
    per: dict = {"joint": [], "joint, unweighted": [], "OpenCV alone": []}
    bound = []
    for d in range(n_draws):
        obs, sigma = draw(rig, np.random.default_rng([seed, 1000 + d]))
        per["joint"].append(errors(calibrate(tmpl, obs, nb, "zhang", "from_target").cameras, cams))
        per["joint, unweighted"].append(errors(calibrate(tmpl, obs, nb, "zhang", "from_target", reweight=False).cameras, cams))
        per["OpenCV alone"].append(errors(opencv_route(tmpl, obs, nb).cameras, cams))
        bound.append(pp_bound(rig, obs, sigma))
    out = {name: {k: (float(np.mean([e[k] for e in v])), float(np.max([e[k] for e in v]))) for k in v[0]} for name, v in per.items()}
    out["pp_bound_px"] = float(np.mean(bound))
    return out
