"""The ``calibrate`` stage: the rig's calibration images -> calibrated cameras (paper Sec. 2.1).

Reads the rig file's calibration captures (a 3D ChArUco object seen by every camera and/or a
planar board shown in several simultaneous poses), detects the targets, calibrates with the
configured method (:mod:`workbench.calib.solve`), verifies with pycolmap and writes:

- ``rig.yaml`` — the input rig with K, dist, R, t filled in for every capture camera. Its file
  paths are rewritten relative to this stage's final folder (``<run>/calibrate``), so the file
  is a valid rig as long as the run folder and the rig keep their relative place; :func:`load`
  reads only the calibration and never needs those files.

The stage's cache key covers what it reads of the rig (:func:`rig_digest`): the rig document and
the calibration captures, not the face images, masks or landmarks, so that subjects captured with
one rig calibrate once (``workbench batch``, ``workbench run --calibration-from``); a finished
stage taken from another run folder gets its ``rig.yaml`` paths rewritten (:func:`relocate`).
- ``colmap/bin`` and ``colmap/text`` — the calibrated rig and the target corners as a COLMAP
  model (principal points and keypoints + 0.5, COLMAP's pixel convention).

World frame: the calibration object's (its planes are placed in world mm in the rig file);
without an object, the board's frame in its first pose. Ground-truth errors of a board-only
calibration are measured after the rigid alignment of the estimated rig onto the true one.
"""

from __future__ import annotations

import hashlib
import os
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field

from workbench.calib import targets, verify
from workbench.calib.determination import principal_point_sigma
from workbench.calib.dlt import check_non_coplanar
from workbench.calib.observations import OBJECT, Observations
from workbench.calib.solve import calibrate, opencv_route
from workbench.core.camera import Camera
from workbench.core.colmap import write_model
from workbench.core.errors import FieldError
from workbench.errors import InputError
from workbench.input_checks import check_image
from workbench.io.images import read_gray
from workbench.io.jsonfile import dumps_json
from workbench.io.yamlfile import parse, read_yaml
from workbench.pipeline import StageConfig, StageContext, file_digest
from workbench.rig.rigfile import RigFile, camera_entry, camera_from_entry, load_rig, write_rig

NAME = "calibrate"
NEEDS: tuple[str, ...] = ()
USES: tuple[str, ...] = ()

MAX_SIGMA_PP_PX = 2.0
"""Default bound on a camera's principal-point standard deviation (px, ``hypot(sigma_cx, sigma_cy)``).
A camera the rig's views determine well lands far below it (the sample rig: 0.6 px, 1024 px
images, f ~ 2900 px, the object and 24 board poses), one calibrated from its single view of
the object alone far above it (the same camera with its board views unusable: 5.6 px, its
principal point then 10 px off). 2 px is twice the accuracy the calibration aims at (1 px,
benchmarks/bench_calibrate.py): at f ~ 2900 px and 1 m it tilts the camera's rays by 0.04
degrees, 0.7 mm at the head, about the triangulated landmarks' own noise (0.25 .. 0.55 mm in
the sample run, more for hand-marked points); beyond it the calibration, not the landmarks,
limits the head."""

MAX_SIGMA_CENTER_MM = 1.0
"""Default bound on a camera centre's standard deviation (mm, root mean square distance).
The sample rig's cameras: 0.14 mm; the camera without board views: 2.6 mm. 1 mm is twice the
calibration's accuracy target (0.5 mm), and a camera displaced by it moves the landmarks it
triangulates by up to about as much, beyond their own noise (0.25 .. 0.55 mm in the sample run);
the same reasoning as :data:`MAX_SIGMA_PP_PX`."""


