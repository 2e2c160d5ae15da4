"""The silhouette warp: hull points onto the mask outline, reference points in place."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from workbench.texture.silhouette import (
    fit_silhouette_warp,
    hull_vertices,
    mask_outline,
    texel_displacement,
    vertex_displacement,
)


def _disc_mask(radius=100.0, center=(200.0, 210.0), size=(400, 420)):
    H, W = size
    y, x = np.mgrid[:H, :W]
    return (x - center[0]) ** 2 + (y - center[1]) ** 2 <= radius**2


def _disc_points(radius, center=(200.0, 210.0), n=4000, seed=0):
    rng = np.random.default_rng(seed)
    r = radius * np.sqrt(rng.random(n))
    a = rng.random(n) * 2 * np.pi
    ring = np.linspace(0, 2 * np.pi, 180, endpoint=False)
    pts = np.vstack([np.column_stack([r * np.cos(a), r * np.sin(a)]), radius * np.column_stack([np.cos(ring), np.sin(ring)])])
    return pts + center


def test_hull_points_land_on_the_outline_and_references_stay():
    mask = _disc_mask()
    uv = _disc_points(110.0)  # the "fitted model" projects 10 px too large
    warp = fit_silhouette_warp(uv, mask, band_frac=0.2)  # band 22 px: the 10 px gap is not capped
    assert warp.capped == 0
    outline = mask_outline(mask)
    moved = warp(uv[hull_vertices(uv)])
    # Every hull vertex goes exactly to its nearest outline pixel (exact interpolation) ...
    assert np.abs(moved - warp.targets).max() < 1e-6
    assert cKDTree(outline).query(moved)[0].max() < 1e-6
    assert np.abs(np.linalg.norm(moved - [200, 210], axis=1) - 100).max() < 1.5
    # ... reference points do not move, and the interior barely does.
    assert len(warp.references) >= 10
    assert np.abs(warp(warp.references) - warp.references).max() < 1e-6
    inner = uv[np.linalg.norm(uv - [200, 210], axis=1) < 60]
    assert np.abs(warp(inner) - inner).max() < 1.0
    # The references sit at least one band inside the hull.
    assert np.linalg.norm(warp.references - [200, 210], axis=1).max() <= 110 - warp.band_px + 1e-6


def test_the_warp_also_pulls_a_too_small_projection_out_to_the_outline():
    mask = _disc_mask()
    uv = _disc_points(92.0)
    warp = fit_silhouette_warp(uv, mask, band_frac=0.2)
    r = np.linalg.norm(warp(uv[hull_vertices(uv)]) - [200, 210], axis=1)
    assert np.abs(r - 100).max() < 1.5


def test_large_gaps_are_capped_and_counted():
    mask = _disc_mask(radius=40.0)
    uv = _disc_points(110.0)
    warp = fit_silhouette_warp(uv, mask, band_frac=0.2, max_shift_frac=0.75)
    shift = np.linalg.norm(warp.targets - warp.sources, axis=1)
    assert warp.capped == len(warp.sources)
    assert shift.max() <= 0.75 * warp.band_px + 1e-9


def test_excluded_vertices_are_not_sources():
    mask = _disc_mask()
    uv = _disc_points(110.0)
    lower = uv[:, 1] > 210 + 60  # e.g. a neck: the mask's outline there is a cut, no silhouette
    warp = fit_silhouette_warp(uv, mask, candidates=~lower)
    h = hull_vertices(uv)
    assert len(warp.sources) == np.sum(~lower[h]) < len(h)
    assert not np.any(np.all(np.isin(warp.sources, uv[h[lower[h]]]), axis=1))
    # The kept sources still land on the outline.
    assert np.abs(warp(warp.sources) - warp.targets).max() < 1e-6


def test_empty_mask_is_refused():
    with pytest.raises(ValueError, match="empty"):
        fit_silhouette_warp(_disc_points(50.0), np.zeros((50, 50), dtype=bool))


def test_texel_displacement_interpolates_vertex_displacements():
    mask = _disc_mask()
    uv = _disc_points(108.0, n=300)
    warp = fit_silhouette_warp(uv, mask)
    D = vertex_displacement(warp, np.vstack([uv, [[np.nan, np.nan]]]))
    assert np.all(D[-1] == 0)
    F = np.array([[0, 1, 2], [3, 4, 5]])
    bary = np.array([[1.0, 0.0, 0.0], [0.2, 0.3, 0.5]])
    d = texel_displacement(D, F, np.array([0, 1]), bary)
    assert np.allclose(d[0], D[0])
    assert np.allclose(d[1], 0.2 * D[3] + 0.3 * D[4] + 0.5 * D[5])
