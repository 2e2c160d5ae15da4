"""Stage ``landmarks``: every capture camera's landmark file, validated and undistorted.

Reads the per-view landmark file named by each capture camera of the rig
(``cameras[i].landmarks``), validates it (:mod:`workbench.landmarks.io`: JSON object, known
names, finite, inside the image) and undistorts every point with the camera model. The cameras
are ``ctx.cameras()``: the calibrate stage's result when the pipeline ran one, else the rig's
prior calibration.

With ``source: detect`` the points are found in the capture images instead and checked across
the views (:mod:`workbench.stages.landmarks_detect`); the output has the same schema.

Output ``landmarks.json``::

    {"names": [...],                       # every name seen in >= 1 view, canonical order
     "views": [{"camera": {...Camera.to_dict()...},
                "source": "landmarks/left.json",     # as the rig file names it
                "observed": {name: [x, y]},      # px, as marked (distorted)
                "undistorted": {name: [x, y]}}]} # px of the ideal pinhole camera

The camera used to undistort travels with its points, so the triangulation downstream works
with exactly the model the undistorted points belong to.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field

from workbench.core.camera import Camera
from workbench.errors import InputError
from workbench.io.jsonfile import read_json, write_json
from workbench.landmarks.io import read_landmarks
from workbench.landmarks.scheme import IBUG68, NAMES
from workbench.pipeline import StageConfig, StageContext
from workbench.rig.rigfile import camera_from_entry
from workbench.stages import landmarks_detect

NAME = "landmarks"
NEEDS: tuple[str, ...] = ()
USES = ("calibrate",)
FILE = "landmarks.json"
MIN_TRIANGULABLE = 4
"""Fewest landmarks seen in >= 2 views for a usable run (the fit's affine term needs 4)."""


class Config(StageConfig):
    source: Literal["files", "detect"] = Field(
        "files", description="files: the rig's landmark files; detect: find them in the images (needs the detect extra)"
    )
    skip_missing: bool = Field(False, description="skip capture cameras that name no landmark file instead of stopping")
    detector: Literal["dlib"] = Field("dlib", description="source: detect: detector backend")
    detect_px: int = Field(640, ge=64, description="source: detect: longest side (px) of the copy the face is searched in")
    outlier_frac: float = Field(0.03, gt=0, description="source: detect: multi-view inlier gate, fraction of the face-box size")
    outlier_min_px: float = Field(3.0, gt=0, description="source: detect: smallest multi-view inlier gate, px")
    convention: bool = Field(True, description="source: detect: move the detections to the card's landmark convention "
                             "(per-landmark offsets derived on the project's heads, workbench/data/landmark_conventions)")
    shape_prior_mm: float | None = Field(20.0, gt=0, description="source: detect, with convention: reject 3D points farther than this "
                                         "from the aligned generic head's landmarks, and break view ties by it; null = off")
    min_confidence: float = Field(0.0, ge=0, le=1, description="source: detect: drop landmarks whose multi-view confidence is below this")


@dataclass
class LandmarkViews:
    """Landmarks of V views over the N names seen anywhere.

    Attributes
    ----------
    cameras : V cameras (the models the points were undistorted with).
    names : N landmark names, canonical order.
    observed : (V, N, 2) px as marked, NaN where a view lacks the point.
    undistorted : (V, N, 2) px of the ideal pinhole camera, NaN where absent.
    sources : V landmark file paths as the rig file names them (relative to its folder).
    sigma_mm : (N,) detection uncertainty per name, mm (``detections.json`` ``sigma_mm`` of a
        ``source: detect`` run; NaN for names without one), or None when the landmarks were
        not detected (files: hand-marked or ground truth).
    detections : camera name -> (68, 2) px, every iBUG-68 point of that view's raw detection
        (also those the multi-view check dropped; NaN where the detector gave none), or None
        when the landmarks were not detected.
    """

    cameras: list[Camera]
    names: list[str]
    observed: np.ndarray
    undistorted: np.ndarray
    sources: list[str]
    sigma_mm: np.ndarray | None = None
    detections: dict[str, np.ndarray] | None = None

    @property
    def detected(self) -> bool:
        """The landmarks were found by the detector (``source: detect``), not read from files."""
        return self.sigma_mm is not None


def check(ctx: StageContext, cfg: Config) -> None:
    """Up-front validation: every capture camera's landmark file parses and lies inside its image,
    and at least :data:`MIN_TRIANGULABLE` landmarks are marked in two or more views."""
    if cfg.source == "detect":
        return landmarks_detect.check(ctx, cfg)
    seen: dict[str, int] = {}
    for i, entry in enumerate(ctx.rig.doc.cameras):
        if entry.role != "capture":
            continue
        if entry.landmarks is None:
            if not cfg.skip_missing:
                raise InputError(ctx.rig.path, f"cameras[{i}].landmarks", f"camera {entry.name!r} names no landmark file")
            continue
        for name in read_landmarks(ctx.rig.resolve(entry.landmarks), entry.width, entry.height):
            seen[name] = seen.get(name, 0) + 1
    n = sum(c >= 2 for c in seen.values())
    if n < MIN_TRIANGULABLE:
        raise InputError(ctx.rig.path, "cameras", f"only {n} landmarks are marked in two or more capture views' landmark files "
                                                  f"(need {MIN_TRIANGULABLE} to triangulate and fit)")


def run(ctx: StageContext, cfg: Config) -> dict:
    if cfg.source == "detect":
        return landmarks_detect.run(ctx, cfg)
    rig = ctx.rig
    cameras = {c.name: c for c in ctx.cameras()}
    views = []
    for i, entry in enumerate(rig.doc.cameras):
        if entry.role != "capture":
            continue
        if entry.landmarks is None:
            if cfg.skip_missing:
                ctx.log.warning("camera %s has no landmark file: skipped", entry.name)
                continue
            raise InputError(rig.path, f"cameras[{i}].landmarks", f"camera {entry.name!r} names no landmark file")
        if entry.name not in cameras:
            raise InputError(rig.path, f"cameras[{i}]", f"no calibrated camera named {entry.name!r}")
        cam = cameras[entry.name]
        path = rig.resolve(entry.landmarks)
        pts = read_landmarks(path, cam.width, cam.height)
        names = list(pts)
        xy = np.array([pts[n] for n in names]).reshape(-1, 2)
        und = cam.undistort_pixels(xy) if len(xy) else xy
        views.append(
            {
                "camera": cam.to_dict(),
                "source": entry.landmarks,
                "observed": {n: [float(a), float(b)] for n, (a, b) in zip(names, xy)},
                "undistorted": {n: [float(a), float(b)] for n, (a, b) in zip(names, und)},
            }
        )
        ctx.log.info("%s: %d landmarks", entry.name, len(names))
    if len(views) < 2:
        raise InputError(rig.path, "cameras", f"need landmark files in at least 2 capture cameras, found {len(views)}")
    seen = {n for v in views for n in v["observed"]}
    names = [n for n in NAMES if n in seen]
    counts = {n: sum(n in v["observed"] for v in views) for n in names}
    single = [n for n in names if counts[n] < 2]
    if single:
        ctx.log.warning("landmarks seen in one view only (not triangulable): %s", ", ".join(single))
    write_json(ctx.out / FILE, {"names": names, "views": views})
    return {
        "n_views": len(views),
        "n_names": len(names),
        "n_triangulable": len(names) - len(single),
        "per_view": {v["camera"]["name"]: len(v["observed"]) for v in views},
    }


def evaluate(ctx: StageContext, cfg: Config) -> dict:
    """Scores against the rig's ground truth: the detector's errors (:func:`workbench.stages.landmarks_detect.evaluate`)
    under ``source: detect``; landmark files are the input itself, so nothing to score."""
    return landmarks_detect.evaluate(ctx, cfg) if cfg.source == "detect" else {}


def load(stage_dir: Path) -> LandmarkViews:
    """Read ``landmarks.json`` of a finished landmarks stage (and the detection sigmas of
    ``detections.json`` when the landmarks were detected)."""
    path = Path(stage_dir) / FILE
    doc = read_json(path)
    names = doc["names"]
    V, N = len(doc["views"]), len(names)
    observed = np.full((V, N, 2), np.nan)
    undistorted = np.full((V, N, 2), np.nan)
    col = {n: j for j, n in enumerate(names)}
    cameras, sources = [], []
    for v, view in enumerate(doc["views"]):
        cameras.append(camera_from_entry(view["camera"], path, f"views[{v}].camera"))
        sources.append(view["source"])
        for n, xy in view["observed"].items():
            observed[v, col[n]] = xy
        for n, xy in view["undistorted"].items():
            undistorted[v, col[n]] = xy
    det = _read_detections(Path(stage_dir))
    if det is None:
        return LandmarkViews(cameras, names, observed, undistorted, sources)
    return LandmarkViews(cameras, names, observed, undistorted, sources, _detection_sigma(det, names), _raw_points(det))


def _read_detections(stage_dir: Path) -> dict | None:
    path = stage_dir / landmarks_detect.DETECTIONS
    return read_json(path) if path.is_file() else None


def _detection_sigma(det: dict, names: list[str]) -> np.ndarray | None:
    """(N,) ``sigma_mm`` of ``detections.json`` in the order of ``names`` (NaN where absent), or None."""
    sig = det.get("sigma_mm")
    if not isinstance(sig, dict):
        return None
    return np.array([float(sig[n]) if isinstance(sig.get(n), (int, float)) else np.nan for n in names])


def _raw_points(det: dict) -> dict[str, np.ndarray] | None:
    """Camera name -> (68, 2) px of every iBUG-68 point the detector gave in that view (NaN
    elsewhere), or None when the record holds no views."""
    if not isinstance(det.get("views"), dict):
        return None
    out = {}
    for cam, view in det["views"].items():
        p = np.full((68, 2), np.nan)
        for n, d in view["points"].items():
            if n in IBUG68:
                p[int(n)] = d["xy"]
        out[cam] = p
    return out

