"""Silhouette targets: rim detection and targets that move a too-small sphere onto the true outline."""

import numpy as np
import open3d as o3d

from workbench.core.camera import Camera
from workbench.fit.silhouette_fit import rim_vertices, silhouette_targets, thin
from workbench.core.rayscene import RayScene


def _sphere(r):
    m = o3d.geometry.TriangleMesh.create_sphere(radius=r, resolution=48)
    return np.asarray(m.vertices), np.asarray(m.triangles)


def _camera(azimuth_deg, size=256):
    a = np.deg2rad(azimuth_deg)
    fwd = -np.array([np.sin(a), 0.0, np.cos(a)])
    down = np.array([0.0, -1.0, 0.0])
    R = np.vstack([np.cross(down, fwd), down, fwd])
    c = -600.0 * fwd
    K = np.array([[500.0, 0, (size - 1) / 2], [0, 500.0, (size - 1) / 2], [0, 0, 1]])
    return Camera(name=f"c{azimuth_deg}", width=size, height=size, K=K, R=R, t=-R @ c)


def _mask(V, F, cam):
    uv = cam.pixel_grid()
    return RayScene(V, F).cast(cam.center, cam.rays(uv)).hit.reshape(cam.height, cam.width)


def test_rim_of_a_sphere_is_its_tangent_circle():
    V, F = _sphere(80.0)
    C = np.array([0.0, 0.0, 600.0])
    rim = rim_vertices(V, F, C)
    # Tangent circle seen from C: (p - C) . p = 0 -> p_z = r^2 / 600.
    assert len(rim) > 40
    assert np.abs(V[rim, 2] - 80.0**2 / 600.0).max() < 8.0


def test_targets_move_a_small_sphere_onto_the_true_outline():
    Vt, Ft = _sphere(80.0)
    V, F = _sphere(74.0)
    cams = [_camera(a) for a in (-30, 0, 30)]
    masks = [_mask(Vt, Ft, c) for c in cams]
    st = silhouette_targets(V, F, np.ones(len(V), bool), cams, masks, max_px=40)
    assert len(st.vertices) > 30 and all(n > 0 for n in st.per_camera.values())
    r_before = np.linalg.norm(V[st.vertices], axis=1)
    r_after = np.linalg.norm(st.targets, axis=1)
    assert np.abs(r_before - 80).mean() > 5.0
    assert np.abs(r_after - 80).mean() < 1.5  # on the true outline's rays, near the true rim


def test_thin_keeps_centres_apart_and_off_the_landmarks():
    V = np.random.default_rng(0).uniform(0, 60, size=(500, 3))
    idx = np.arange(500)
    keep = thin(V, idx, np.array([0]), 10.0)
    chosen = V[idx[keep]]
    assert not keep[0] and 5 < keep.sum() < 300
    d = np.linalg.norm(chosen[:, None] - chosen[None], axis=2) + np.eye(len(chosen)) * 1e9
    assert np.all(np.linalg.norm(chosen - V[0], axis=1) > 10.0) and d.min() > 0


def test_refine_with_silhouettes_reduces_the_error():
    from dataclasses import dataclass, replace

    from workbench.fit.model_fit import fit_model

    @dataclass(frozen=True)
    class Ball:
        V: np.ndarray
        F: np.ndarray
        landmarks: dict
        regions: dict

        def warp(self, f):
            return replace(self, V=f(self.V))

    from workbench.fit.silhouette_fit import SilhouetteRounds, refine_with_silhouettes

    V, F = _sphere(74.0)
    Vt, Ft = V * np.array([1.15, 1.0, 1.0]), F  # the truth: wider than the generic
    rng = np.random.default_rng(2)
    lm = {str(i): int(k) for i, k in enumerate(rng.choice(np.flatnonzero(V[:, 2] > 40), 8, replace=False))}
    ball = Ball(V, F, lm, {"face": np.arange(len(V))})
    pts = {n: Vt[k] * 0.98 for n, k in lm.items()}  # landmarks say "a bit smaller": a similarity error
    fitted, fit = fit_model(ball, pts)
    cams = [_camera(a) for a in (-30, 0, 30)]
    masks = [_mask(Vt, Ft, c) for c in cams]
    refined, fit2, info = refine_with_silhouettes(ball, fit, cams, masks, SilhouetteRounds(rounds=2, smoothing=5.0, spacing_mm=15.0))
    scene = RayScene(Vt, Ft)
    assert info["rounds"][0]["targets"] > 10
    assert np.median(scene.distance(refined.V)) < 0.7 * np.median(scene.distance(fitted.V))
    np.testing.assert_allclose(fit2(fit.source), fit.target, atol=1e-3)  # landmarks still followed
