"""Texture bake speed: a 2048x2048 atlas baked from 3 views of the shipped generic head.

Rows: the bake time (atlas rasterisation precomputed: it depends on the generic model's atlas
only and is reused across individuals and bakes), the rasterisation itself, and the rays per
second the bake reaches (occlusion + depth-map rays) next to the raw Open3D RaycastingScene
figure for the same number of coherent rays on the same mesh. Memory rows: the peak RSS of a
fresh process that bakes the texture stage's two variants (warp on and off) at 2048^2 and
4096^2 as the stage does (atlas rasterisation included), and how much of it the bake adds over
the process before it.

Run alone: ``python -m benchmarks.bench_texture`` (``--memory R``: one such
process, printing its figures and the bakes' SHA-256 as JSON). The load average is printed
beside the figures: on a shared machine wall times scale with it (the CPU time less so).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # tiny dense solves; threads only contend

import time
import numpy as np

RES = 2048
MEMORY_RES = (2048, 4096)
MEMORY_LIMIT_MB = 4096
ROOT = Path(__file__).resolve().parents[1]


def _head():
    from workbench.generic.model import default_card_path, load_model

    m = load_model(default_card_path())
    return m.V, m.F, m.UV, m.FUV


def _camera(name, eye, size=1024, f=2200.0):
    from workbench.render.views import look_at
    from workbench.core.camera import Camera

    R, t = look_at(eye, np.zeros(3))
    K = np.array([[f, 0, (size - 1) / 2], [0, f, (size - 1) / 2], [0, 0, 1]])
    return Camera(name, size, size, K, R, t, dist=np.array([-0.05, 0.01, 0.0, 0.0]), model="OPENCV")


def _photo(scene, cam):
    d = cam.rays(cam.pixel_grid())
    h = scene.cast(cam.center, d)
    X = cam.center + np.where(h.hit[:, None], h.t[:, None], 0.0) * d
    img = 127.5 + 100 * np.sin(X / 40.0)
    img[~h.hit] = (0, 255, 0)
    shape = (cam.height, cam.width)
    return np.clip(img, 0, 255).astype(np.uint8).reshape(*shape, 3), h.hit.reshape(shape)


def _views(V, F):
    from workbench.core.rayscene import RayScene
    from workbench.texture.bake import View

    scene = RayScene(V, F)
    cams = [_camera("front", (0, 0, 900)), _camera("left", (640, 0, 640)), _camera("right", (-640, 0, 640))]
    return scene, cams, [View(c, *_photo(scene, c)) for c in cams]


def _rss_mb() -> float:
    """Resident set size of this process now, MB (Linux /proc)."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def memory_child(res: int) -> dict:
    """In this process: bake the stage's two variants (warp on, off) at ``res`` as the texture
    stage does (the bake rasterises the atlas itself); figures + digests."""
    import hashlib

    from workbench.texture.bake import BakeOptions, bake_variants

    V, F, UV, FUV = _head()
    _, _, views = _views(V, F)
    before = _rss_mb()
    t = time.perf_counter()
    bakes = bake_variants(V, F, UV, FUV, views, [BakeOptions(resolution=res), BakeOptions(resolution=res, silhouette_warp=False)])
    wall = time.perf_counter() - t
    h = hashlib.sha256()
    for b in bakes:
        for a in (b.texture, b.sampled, b.source, b.confidence):
            h.update(a.tobytes())
        h.update(json.dumps(b.stats, sort_keys=True).encode())
    import resource

    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # Linux: kB
    return {"resolution": res, "peak_rss_mb": round(peak, 1), "rss_before_mb": round(before, 1), "bake_s": round(wall, 3),
            "sha256": h.hexdigest()}


def memory(res: int) -> dict:
    """The figures of :func:`memory_child` run in a fresh process (so its peak RSS is the bake's)."""
    p = subprocess.run([sys.executable, "-m", "benchmarks.bench_texture", "--memory", str(res)], capture_output=True, text=True, cwd=ROOT)
    if p.returncode:
        raise RuntimeError(f"bake at {res}^2 failed: {p.stderr.strip()[-500:]}")
    return json.loads(p.stdout.strip().splitlines()[-1])


def run() -> list[dict]:
    import open3d as o3d

    from workbench.texture.atlas import rasterize
    from workbench.texture.bake import BakeOptions, bake

    V, F, UV, FUV = _head()
    scene, cams, views = _views(V, F)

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
    from workbench.core.mesh import face_normals
    from workbench.texture.atlas import surface_samples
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
    ] + [row for res in MEMORY_RES for row in _memory_rows(memory(res))]


def _memory_rows(m: dict) -> list[dict]:
    res = m["resolution"]
    what = f"bake {res}x{res}, warp on + off, 3 views"
    return [
        {"figure": f"peak RSS of a process that does a {what}", "unit": "MB", "ours": m["peak_rss_mb"], "peer": None, "peer_name": None,
         "target": f"<= {MEMORY_LIMIT_MB} MB" if res >= 4096 else None},
        {"figure": f"  of which the bake (peak - RSS before it; rasterisation included), {res}x{res}", "unit": "MB", "ours": round(m["peak_rss_mb"] - m["rss_before_mb"], 1),
         "peer": None, "peer_name": None, "target": None},
    ]


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--memory":
        print(json.dumps(memory_child(int(sys.argv[2]))))
        sys.exit(0)
    from benchmarks.run import table

    print(table([{"bench": "texture", **r} for r in run()]))
