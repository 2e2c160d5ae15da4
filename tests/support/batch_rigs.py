"""Small synthetic subjects for the batch tests: one rendered calibration capture (a 3-plane
object, one board view, 640x480) shared by several subject folders, each with its own face
(landmark files of a different seeded head) and ground truth."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

from tests.support.calib_scenes import image_rig, write_image_rig
from workbench.io.jsonfile import write_json
from workbench.io.yamlfile import read_yaml
from workbench.landmarks.io import write_landmarks
from workbench.landmarks.scheme import NAMES
from workbench.rig.rigfile import write_rig
from workbench.synth.three_views import head_points, observe


def write_capture(folder: Path) -> Path:
    """The rig's calibration capture (rig.yaml without faces, calib/, ground_truth/rig.yaml); its folder."""
    write_image_rig(folder, n_boards=1)
    return folder


def write_subject(folder: Path, capture: Path, seed: int) -> Path:
    """A subject captured with the rig of ``capture``: its calibration images and rig document
    copied, landmark files of a seeded head, the head's true landmarks. Returns the rig.yaml path."""
    folder = Path(folder)
    shutil.copytree(capture / "calib", folder / "calib")
    (folder / "ground_truth").mkdir(parents=True)
    (folder / "landmarks").mkdir()
    shutil.copyfile(capture / "ground_truth" / "rig.yaml", folder / "ground_truth" / "rig.yaml")
    X = head_points(len(NAMES), seed=seed)
    cams = image_rig()
    doc = read_yaml(capture / "rig.yaml")
    for cam, entry, obs in zip(cams, doc["cameras"], observe(cams, X, 0.3, seed)):
        pts = {n: xy for n, xy in zip(NAMES, obs) if np.all(np.isfinite(xy)) and cam.in_image(xy[None])[0]}
        write_landmarks(folder / "landmarks" / f"{cam.name}.json", pts)
        entry["landmarks"] = f"landmarks/{cam.name}.json"
    write_json(folder / "ground_truth" / "landmarks.json", {n: [float(v) for v in x] for n, x in zip(NAMES, X)})
    write_rig(folder / "rig.yaml", doc)
    return folder / "rig.yaml"
