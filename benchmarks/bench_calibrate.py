"""Calibration accuracy and speed: every method vs the OpenCV-alone route, on the same detections.

Rig: ``sample_rigs/synthetic_3cam`` when present, else a toy-head rig rendered into a temporary
folder by :func:`workbench.synth.rig.synthesize_rig` (640 px, 12 board poses). Also: the OpenCV
stereo sample photos (real photographs), our joint stereo RMS beside ``cv2.stereoCalibrate``'s. Run alone: ``python -m benchmarks.bench_calibrate [RIG_YAML]``.

Note on the sample rig (f ~ 2900 px on 1024 px images, ~20 degrees of field): the principal
point, the rotation and tangential distortion are nearly interchangeable there (see
workbench.calib.refine); with the true corners every route recovers the true cameras to 1e-12,
so the errors are the corner noise propagated (Cramer-Rao bound of the principal point, full
model, 0.08 px corners: 2 px with 24 poses of a 10 x 7 board, 0.8 px with the 18 x 13 board).
The row "corner detection RMS" measures the detected corners against the true projections.

Noise draws (benchmarks/_calib_draws.py): the issue's comparable rig (3 cameras at 1 m,
f = 3600 px, 12 board poses; built with workbench.synth, nothing written) and the sample rig's
true cameras, N seeded draws of per-view Gaussian noise on the true corners, joint refinement
(ours) vs OpenCV alone (peer): mean and max over the draws of the max over cameras, in the
object's world and, "rig", after the rigid alignment onto the true cameras; and the
Cramer-Rao standard deviation of the principal point (joint problem, full distortion model),
the information limit of any route on those observations.
"""

from __future__ import annotations

import logging
import os
import sys
import tempfile
import time
import types
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

SAMPLE = ROOT / "sample_rigs" / "synthetic_3cam" / "rig.yaml"
ASSETS = Path(os.environ.get("WORKBENCH_ASSETS", ROOT.parent / "shared" / "assets"))
STEREO = ASSETS / "opencv_stereo"
KEYS = (("focal_err_pct", "%", "<= 0.2"), ("pp_err_px", "px", "<= 1 (aim 0.5)"), ("rot_err_deg", "deg", "<= 0.05"), ("center_err_mm", "mm", "<= 0.5 (aim 0.2)"))
ROUTES = (("dlt", "from_target"), ("dlt", "epipolar"), ("zhang", "from_target"), ("zhang", "epipolar"))


def _rig_path(tmp: Path) -> tuple[Path, str]:
    if len(sys.argv) > 1 and __name__ == "__main__":
        return Path(sys.argv[1]), Path(sys.argv[1]).parent.name
    if SAMPLE.is_file():
        return SAMPLE, "sample_rigs/synthetic_3cam"
    from workbench.synth.rig import SynthOptions, synthesize_rig
    from workbench.synth.subject import toy_subject

    synthesize_rig(tmp / "rig", toy_subject(), SynthOptions(image_size=640, board_poses=12))
    return tmp / "rig" / "rig.yaml", "synthetic toy rig (640 px, 12 board poses)"


def _truth_errors(rig, cams) -> dict:
    from workbench.stages.calibrate import truth_metrics

    return truth_metrics(rig, cams, world_is_object=rig.doc.calibration.object is not None)


def _detection_rms(rig, templates, obs) -> float | None:
    """RMS (px) of the detected corners against their true projections (rigs with board_poses.yaml)."""
    import numpy as np

    from workbench.io.yamlfile import read_yaml
    from workbench.rig.rigfile import load_rig

    gt = rig.resolve(rig.doc.ground_truth) if rig.doc.ground_truth else None
    if gt is None or not (gt / "board_poses.yaml").is_file():
        return None
    cams = {c.name: c for c in load_rig(gt / "rig.yaml").cameras("capture")}
    poses = read_yaml(gt / "board_poses.yaml")["poses"]
    Xw = obs.X.copy()
    b = obs.frame >= 0
    R = np.array([p["R"] for p in poses], dtype=np.float64)
    t = np.array([p["t"] for p in poses], dtype=np.float64)
    Xw[b] = np.einsum("nij,nj->ni", R[obs.frame[b]], obs.X[b]) + t[obs.frame[b]]
    e2 = np.zeros(len(obs))
    for i, tpl in enumerate(templates):
        s = obs.cam == i
        e2[s] = np.sum((cams[tpl.name].project(Xw[s])[0] - obs.uv[s]) ** 2, axis=1)
    return float(np.sqrt(e2.mean()))