class Config(StageConfig):
    method: Literal["dlt", "zhang"] = Field("dlt", description="intrinsics: DLT + RQ on the 3D object (paper), or Zhang on the board views")
    extrinsics: Literal["from_target", "epipolar"] = Field("from_target", description="camera poses: PnP on the targets, or the paper's 8-point F -> E route")
    refine: bool = Field(True, description="joint bundle adjustment of all cameras over all target observations")
    distortion: Literal["auto", "none", "k1", "k1k2", "full"] = Field("auto", description="distortion terms refined for OPENCV cameras; auto = chosen per camera by Wald tests on the joint refinement")
    use_board: bool = Field(True, description="use the board views (when the rig has them) besides the 3D object")
    min_corners: int = Field(12, ge=6, description="fewest corners accepted in an object image / per camera over the board views")
    min_board_views: int = Field(3, ge=1, description="fewest usable board views per camera for method zhang")
    compare_opencv: bool = Field(False, description="evaluate, experiment: also report what OpenCV alone gives (calibrateCamera + stereoCalibrate) on the same detections")
    max_sigma_pp_px: float = Field(MAX_SIGMA_PP_PX, gt=0, description="fail when a camera's principal point is determined worse than this standard deviation (px; the default's reason: MAX_SIGMA_PP_PX)")
    max_sigma_center_mm: float = Field(MAX_SIGMA_CENTER_MM, gt=0, description="fail when a camera's centre is determined worse than this standard deviation (mm; the default's reason: MAX_SIGMA_CENTER_MM)")
    allow_weak: bool = Field(False, description="a camera beyond max_sigma_pp_px / max_sigma_center_mm only gets a warning, and the run goes on")


def check(ctx: StageContext, cfg: Config) -> None:
    """Up-front validation (before any stage runs): the captures the method needs, every file
    present, a complete 8-bit PNG or JPEG of its camera's size by its header
    (:func:`workbench.input_checks.check_image`)."""
    rig = ctx.rig
    cal = rig.doc.calibration
    if cfg.method == "zhang" and not cfg.use_board:
        raise InputError(ctx.pipeline.source, "calibrate.use_board",
                         "method zhang calibrates from the board views, so use_board: false contradicts it (drop it, or use method dlt)")
    _require_captures(rig, cfg)
    sizes = {e.name: (e.width, e.height) for e in rig.doc.cameras}
    for kind, imgs in (("object", cal.object.images if cal.object else {}), ("board", cal.board.images if cal.board else {})):
        for name in imgs:
            if name not in sizes:
                raise InputError(rig.path, f"calibration.{kind}.images.{name}", f"no camera named {name!r} in the rig")
    names = [e.name for e in rig.entries("capture")]
    if cal.object is not None:
        for name, rel in cal.object.images.items():
            _check_file(rig, rel, f"calibration.object.images.{name}", sizes[name])
        if cfg.method == "dlt":
            for name in names:
                if name not in cal.object.images:
                    raise InputError(rig.path, f"calibration.object.images.{name}", f"camera {name!r} has no image of the calibration object")
    if cal.board is not None:
        for name, rels in cal.board.images.items():
            for k, rel in enumerate(rels):
                _check_file(rig, rel, f"calibration.board.images.{name}[{k}]", sizes[name])


def _require_captures(rig, cfg: Config) -> None:
    cal = rig.doc.calibration
    if cfg.method == "dlt" and cal.object is None:
        raise InputError(rig.path, "calibration.object", "method dlt needs a 3D calibration object (calibration.object)")
    if cfg.method == "zhang" and cal.board is None:
        raise InputError(rig.path, "calibration.board", "method zhang needs a planar calibration board (calibration.board)")


def _check_file(rig, rel: str, field: str, size: tuple[int, int]) -> None:
    if not rig.resolve(rel).is_file():
        raise InputError(rig.path, field, f"calibration image not found: {rig.resolve(rel)}")
    check_image(rig.resolve(rel), size, field)


