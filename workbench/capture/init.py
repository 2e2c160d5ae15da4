"""A rig folder from a folder of captures: ``workbench init RIG_DIR --images DIR [--calib DIR]``.

Accepted file names (extensions ``.jpg``, ``.jpeg``, ``.png`` in any case; other files and
hidden files are ignored):

==============================  ================================================================
``<camera>.jpg`` / ``.png``     the capture of camera ``<camera>`` (in ``--images``); one per camera
``<camera>.json``               optional landmark file of that camera (in ``--images``)
``mask_<camera>.png``           optional head mask of that camera (in ``--images``)
``object_<camera>.<ext>``       the camera's shot of the two-plate object (in ``--calib``)
``board_<camera>_<pose>.<ext>`` the camera's shot of board pose ``<pose>`` (in ``--calib``); a pose
                                label (``00``, ``07``, ``a``; no underscore) must have one shot per
                                camera, all taken at the same instant
``rig_calibration.yaml``        the targets' description written by ``workbench targets`` (in ``--calib``)
==============================  ================================================================

Without ``--calib`` the calibration shots are looked for in the ``--images`` folder (files with
the ``board_`` / ``object_`` / ``mask_`` prefixes are never camera captures). Camera names come
from the capture file names, so ``board_left_03.png`` belongs to the camera of ``left.jpg``.

Rules: at least two cameras; every shot of one camera has the capture's size (one camera, one
zoom setting); with calibration shots, every camera has some, and every board pose has a shot in
every camera. Sizes are read from the file headers and turned by the EXIF orientation the way
OpenCV's reader turns the pixels; every image is decoded once to prove it is readable. The
user's files are copied (``--link``: symlinked) into the rig folder, never moved or changed; the
folder is written beside its target and renamed into place at the end, so a refused or failed
init leaves nothing behind. EXIF focal lengths become comments in ``rig.yaml`` (a hint; the
calibrate stage measures the focal length).
"""

from __future__ import annotations

import math
import os
import re
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from workbench.errors import InputError

IMAGE_EXTENSIONS = (".jpg", ".jpeg", ".png")
BOARD_NAME = re.compile(r"^board_(?P<camera>.+)_(?P<pose>[^_]+)$")
OBJECT_NAME = re.compile(r"^object_(?P<camera>.+)$")
MASK_NAME = re.compile(r"^mask_(?P<camera>.+)$")
CAMERA_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]*$")
"""Camera names: letters, digits, ``.``, ``-``, ``_`` (they become YAML keys and file names)."""
TARGETS_FILE = "rig_calibration.yaml"
FULL_FRAME_DIAGONAL_MM = math.hypot(36.0, 24.0)
"""Diagonal of the 35 mm frame: a 35 mm equivalent focal length f35 gives f_px = f35 * diag_px / this."""
_EXIF_IFD, _FOCAL, _FOCAL_35, _ORIENTATION = 0x8769, 0x920A, 0xA405, 0x0112


@dataclass(frozen=True)
class InitOptions:
    """Where the captures are: ``images`` (captures), ``calib`` (calibration shots; default ``images``),
    ``targets`` (a ``rig_calibration.yaml``), ``link`` (symlink instead of copy)."""

    images: Path
    calib: Path | None = None
    targets: Path | None = None
    link: bool = False


@dataclass(frozen=True)
class Shot:
    """One image file: ``path``, ``size`` (width, height) px as OpenCV reads it, EXIF ``focal_mm`` / ``focal_35mm``."""

    path: Path
    size: tuple[int, int]
    focal_mm: float | None = None
    focal_35mm: float | None = None


@dataclass
class Capture:
    """What a captures folder holds, by camera name (sorted)."""

    images: dict[str, Shot] = field(default_factory=dict)
    landmarks: dict[str, Path] = field(default_factory=dict)
    masks: dict[str, Shot] = field(default_factory=dict)
    objects: dict[str, Shot] = field(default_factory=dict)
    boards: dict[str, dict[str, Shot]] = field(default_factory=dict)


@dataclass
class InitReport:
    """What ``init`` did (``lines``, one fact each) and the command to run next."""

    lines: list[str]
    next_command: str


