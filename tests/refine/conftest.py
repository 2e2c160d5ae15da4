"""Rendered scenes shared by the refinement tests (each rendered once for the package)."""

import pytest

from tests.refine.scenes import capture, grid_plane, icosphere, noise_albedo, rig
from workbench.refine.views import make_views

PLANE_OFFSET_MM = 1.3
"""The true plane lies this far in front of the fitted one (z = 0), along its normal +z."""

SPHERE_RADIUS_MM = 50.0
SPHERE_OFFSET_MM = 1.0
"""The true sphere's radius is the fitted one's plus this."""

GAINS = [(1.0, 0.0), (0.8, 12.0), (1.15, -6.0)]
"""Per-camera exposure (gain, offset in grey levels): the views differ by more than the shading."""


@pytest.fixture(scope="package")
def cameras():
    return rig()


@pytest.fixture(scope="package")
def plane_views(cameras):
    V, F = grid_plane(200.0, 200.0, z=PLANE_OFFSET_MM)
    return make_views(cameras, capture(V, F, cameras, noise_albedo(1), GAINS), levels=3)


@pytest.fixture(scope="package")
def sphere_views(cameras):
    V, F = icosphere(6, SPHERE_RADIUS_MM + SPHERE_OFFSET_MM)
    return make_views(cameras, capture(V, F, cameras, noise_albedo(2), GAINS), levels=3)