def run(ctx: StageContext, cfg: Config) -> dict:
    rig = ctx.rig
    entries = rig.entries("capture")
    templates = [_template(e) for e in entries]
    obs, names, n_boards = detect_all(rig, templates, cfg, ctx.log, ctx.progress)
    try:
        sol = calibrate(templates, obs, n_boards, cfg.method, cfg.extrinsics, cfg.refine, cfg.distortion)
    except FieldError as e:  # the algorithms name no file; the rig file is the input at fault
        raise InputError(rig.path, e.field, e.message) from None
    check_determined(rig, sol.sigma, cfg, ctx.log)
    rec = verify.calibration_model(sol.cameras, obs, sol.world_from_board, names)
    reproj = verify.reprojection_errors(rec, sol.cameras)
    metrics: dict = {
        "method": cfg.method,
        "extrinsics": cfg.extrinsics,
        "distortion_model": sol.info.get("distortion_model"),
        "rms_px": sol.rms_px,
        "rms_initial_px": sol.info["rms_initial_px"],
        "reproj_px": reproj,
        "sampson_px": verify.sampson_errors(sol.cameras, obs),
        "corners": {c.name: int(np.sum(obs.cam == i)) for i, c in enumerate(templates)},
        "sigma": sol.sigma,
    }
    final_dir = ctx.out.parent / NAME  # where the runner renames ctx.out to
    write_rig(ctx.out / "rig.yaml", calibrated_rig_doc(rig, {c.name: camera_entry(c) for c in sol.cameras}, final_dir))
    write_model(rec, ctx.out / "colmap" / "bin", ctx.out / "colmap" / "text")
    for name, r in sol.rms_px.items():
        ctx.log.info("calibrate: %s RMS %.3f px", name, r)
    return metrics


def check_determined(rig, sigma: dict[str, dict[str, float]], cfg: Config, log) -> None:
    """Refuse (or, with ``allow_weak``, warn about) a camera the calibration does not determine.

    ``sigma``: per camera the standard deviations of :func:`workbench.calib.determination.camera_sigmas`.
    A camera fails when its principal point's (``hypot(sigma_cx, sigma_cy)``) exceeds
    ``max_sigma_pp_px`` or its centre's exceeds ``max_sigma_center_mm``: one
    :class:`~workbench.errors.InputError` naming the rig file and the camera (``cameras[i]``).
    """
    index = {e.name: i for i, e in enumerate(rig.doc.cameras)}
    for name, sig in sigma.items():
        pp, centre = principal_point_sigma(sig), sig["center_mm"]
        weak = []
        if pp > cfg.max_sigma_pp_px:
            weak.append(f"its principal point to {pp:.3g} px (calibrate.max_sigma_pp_px: {cfg.max_sigma_pp_px:g})")
        if centre > cfg.max_sigma_center_mm:
            weak.append(f"its centre to {centre:.3g} mm (calibrate.max_sigma_center_mm: {cfg.max_sigma_center_mm:g})")
        if not weak:
            continue
        what = (f"camera {name!r} is not determined by the calibration views: they fix " + " and ".join(weak)
                + " (one standard deviation); give it more usable views of the targets")
        if not cfg.allow_weak:
            raise InputError(rig.path, f"cameras[{index[name]}]", what + ", or set calibrate.allow_weak: true")
        log.warning("calibrate: WEAK CALIBRATION, used because calibrate.allow_weak is true: %s: cameras[%d]: %s", rig.path, index[name], what)


def evaluate(ctx: StageContext, cfg: Config) -> dict:
    """Errors of the calibration in ``ctx.out`` against the rig's ground truth
    (:func:`truth_metrics`) and, opted in by ``compare_opencv``, what OpenCV alone
    (calibrateCamera + stereoCalibrate) gives on the same detections (``opencv_alone``)."""
    rig = ctx.rig
    world_is_object = _world_is_object(rig)
    metrics = truth_metrics(rig, load(ctx.out), world_is_object)
    if cfg.compare_opencv:
        templates = [_template(e) for e in rig.entries("capture")]
        obs, _, n_boards = detect_all(rig, templates, cfg, ctx.log, ctx.progress)
        peer = opencv_route(templates, obs, n_boards)
        metrics["opencv_alone"] = {"rms_px": peer.rms_px} | truth_metrics(rig, peer.cameras, world_is_object)
    return metrics


def _world_is_object(rig) -> bool:
    """The world frame is the calibration object's (it was detected: every object image must
    yield corners), else the board's first pose."""
    obj = rig.doc.calibration.object
    return obj is not None and bool(obj.images)