def rig_rows() -> list[dict]:
    from workbench.calib.solve import calibrate, opencv_route
    from workbench.rig.rigfile import load_rig
    from workbench.stages import calibrate as stage

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        path, label = _rig_path(Path(tmp))
        rig = load_rig(path)
        templates = [stage._template(e) for e in rig.entries("capture")]
        cfg = stage.Config(method="dlt")
        obs, _, n_boards = stage.detect_all(rig, templates, cfg, logging.getLogger("bench"))
        peer = opencv_route(templates, obs, n_boards)
        peer_err = _truth_errors(rig, peer.cameras)
        det = _detection_rms(rig, templates, obs)
        if det is not None:
            rows.append({"figure": f"{label}: corner detection RMS vs true projections", "unit": "px", "ours": det, "peer": None, "peer_name": None, "target": None})
        for method, extr in ROUTES:
            for refine in (True, False):
                sol = calibrate(templates, obs, n_boards, method, extr, refine)
                err = _truth_errors(rig, sol.cameras)
                tag = f"{label}: {method}+{extr}{'' if refine else ' (no BA)'}"
                for key, unit, target in KEYS:
                    rows.append({"figure": f"{tag} max {key}", "unit": unit, "ours": err[key]["max"], "peer": peer_err[key]["max"],
                                 "peer_name": "OpenCV calibrateCamera + stereoCalibrate", "target": target if refine else None})
                rows.append({"figure": f"{tag} RMS reprojection", "unit": "px", "ours": sol.rms_px["overall"], "peer": peer.rms_px["overall"],
                             "peer_name": "OpenCV calibrateCamera + stereoCalibrate", "target": "<= 0.3" if refine else None})
        for method in ("dlt", "zhang"):
            out = Path(tmp) / f"run_{method}" / "calibrate"
            out.mkdir(parents=True)
            ctx = types.SimpleNamespace(out=out, rig=rig, log=logging.getLogger("bench"), progress=lambda it, total=None, description="": it)
            t0, c0 = time.perf_counter(), time.process_time()
            stage.run(ctx, stage.Config(method=method))
            rows.append({"figure": f"{label}: calibrate stage wall time ({method})", "unit": "s", "ours": time.perf_counter() - t0,
                         "peer": None, "peer_name": None, "target": "<= 5"})
            # CPU time of all threads: an upper bound of the wall time on 2 idle cores (wall time on a shared machine is not)
            rows.append({"figure": f"{label}: calibrate stage CPU time, all threads ({method})", "unit": "s", "ours": time.process_time() - c0,
                         "peer": None, "peer_name": None, "target": "<= 5"})
    return rows


def stereo_rows() -> list[dict]:
    if not (STEREO / "left01.jpg").is_file():
        return []
    from workbench.calib.solve import calibrate, opencv_route
    from workbench.calib.stereo_photos import load_observations

    tmpl, obs, n = load_observations(STEREO)
    cv = opencv_route(tmpl, obs, n)
    cv_rms = cv.info["stereo_rms_px"]["left-right"]
    rows = []
    for extr, refine, name in (("from_target", True, "joint BA"), ("epipolar", True, "8-point + BA"), ("epipolar", False, "8-point, no BA")):
        sol = calibrate(tmpl, obs, n, "zhang", extr, refine)
        rows.append({"figure": f"OpenCV stereo photos: stereo RMS, {name}", "unit": "px", "ours": sol.rms_px["overall"], "peer": cv_rms,
                     "peer_name": "cv2.stereoCalibrate (FIX_INTRINSIC)", "target": "within 2 % of peer" if refine and extr == "from_target" else None})
        c0, c1 = sol.cameras
        base = abs((c1.t - c1.R @ c0.R.T @ c0.t)[0])
        rows.append({"figure": f"OpenCV stereo photos: baseline |tx|, {name}", "unit": "squares", "ours": float(base), "peer": 3.338,
                     "peer_name": "stereoCalibrate USE_INTRINSIC_GUESS (SOURCE.md)", "target": None})
    return rows


N_DRAWS = {"comparable": 8, "sample": 4}
DRAW_KEYS = (("pp_err_px", "px", "<= 0.5"), ("center_err_mm", "mm", "<= 0.2"), ("rot_err_deg", "deg", None), ("focal_err_pct", "%", None),
             ("rig_center_err_mm", "mm", None), ("rig_rot_err_deg", "deg", None))


def draw_rows() -> list[dict]:
    """Joint vs OpenCV alone over seeded noise draws (module notes)."""
    from benchmarks import _calib_draws as cd

    from workbench.rig.rigfile import load_rig

    rigs = [(f"comparable rig (3 cams, 1 m, f {cd.FOCAL_PX:.0f} px, {cd.N_POSES} poses), {N_DRAWS['comparable']} noise draws", cd.comparable_rig(), N_DRAWS["comparable"])]
    if SAMPLE.is_file():
        rigs.append((f"sample rig true corners, {N_DRAWS['sample']} noise draws", cd.sample_rig(load_rig(SAMPLE)), N_DRAWS["sample"]))
    rows = []
    for label, rig, n in rigs:
        res = cd.compare(rig, n)
        for key, unit, target in DRAW_KEYS:
            for j, stat in enumerate(("mean", "max")):
                for route in ("joint", "joint, unweighted"):
                    rows.append({"figure": f"{label}: {stat} {key}, {route}", "unit": unit, "ours": res[route][key][j], "peer": res["OpenCV alone"][key][j],
                                 "peer_name": "OpenCV calibrateCamera + stereoCalibrate", "target": target if route == "joint" else None})
        rows.append({"figure": f"{label}: Cramer-Rao sd of the principal point (max camera)", "unit": "px", "ours": res["pp_bound_px"], "peer": None, "peer_name": None, "target": None})
    return rows


def run() -> list[dict]:
    return rig_rows() + draw_rows() + stereo_rows()


def _fmt(v) -> str:
    return "" if v is None else f"{v:.4g}"


if __name__ == "__main__":
    rows = run()
    w = max(len(r["figure"]) for r in rows)
    print(f"{'figure':<{w}}  {'unit':<7} {'ours':>9} {'peer':>9}  target")
    for r in rows:
        print(f"{r['figure']:<{w}}  {r['unit']:<7} {_fmt(r['ours']):>9} {_fmt(r['peer']):>9}  {r['target'] or ''}")
