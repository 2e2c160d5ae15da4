"""Write a complete synthetic rig folder: captures, calibration captures and ground truth.

Layout (paths relative to the rig folder)::

    rig.yaml                      cameras (image, mask, landmarks; NO calibration) + calibration captures
    images/<cam>.png              RGB captures (the held-out camera too)
    masks/<cam>.png               head masks (white = head, neck cut horizontally)
    landmarks/<cam>.json          {name: [x, y]} px, visible points only, with pixel noise
    calib/object_<cam>.png        the two-plane ChArUco object, all capture cameras at once (grey)
    calib/board_<cam>_<k>.png     planar ChArUco board, pose k simultaneous in every capture camera (grey)
    ground_truth/rig.yaml         every camera with its TRUE K, dist, R, t (held-out included)
    ground_truth/subject.ply      true surface (mm, world) with albedo vertex colours
    ground_truth/subject.obj      with subject.mtl and subject_albedo.png: only when the subject has UVs
    ground_truth/landmarks.json   {name: [x, y, z]} mm
    ground_truth/board_poses.yaml world_from_board (R, t) of every board pose
    ground_truth/synth.yaml       the options the rig was made with

Everything is written into a hidden temporary folder beside the target and renamed into place
at the end, so a failed run never leaves a half-written rig. Randomness comes from
``numpy.random.default_rng([seed, stream])`` with one stream per concern (cameras, boards,
landmark noise), so the same options give byte-identical files.
"""

from __future__ import annotations

import os
import shutil
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from workbench.core.camera import Camera
from workbench.errors import InputError
from workbench.io.images import write_png
from workbench.io.jsonfile import write_json
from workbench.io.mesh import write_mtl, write_obj, write_ply
from workbench.io.yamlfile import write_yaml
from workbench.landmarks.scheme import NAMES
from workbench.render.raycast import Render, Scene, sample_bilinear
from workbench.rig.rigfile import camera_entry, write_rig
from workbench.synth.cameras import rig_cameras
from workbench.synth.capture import bake_albedo, head_mask, visible_landmarks
from workbench.synth.subject import Subject
from workbench.synth.targets import Board, board_poses, plane_surfaces, posed_board_surface, ridge_object
from workbench.progress import no_progress

HEAD_BACKGROUND = (72, 84, 98)
CALIB_BACKGROUND = (118, 118, 118)
CALIB_AMBIENT = 0.7
OBJECT_BOARD = Board((7, 5), 30.0, 22.0)
PLANAR_BOARD = Board((18, 13), 15.0, 11.0, 0, "DICT_4X4_250")
"""The planar calibration board: 270 x 195 mm, 204 inner corners of 15 mm squares. With f ~ 2900
px on 1024 px images the principal point is told apart from a rotation plus tangential
distortion only by corners in the image periphery (workbench.calib.refine), so its precision
grows with the number of corners there, not with the board's tilt: hence many small squares
(``benchmarks/bench_calibrate.py`` reports the Cramer-Rao bound of the principal point)."""


@dataclass(frozen=True)
class SynthOptions:
    """Options of a synthetic rig (the CLI's flags)."""

    cameras: int = 3
    noise_px: float = 0.5
    image_size: int = 1024
    board_poses: int = 24
    seed: int = 0
    supersample: int = 2
    texture_size: int = 1024


def head_target(subject: Subject) -> np.ndarray:
    """(3,) the point the cameras look at: the landmarks' centre, moved back to mid-head, mm."""
    _, X = subject.landmark_array
    width = np.ptp(X[:, 0]) if len(X) > 1 else np.ptp(subject.V[:, 0])
    c = X.mean(axis=0) if len(X) else subject.V.mean(axis=0)
    return c - np.array([0.0, 0.0, 0.35 * width])


def neck_cut(subject: Subject) -> float:
    """World height (y, mm) below which the head mask stops: a little under the chin."""
    L = subject.landmarks
    if "8" in L and all(str(i) in L for i in range(17, 27)):
        chin, brow = L["8"][1], np.mean([L[str(i)][1] for i in range(17, 27)])
        return float(chin - 0.35 * (brow - chin))
    _, X = subject.landmark_array
    return float(X[:, 1].min() - 40.0) if len(X) else -np.inf


