"""Synthetic cameras and points for the landmark/triangulation tests (no files, seeded)."""

from __future__ import annotations

import numpy as np

from workbench.core.camera import Camera

DIST = np.array([-0.12, 0.05, 1e-3, -5e-4])


def look_at(name: str, centre, target=(0.0, 0.0, 0.0), f: float = 1500.0, size=(1024, 1024), dist=DIST) -> Camera:
    """A camera at ``centre`` (mm) looking at ``target``, world +y up, OPENCV distortion."""
    C = np.asarray(centre, float)
    z = np.asarray(target, float) - C
    z /= np.linalg.norm(z)
    down = np.array([0.0, -1.0, 0.0])
    y = down - (down @ z) * z
    y /= np.linalg.norm(y)
    x = np.cross(y, z)
    R = np.stack([x, y, z])
    K = np.array([[f, 0, size[0] / 2 - 0.5 + 7.3], [0, f * 1.002, size[1] / 2 - 0.5 - 4.1], [0, 0, 1]])
    return Camera(name, size[0], size[1], K, R, -R @ C, np.asarray(dist, float), "OPENCV")


def three_cameras(distance: float = 600.0) -> list[Camera]:
    out = []
    for name, yaw in (("right", -35.0), ("front", 0.0), ("left", 35.0)):
        a = np.radians(yaw)
        out.append(look_at(name, (distance * np.sin(a), 40.0, distance * np.cos(a))))
    return out


def head_points(n: int, seed: int = 0) -> np.ndarray:
    """(n, 3) points on the front half of a head-sized ellipsoid, mm."""
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(n, 3))
    d[:, 2] = np.abs(d[:, 2])
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return d * np.array([75.0, 100.0, 90.0])


def observe(cameras: list[Camera], X: np.ndarray, noise_px: float = 0.0, seed: int = 1) -> np.ndarray:
    """(V, N, 2) distorted pixel observations with optional Gaussian noise."""
    rng = np.random.default_rng(seed)
    obs = np.stack([c.project(X)[0] for c in cameras])
    return obs + noise_px * rng.normal(size=obs.shape)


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


class FakeContext:
    """The attributes of ``workbench.pipeline.StageContext`` the landmark stages use."""

    def __init__(self, out, rig, inputs=None, cameras=None):
        import logging

        self.out, self.rig, self.inputs = out, rig, inputs or {}
        self._cameras = cameras
        self.log = logging.getLogger("workbench.test")
        out.mkdir(parents=True, exist_ok=True)

    def input(self, stage):
        from workbench.stages import READERS

        return READERS[stage](self.inputs[stage]) if stage in self.inputs else None

    def cameras(self):
        return self._cameras if self._cameras is not None else self.rig.cameras()

    def progress(self, iterable, total=None, description=""):
        return iterable
