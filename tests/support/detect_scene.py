"""A rendered ICT-FaceKit head with painted brows, lips and irises, for the detection tests.

The head is read from ``../shared/assets`` (skipped by the caller when absent), scaled from cm
to mm and shifted so the origin sits near the centre of the head. Ground truth: the 68 iBUG
landmark vertices listed in the asset's SOURCE.md (ICT-FaceKit README), projected through the
same :class:`Camera` the renderer casts rays with, and the rendered silhouette as the mask.
The painting only gives the detector the cues a real face has (brows, lip colour, irises); it is
placed from the same landmark vertices, so "true" positions keep ICT's definition.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from workbench.generic.anthropometry import ICT_FACEKIT_IBUG68

from workbench.synth.three_views import view_camera

from tests.support.paths import ASSETS

ICT = ASSETS / "ict_facekit"

ICT_IBUG68 = tuple(ICT_FACEKIT_IBUG68)
"""ICT-FaceKit vertex index of each iBUG-68 landmark (from the ICT-FaceKit README)."""

SKIN = 14062  # vertices 0..14061: face, scalp, ears, neck, sockets (one shell)
EYES = (21451, 24591)
SHIFT = np.array([0.0, 20.0, 10.0])  # mm: head centre to the origin


def available() -> bool:
    return (ICT / "identities" / "ict_identity_seed1.obj").is_file()


@dataclass
class Head:
    V: np.ndarray  # (#V, 3) mm
    F: np.ndarray  # (#F, 3)
    colors: np.ndarray  # (#V, 3) in [0, 1]
    landmarks: np.ndarray  # (68, 3) mm, iBUG order


def load_head(seed: int | None = 1) -> Head:
    """ICT identity ``seed`` (1-4), or the neutral (mean) head for None."""
    from workbench.io.mesh import read_mesh

    path = ICT / "generic_neutral_mesh.obj" if seed is None else ICT / "identities" / f"ict_identity_seed{seed}.obj"
    V, F = read_mesh(path)
    V = V * 10.0 - SHIFT
    keep = np.all(F < SKIN, axis=1) | np.all((F >= EYES[0]) & (F < EYES[1]), axis=1)
    F = F[keep]
    L = V[list(ICT_IBUG68)]
    return Head(V, F, _paint(V, L), L)


def _paint(V: np.ndarray, L: np.ndarray) -> np.ndarray:
    from matplotlib.path import Path as Poly

    col = np.tile([0.86, 0.66, 0.55], (len(V), 1))
    skin = np.arange(SKIN)
    front = V[skin, 2] > L[30, 2] - 60.0
    # Brows: a band whose upper edge holds the brow landmarks (iBUG marks the upper edge).
    for a, b in ((17, 22), (22, 27)):
        P = L[a:b]
        for p, q in zip(P[:-1], P[1:]):
            d = q[:2] - p[:2]
            s = np.clip(((V[skin, :2] - p[:2]) @ d) / (d @ d), 0, 1)
            foot = p + s[:, None] * (q - p)
            dy = V[skin, 1] - foot[:, 1]
            dx = np.linalg.norm(V[skin][:, [0, 2]] - foot[:, [0, 2]], axis=1)
            sel = front & (dy > -6.0) & (dy < 1.0) & (dx < 6.0)
            col[skin[sel]] = [0.32, 0.22, 0.16]
    # Lips: inside the outer lip contour (48..59) seen from the front.
    lips = Poly(L[48:60, :2]).contains_points(V[skin, :2]) & (V[skin, 2] > L[51, 2] - 15.0)
    col[skin[lips]] = [0.72, 0.38, 0.38]
    # Eyeballs: white sclera, dark iris facing forward.
    eye = np.arange(*EYES)
    for side in (V[eye, 0] > 0, V[eye, 0] <= 0):
        e = eye[side]
        d = V[e] - V[e].mean(axis=0)
        cosz = d[:, 2] / np.maximum(np.linalg.norm(d, axis=1), 1e-9)
        col[e] = [0.92, 0.92, 0.9]
        col[e[cosz > 0.93]] = [0.28, 0.18, 0.12]
    return col


def cameras(size: int = 1024, f: float | None = None, distance: float = 600.0, yaws=(-30.0, 0.0, 30.0)):
    """Cameras on a horizontal arc looking at the head (names right/front/left by yaw sign)."""
    f = 2000.0 * size / 1024 if f is None else f
    names = {-1: "right", 0: "front", 1: "left"}
    out = []
    for yaw in yaws:
        a = np.radians(yaw)
        name = names[int(np.sign(yaw))] if len(yaws) <= 3 else f"cam{len(out)}"
        out.append(view_camera(name, (distance * np.sin(a), 40.0, distance * np.cos(a)), f=f, size=(size, size)))
    return out


def render_views(head: Head, cams, supersample: int = 2, background=(90, 100, 110)):
    """Render every camera: list of (rgb uint8, mask bool, true 2D landmarks (68, 2) px, NaN if hidden)."""
    from workbench.render.raycast import Scene, Surface

    scene = Scene([Surface(head.V, head.F, vertex_colors=head.colors)])
    out = []
    for cam in cams:
        r = scene.render(cam, supersample=supersample, background=background)
        uv, _ = cam.project(head.landmarks)
        d = head.landmarks - cam.center
        t = np.linalg.norm(d, axis=1)
        hidden = scene.rays.occluded(np.broadcast_to(cam.center, d.shape), d / t[:, None], tfar=t - 1.0)
        uv[hidden] = np.nan
        out.append((r.rgb, r.mask, uv))
    return out


_CACHE: dict = {}


def rendered(seed: int = 1, size: int = 512, background: str | None = None):
    """(head, cameras, views) rendered once per test session (see :func:`render_views`).

    ``background``: None for a flat grey, or the name of an OpenCV sample photo in
    ``opencv_stereo`` (a cluttered scene behind the head).
    """
    key = (seed, size, background)
    if key not in _CACHE:
        head = load_head(seed)
        cams = cameras(size)
        bg = (90, 100, 110)
        if background is not None:
            from workbench.io.images import read_image
            import cv2

            bg = cv2.resize(read_image(ASSETS / "opencv_stereo" / background), (size, size), interpolation=cv2.INTER_AREA)
        _CACHE[key] = (head, cams, render_views(head, cams, supersample=1, background=bg))
    return _CACHE[key]