def synthesize_rig(out_dir: str | Path, subject: Subject, opts: SynthOptions = SynthOptions(), *,
                   force: bool = False, log=None, command: str | None = None, progress=no_progress) -> dict:
    """Render and write a synthetic rig folder (see the module docstring).

    ``command`` (the CLI line that made it, without machine-specific paths) goes into
    ``ground_truth/synth.yaml`` so the rig can be regenerated. ``log`` gets a line as each phase
    starts; ``progress`` (:mod:`workbench.progress`) is shown over each phase's renders.

    Returns
    -------
    dict of a few figures (cameras, visible landmarks per view, board poses) for the caller to print.
    """
    out = Path(out_dir)
    if out.exists() and any(out.iterdir()) and not force:
        raise InputError(out, "", "rig folder exists and is not empty (use --force to replace it)")
    tmp = out.parent / f".{out.name}.tmp-{os.getpid()}"
    if tmp.exists():
        shutil.rmtree(tmp)
    for sub in ("images", "masks", "landmarks", "calib", "ground_truth"):
        (tmp / sub).mkdir(parents=True)
    say = log or (lambda msg: None)
    try:
        summary = _write(tmp, subject, opts, (say, progress), command)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    if out.exists():
        trash = out.parent / f".{out.name}.old-{os.getpid()}"
        out.rename(trash)
        tmp.rename(out)
        shutil.rmtree(trash)
    else:
        tmp.rename(out)
    return summary


@dataclass
class _HeadViews:
    """What the head captures leave for the rig file and the ground truth."""

    entries: list[tuple[Camera, dict[str, str]]]
    """(camera, {"image", "mask"[, "landmarks"]: path relative to the rig folder}), capture cameras then held-out."""
    held: Camera
    counts: dict[str, int]
    """Visible landmarks per capture camera."""
    landmarks: dict[str, np.ndarray]
    """The subject's true landmarks, mm, in the rig file's order."""
    cut: float
    """World height (y, mm) of the masks' neck cut."""


def _write(root: Path, subject: Subject, o: SynthOptions, out, command: str | None = None) -> dict:
    """Every part of the rig folder into ``root``; ``out`` is ``(say, progress)``."""
    say = out[0]
    target = head_target(subject)
    cams, held = rig_cameras(o.cameras, target, np.random.default_rng([o.seed, 1]), image_size=o.image_size)
    views = _write_head_views(root, subject, cams, held, o, out)
    planes, obj_images = _write_object_views(root, target, cams, o, out)
    poses, board_images = _write_board_views(root, target, cams, o, out)
    write_rig(root / "rig.yaml", _rig_doc(views, planes, obj_images, board_images))
    say("writing the ground truth")
    _write_ground_truth(root / "ground_truth", views, subject, poses, o, command)
    return {"cameras": [c.name for c in cams + [held]], "visible_landmarks": views.counts, "board_poses": len(poses)}


def _write_head_views(root: Path, subject: Subject, cams: list[Camera], held: Camera, o: SynthOptions, out) -> _HeadViews:
    """Head captures, masks and (capture cameras only) noisy visible landmarks of every camera."""
    allcams = cams + [held]
    say, progress = out
    say(f"rendering the head ({len(allcams)} views)")
    head = Scene([subject.surface()])
    noise_rng = np.random.default_rng([o.seed, 3])
    cut = neck_cut(subject)
    entries, counts = [], {}
    landmarks = {n: subject.landmarks[n] for n in _ordered(subject.landmarks)}
    for cam in progress(allcams, total=len(allcams), description="synth: head views"):
        r = head.render(cam, supersample=o.supersample, background=HEAD_BACKGROUND)
        write_png(root / "images" / f"{cam.name}.png", r.rgb)
        write_png(root / "masks" / f"{cam.name}.png", head_mask(r, cam, cut))
        paths = {"image": f"images/{cam.name}.png", "mask": f"masks/{cam.name}.png"}
        if cam is not held:
            lm = visible_landmarks(head.rays, cam, landmarks, noise_px=o.noise_px, rng=noise_rng)
            _write_json(root / "landmarks" / f"{cam.name}.json", lm)
            paths["landmarks"] = f"landmarks/{cam.name}.json"
            counts[cam.name] = len(lm)
        entries.append((cam, paths))
    return _HeadViews(entries, held, counts, landmarks, cut)


def _write_object_views(root: Path, target: np.ndarray, cams: list[Camera], o: SynthOptions, out) -> tuple[list[dict], dict[str, str]]:
    """The calibration object seen by every capture camera at once: (its planes, image path by camera)."""
    say, progress = out
    say("rendering the calibration object")
    planes = ridge_object(target, OBJECT_BOARD)
    obj_scene = Scene(plane_surfaces(planes))
    obj_images = {}
    for cam in progress(cams, total=len(cams), description="synth: calibration object"):
        rel = f"calib/object_{cam.name}.png"
        _write_gray(root / rel, obj_scene.render(cam, supersample=o.supersample, ambient=CALIB_AMBIENT, background=CALIB_BACKGROUND))
        obj_images[cam.name] = rel
    return planes, obj_images


