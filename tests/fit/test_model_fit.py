"""Model fitting (similarity then RBF) and the surface-error measurement."""

from dataclasses import dataclass, replace
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from workbench.core.figures import summary
from workbench.core.errors import FieldError
from workbench.fit.model_fit import correspondences, fit_landmarks, fit_model, landmark_weights
from workbench.fit.surface_error import error_report, error_scale
from workbench.generic.skin import near_landmarks
from workbench.core.rayscene import RayScene
from workbench.generic.anthropometry import ICT_FACEKIT_IBUG68

ICT_LANDMARKS = list(ICT_FACEKIT_IBUG68)  # ICT-FaceKit README: Multi-PIE 68-point vertex indices (see assets SOURCE.md)
SKIN = 14062  # ICT vertices 0..14061 form the skin shell


@dataclass(frozen=True)
class _Model:
    """The smallest stand-in for GenericModel: vertices, landmarks, one extra point set, warp."""

    V: np.ndarray
    F: np.ndarray
    landmarks: dict
    extra: np.ndarray

    def warp(self, f):
        return replace(self, V=f(self.V), extra=f(self.extra))


def _sphere(r=80.0):
    import open3d as o3d

    m = o3d.geometry.TriangleMesh.create_sphere(radius=r, resolution=40)
    return np.asarray(m.vertices), np.asarray(m.triangles)


def test_fit_model_moves_every_part_with_the_same_map():
    V, F = _sphere()
    idx = np.random.default_rng(1).choice(len(V), 30, replace=False)
    model = _Model(V, F, {f"p{i}": int(k) for i, k in enumerate(idx)}, extra=V[:10] * 0.5)
    R = Rotation.from_rotvec([0.1, 0.2, -0.3]).as_matrix()
    points = {n: 1.2 * V[k] @ R.T + [5, 6, 7] + np.sin(V[k]) for n, k in model.landmarks.items()}
    fitted, fit = fit_model(model, points)
    np.testing.assert_allclose(fitted.V[idx], [points[f"p{i}"] for i in range(30)], atol=1e-8)
    np.testing.assert_allclose(fitted.extra, fit(model.extra), atol=1e-12)
    assert fit.similarity.scale == pytest.approx(1.2, rel=0.05)
    assert fit.residuals().max() < 1e-8 and fit.similarity_residuals().max() > 0.1


def test_similarity_part_is_exact_for_a_similar_target():
    V, _ = _sphere()
    src = V[::50]
    R = Rotation.from_rotvec([0.4, -0.2, 0.9]).as_matrix()
    fit = fit_landmarks(src, 0.9 * src @ R.T + 3.0)
    assert fit.similarity_residuals().max() < 1e-9
    assert np.abs(fit.rbf.coeffs).max() < 1e-9


def test_correspondences_by_name_and_subset():
    V = np.arange(30.0).reshape(10, 3)
    lm = {"a": 0, "b": 3, "c": 5}
    names, src, dst = correspondences(lm, V, {"c": np.ones(3), "a": np.zeros(3), "z": np.ones(3)})
    assert names == ("a", "c") and np.array_equal(src, V[[0, 5]]) and np.array_equal(dst[1], np.ones(3))
    assert correspondences(lm, V, {"a": np.zeros(3), "c": np.ones(3)}, subset=["c"])[0] == ("c",)
    with pytest.raises(FieldError):
        correspondences(lm, V, {"a": np.zeros(3)}, subset=["b"])
    with pytest.raises(FieldError):
        correspondences(lm, V, {"q": np.zeros(3)})


def test_landmark_weights_are_inverse_variance_with_median_one():
    w = landmark_weights(np.array([1.0, 2.0, 0.5]))
    np.testing.assert_allclose(w, [1.0, 0.25, 4.0])


def test_surface_error_of_a_scaled_sphere():
    V, F = _sphere(r=80.0)
    scene = RayScene(V, F)
    d, figs = error_report(V * 1.05, scene, {"all": np.ones(len(V), bool), "top": V[:, 1] > 40})
    assert figs["all"]["median"] == pytest.approx(4.0, abs=0.05)  # 5 % of 80 mm
    assert figs["top"]["max"] <= figs["all"]["max"] + 1e-9
    assert np.isfinite(d).all()
    assert set(summary(np.array([]))) == {"median", "p95", "max"}


def test_near_landmarks_and_colors():
    V = np.array([[0, 0, 0], [10, 0, 0], [30, 0, 0]], float)
    assert near_landmarks(V, np.zeros((1, 3)), 25.0).tolist() == [True, True, False]
    d = np.array([0.0, 10.0, np.nan])
    c = error_scale(d, vmax_mm=5.0).colours(d)
    assert c.dtype == np.uint8 and c.shape == (3, 3)
    assert c[0].sum() < c[1].sum() and (c[2] == 128).all()
    spread = np.linspace(0.0, 1.0, 1001)
    spread[-40:] = 50.0  # 4 % outliers do not set the top of the scale
    auto = error_scale(spread)
    assert auto.vmax == pytest.approx(0.95) and auto.unit == "mm" and "95th percentile" in auto.note


@pytest.fixture(scope="module")
def ict():
    from tests.support.paths import asset

    from workbench.io.mesh import read_mesh

    V0, F0 = read_mesh(asset("ict_facekit", "generic_neutral_mesh.obj"))
    V1, _ = read_mesh(asset("ict_facekit", "identities", "ict_identity_seed1.obj"))
    F = F0[np.all(F0 < SKIN, axis=1)]
    return 10.0 * V0[:SKIN], 10.0 * V1[:SKIN], F  # cm -> mm


def test_ict_identity_fit_beats_similarity(ict):
    """ICT neutral fitted to an ICT identity through its 68 landmarks: inner face < 1 mm median."""
    V0, V1, F = ict
    fit = fit_landmarks(V0[ICT_LANDMARKS], V1[ICT_LANDMARKS])
    scene = RayScene(V1, F)
    Vs = fit.similarity(V0)
    inner = near_landmarks(Vs, Vs[ICT_LANDMARKS], 25.0)
    masks = {"inner": inner, "head": np.ones(len(V0), bool)}
    _, rbf = error_report(fit(V0), scene, masks)
    _, sim = error_report(Vs, scene, masks)
    assert rbf["inner"]["median"] < 0.75 and rbf["inner"]["p95"] < 2.5
    assert rbf["inner"]["median"] < 0.7 * sim["inner"]["median"]
    assert rbf["head"]["median"] < sim["head"]["median"]
    np.testing.assert_allclose(fit(V0[ICT_LANDMARKS]), V1[ICT_LANDMARKS], atol=1e-8)
