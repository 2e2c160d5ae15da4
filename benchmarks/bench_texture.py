"""Texture bake speed: a 2048x2048 atlas baked from 3 views of the shipped generic head.

Rows: the bake time (atlas rasterisation precomputed: it depends on the generic model's atlas
only and is reused across individuals and bakes), the rasterisation itself, and the rays per
second the bake reaches (occlusion + depth-map rays) next to the raw Open3D RaycastingScene
figure for the same number of coherent rays on the same mesh.

Run alone: ``PYTHONPATH=. python benchmarks/bench_texture.py``. The load average is printed
beside the figures: on a shared machine wall times scale with it (the CPU time less so).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # tiny dense solves; threads only contend

import time
import numpy as np

RES = 2048


def _head():
    from workbench.generic.model import default_card_path, load_model

    m = load_model(default_card_path())
    return m.V, m.F, m.UV, m.FUV


def _camera(name, eye, size=1024, f=2200.0):
    from workbench.rig.camera import Camera

    eye = np.asarray(eye, dtype=np.float64)
    z = -eye / np.linalg.norm(eye)
    x = np.cross(z, [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    R = np.vstack([x, np.cross(z, x), z])
    K = np.array([[f, 0, (size - 1) / 2], [0, f, (size - 1) / 2], [0, 0, 1]])
    return Camera(name, size, size, K, R, -R @ eye, dist=np.array([-0.05, 0.01, 0.0, 0.0]), model="OPENCV")


def _photo(scene, cam):
    d = cam.rays(cam.pixel_grid())
    h = scene.cast(cam.center, d)
    X = cam.center + np.where(h.hit[:, None], h.t[:, None], 0.0) * d
    img = 127.5 + 100 * np.sin(X / 40.0)
    img[~h.hit] = (0, 255, 0)
    shape = (cam.height, cam.width)
    return np.clip(img, 0, 255).astype(np.uint8).reshape(*shape, 3), h.hit.reshape(shape)


def run() -> list[dict]:
    import open3d as o3d

    from workbench.render.scene import RayScene
    from workbench.texture.atlas import rasterize
    from workbench.texture.bake import BakeOptions, View, bake

    V, F, UV, FUV = _head()
    scene = RayScene(V, F)
    cams = [_camera("front", (0, 0, 900)), _camera("left", (640, 0, 640)), _camera("right", (-640, 0, 640))]
    views = [View(c, *_photo(scene, c)) for c in cams]

    t = time.perf_counter()
    cov = rasterize(UV, FUV, RES)
    t_raster = time.perf_counter() - t
    opts = BakeOptions(resolution=RES)
    bake(V, F, UV, FUV, views, BakeOptions(resolution=64))  # warm-up (imports, BVH code paths)
    times, cpu = [], []
    for _ in range(3):
        t, c = time.perf_counter(), time.process_time()
        b = bake(V, F, UV, FUV, views, opts, coverage=cov)
        times.append(time.perf_counter() - t)
        cpu.append(time.process_time() - c)
    t_bake, c_bake = min(times), min(cpu)
    rays = b.stats["rays"]

    # Occlusion queries alone: the front view's front-facing texel points towards its centre,
    # through the workbench (RayScene.occluded via visibility.occluded) and raw Open3D.
    from workbench.texture.atlas import face_normals, surface_samples
    from workbench.texture.visibility import backfacing, occluded

    _, tri, bary = cov.flat()
    P, _ = surface_samples(V, F, tri, bary)
    C = cams[0].center
    P = P[~backfacing(face_normals(V, F), V[F[:, 0]], C)[tri]]
    occluded(scene, P[:1000], C)
    t = time.perf_counter()
    occluded(scene, P, C)
    ours_occ = len(P) / (time.perf_counter() - t)
    raw = o3d.t.geometry.RaycastingScene()
    raw.add_triangles(o3d.core.Tensor(V.astype(np.float32)), o3d.core.Tensor(F.astype(np.uint32)))
    d = (C - P).astype(np.float32)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    rays_t = o3d.core.Tensor(np.ascontiguousarray(np.hstack([P.astype(np.float32), d])))
    raw.test_occlusions(rays_t[:1000], tnear=0.05)
    t = time.perf_counter()
    raw.test_occlusions(rays_t, tnear=0.05)
    raw_occ = len(P) / (time.perf_counter() - t)

    # Raw RaycastingScene: as many coherent camera rays (pinhole grid) on the same mesh.
    cam = cams[0]
    side = int(np.sqrt(rays / 3)) + 1
    rr = o3d.t.geometry.RaycastingScene.create_rays_pinhole(
        intrinsic_matrix=o3d.core.Tensor(cam.K * side / cam.width), extrinsic_matrix=o3d.core.Tensor(cam.cam_from_world), width_px=side, height_px=side)
    raw.cast_rays(rr)
    t = time.perf_counter()
    for _ in range(3):
        raw.cast_rays(rr)
    raw_rate = 3 * side * side / (time.perf_counter() - t)

    return [
        {"figure": f"bake {RES}x{RES} from 3 views (1024^2 images, {len(F)} triangles)", "unit": "s", "ours": round(t_bake, 3), "peer": None, "peer_name": None, "target": "<= 3 s on 2 cores"},
        {"figure": "CPU time of that bake (all threads)", "unit": "s", "ours": round(c_bake, 3), "peer": None, "peer_name": None, "target": None},
        {"figure": "load average (1 min) when measured (2 cores shared)", "unit": "", "ours": round(os.getloadavg()[0], 2), "peer": None, "peer_name": None, "target": None},
        {"figure": f"atlas rasterisation {RES}x{RES} (once per atlas)", "unit": "s", "ours": round(t_raster, 3), "peer": None, "peer_name": None, "target": None},
        {"figure": "occlusion rays per second (texel points -> camera centre)", "unit": "Mrays/s", "ours": round(ours_occ / 1e6, 2), "peer": round(raw_occ / 1e6, 2), "peer_name": "raw RaycastingScene.test_occlusions, same rays", "target": None},
        {"figure": "whole-bake throughput (occlusion + depth-map rays / bake time)", "unit": "Mrays/s", "ours": round(rays / t_bake / 1e6, 2), "peer": round(raw_rate / 1e6, 2), "peer_name": "raw RaycastingScene.cast_rays, coherent", "target": None},
        {"figure": "rays cast per bake", "unit": "Mrays", "ours": round(rays / 1e6, 3), "peer": None, "peer_name": None, "target": None},
    ]


if __name__ == "__main__":
    rows = run()
    w = max(len(r["figure"]) for r in rows)
    print(f"{'figure':<{w}}  {'ours':>10}  {'peer':>10}  unit      target / peer")
    for r in rows:
        peer = "" if r["peer"] is None else f"{r['peer']:>10}"
        print(f"{r['figure']:<{w}}  {r['ours']:>10}  {peer:>10}  {r['unit']:<8}  {r['target'] or ''} {r['peer_name'] or ''}")