def rig_digest(rig) -> str:
    """SHA-256 of what this stage reads of the rig: the parsed rig document (every entry of it
    goes into the stage's ``rig.yaml``, the calibration captures' description and image paths into
    its figures and COLMAP model), the calibration images' contents and the ground-truth rig file
    (``evaluate``'s true cameras). Not the face images, masks or landmark files: they are only
    named in ``rig.yaml``, so subjects captured with one rig (one rig document, the same
    calibration images) share one key. A missing image hashes as missing (``check`` reports it)."""
    h = hashlib.sha256(dumps_json(rig.doc.model_dump(mode="json")).encode())
    cal = rig.doc.calibration
    files = list(cal.object.images.values()) if cal.object is not None else []
    files += [rel for rels in cal.board.images.values() for rel in rels] if cal.board is not None else []
    if rig.doc.ground_truth:
        files.append(f"{rig.doc.ground_truth}/rig.yaml")
    for rel in files:
        p = rig.resolve(rel)
        h.update(f"{rel}\0{file_digest(p) if p.is_file() else 'missing'}\0".encode())
    return h.hexdigest()


def relocate(ctx: StageContext) -> None:
    """Rewrite ``rig.yaml`` of a finished calibrate folder copied into ``ctx.out`` from another run
    folder with the same key: the same calibration (K, dist, R, t taken as written), this run's rig
    paths relative to this run's stage folder, so the folder is byte-identical to one calibrated here."""
    path = ctx.out / "rig.yaml"
    doc = read_yaml(path)
    calibrated = {c["name"]: c for c in doc["cameras"] if c.get("role", "capture") == "capture"}
    write_rig(path, calibrated_rig_doc(ctx.rig, calibrated, ctx.out.parent / NAME))


def load(stage_dir: Path) -> list[Camera]:
    """The calibrated capture cameras of a finished calibrate stage (reads ``rig.yaml``)."""
    path = Path(stage_dir) / "rig.yaml"
    doc = parse(RigFile, read_yaml(path), path)
    return [camera_from_entry(c.model_dump(), path, f"cameras[{i}]") for i, c in enumerate(doc.cameras) if c.role == "capture"]


# ---------------------------------------------------------------------------- detection
def detect_all(rig, templates: list[Camera], cfg: Config, log, progress=None) -> tuple[Observations, dict, int]:
    """Detect every calibration target of the rig; returns observations, image names, board count."""
    cal = rig.doc.calibration
    _require_captures(rig, cfg)
    obj = cal.object
    board = cal.board if (cfg.use_board or cfg.method == "zhang") else None
    jobs = []  # (camera index, frame, rig-relative path, rig-file field)
    for i, t in enumerate(templates):
        if obj is not None:
            rel = obj.images.get(t.name)
            if rel is None:
                if cfg.method == "dlt":
                    raise InputError(rig.path, f"calibration.object.images.{t.name}", f"camera {t.name!r} has no image of the calibration object")
            else:
                jobs.append((i, OBJECT, rel, f"calibration.object.images.{t.name}"))
        if board is not None:
            for k, rel in enumerate(board.images.get(t.name, [])):
                jobs.append((i, k, rel, f"calibration.board.images.{t.name}[{k}]"))
    X_obj = targets.object_corners_world(obj.planes) if obj is not None else None
    X_board = targets.board_corners(board.squares, board.square_mm) if board is not None else None

    def one(job):
        i, k, rel, field = job
        t = templates[i]
        gray = read_gray(rig.resolve(rel), (t.width, t.height), field)
        if k == OBJECT:
            return targets.detect_object(gray, obj.planes, obj.dictionary, rig.path)
        return targets.detect_board(gray, board, rig.path)

    with ThreadPoolExecutor(max_workers=2) as pool:  # OpenCV releases the GIL while detecting
        it = pool.map(one, jobs)
        dets = list(progress(it, total=len(jobs), description="detecting targets") if progress else it)
    parts, names = [], {}
    n_boards = 0
    board_count = {i: 0 for i in range(len(templates))}
    board_files = {i: [] for i in range(len(templates))}
    skipped: dict[str, list[str]] = {}
    for (i, k, rel, field), d in zip(jobs, dets):
        t = templates[i]
        path = rig.resolve(rel)
        if k == OBJECT:
            if len(d) < cfg.min_corners:
                raise InputError(path, field, f"camera {t.name!r}: {len(d)} corners of the calibration object detected, need at least {cfg.min_corners}")
            if cfg.method == "dlt":
                try:
                    check_non_coplanar(X_obj[d.ids], field)
                except FieldError as e:
                    raise InputError(path, f"{field} (camera {t.name!r} sees only one plane of the object)", e.message) from None
            parts.append(Observations.of(i, OBJECT, d.ids, X_obj[d.ids], d.uv))
        else:
            board_files[i].append(str(path))
            if len(d) < 6:  # the board turned away or out of view: expected in some poses of a sweep
                skipped.setdefault(t.name, []).append(Path(rel).name)
                continue
            parts.append(Observations.of(i, k, d.ids, X_board[d.ids], d.uv))
            board_count[i] += 1
            n_boards = max(n_boards, k + 1)
        names[(i, k)] = Path(rel).as_posix()
    for cam, files in skipped.items():
        log.info("calibrate: camera %s: %d board view(s) with fewer than 6 corners not used (%s)", cam, len(files), ", ".join(files))
    if cfg.method == "zhang":
        for i, t in enumerate(templates):
            if board_count[i] < cfg.min_board_views:
                files = ", ".join(board_files[i]) or "no images"
                raise InputError(rig.path, f"calibration.board.images.{t.name}", f"camera {t.name!r} sees the board in {board_count[i]} views (need {cfg.min_board_views}): {files}")
    obs = Observations.concat(parts)
    for i, t in enumerate(templates):
        if np.sum(obs.cam == i) < cfg.min_corners:
            raise InputError(rig.path, "calibration", f"camera {t.name!r} never sees the calibration target")
    return obs, names, n_boards


