"""core.mesh: normals of a known tetrahedron, edges and adjacency, the flip test, triangle quality."""

import numpy as np
import pytest

from workbench.core.mesh import (
    UNDEFINED_NORMAL,
    edge_lengths,
    edges,
    face_areas,
    face_cross,
    face_normals,
    flipped,
    triangle_quality,
    vertex_adjacency,
    vertex_normals,
)

# the unit right tetrahedron, faces wound outward
TET_V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
TET_F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])


def test_tetrahedron_face_normals_and_areas():
    s = 1 / np.sqrt(3)
    assert np.allclose(face_normals(TET_V, TET_F), [[0, 0, -1], [0, -1, 0], [-1, 0, 0], [s, s, s]], atol=1e-15)
    assert np.allclose(face_areas(TET_V, TET_F), [0.5, 0.5, 0.5, np.sqrt(3) / 2])
    assert np.allclose(face_cross(TET_V, TET_F), face_normals(TET_V, TET_F) * 2 * face_areas(TET_V, TET_F)[:, None])


def test_tetrahedron_vertex_normals_are_area_weighted():
    N = vertex_normals(TET_V, TET_F)
    assert np.allclose(np.linalg.norm(N, axis=1), 1.0)
    # the origin: three unit-area-halves facing -x, -y, -z -> (-1, -1, -1) / sqrt(3)
    assert np.allclose(N[0], -np.ones(3) / np.sqrt(3))
    # vertex (1, 0, 0): faces -z (0.5), -y (0.5) and the slanted one (sqrt(3)/2 * (1,1,1)/sqrt(3) = (0.5,0.5,0.5))
    n1 = np.array([0.5, 0.5, 0.5]) + np.array([0, 0, -0.5]) + np.array([0, -0.5, 0])
    assert np.allclose(N[1], n1 / np.linalg.norm(n1))


def test_a_vertex_normal_leans_towards_the_larger_triangle():
    # a hinge along the x axis: a 1 x 1 triangle in z = 0 (normal +z) and a 1 x 3 one in y = 0 (normal +y)
    V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 3]])
    F = np.array([[0, 1, 2], [0, 3, 1]])
    n = np.array([0.0, 3.0, 1.0])
    assert np.allclose(vertex_normals(V, F)[0], n / np.linalg.norm(n), atol=1e-15)


def test_unused_and_degenerate_vertices_get_the_undefined_normal():
    V = np.vstack([TET_V, [[5.0, 5, 5]], [[0, 0, 0], [1, 1, 1], [2, 2, 2]]])
    F = np.vstack([TET_F, [[5, 6, 7]]])  # vertex 4 unused; 5-7 only in a collinear triangle
    N = vertex_normals(V, F)
    for i in (4, 5, 6, 7):
        assert np.array_equal(N[i], UNDEFINED_NORMAL)
    assert np.array_equal(face_normals(V, F)[-1], np.zeros(3))


def test_edges_and_lengths_of_the_tetrahedron():
    E = edges(TET_F)
    assert E.dtype == np.int64 and E.shape == (6, 2)
    assert {tuple(sorted(e)) for e in E.tolist()} == {(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)}
    L = dict(zip(map(lambda e: tuple(sorted(e)), E.tolist()), edge_lengths(TET_V, E)))
    assert L[(0, 1)] == 1.0 and L[(1, 2)] == pytest.approx(np.sqrt(2))


def test_vertex_adjacency_has_the_diagonal_and_is_symmetric():
    F = np.array([[0, 1, 2], [2, 1, 3]])
    A = vertex_adjacency(F, 5).toarray()
    assert (A == A.T).all() and A.diagonal().all()
    assert A[0].tolist() == [True, True, True, False, False]
    assert A[4].tolist() == [False, False, False, False, True]  # unused: only itself


def test_flip_test_on_a_folded_quad():
    V = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
    F = np.array([[0, 1, 2], [0, 2, 3]])
    N0 = face_cross(V, F)
    assert not flipped(N0, V, F).any()
    X = V.copy()
    X[3] = [1.5, -0.5, 0.0]  # vertex 3 pulled across the diagonal 0-2: the second triangle folds over
    assert flipped(N0, X, F).tolist() == [False, True]
    X[3] = [0.0, 1.0, 5.0]  # bent up 79 degrees, not over: still facing the same side
    assert not flipped(N0, X, F).any()
    X[3] = [0.5, 0.5, 0.0]  # squeezed flat onto the diagonal: zero normal, not counted
    assert not flipped(N0, X, F).any()


def test_triangle_quality():
    h = np.sqrt(3) / 2
    V = np.array([[0.0, 0, 0], [1, 0, 0], [0.5, h, 0], [0.5, 1e-3, 0], [2, 0, 0]])
    F = np.array([[0, 1, 2], [0, 1, 3], [0, 1, 4]])
    q = triangle_quality(V, F)
    assert q[0] == pytest.approx(1.0, abs=1e-15)
    assert 0 < q[1] < 0.01 and q[2] == 0.0
    # scale-free
    assert np.allclose(triangle_quality(37.0 * V, F), q)