def read_shot(path: Path) -> Shot:
    """Size and EXIF focal lengths of one JPEG/PNG, after proving OpenCV can decode it.

    The size is the header's, with width and height swapped for EXIF orientations 5-8 (OpenCV's
    reader applies the orientation, so the pipeline sees the turned image).
    """
    import cv2
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as im:
            w, h = im.size
            exif = im.getexif()
    except (UnidentifiedImageError, OSError, ValueError):
        raise InputError(path, "", "not a readable JPEG or PNG image") from None
    if cv2.imread(str(path), cv2.IMREAD_REDUCED_GRAYSCALE_2) is None:
        raise InputError(path, "", "not a readable JPEG or PNG image (OpenCV cannot decode it)")
    if exif.get(_ORIENTATION) in (5, 6, 7, 8):
        w, h = h, w
    sub = exif.get_ifd(_EXIF_IFD) if exif else {}
    focal = _positive(sub.get(_FOCAL))
    focal35 = _positive(sub.get(_FOCAL_35))
    return Shot(path, (int(w), int(h)), focal, focal35)


def _positive(value) -> float | None:
    try:
        v = float(value)
    except (TypeError, ValueError, ZeroDivisionError):
        return None
    return v if math.isfinite(v) and v > 0 else None


def _image_files(folder: Path) -> list[Path]:
    return sorted(p for p in folder.iterdir() if p.is_file() and not p.name.startswith(".") and p.suffix.lower() in IMAGE_EXTENSIONS)


def scan_captures(images: Path, calib: Path) -> Capture:
    """Sort a captures folder (and a calibration folder) into a :class:`Capture` by the module's name rules.

    Raises :class:`InputError` (one line naming the file or folder) for a missing folder, no
    captures, one camera, two captures of one camera, an unreadable image, a shot of an unknown
    camera or a calibration-folder image that matches no pattern.
    """
    for folder, flag in ((images, "--images"), (calib, "--calib")):
        if not folder.is_dir():
            raise InputError(folder, "", f"{flag} folder not found")
    cap = Capture()
    calib_files = []
    for p in _image_files(images):
        if BOARD_NAME.match(p.stem) or OBJECT_NAME.match(p.stem):
            if images.resolve() == calib.resolve():
                calib_files.append(p)
            continue
        m = MASK_NAME.match(p.stem)
        if m:
            cap.masks[m["camera"]] = read_shot(p)
            continue
        if not CAMERA_NAME.match(p.stem):
            raise InputError(p, "", "a camera name (the file name) may hold letters, digits, '.', '-' and '_' only; rename the file")
        if p.stem in cap.images:
            raise InputError(p, "", f"a second capture of camera {p.stem!r} (also {cap.images[p.stem].path.name}); keep one")
        cap.images[p.stem] = read_shot(p)
    if not cap.images:
        raise InputError(images, "", "no capture images (<camera>.jpg, .jpeg or .png, one per camera)")
    if len(cap.images) < 2:
        only = next(iter(cap.images.values())).path.name
        raise InputError(images, "", f"only one camera ({only}); a rig needs captures from two or more cameras")
    for name, shot in cap.masks.items():
        _known_camera(cap, name, shot.path)
    for p in sorted(images.glob("*.json")):
        if p.stem in cap.images:
            cap.landmarks[p.stem] = p
    if images.resolve() != calib.resolve():
        calib_files = _image_files(calib)
    for p in calib_files:
        _add_calibration_shot(cap, p)
    return cap


def _known_camera(cap: Capture, name: str, path: Path) -> None:
    if name not in cap.images:
        raise InputError(path, "", f"no capture for camera {name!r} (expected {name}.jpg or {name}.png beside the captures; "
                         f"cameras: {', '.join(cap.images)})")


def _add_calibration_shot(cap: Capture, p: Path) -> None:
    m = BOARD_NAME.match(p.stem)
    if m:
        cam, pose = m["camera"], m["pose"]
        _known_camera(cap, cam, p)
        if pose in cap.boards.setdefault(cam, {}):
            raise InputError(p, "", f"a second shot of board pose {pose!r} for camera {cam!r}")
        cap.boards[cam][pose] = read_shot(p)
        return
    m = OBJECT_NAME.match(p.stem)
    if m:
        _known_camera(cap, m["camera"], p)
        if m["camera"] in cap.objects:
            raise InputError(p, "", f"a second object shot for camera {m['camera']!r}")
        cap.objects[m["camera"]] = read_shot(p)
        return
    raise InputError(p, "", "not a calibration shot name (expected board_<camera>_<pose>.<ext> or object_<camera>.<ext>)")


