"""The grid-split self-intersection test finds exactly the face pairs Open3D's all-pairs test finds."""

import numpy as np
import open3d as o3d

from workbench.generic import meshing
from workbench.generic.meshing import self_intersecting_faces


def _mesh(*spheres):
    m = o3d.geometry.TriangleMesh()
    for radius, resolution, at in spheres:
        m += o3d.geometry.TriangleMesh.create_sphere(radius, resolution).translate(at)
    return m


def test_the_same_faces_as_open3d_all_pairs(monkeypatch):
    m = _mesh((50.0, 30, (0, 0, 0)), (40.0, 25, (45, 10, 5)), (8.0, 10, (0, 0, 49)))  # two overlaps, one grazing the surface
    V, F = np.asarray(m.vertices), np.asarray(m.triangles)
    truth = np.unique(np.asarray(m.get_self_intersecting_triangles()))
    assert len(truth) > 100
    monkeypatch.setattr(meshing, "CELL_FACES", 200)  # many cells: pairs straddle cell borders
    assert np.array_equal(self_intersecting_faces(V, F), truth)


def test_a_clean_mesh_and_shared_vertices_are_no_intersection():
    m = _mesh((50.0, 30, (0, 0, 0)), (20.0, 20, (200, 0, 0)))
    assert len(self_intersecting_faces(np.asarray(m.vertices), np.asarray(m.triangles))) == 0
