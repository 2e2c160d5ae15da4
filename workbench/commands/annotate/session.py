"""What the annotation page edits: the rig's views, their cameras, the pre-filled points, and saving.

Each capture camera of ``rig.yaml`` is one view (held-out cameras, kept for evaluation, are not
shown). Its points are pre-filled from the first source
that has them:

1. the view's landmark file: the one ``rig.yaml`` names (``cameras[].landmarks``), else
   ``landmarks/<camera>.json`` in the rig folder when a previous session wrote it;
2. the run's triangulated points (``--run``) projected through the view's camera, distortion
   included (only the points that land inside the image);
3. the ``detect`` extra's 68 points, when it is installed and finds a face;
4. nothing: every point is placed by hand.

Saving validates each view's points with the landmark file reader
(:func:`workbench.landmarks.io.parse_landmarks`: known names, finite numbers, inside the image,
not degenerate) and writes nothing unless every view passes; then each changed view's file is
written with :func:`workbench.landmarks.io.write_landmarks` (atomic). A camera whose rig.yaml
entry names no landmark file gets ``landmarks/<camera>.json`` in the rig folder, and the save
says which line rig.yaml needs: rig.yaml itself is never rewritten (it holds the user's comments),
nor is any image.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from workbench.commands.annotate.geometry import projected_points
from workbench.core.camera import Camera
from workbench.errors import InputError
from workbench.landmarks.io import parse_landmarks, read_landmarks, write_landmarks
from workbench.rig.rigfile import Rig, load_rig

if TYPE_CHECKING:
    from workbench.commands.annotate.mesh_views import MeshTarget
    from workbench.stages.triangulate import Points3D

log = logging.getLogger("workbench.annotate")


@dataclass
class View:
    """One camera's view: its image, where its landmarks are saved, its camera, its points.

    Attributes
    ----------
    name, width, height : the rig file's camera entry (px).
    image : the capture image, or None (the page draws a blank frame).
    landmarks_path : the landmark file saving writes.
    declared : rig.yaml names ``landmarks_path`` (else the save says what to add).
    camera : the calibrated camera, or None (no epipolar lines, no re-triangulation).
    points : name -> [x, y] px, the pre-filled points.
    source : where ``points`` came from, for the page.
    png : the view's image as PNG bytes when it is made in memory (a rendering), else None.
    """

    name: str
    width: int
    height: int
    image: Path | None
    landmarks_path: Path
    declared: bool
    camera: Camera | None = None
    points: dict[str, list[float]] = field(default_factory=dict)
    source: str = "none: place the points by hand"
    png: bytes | None = None


@dataclass
class Session:
    """What is being annotated: its views (a rig's capture cameras in rig order, or a mesh's
    virtual cameras) and startup notes.

    Attributes
    ----------
    path : the rig's rig.yaml, or the mesh file.
    views : the views, each with its camera or None.
    notes : lines for the console and the page.
    rig : the rig (saving writes its landmark files), or None.
    mesh : the mesh whose surface points saving writes
        (:class:`~workbench.commands.annotate.mesh_views.MeshTarget`), or None.
    """

    path: Path
    views: list[View]
    notes: list[str] = field(default_factory=list)
    rig: Rig | None = None
    mesh: MeshTarget | None = None

    @property
    def calibrated(self) -> bool:
        """Every view has a camera (the epipolar lines and re-triangulation need them all)."""
        return all(v.camera is not None for v in self.views)

    def view(self, name: str) -> View:
        for v in self.views:
            if v.name == name:
                return v
        raise InputError(self.path, "cameras", f"no capture camera named {name!r}")


def open_session(rig_dir: str | Path, run_dir: str | Path | None = None, detect: bool = True) -> Session:
    """Load a rig folder (and optionally a run folder) for annotation.

    Raises
    ------
    InputError
        The rig folder or its rig.yaml is missing or invalid; the run folder is not a run, has no
        cameras, or its cameras do not match the rig's.
    """
    rig_dir = Path(rig_dir)
    if not rig_dir.is_dir():
        raise InputError(rig_dir, "", "rig folder not found (expected a folder holding rig.yaml)")
    rig = load_rig(rig_dir / "rig.yaml")
    cameras, points3d = _run_geometry(rig, Path(run_dir)) if run_dir is not None else (_rig_cameras(rig), None)
    views = []
    for entry in rig.entries():
        declared = entry.landmarks is not None
        path = rig.resolve(entry.landmarks) if declared else rig.root / "landmarks" / f"{entry.name}.json"
        views.append(View(entry.name, entry.width, entry.height, rig.resolve(entry.image), path, declared, cameras.get(entry.name)))
    session = Session(rig.path, views, rig=rig)
    for v in views:
        _prefill(v, points3d, detect, session.notes)
        if not v.declared:
            rel = v.landmarks_path.relative_to(rig.root).as_posix()
            session.notes.append(f"{v.name}: rig.yaml names no landmark file; saving writes {rel} (then add "
                                 f"`landmarks: {rel}` to the camera in rig.yaml)")
    return session


def _rig_cameras(rig: Rig) -> dict[str, Camera]:
    """The rig file's prior calibrations of the capture cameras that have one."""
    return {e.name: rig.camera(e.name) for e in rig.entries() if e.K is not None and e.R is not None and e.t is not None}