def check_capture(cap: Capture, calib: Path) -> None:
    """The cross-file rules (module notes): one size per camera, calibration for every camera, complete poses."""
    for cam, img in cap.images.items():
        others = [cap.masks.get(cam), cap.objects.get(cam), *cap.boards.get(cam, {}).values()]
        for shot in others:
            if shot is not None and shot.size != img.size:
                raise InputError(shot.path, "", f"{shot.size[0]}x{shot.size[1]} px, but the capture of camera {cam!r} ({img.path.name}) is "
                                 f"{img.size[0]}x{img.size[1]} px; every shot of one camera must have one size (same camera, same zoom)")
    if cap.objects or cap.boards:
        for cam in cap.images:
            if cam not in cap.objects and cam not in cap.boards:
                raise InputError(calib, "", f"camera {cam!r} has no calibration shots (object_{cam}.*, board_{cam}_<pose>.*)")
    if cap.objects and len(cap.objects) != len(cap.images):
        missing = sorted(set(cap.images) - set(cap.objects))
        raise InputError(calib, "", f"object shots for {', '.join(sorted(cap.objects))} but not for {', '.join(missing)} "
                         f"(object_<camera>.*: every camera sees the object at once)")
    poses = board_poses(cap)
    for cam in cap.boards:
        for pose in poses:
            if pose not in cap.boards[cam]:
                have = next(shots[pose] for shots in cap.boards.values() if pose in shots)
                raise InputError(have.path, "", f"board pose {pose!r} has no shot by camera {cam!r} (board_{cam}_{pose}.*); "
                                 f"every pose needs one shot per camera: add it or remove the pose's shots")
    if cap.boards and len(cap.boards) != len(cap.images):
        missing = sorted(set(cap.images) - set(cap.boards))
        raise InputError(calib, "", f"board shots for {', '.join(sorted(cap.boards))} but not for {', '.join(missing)}")


def board_poses(cap: Capture) -> list[str]:
    """The board pose labels of a capture, numbers in numeric order (``2`` before ``10``), then the rest."""
    labels = {pose for shots in cap.boards.values() for pose in shots}
    return sorted(labels, key=lambda p: (0, int(p), p) if p.isdigit() else (1, 0, p))


def load_targets(path: Path | None, calib: Path) -> tuple[dict, str]:
    """The ``calibration:`` section of the printed targets and where it came from.

    ``path``, else ``calib/rig_calibration.yaml``, else the sample rig's targets (the defaults of
    ``workbench targets``).
    """
    from workbench.io.yamlfile import parse, read_yaml
    from workbench.rig.rigfile import CalibrationCaptures

    if path is None and (calib / TARGETS_FILE).is_file():
        path = calib / TARGETS_FILE
    if path is None:
        from workbench.capture.targets import calibration_section, default_targets

        return calibration_section(default_targets()), "the sample rig's targets (workbench targets' defaults)"
    doc = read_yaml(path)
    if not isinstance(doc, dict) or "calibration" not in doc:
        raise InputError(path, "calibration", "expected the calibration section written by workbench targets")
    parse(CalibrationCaptures, doc["calibration"], path, "calibration")
    return doc["calibration"], str(path)


def rig_document(cap: Capture, targets: dict) -> dict:
    """The rig document (plain dict, :class:`~workbench.rig.rigfile.RigFile` schema) of a checked capture."""
    cams = []
    for cam, img in cap.images.items():
        e = {"name": cam, "width": img.size[0], "height": img.size[1], "model": "OPENCV", "image": f"images/{img.path.name}"}
        if cam in cap.masks:
            e["mask"] = f"masks/{cap.masks[cam].path.name}"
        if cam in cap.landmarks:
            e["landmarks"] = f"landmarks/{cap.landmarks[cam].name}"
        cams.append(e)
    doc = {"units": "mm", "cameras": cams}
    cal = {}
    if cap.objects:
        obj = targets.get("object")
        if obj is None:
            raise InputError("--targets", "calibration.object", "object shots were given but the targets file has no object")
        cal["object"] = {**obj, "images": {cam: f"calib/{cap.objects[cam].path.name}" for cam in cap.images}}
    if cap.boards:
        board = targets.get("board")
        if board is None:
            raise InputError("--targets", "calibration.board", "board shots were given but the targets file has no board")
        poses = board_poses(cap)
        cal["board"] = {**board, "images": {cam: [f"calib/{cap.boards[cam][p].path.name}" for p in poses] for cam in cap.images}}
    if cal:
        doc["calibration"] = cal
    return doc


def exif_hints(cap: Capture) -> dict[str, list[str]]:
    """Comment lines with each camera's EXIF focal length and the focal length in pixels it implies."""
    out = {}
    for cam, s in cap.images.items():
        if s.focal_mm is None and s.focal_35mm is None:
            continue
        text = f"EXIF: focal length {s.focal_mm:g} mm" if s.focal_mm is not None else "EXIF:"
        if s.focal_35mm is not None:
            f_px = s.focal_35mm * math.hypot(*s.size) / FULL_FRAME_DIAGONAL_MM
            text += f"{',' if s.focal_mm is not None else ''} {s.focal_35mm:g} mm in 35 mm terms: f ~ {f_px:.0f} px"
        out[cam] = [text + " (a hint; the calibrate stage measures it)"]
    return out


