"""A rig folder on disk for the landmark and triangulation stage tests (synthetic, seeded)."""

from __future__ import annotations

import numpy as np

from workbench.core.camera import Camera
from workbench.synth.three_views import observe


def write_rig_folder(folder, cameras: list[Camera], X: np.ndarray, names: list[str], noise_px: float = 0.0, seed: int = 1,
                     edit=None):
    """A rig folder on disk: rig.yaml with prior calibration, landmarks/<cam>.json, ground_truth/landmarks.json.

    ``edit(obs)`` may modify the (V, N, 2) observations before they are written.
    Returns the rig.yaml path.
    """
    from pathlib import Path

    from workbench.io.jsonfile import write_json
    from workbench.landmarks.io import write_landmarks
    from workbench.rig.rigfile import camera_entry, write_rig

    folder = Path(folder)
    (folder / "landmarks").mkdir(parents=True, exist_ok=True)
    (folder / "ground_truth").mkdir(exist_ok=True)
    obs = observe(cameras, X, noise_px, seed)
    if edit is not None:
        edit(obs)
    entries = []
    for cam, o in zip(cameras, obs):
        pts = {n: xy for n, xy in zip(names, o) if np.all(np.isfinite(xy)) and cam.in_image(xy[None])[0]}
        write_landmarks(folder / "landmarks" / f"{cam.name}.json", pts)
        entries.append(camera_entry(cam, landmarks=f"landmarks/{cam.name}.json"))
    write_json(folder / "ground_truth" / "landmarks.json", {n: [float(v) for v in x] for n, x in zip(names, X)})
    write_rig(folder / "rig.yaml", {"units": "mm", "cameras": entries, "ground_truth": "ground_truth"})
    return folder / "rig.yaml"
