"""The shipped generic head: a closed, outward, self-intersection-free mesh with separate lips."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial.transform import Rotation

from workbench.core.rayscene import RayScene
from workbench.generic.meshing import components, self_intersecting_faces, signed_volume
from workbench.landmarks.scheme import MIRROR


def _edges(F):
    E = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    return E


def test_every_shell_is_closed_manifold_and_outward(generic_model):
    V, F = generic_model.V, generic_model.F
    E = _edges(F)
    _, counts = np.unique(E, axis=0, return_counts=True)
    assert np.all(counts == 2), "every edge must have exactly two faces (closed, edge-manifold)"
    lab = components(F, len(V))
    shells = np.unique(lab)
    assert len(shells) == 3, "skin + two eyeballs"
    for s in shells:
        Fs = F[lab[F[:, 0]] == s]
        assert signed_volume(V, Fs) > 0, "faces must wind outward"
    # outward: rays from far outside hit front faces (normal against the ray)
    scene = RayScene(V, F)
    dirs = np.array([[0, 0, -1], [1, 0, 0], [-1, 0, 0], [0, -1, 0], [0, 0, 1]], dtype=float)
    origins = -dirs * 400 + [0.0, -10.0, 10.0]
    h = scene.cast(origins, dirs)
    assert np.all(h.hit) and np.all(np.sum(h.normal * dirs, axis=1) < 0)


@pytest.mark.slow
def test_no_self_intersections(generic_model):
    assert len(self_intersecting_faces(generic_model.V, generic_model.F)) == 0


def test_eyeballs_sit_inside_the_skin_without_touching_it(generic_model):
    eyes = generic_model.regions["eyeballs"]
    skin_faces = generic_model.F[~np.isin(generic_model.F, eyes).any(axis=1)]
    d = RayScene(generic_model.V, skin_faces).distance(generic_model.V[eyes])
    assert d.min() > 0.5


def _graph_distance(V, F, a, b):
    E = _edges(F)
    w = np.linalg.norm(V[E[:, 0]] - V[E[:, 1]], axis=1)
    G = csr_matrix((np.r_[w, w], (np.r_[E[:, 0], E[:, 1]], np.r_[E[:, 1], E[:, 0]])), shape=(len(V), len(V)))
    return dijkstra(G, indices=[a])[0, b]


def test_lips_are_separate_along_the_mouth_line(generic_model):
    L = generic_model.landmarks
    V, F = generic_model.V, generic_model.F
    for up, low in (("61", "67"), ("62", "66"), ("63", "65")):
        assert L[up] != L[low]
        straight = np.linalg.norm(V[L[up]] - V[L[low]])
        assert straight < 4.0
        # along the surface the two lips only meet around the mouth corners or through the cavity
        assert _graph_distance(V, F, L[up], L[low]) > 15.0


def test_jaw_rotation_opens_the_mouth(generic_model):
    L, V, w = generic_model.landmarks, generic_model.V, generic_model.jaw_weights
    assert w[L["62"]] == 0.0 and w[L["66"]] == 1.0 and w[L["8"]] == 1.0
    assert w[L["30"]] == 0.0 and w[L["27"]] == 0.0
    a0, a1 = generic_model.jaw_axis
    R = Rotation.from_rotvec(np.radians(12.0) * (a1 - a0) / np.linalg.norm(a1 - a0)).as_matrix()
    Vr = a0 + (V - a0) @ R.T
    if Vr[L["8"], 1] > V[L["8"], 1]:  # pick the direction that lowers the chin
        R = R.T
        Vr = a0 + (V - a0) @ R.T
    Vo = V + w[:, None] * (Vr - V)
    gap0 = V[L["62"], 1] - V[L["66"], 1]
    gap1 = Vo[L["62"], 1] - Vo[L["66"], 1]
    assert gap1 > gap0 + 10.0


def test_landmarks_are_distinct_skin_vertices(generic_model):
    idx = list(generic_model.landmarks.values())
    assert len(set(idx)) == len(idx)
    assert not np.isin(idx, generic_model.regions["eyeballs"]).any()


def test_landmarks_are_mirror_symmetric(generic_model):
    P = {k: generic_model.V[i] for k, i in generic_model.landmarks.items()}
    for k, p in P.items():
        q = P[MIRROR[k]]
        assert abs(p[0] + q[0]) < 1.5 and abs(p[1] - q[1]) < 1.5 and abs(p[2] - q[2]) < 1.5, k
    assert P["36"][0] < P["39"][0] < 0 < P["42"][0] < P["45"][0]   # iBUG 36 is the subject's right (x < 0)
    assert P["ear_r_tragus"][0] < -60 and P["ear_l_tragus"][0] > 60


def test_regions_are_plausible(generic_model):
    V, R = generic_model.V, generic_model.regions
    assert np.all(V[R["mouth_cavity"], 2] < V[generic_model.landmarks["62"], 2])
    assert set(R["eyeballs"]).isdisjoint(R["face"]) and set(R["skull"]).isdisjoint(R["face"])
    lm = np.array(list(generic_model.landmarks.values()))
    face_lm = [generic_model.landmarks[str(i)] for i in range(17, 68)]
    assert np.isin(face_lm, R["face"]).mean() > 0.8
    assert not np.isin(lm, R["eyeballs"]).any()
    assert np.argmax(V[:, 1]) in set(R["skull"])  # the top of the head is pinned
    assert np.argmin(V[:, 2]) in set(R["skull"])  # and the back of it
