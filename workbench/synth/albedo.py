"""Procedural skin albedo: a solid texture over 3D position, guided by the 3D landmarks.

``skin_albedo(landmarks, params)`` returns a function ``(N, 3) world points -> (N, 3) RGB`` that
colours any head in the head frame (+y up, +z out of the face) — with or without UVs — from
its iBUG-68 landmarks alone:

- skin tone (light .. dark, one parameter) with a little redness on the cheeks;
- lips: inside the outer lip contour (48-59) seen from the front, redder and darker, with a
  dark mouth line inside the inner contour (60-67);
- brows: a tapered band hanging below 17-21 / 22-26, dark, streaked by anisotropic noise. The
  landmarks are the brow's **upper edge**, as in the iBUG-68 / 300-W markup (Sagonas et al.,
  300 Faces in-the-Wild, 2013: five points per brow along its upper contour, outer end to inner
  end), the convention the dlib predictor was trained on; the band is ``BROW_HALF`` mm thick
  (x2) at the inner end, tapering to the tail;
- eyes: inside the eye contours (36-41 / 42-47) sclera, an iris disc (with a pupil) centred in
  the eye opening, a dark lash line along the upper lid;
- hair: an optional cap above a hairline one "face third" above the brows, falling to the nape;
- low-amplitude band-limited noise (3 octaves, 1-12 mm) everywhere, so that every
  patch of skin has texture to match and sample.

The regions are 2D tests on the frontal projection (x, y), restricted to points in front of the
relevant landmarks (z), so the back of the head never gets lips. Everything is a pure function
of the points, the landmarks and the parameters (noise from seeded tables): deterministic.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.ndimage import gaussian_filter, map_coordinates

from workbench.render.raycast import AlbedoFn

TONES = np.array([[0.93, 0.76, 0.66], [0.84, 0.64, 0.51], [0.70, 0.50, 0.37], [0.47, 0.32, 0.23]])
"""Skin tone palette, light to dark (sRGB in [0, 1]); ``tone`` in [0, 1] interpolates along it."""

HAIR = np.array([[0.09, 0.07, 0.06], [0.25, 0.16, 0.10], [0.55, 0.40, 0.24], [0.75, 0.62, 0.42]])
"""Hair colours: black, dark brown, light brown, blond."""

BROW_HALF = (4.0, 2.0)
"""Half-thickness of a brow, mm: at the inner end (21 / 22) and the tail (17 / 26)."""

IRIS = np.array([[0.30, 0.18, 0.10], [0.22, 0.36, 0.50], [0.30, 0.38, 0.22], [0.45, 0.30, 0.15]])
"""Iris colours: brown, blue, green, hazel."""


@dataclass(frozen=True)
class SkinParams:
    """Parameters of the procedural albedo.

    tone : skin tone in [0, 1] (0 light, 1 dark). hair, iris : RGB in [0, 1] (hair None: bald).
    noise : relative amplitude of the skin noise. seed : noise seed.
    """

    tone: float = 0.3
    hair: tuple[float, float, float] | None = tuple(HAIR[1])
    iris: tuple[float, float, float] = tuple(IRIS[0])
    noise: float = 0.06
    seed: int = 0

    @property
    def skin(self) -> np.ndarray:
        x = np.clip(self.tone, 0, 1) * (len(TONES) - 1)
        i = min(int(x), len(TONES) - 2)
        return TONES[i] + (x - i) * (TONES[i + 1] - TONES[i])


def random_skin(seed: int) -> SkinParams:
    """Skin parameters drawn from ``numpy.random.default_rng(seed)`` (tone, hair, iris)."""
    rng = np.random.default_rng([seed, 0x5EED])
    hair = None if rng.random() < 0.1 else tuple(float(c) for c in HAIR[rng.integers(len(HAIR))])
    return SkinParams(
        tone=float(rng.random()),
        hair=hair,
        iris=tuple(float(c) for c in IRIS[rng.integers(len(IRIS))]),
        noise=0.06,
        seed=int(seed),
    )


def skin_albedo(landmarks: dict[str, np.ndarray], params: SkinParams = SkinParams()) -> AlbedoFn:
    """The solid-texture albedo of a head.

    Parameters
    ----------
    landmarks : name -> (3,) point in the head frame, mm (iBUG names "0".."67"; missing groups
        simply lose their feature).
    params : :class:`SkinParams`.

    Returns
    -------
    ``albedo(P)``: (N, 3) world points, mm -> (N, 3) float64 RGB in [0, 1].
    """
    L = {k: np.asarray(v, dtype=np.float64) for k, v in landmarks.items()}
    features = _features(L)
    skin = params.skin

    def albedo(P: np.ndarray) -> np.ndarray:
        P = np.asarray(P, dtype=np.float64)
        seed = params.seed
        n = (
            0.5 * _value_noise(P / 12.0, seed)
            + 0.3 * _value_noise(P / 3.0, seed + 1)
            + 0.2 * _value_noise(P / 1.0, seed + 2)
        )
        col = skin[None, :] * (1.0 + params.noise * 2.0 * (n[:, None] - 0.5))
        for c, s in features["cheeks"]:
            w = 0.35 * np.exp(-np.sum((P - c) ** 2, axis=1) / (2 * s * s))
            col = _mix(col, skin * np.array([1.0, 0.72, 0.70]), w)
        if params.hair is not None and "hairline" in features:
            col = _mix(col, _hair(P, np.asarray(params.hair), seed), _hair_weight(P, features["hairline"], seed))
        for poly, zmin in features["brows"]:
            w = _band(P, poly, zmin, half=BROW_HALF) * (0.55 + 0.45 * _streaks(P, seed + 3))
            hair = np.asarray(params.hair if params.hair is not None else HAIR[1])
            brow = np.minimum(0.55 * hair + 0.45 * HAIR[1], 0.5 * skin)  # darker than hair and skin: always visible
            col = _mix(col, brow, w)
        if "lips" in features:
            outer, inner, zmin = features["lips"]
            col = _mix(col, skin * np.array([0.88, 0.60, 0.60]), 0.85 * _inside(P, outer, zmin, 0.8))
            col = _mix(col, np.array([0.18, 0.05, 0.05]), _inside(P, inner, zmin, 0.4, grow=0.4))
        for contour, center, radius, zmin in features["eyes"]:
            eye = _inside(P, contour, zmin, 0.3)
            idx = np.flatnonzero(eye > 0)
            if idx.size:
                col[idx] = _mix(col[idx], _eye(P[idx], center, radius, np.asarray(params.iris), seed), eye[idx])
            col = _mix(col, np.array([0.08, 0.06, 0.05]), 0.85 * _band(P, contour[:4], zmin, half=(0.7, 0.9)))
        return np.clip(col, 0.0, 1.0)

    return albedo


# ---------------------------------------------------------------------------- landmark features
def _features(L: dict[str, np.ndarray]) -> dict:
    """Regions derived from the landmarks (polygons in x, y; z limits in front)."""
    def pts(idx):
        return np.array([L[str(i)] for i in idx]) if all(str(i) in L for i in idx) else None

    f: dict = {"brows": [], "eyes": [], "cheeks": []}
    for idx in ((21, 20, 19, 18, 17), (22, 23, 24, 25, 26)):  # inner end first
        p = pts(idx)
        if p is not None:
            # the centre line hangs one half-thickness below the upper edge (the landmarks)
            seg = np.linalg.norm(np.diff(p[:, :2], axis=0), axis=1)
            s = np.concatenate([[0.0], np.cumsum(seg)]) / max(seg.sum(), 1e-12)
            h = BROW_HALF[0] + (BROW_HALF[1] - BROW_HALF[0]) * s
            f["brows"].append((p - h[:, None] * np.array([0.0, 1.0, 0.0]), p[:, 2].min() - 15.0))
    for idx in (range(36, 42), range(42, 48)):
        p = pts(idx)
        if p is not None:
            center = p.mean(axis=0)
            width = np.linalg.norm(p[3] - p[0])
            f["eyes"].append((p, center, 0.195 * width, p[:, 2].min() - 12.0))
    outer, inner = pts(range(48, 60)), pts(range(60, 68))
    if outer is not None and inner is not None:
        f["lips"] = (outer, inner, outer[:, 2].min() - 8.0)
    jaw, nose = pts((2, 14)), pts((31, 35))
    if jaw is not None and nose is not None:
        for a, b in ((jaw[0], nose[0]), (jaw[1], nose[1])):
            c = 0.55 * a + 0.45 * b + np.array([0.0, 6.0, 8.0])
            f["cheeks"].append((c, 0.25 * np.linalg.norm(a - b) + 4.0))
    brow, base, chin = pts(range(17, 27)), pts((33,)), pts((8,))
    if brow is not None and base is not None and chin is not None:
        by = brow[:, 1].mean()
        third = by - base[0, 1]
        f["hairline"] = (
            by + 0.9 * third,  # front hairline, about one face third above the brows
            base[0, 1] - 0.2 * third,  # nape
            by + 0.25 * third,  # at the temples
            brow[:, 2].max(),
            np.array([0.5 * (brow[0, 0] + brow[-1, 0]), 0.0, brow[:, 2].mean() - 1.2 * third]),
        )
    return f


def _eye(P: np.ndarray, center: np.ndarray, radius: float, iris: np.ndarray, seed: int) -> np.ndarray:
    """(N, 3) eyeball colour: sclera, an iris disc of ``radius`` mm (darker rim, noise), a pupil."""
    r = np.linalg.norm(P[:, :2] - center[:2], axis=1)
    sclera = np.broadcast_to(np.array([0.88, 0.85, 0.82]), P.shape)
    ring = np.clip((r - 0.78 * radius) / (0.22 * radius), 0, 1)[:, None]
    iris_c = iris * (0.8 + 0.4 * _value_noise(P / 0.6, seed + 4))[:, None] * (1 - 0.45 * ring)
    e = _mix(sclera, iris_c, _smooth(radius + 0.3, radius - 0.3, r))
    return _mix(e, np.array([0.03, 0.03, 0.03]), _smooth(0.42 * radius + 0.2, 0.42 * radius - 0.2, r))


def _hair_weight(P: np.ndarray, hairline: tuple, seed: int) -> np.ndarray:
    """Hair coverage: above a hairline that falls from the forehead over the temples to the nape."""
    front_y, nape_y, temple_y, _, axis = hairline
    d = P - axis
    theta = np.arctan2(np.abs(d[:, 0]), d[:, 2])  # 0 front, pi/2 side, pi back
    c = np.cos(theta)
    y_line = np.where(c > 0, temple_y + (front_y - temple_y) * c ** 2, temple_y + (nape_y - temple_y) * c ** 2)
    y_line = y_line + 3.0 * (_value_noise(P / 4.0, seed + 5) - 0.5)
    return _smooth(y_line - 2.5, y_line + 2.5, P[:, 1])


def _hair(P: np.ndarray, color: np.ndarray, seed: int) -> np.ndarray:
    s = 0.7 + 0.5 * _streaks(P, seed + 6)
    return color[None, :] * s[:, None]


def _streaks(P: np.ndarray, seed: int) -> np.ndarray:
    """Anisotropic noise in [0, 1]: fine across (x), coarse along (y) — like hair strands."""
    return _value_noise(P * np.array([1 / 0.5, 1 / 4.0, 1 / 0.5]), seed)


def _inside(P: np.ndarray, poly: np.ndarray, zmin: float, soft: float, grow: float = 0.0) -> np.ndarray:
    """(N,) weight in [0, 1]: P inside the polygon in (x, y) (soft edge ``soft`` mm) and z > zmin."""
    w = np.zeros(len(P))
    lo, hi = poly[:, :2].min(axis=0) - soft - grow, poly[:, :2].max(axis=0) + soft + grow
    sel = np.all((P[:, :2] >= lo) & (P[:, :2] <= hi), axis=1) & (P[:, 2] > zmin)
    if sel.any():
        sd = _signed_distance_2d(P[sel, :2], poly[:, :2]) - grow
        w[sel] = _smooth(soft, -soft, sd)
    return w


def _band(P: np.ndarray, line: np.ndarray, zmin: float, half: tuple[float, float] = (3.2, 1.6)) -> np.ndarray:
    """(N,) weight: within a tapered half-width (start, end mm) of a polyline in (x, y), z > zmin."""
    w = np.zeros(len(P))
    m = max(half) + 1.0
    lo, hi = line[:, :2].min(axis=0) - m, line[:, :2].max(axis=0) + m
    sel = np.all((P[:, :2] >= lo) & (P[:, :2] <= hi), axis=1) & (P[:, 2] > zmin)
    if sel.any():
        d, s = _polyline_distance(P[sel, :2], line[:, :2])
        h = half[0] + (half[1] - half[0]) * s
        w[sel] = _smooth(h + 0.5, h - 0.5, d)
    return w


def _polyline_distance(Q: np.ndarray, line: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance of (N, 2) points to an open polyline and the arc-length fraction of the nearest point."""
    a, b = line[:-1], line[1:]
    ab = b - a
    seg_len = np.linalg.norm(ab, axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg_len)])
    t = np.clip(np.einsum("nkd,kd->nk", Q[:, None, :] - a[None], ab) / np.maximum(seg_len ** 2, 1e-12), 0, 1)
    d = np.linalg.norm(Q[:, None, :] - (a[None] + t[..., None] * ab[None]), axis=2)
    k = np.argmin(d, axis=1)
    r = np.arange(len(Q))
    return d[r, k], (cum[k] + t[r, k] * seg_len[k]) / max(cum[-1], 1e-12)


