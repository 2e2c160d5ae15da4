"""core.topology: components, open boundaries, winding faults, signed volume, compaction; core.mesh.unit_square_uv."""

import numpy as np

from workbench.core.mesh import unit_square_uv
from workbench.core.topology import boundary_loops, compact, components, orientation_faults, signed_volume

TET_V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
TET_F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])  # counter-clockwise seen from outside


def test_a_closed_outward_tetrahedron():
    assert boundary_loops(TET_F, 4) == (0, 0)
    assert orientation_faults(TET_F) == (0, 0)
    assert signed_volume(TET_V, TET_F) == np.float64(1.0 / 6.0)
    assert signed_volume(TET_V, TET_F[:, ::-1]) < 0


def test_open_and_flipped_and_split_meshes():
    assert boundary_loops(TET_F[:3], 4) == (1, 3)  # one face off: a triangle-shaped hole
    F = TET_F.copy()
    F[0] = F[0, ::-1]
    assert orientation_faults(F) == (3, 0)  # the flipped face runs each of its edges as a neighbour does
    two = np.vstack([TET_F, TET_F + 5])  # vertex 4 is in no triangle
    assert components(two, 9).tolist() == [0, 0, 0, 0, 1, 2, 2, 2, 2]
    used, Fc = compact(two, 9)
    assert used.tolist() == [0, 1, 2, 3, 5, 6, 7, 8] and Fc.max() == 7 and np.array_equal(Fc[:4], TET_F)


def test_unit_square_uv_fits_tiles_and_drops_unused():
    UV = np.array([[0.5, 0.5], [1.5, 0.5], [1.5, 0.9], [9.0, 9.0]])
    FUV = np.array([[0, 1, 2]])
    uv, f = unit_square_uv(UV, FUV)
    np.testing.assert_allclose(uv, [[0.25, 0.25], [0.75, 0.25], [0.75, 0.45]])
    assert f.tolist() == [[0, 1, 2]]
    assert np.array_equal(unit_square_uv(UV, FUV, rescale=False)[0], UV[:3])
