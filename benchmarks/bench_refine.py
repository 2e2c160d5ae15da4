"""Benchmark: the dense refinement against OpenCV's StereoSGBM on the same views, same region, same truth.

The shipped sample rig with its TRUE cameras (so both methods see the same calibration) and
its three capture images. Ours: landmarks -> triangulate -> fit -> :func:`workbench.refine.card.refine_model`
with the refine stage's defaults; the figure is the point-to-surface distance of the refined
inner-face vertices to the true surface. Peer, the dense stereo a user would try first: for
the camera pairs (center, right) and (center, left), ``cv2.stereoRectify`` + remap, semi-global
block matching (``cv2.StereoSGBM``, 5x5 blocks, 3-way, the disparity range of the fitted head's depths,
uniqueness 10, speckle filter), ``reprojectImageTo3D``, kept inside the rectified head mask, both pairs
fused; its figure is the distance of its points to the true surface over the same region: the
points whose nearest fitted vertex is an inner-face vertex and that lie within 20 mm of the fitted
surface (a gross match elsewhere in the head is not counted against it). Times: the refinement
alone (views built) against the SGBM matching and triangulation of both pairs. Target (issue 19):
ours at most half of SGBM's median error.

    python -m benchmarks.bench_refine
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import cv2
import numpy as np
from scipy.spatial import cKDTree

ROOT = Path(__file__).resolve().parents[1]
PAIRS = (("center", "right"), ("center", "left"))


def _sample_fit(tmp: Path):
    from workbench.io.yamlfile import read_yaml, write_yaml
    from workbench.rig.rigfile import load_rig
    from workbench.stages import context, fit, landmarks, triangulate

    sample = ROOT / "sample_rigs" / "synthetic_3cam"
    doc = read_yaml(sample / "rig.yaml")
    truth = {c["name"]: c for c in read_yaml(sample / "ground_truth" / "rig.yaml")["cameras"]}
    for c in doc["cameras"]:
        for key in ("image", "mask", "landmarks"):
            if c.get(key):
                c[key] = str(sample / c[key])
        c.update({k: truth[c["name"]][k] for k in ("K", "dist", "R", "t", "model")})
    doc["ground_truth"] = str(sample / "ground_truth")
    doc.pop("calibration", None)
    write_yaml(tmp / "rig.yaml", doc)
    rig = load_rig(tmp / "rig.yaml")
    from workbench.generic.model import default_card_path

    def ctx(name, inputs):
        (tmp / name).mkdir()
        return context(out=tmp / name, inputs={k: tmp / k for k in inputs}, rig=rig, generic_card=default_card_path(), pipeline=None)

    landmarks.run(ctx("landmarks", []), landmarks.Config())
    triangulate.run(ctx("triangulate", ["landmarks"]), triangulate.Config(colmap_check=False, overlays=False))
    fit.run(ctx("fit", ["triangulate"]), fit.Config(heatmap_png=False))
    return rig, fit.load(tmp / "fit")


def sgbm_points(cam1, cam2, img1, img2, mask1, mask2, head: np.ndarray) -> np.ndarray:
    """(N, 3) world points of OpenCV's rectified semi-global matching of one camera pair, mm
    (the pair is ordered so that the first camera is the left one after rectification). The
    disparity range covers the depths of ``head`` (N, 3) world points (the fitted mesh) +-30 mm;
    the rectification keeps each camera's principal point (no zero-disparity shift), so the
    head's disparities stay within the image at this rig's 3200 px focal length and 0.5 m baseline."""
    size = (cam1.width, cam1.height)
    R = cam2.R @ cam1.R.T
    T = (cam2.t - R @ cam1.t).reshape(3, 1)
    d1, d2 = (np.asarray(c.dist, dtype=np.float64).reshape(1, -1) for c in (cam1, cam2))
    R1, R2, P1, P2, Q, _, _ = cv2.stereoRectify(cam1.K, d1, cam2.K, d2, size, R, T, flags=0, alpha=0)
    if P2[0, 3] > 0:  # the second camera is on the left: match the other way round
        return sgbm_points(cam2, cam1, img2, img1, mask2, mask1, head)
    maps = [cv2.initUndistortRectifyMap(c.K, d, Rr, P, size, cv2.CV_32FC1) for c, d, Rr, P in ((cam1, d1, R1, P1), (cam2, d2, R2, P2))]
    g1, g2 = (cv2.remap(cv2.cvtColor(im, cv2.COLOR_RGB2GRAY), *m, cv2.INTER_LINEAR) for im, m in zip((img1, img2), maps))
    m1 = cv2.remap(mask1.astype(np.uint8), *maps[0], cv2.INTER_NEAREST) > 0
    f, baseline = P1[0, 0], -P2[0, 3] / P2[0, 0]
    shift = P1[0, 2] - P2[0, 2]  # principal points after rectification: x1 - x2 = f B / Z + shift
    z = (cam1.to_camera(head) @ R1.T)[:, 2]
    lo = int(np.floor(f * baseline / (z.max() + 30.0) + shift))
    n = int(np.ceil((f * baseline / (z.min() - 30.0) + shift - lo) / 16.0)) * 16
    sgbm = cv2.StereoSGBM_create(minDisparity=lo, numDisparities=n, blockSize=5, P1=8 * 25, P2=32 * 25,
                                 uniquenessRatio=10, speckleWindowSize=100, speckleRange=2, mode=cv2.STEREO_SGBM_MODE_SGBM_3WAY)
    disp = sgbm.compute(g1, g2).astype(np.float32) / 16.0
    X = cv2.reprojectImageTo3D(disp, Q)
    ok = m1 & (disp >= lo) & np.all(np.isfinite(X), axis=2)
    Xc1 = X[ok].astype(np.float64) @ R1  # rectified -> camera 1 (R1 rotates camera 1 into the rectified frame)
    return (Xc1 - cam1.t) @ cam1.R  # camera 1 -> world


def run() -> list[dict]:
    from workbench.core.rayscene import RayScene
    from workbench.generic.skin import inner_face
    from workbench.generic.model import default_card_path, load_model
    from workbench.io.images import read_image, read_mask
    from workbench.io.mesh import read_mesh
    from workbench.refine.card import refine_model
    from workbench.refine.views import make_views
    from workbench.stages.refine import Config

    with tempfile.TemporaryDirectory() as tmp:
        rig, fitted = _sample_fit(Path(tmp))
    cams = rig.cameras("capture")
    images = {c.name: read_image(rig.resolve(rig.entry(c.name).image)) for c in cams}
    masks = {c.name: read_mask(rig.resolve(rig.entry(c.name).mask)) for c in cams}
    cfg = Config()
    views = make_views(cams, [images[c.name] for c in cams], [masks[c.name] for c in cams], cfg.levels)
    t = time.perf_counter()
    refined, _ = refine_model(fitted, views, cfg.options)
    ours_s = time.perf_counter() - t

    truth = RayScene(*read_mesh(rig.resolve(rig.doc.ground_truth) / "subject.ply"))
    inner = inner_face(load_model(default_card_path()), cfg.inner_radius_mm)
    ours = truth.distance(refined.V[inner])
    by_name = {c.name: c for c in cams}
    t = time.perf_counter()
    pts = np.vstack([sgbm_points(by_name[a], by_name[b], images[a], images[b], masks[a], masks[b], fitted.V) for a, b in PAIRS])
    sgbm_s = time.perf_counter() - t
    near, idx = cKDTree(fitted.V).query(pts)
    region = inner[idx] & (near < 20.0)
    theirs = truth.distance(pts[region])
    med = lambda d: float(np.median(d))  # noqa: E731
    p95 = lambda d: float(np.percentile(d, 95))  # noqa: E731
    return [
        {"figure": "inner face, median distance to the true surface", "unit": "mm", "ours": round(med(ours), 3),
         "peer": round(med(theirs), 3), "peer_name": f"OpenCV StereoSGBM {cv2.__version__}, 2 pairs fused", "target": "ours <= half"},
        {"figure": "inner face, p95 distance to the true surface", "unit": "mm", "ours": round(p95(ours), 3),
         "peer": round(p95(theirs), 3), "peer_name": "OpenCV StereoSGBM", "target": None},
        {"figure": "points scored (ours: inner-face vertices)", "unit": "", "ours": int(len(ours)), "peer": int(len(theirs)),
         "peer_name": "OpenCV StereoSGBM", "target": None},
        {"figure": "time (ours: refinement of 24k vertices; peer: matching + triangulation)", "unit": "s",
         "ours": round(ours_s, 2), "peer": round(sgbm_s, 2), "peer_name": "OpenCV StereoSGBM", "target": "ours <= 10 s"},
    ]


if __name__ == "__main__":
    from benchmarks.run import table

    print(table([{"bench": "refine", **r} for r in run()]))
