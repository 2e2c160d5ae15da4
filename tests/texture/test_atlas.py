"""Atlas rasterisation by ray casting: one triangle per chart texel, exact barycentrics."""

import numpy as np

from tests.support.texture_scenes import sphere_with_atlas
from workbench.texture.atlas import rasterize, surface_samples, texel_centers, uv_to_texel


def _brute_force_counts(UV, FUV, R, margin):
    """Number of triangles whose interior (shrunk by ``margin`` in barycentric terms) holds each texel centre."""
    centers = texel_centers(R).reshape(R, R, 2)
    counts = np.zeros((R, R), dtype=np.int64)
    owner = np.full((R, R), -1, dtype=np.int64)
    T = UV[FUV]
    for f, (a, b, c) in enumerate(T):
        lo = np.floor(np.minimum(np.minimum(a, b), c) * R).astype(int)
        hi = np.ceil(np.maximum(np.maximum(a, b), c) * R).astype(int)
        cols = slice(max(lo[0], 0), min(hi[0], R))
        rows = slice(max(R - hi[1], 0), min(R - lo[1], R))
        p = centers[rows, cols]
        m = np.column_stack([b - a, c - a])
        w = np.linalg.solve(m, (p - a).reshape(-1, 2).T).T
        w0 = 1 - w.sum(axis=1)
        inside = ((w0 > margin) & (w[:, 0] > margin) & (w[:, 1] > margin)).reshape(p.shape[:2])
        counts[rows, cols] += inside
        owner[rows, cols][inside] = f  # basic slicing: a view into owner
    return counts, owner


def test_rasterisation_covers_every_chart_texel_exactly_once():
    V, F, UV, FUV = sphere_with_atlas()
    R = 128
    cov = rasterize(UV, FUV, R)
    strict, owner = _brute_force_counts(UV, FUV, R, 1e-6)
    loose, _ = _brute_force_counts(UV, FUV, R, -1e-6)
    assert strict.max() == 1  # the atlas charts do not overlap
    # Every texel strictly inside a triangle is assigned to exactly that triangle ...
    assert np.array_equal(cov.tri[strict == 1], owner[strict == 1])
    # ... every texel in no triangle is a gutter texel, and edge texels get one of their triangles.
    assert np.all(cov.tri[loose == 0] == -1)
    assert np.all(cov.tri[loose > 0] >= 0)
    assert cov.covered.mean() > 0.3


def test_barycentrics_reproduce_the_texel_centres():
    V, F, UV, FUV = sphere_with_atlas()
    R = 256
    cov = rasterize(UV, FUV, R)
    idx, tri, bary = cov.flat()
    assert np.all(bary >= -1e-6) and np.allclose(bary.sum(axis=1), 1)
    uv = np.einsum("mk,mkd->md", bary, UV[FUV[tri]])
    assert np.abs(uv - texel_centers(R)[idx]).max() < 1e-5
    # Texel coordinates of the centres are the integer (col, row) grid.
    cr = uv_to_texel(texel_centers(R)[idx], R)
    assert np.allclose(cr, np.column_stack([idx % R, idx // R]))


def test_surface_samples_lie_on_the_mesh_with_outward_normals():
    V, F, UV, FUV = sphere_with_atlas()
    cov = rasterize(UV, FUV, 128)
    _, tri, bary = cov.flat()
    P, N = surface_samples(V, F, tri, bary)
    r = np.linalg.norm(P, axis=1)
    assert r.max() <= 100 + 1e-9 and r.min() > 99.0  # chords of a 100 mm sphere
    assert np.allclose(np.linalg.norm(N, axis=1), 1)
    assert np.einsum("md,md->m", N, P / r[:, None]).min() > 0.99


def test_rasterize_is_cached_per_atlas_and_resolution_and_read_only():
    from workbench.texture import atlas

    UV = np.array([[0.1, 0.1], [0.9, 0.1], [0.5, 0.9]])
    FUV = np.array([[0, 1, 2]])
    a = atlas.rasterize(UV, FUV, 64)
    assert atlas.rasterize(UV.copy(), FUV.copy(), 64) is a  # the same atlas: the cached coverage
    assert not a.tri.flags.writeable and not a.bary.flags.writeable
    b = atlas.rasterize(UV * 0.5, FUV, 64)  # another atlas: its own
    assert b is not a and b.covered.sum() < a.covered.sum()
    fresh = atlas._rasterize(UV, FUV, 64)
    assert np.array_equal(fresh.tri, a.tri) and np.array_equal(fresh.bary, a.bary)