def _run_geometry(rig: Rig, run_dir: Path) -> tuple[dict[str, Camera], Points3D | None]:
    """(camera name -> calibrated camera, the triangulate stage's points or None) of a run folder."""
    from workbench.stages.runfolder import RunFolder

    if not run_dir.is_dir():
        raise InputError(run_dir, "--run", "run folder not found")
    run = RunFolder(run_dir, rig_path=rig.path)
    if not run.has("calibrate") and len(_rig_cameras(rig)) < len(rig.entries()):
        raise InputError(run_dir / "calibrate", "rig.yaml", "this run has no cameras (no finished calibrate stage) and "
                                                             "rig.yaml has no prior K, R, t for every camera")
    cameras = {c.name: c for c in run.cameras}
    source = run.folder("calibrate") / "rig.yaml" if run.has("calibrate") else rig.path
    for i, e in enumerate(rig.entries()):
        cam = cameras.get(e.name)
        if cam is None:
            raise InputError(source, "cameras", f"no camera named {e.name!r} (the rig's camera {i}); is this run of another rig?")
        if (cam.width, cam.height) != (e.width, e.height):
            raise InputError(source, f"cameras.{e.name}", f"{cam.width}x{cam.height} px, rig.yaml says {e.width}x{e.height}")
    return cameras, run.points


def _prefill(view: View, points3d: Points3D | None, detect: bool, notes: list[str]) -> None:
    """Fill ``view.points`` and ``view.source`` from the first source that has points (module notes)."""
    if view.landmarks_path.is_file():
        try:
            pts = read_landmarks(view.landmarks_path, view.width, view.height)
            named = "" if view.declared else " (rig.yaml does not name it)"
            view.points, view.source = point_lists(pts), f"file {view.landmarks_path.name}{named}"
            return
        except InputError as e:
            notes.append(f"{view.name}: not pre-filled from its landmark file: {e}")
    if points3d is not None and view.camera is not None and len(points3d.names):
        uv = projected_points(view.camera, points3d.names, points3d.X)
        if uv:
            view.points, view.source = point_lists(uv), f"the run's triangulated points projected ({len(uv)} in the image)"
            return
    if detect and view.image is not None:
        log.info("annotate: %s: detecting landmarks in %s", view.name, view.image)
        found = _detected(view)
        if found is not None:
            view.points, view.source = found
            return
    view.source = "none: place the points by hand"


def _detected(view: View) -> tuple[dict[str, list[float]], str] | None:
    """(points, source) from the ``detect`` extra, or None when it is not installed or finds no face."""
    from workbench.io.images import read_image
    from workbench.landmarks.detect import DetectorUnavailable, detect

    try:
        found = detect(read_image(view.image))
    except DetectorUnavailable:
        return None
    if found is None:
        return None
    inside = {str(k): p for k, p in enumerate(found.points) if -0.5 <= p[0] <= view.width - 0.5 and -0.5 <= p[1] <= view.height - 0.5}
    return point_lists(inside), f"detection ({found.backend}, {len(inside)} points: check every one)"


def point_lists(points: dict[str, np.ndarray]) -> dict[str, list[float]]:
    """name -> [x, y] (JSON-ready floats) of name -> (2,) px."""
    return {n: [float(p[0]), float(p[1])] for n, p in points.items()}


@dataclass(frozen=True)
class SaveResult:
    """What a save did: files written, files already holding these points, and advice lines."""

    written: list[str]
    unchanged: list[str]
    notes: list[str]


def save_marks(session: Session, marks: dict) -> SaveResult:
    """Validate every view's marks, then write the changed landmark files (module notes).

    Parameters
    ----------
    marks : camera name -> {landmark name: [x, y] px or null (unseen)}.

    Raises
    ------
    InputError
        The first invalid view (unknown camera, unknown name, not two finite numbers, outside the
        image, degenerate), naming its landmark file and the point; nothing is written then.
    """
    if not isinstance(marks, dict):
        raise InputError("save", "marks", "expected {camera: {name: [x, y]}}")
    planned = []
    for cam, doc in marks.items():
        view = session.view(str(cam))
        points = parse_landmarks(doc, view.landmarks_path, view.width, view.height)
        planned.append((view, points))
    written, unchanged, notes = [], [], []
    for view, points in planned:
        path = view.landmarks_path
        if (not path.is_file() and not points) or (path.is_file() and _same(path, points)):
            unchanged.append(str(path))
            continue
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            write_landmarks(path, points)
        except OSError as e:
            raise OSError(e.errno, e.strerror or str(e), str(path)) from None
        view.points = point_lists(points)
        written.append(str(path))
        log.info("annotate: wrote %s (%d points)", path, len(points))
        if not view.declared:
            rel = path.relative_to(session.rig.root).as_posix()
            notes.append(f"rig.yaml names no landmark file for camera {view.name!r}: add `landmarks: {rel}` to its entry "
                         f"(and landmarks.source: files in the pipeline) so the pipeline reads it")
    return SaveResult(written, unchanged, notes)


def _same(path: Path, points: dict[str, np.ndarray]) -> bool:
    """The file already holds exactly these points (its own layout is then kept: a hand-written file
    is not rewritten by a save that changed none of its points)."""
    try:
        held = read_landmarks(path)
    except InputError:
        return False
    return list(held) == list(points) and all(np.array_equal(held[n], points[n]) for n in points)