def _write_board_views(root: Path, target: np.ndarray, cams: list[Camera], o: SynthOptions, out):
    """The planar board in varied poses, each seen by every capture camera simultaneously.

    Returns (poses [(R, t) world_from_board], image paths by camera in pose order).
    """
    say, progress = out
    say(f"rendering {o.board_poses} board poses")
    poses = board_poses(PLANAR_BOARD, target, cams, o.board_poses, np.random.default_rng([o.seed, 2]))
    board_images = {c.name: [] for c in cams}
    for k, (R, t) in progress(list(enumerate(poses)), total=len(poses), description="synth: board poses"):
        sc = Scene([posed_board_surface(PLANAR_BOARD, R, t)])
        for cam in cams:
            rel = f"calib/board_{cam.name}_{k:02d}.png"
            _write_gray(root / rel, sc.render(cam, supersample=o.supersample, ambient=CALIB_AMBIENT, background=CALIB_BACKGROUND))
            board_images[cam.name].append(rel)
    return poses, board_images


def _rig_doc(views: _HeadViews, planes: list[dict], obj_images: dict[str, str], board_images: dict[str, list[str]]) -> dict:
    """The rig file: cameras without calibration, the calibration captures, the ground truth folder."""
    cam_docs = []
    for cam, paths in views.entries:
        d = {"name": cam.name, "width": cam.width, "height": cam.height, "model": cam.model}
        if cam is views.held:
            d["role"] = "heldout"
        cam_docs.append(d | paths)
    b = PLANAR_BOARD
    return {
        "units": "mm",
        "cameras": cam_docs,
        "calibration": {
            "object": {"dictionary": OBJECT_BOARD.dictionary, "planes": planes, "images": obj_images},
            "board": {
                "type": "charuco",
                "dictionary": b.dictionary,
                "squares": [int(s) for s in b.squares],
                "square_mm": float(b.square_mm),
                "marker_mm": float(b.marker_mm),
                "images": board_images,
            },
        },
        "ground_truth": "ground_truth",
    }


def _write_ground_truth(gt: Path, views: _HeadViews, subject: Subject, poses, o: SynthOptions, command: str | None) -> None:
    """True cameras, surface, landmarks, board poses and the options, into ``gt``."""
    true_cams = []
    for cam, paths in views.entries:
        e = camera_entry(cam, **({"role": "heldout"} if cam is views.held else {}), **{k: f"../{v}" for k, v in paths.items()})
        true_cams.append(e)
    write_rig(gt / "rig.yaml", {"units": "mm", "cameras": true_cams})
    _write_subject(gt, subject, o.texture_size)
    _write_json(gt / "landmarks.json", {n: [float(c) for c in p] for n, p in views.landmarks.items()})
    write_yaml(gt / "board_poses.yaml", {
        "convention": "X_world = R @ X_board + t (board frame: OpenCV ChArUco object points, mm)",
        "poses": [{"R": [[float(x) for x in row] for row in R], "t": [float(x) for x in t]} for R, t in poses],
    })
    write_yaml(gt / "synth.yaml", {
        "command": command,
        "subject": subject.name,
        "seed": o.seed,
        "cameras": o.cameras,
        "noise_px": o.noise_px,
        "image_size": o.image_size,
        "board_poses": o.board_poses,
        "supersample": o.supersample,
        "skin": {"tone": float(subject.skin.tone), "seed": int(subject.skin.seed)},
        "neck_cut_y_mm": round(views.cut, 6),
    })


def _write_subject(gt: Path, subject: Subject, texture_size: int) -> None:
    V, F = subject.V, subject.F
    if subject.texture is not None:
        colors = _vertex_albedo_from_texture(subject, sample_bilinear)
        tex = subject.texture
    else:
        albedo = subject.albedo()
        colors = albedo(V)
        tex = bake_albedo(albedo, V, F, subject.UV, subject.FUV, texture_size) if subject.UV is not None else None
    write_ply(gt / "subject.ply", V, F, np.clip(np.rint(colors * 255), 0, 255).astype(np.uint8))
    if tex is not None and subject.UV is not None:
        write_png(gt / "subject_albedo.png", tex)
        write_mtl(gt / "subject.mtl", "subject", "subject_albedo.png")
        write_obj(gt / "subject.obj", V, F, subject.UV, subject.FUV, material="subject", mtllib="subject.mtl")


def _vertex_albedo_from_texture(subject: Subject, sample) -> np.ndarray:
    """Per-vertex albedo of a textured subject: the mean texture colour at the vertex's UV corners."""
    acc = np.zeros((len(subject.V), 3))
    cnt = np.zeros(len(subject.V))
    uvc = sample(subject.texture, subject.UV) / 255.0
    for k in range(3):
        np.add.at(acc, subject.F[:, k], uvc[subject.FUV[:, k]])
        np.add.at(cnt, subject.F[:, k], 1)
    return acc / np.maximum(cnt, 1)[:, None]


def _ordered(landmarks: dict) -> list[str]:
    known = [n for n in NAMES if n in landmarks]
    return known + sorted(n for n in landmarks if n not in NAMES)


def _write_json(path: Path, data: dict) -> None:
    write_json(path, data)


def _write_gray(path: Path, r: Render) -> None:
    write_png(path, cv2.cvtColor(r.rgb, cv2.COLOR_RGB2GRAY))
