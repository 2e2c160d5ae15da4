"""Rig and run folders for the annotation page's tests, in a temporary folder (the sample rig is never written).

:func:`annotate_rig` copies the sample rig's capture cameras into ``folder/rig``: rig.yaml with
the images referenced by absolute path (read only) and the landmark files copied (the page
writes them). :func:`annotate_run` makes a minimal finished run beside it: the calibrate stage's
rig.yaml with the TRUE cameras and the triangulate stage's points3d.json with the TRUE 3D
landmarks, so reprojections and re-triangulations are exact.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

from workbench.io.jsonfile import read_json, write_json
from workbench.io.yamlfile import read_yaml, write_yaml

REPO = Path(__file__).resolve().parents[2]
SAMPLE = REPO / "sample_rigs" / "synthetic_3cam"


def annotate_rig(folder: Path, size: tuple[int, int] | None = None, declare_landmarks: bool = True) -> Path:
    """``folder/rig`` (returned): the sample rig's capture cameras. With ``size`` (W, H) the images
    are a large photo: upscaled by the smallest whole factor that covers the size, cropped to it
    (top-left kept), stored as JPEG, with the landmark files scaled to match (points off the crop dropped)."""
    rig = folder / "rig"
    (rig / "landmarks").mkdir(parents=True)
    cams = []
    for c in read_yaml(SAMPLE / "rig.yaml")["cameras"]:
        if c.get("role") == "heldout":
            continue
        entry = {k: c[k] for k in ("name", "width", "height", "model")} | {"image": str(SAMPLE / c["image"])}
        k = 1
        if size is not None:
            k = int(np.ceil(max(size[0] / c["width"], size[1] / c["height"])))
            entry["image"] = str(_large(SAMPLE / c["image"], rig / "images", k, size))
            entry["width"], entry["height"] = size
        marks = {n: [(x + 0.5) * k - 0.5, (y + 0.5) * k - 0.5] for n, (x, y) in read_json(SAMPLE / c["landmarks"]).items()}
        marks = {n: p for n, p in marks.items() if p[0] < entry["width"] - 1 and p[1] < entry["height"] - 1}
        write_json(rig / "landmarks" / f"{c['name']}.json", marks)
        if declare_landmarks:
            entry["landmarks"] = f"landmarks/{c['name']}.json"
        cams.append(entry)
    if not declare_landmarks:
        shutil.rmtree(rig / "landmarks")
    write_yaml(rig / "rig.yaml", {"units": "mm", "cameras": cams})
    return rig


def _large(src: Path, out: Path, k: int, size: tuple[int, int]) -> Path:
    import cv2

    out.mkdir(parents=True, exist_ok=True)
    img = cv2.resize(cv2.imread(str(src), cv2.IMREAD_COLOR), None, fx=k, fy=k, interpolation=cv2.INTER_LINEAR)
    dst = out / f"{src.stem}.jpg"  # a large photo as cameras store it
    cv2.imwrite(str(dst), img[: size[1], : size[0]], [cv2.IMWRITE_JPEG_QUALITY, 85])
    return dst


def true_cameras() -> list:
    """The sample rig's true capture cameras (ground truth), rig order."""
    from workbench.rig.rigfile import camera_from_entry

    path = SAMPLE / "ground_truth" / "rig.yaml"
    return [camera_from_entry(c, path, f"cameras[{i}]") for i, c in enumerate(read_yaml(path)["cameras"]) if c.get("role") != "heldout"]


def true_points() -> tuple[list[str], np.ndarray]:
    """(names, (N, 3) mm) of the sample subject's true landmarks."""
    doc = read_json(SAMPLE / "ground_truth" / "landmarks.json")
    return list(doc), np.array(list(doc.values()), dtype=np.float64)


def annotate_run(folder: Path, with_points: bool = True) -> Path:
    """``folder/run`` (returned): a finished run with the true cameras (and the true points)."""
    run = folder / "run"
    (run / "calibrate").mkdir(parents=True)
    write_yaml(run / "config.yaml", {"name": "annotate-test", "rig": str(folder / "rig" / "rig.yaml")})
    write_yaml(run / "calibrate" / "rig.yaml", {"units": "mm", "cameras": [c.to_dict() for c in true_cameras()]})
    write_json(run / "calibrate" / "manifest.json", {})
    if with_points:
        (run / "triangulate").mkdir()
        names, X = true_points()
        pts = {n: {"xyz": x.tolist(), "sigma_mm": 0.1, "cov_mm2": (np.eye(3) * 0.01 / 3).tolist()} for n, x in zip(names, X)}
        write_json(run / "triangulate" / "points3d.json", {"sigma_px": 0.5, "points": pts, "skipped": []})
        write_json(run / "triangulate" / "manifest.json", {})
    return run