def _place(src: Path, dst: Path, link: bool) -> None:
    dst.parent.mkdir(parents=True, exist_ok=True)
    if link:
        os.symlink(src.resolve(), dst)
    else:
        shutil.copy2(src, dst)


def pipeline_text(rig_name: str, detect: bool) -> str:
    """The rig folder's ``pipeline.yaml``: the whole pipeline on this rig, landmarks from files or detection."""
    from workbench.capture.rigtext import yaml_scalar

    source = ("detect     # no landmark file for every camera: found in the images (needs the detect extra)" if detect
              else "files      # the cameras' landmark files (rig.yaml: cameras[].landmarks)")
    return (f"# The whole pipeline on this rig: workbench run pipeline.yaml (every key: workbench config --doc).\n"
            f"name: {yaml_scalar(rig_name)}\n"
            f"rig: rig.yaml\n"
            f"stages: [calibrate, landmarks, triangulate, fit, texture, expressions, export, report]\n"
            f"landmarks:\n"
            f"  source: {source}\n")


def init_rig(rig_dir: Path, opts: InitOptions) -> InitReport:
    """Build a rig folder from captures (module notes); returns what was done and the next command.

    Raises :class:`InputError` when ``rig_dir`` exists and is not empty, or for a bad captures
    folder (see :func:`scan_captures`, :func:`check_capture`); nothing is written then.
    """
    from workbench.rig.rigfile import load_rig

    rig_dir = Path(rig_dir)
    if rig_dir.exists() and (not rig_dir.is_dir() or any(rig_dir.iterdir())):
        raise InputError(rig_dir, "", "exists and is not empty; give a new folder (your captures are never overwritten)")
    images = Path(opts.images)
    calib = Path(opts.calib) if opts.calib is not None else images
    cap = scan_captures(images, calib)
    check_capture(cap, calib)
    targets, targets_from = load_targets(opts.targets, calib)
    doc = rig_document(cap, targets)
    from workbench.capture.rigtext import rig_text

    text = rig_text(doc, exif_hints(cap))
    rig_dir.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{rig_dir.name}.", dir=rig_dir.parent))
    try:
        for cam, shot in cap.images.items():
            _place(shot.path, tmp / "images" / shot.path.name, opts.link)
        for shot in cap.masks.values():
            _place(shot.path, tmp / "masks" / shot.path.name, opts.link)
        for path in cap.landmarks.values():
            _place(path, tmp / "landmarks" / path.name, opts.link)
        for shot in [*cap.objects.values(), *(s for shots in cap.boards.values() for s in shots.values())]:
            _place(shot.path, tmp / "calib" / shot.path.name, opts.link)
        (tmp / "rig.yaml").write_text(text, encoding="utf-8")
        detect = len(cap.landmarks) < len(cap.images)
        (tmp / "pipeline.yaml").write_text(pipeline_text(rig_dir.name or "rig", detect), encoding="utf-8")
        load_rig(tmp / "rig.yaml")
        if rig_dir.exists():
            rig_dir.rmdir()
        tmp.rename(rig_dir)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return _report(rig_dir, cap, targets_from, detect, opts.link)


def _report(rig_dir: Path, cap: Capture, targets_from: str, detect: bool, link: bool) -> InitReport:
    sizes = ", ".join(f"{c} {s.size[0]}x{s.size[1]}" for c, s in cap.images.items())
    n_poses = len(board_poses(cap))
    lines = [f"wrote {rig_dir}/rig.yaml and pipeline.yaml ({'linked' if link else 'copied'} the images)",
             f"{len(cap.images)} cameras: {sizes}",
             f"calibration: {'object shots, ' if cap.objects else 'no object, '}{n_poses} board poses; targets: {targets_from}"]
    if not cap.objects and not cap.boards:
        lines.append("no calibration shots: add object_<camera>.* and/or board_<camera>_<pose>.* and run init again")
    for cam, hint in exif_hints(cap).items():
        lines.append(f"{cam}: {hint[0]}")
    if detect:
        missing = [c for c in cap.images if c not in cap.landmarks]
        lines.append(f"no landmark file for {', '.join(missing)}: pipeline.yaml detects them (landmarks.source: detect, "
                     f"the detect extra); or add <camera>.json files in the documented format")
    return InitReport(lines, f"workbench run {rig_dir}/pipeline.yaml")
