"""Renderer throughput: rays per second of ``workbench.render`` vs raw Open3D ``cast_rays``.

Both cast the same rays (a 1024 x 1024 distorted camera at 1 m looking at the shipped generic
head, supersample 2 = 4.2 M colour rays + 1 M geometry rays). "ours" is the full render
(rays, geometry buffers, normals, procedural albedo, shading, anti-aliasing) per ray cast;
the peer is Open3D's RaycastingScene.cast_rays alone on the same rays. A second row times the
render with a constant colour (no albedo function), a third the ray generation (Camera.rays
with distortion undone, cold cache).
"""

from __future__ import annotations

import numpy as np
import open3d as o3d

from benchmarks.timing import best_of
from workbench.core import rayscene as ray_dirs
from workbench.core.camera import Camera
from workbench.core.rayscene import camera_directions
from workbench.render.raycast import Scene, Surface
from workbench.render.views import look_at


def _setup():
    from workbench.synth.subject import generic_subject

    subject = generic_subject()
    from workbench.synth.rig import head_target

    target = head_target(subject)
    R, t = look_at(target + np.array([0.0, 0.0, 1000.0]), target)
    f = 2.9 * 1024
    K = np.array([[f, 0, 511.5], [0, f, 511.5], [0, 0, 1.0]])
    cam = Camera("bench", 1024, 1024, K, R, t, np.array([-0.05, 0.02, 2e-4, -1e-4]), "OPENCV")
    return subject, cam


def run() -> list[dict]:
    subject, cam = _setup()
    s = 2
    ray_dirs._DIR_CACHE.clear()
    t_rays, _ = best_of(lambda: (ray_dirs._DIR_CACHE.clear(), camera_directions(cam, s), camera_directions(cam, 1)), repeat=1)
    n_rays = cam.width * cam.height * (s * s + 1)

    textured = Scene([subject.surface()])
    plain = Scene([Surface(subject.V, subject.F)])
    textured.render(cam, supersample=s)  # warm: BVH + ray cache
    plain.render(cam, supersample=s)
    t_ours, _ = best_of(lambda: textured.render(cam, supersample=s))
    t_plain, _ = best_of(lambda: plain.render(cam, supersample=s))

    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(subject.V.astype(np.float32)), o3d.core.Tensor(subject.F.astype(np.uint32)))
    d = np.vstack([camera_directions(cam, s), camera_directions(cam, 1)])
    rays = o3d.core.Tensor(np.hstack([np.broadcast_to(cam.center.astype(np.float32), d.shape), d]).astype(np.float32))
    scene.cast_rays(rays)
    t_raw, _ = best_of(lambda: scene.cast_rays(rays))

    rate = lambda t: n_rays / t / 1e6
    return [
        {"figure": "render rays/s (procedural albedo, 1024^2 x s=2)", "unit": "M rays/s", "ours": rate(t_ours),
         "peer": rate(t_raw), "peer_name": "Open3D RaycastingScene.cast_rays (same rays)", "target": None},
        {"figure": "render rays/s (constant colour)", "unit": "M rays/s", "ours": rate(t_plain),
         "peer": rate(t_raw), "peer_name": "Open3D RaycastingScene.cast_rays (same rays)", "target": None},
        {"figure": "ray generation (distortion undone, cold cache)", "unit": "M rays/s", "ours": rate(t_rays),
         "peer": None, "peer_name": None, "target": None},
        {"figure": "render wall time per 1024^2 image (procedural albedo)", "unit": "s", "ours": t_ours,
         "peer": None, "peer_name": None, "target": "< 5 s on 2 cores"},
    ]


if __name__ == "__main__":
    from benchmarks.run import table

    print(table([{"bench": "render", **r} for r in run()]))