# ---------------------------------------------------------------------------- outputs
def calibrated_rig_doc(rig, calibrated: dict[str, dict], final_dir: Path) -> dict:
    """The input rig document with the calibration filled in and paths relative to ``final_dir``.

    ``calibrated``: camera name -> its calibrated rig-file entry (``K``, ``dist``, ``R``, ``t``
    as :func:`~workbench.rig.rigfile.camera_entry` writes them; other keys are ignored).
    """
    doc = rig.doc.model_dump(mode="json", exclude_none=True)
    by_name = calibrated

    def rel(p: str) -> str:
        return Path(os.path.relpath(Path(os.path.abspath(rig.root / p)), os.path.abspath(final_dir))).as_posix()

    out_cams = []
    for e in rig.doc.cameras:
        d = e.model_dump(mode="json", exclude_none=True)
        for key in ("image", "mask", "landmarks"):
            if key in d:
                d[key] = rel(d[key])
        if e.name in by_name:
            entry = by_name[e.name]
            d = {k: v for k, v in d.items() if k not in ("K", "dist", "R", "t")} | {k: entry[k] for k in ("K", "dist", "R", "t")}
        out_cams.append(d)
    doc["cameras"] = out_cams
    cal = doc.get("calibration", {})
    if cal.get("object"):
        cal["object"]["images"] = {k: rel(v) for k, v in cal["object"]["images"].items()}
    if cal.get("board"):
        cal["board"]["images"] = {k: [rel(v) for v in vs] for k, vs in cal["board"]["images"].items()}
    if doc.get("ground_truth"):
        doc["ground_truth"] = rel(doc["ground_truth"])
    return doc


def truth_metrics(rig, cams: list[Camera], world_is_object: bool) -> dict:
    """{"focal_err_pct": {cam: .., "max": ..}, "pp_err_px": .., "rot_err_deg": .., "center_err_mm": ..} or {}."""
    if not rig.doc.ground_truth:
        return {}
    gt_path = rig.resolve(rig.doc.ground_truth) / "rig.yaml"
    gt = load_rig(gt_path)
    gt_cams = {c.name: c for c in gt.cameras("capture")}
    missing = [c.name for c in cams if c.name not in gt_cams]
    if missing:
        raise InputError(gt_path, "cameras", f"no ground truth for camera(s) {missing}")
    ref = [gt_cams[c.name] for c in cams]
    est = cams if world_is_object else verify.transform_cameras(cams, verify.rigid_alignment(cams, ref))
    out: dict = {}
    for c, g in zip(est, ref):
        for k, v in verify.errors_vs_truth(c, g).items():
            out.setdefault(k, {})[c.name] = v
    for k in out:
        out[k]["max"] = max(out[k].values())
    return out


def _template(e) -> Camera:
    return Camera(e.name, e.width, e.height, np.eye(3), np.eye(3), np.zeros(3), np.zeros(4) if e.model == "OPENCV" else np.zeros(0), e.model)