def _signed_distance_2d(Q: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Signed distance of (N, 2) points to a closed polygon (negative inside; even-odd rule)."""
    a, b = poly, np.roll(poly, -1, axis=0)
    ab = b - a
    t = np.clip(np.einsum("nkd,kd->nk", Q[:, None, :] - a[None], ab) / np.maximum(np.sum(ab ** 2, axis=1), 1e-12), 0, 1)
    d = np.linalg.norm(Q[:, None, :] - (a[None] + t[..., None] * ab[None]), axis=2).min(axis=1)
    y, x = Q[:, 1:2], Q[:, 0:1]
    cross = ((a[None, :, 1] > y) != (b[None, :, 1] > y)) & (
        x < a[None, :, 0] + (y - a[None, :, 1]) * ab[None, :, 0] / np.where(ab[:, 1] == 0, 1e-12, ab[:, 1])[None]
    )
    inside = np.sum(cross, axis=1) % 2 == 1
    return np.where(inside, -d, d)


# ---------------------------------------------------------------------------- noise and blending
_TABLE = 64


@lru_cache(maxsize=16)
def _noise_table(seed: int) -> np.ndarray:
    """A periodic (64^3) table of smoothed uniform noise in [0, 1] and a rotation to hide the lattice."""
    rng = np.random.default_rng([seed, 0xA1BED0])
    t = gaussian_filter(rng.standard_normal((_TABLE,) * 3), sigma=1.0, mode="wrap")
    t = (t - t.min()) / (t.max() - t.min())
    q, r = np.linalg.qr(rng.standard_normal((3, 3)))
    return np.ascontiguousarray(t, dtype=np.float32), q * np.sign(np.diag(r))


def _value_noise(X: np.ndarray, seed: int) -> np.ndarray:
    """(N,) band-limited noise in [0, 1], features about 2 units across (X in lattice units).

    A seeded periodic table, sampled trilinearly (``scipy.ndimage.map_coordinates``) in a
    seed-dependent rotated frame; the period is 64 units.
    """
    table, rot = _noise_table(int(seed) & 0x7FFFFFFF)
    X = np.asarray(X, dtype=np.float64)
    Y = np.stack([X[:, 0] * r[0] + X[:, 1] * r[1] + X[:, 2] * r[2] for r in rot])  # (3, N); BLAS-free
    return map_coordinates(table, Y, order=1, mode="grid-wrap").astype(np.float64)


def _smooth(e0: float | np.ndarray, e1: float | np.ndarray, x: np.ndarray) -> np.ndarray:
    """Smoothstep from 0 at e0 to 1 at e1 (either order)."""
    t = np.clip((x - e0) / (e1 - e0), 0.0, 1.0)
    return t * t * (3 - 2 * t)


def _mix(a: np.ndarray, b: np.ndarray, w: np.ndarray) -> np.ndarray:
    """``a + (b - a) w`` row-wise, computed only where ``w > 0`` (most regions are small)."""
    w = np.asarray(w)
    idx = np.flatnonzero(w > 0)
    out = np.array(a, dtype=np.float64, copy=True)
    if idx.size:
        b = np.asarray(b, dtype=np.float64)
        bb = b[idx] if b.ndim == 2 else b
        out[idx] += (bb - out[idx]) * w[idx, None]
    return out
