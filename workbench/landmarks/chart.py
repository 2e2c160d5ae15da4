"""The landmark chart: every name of the scheme drawn where it lies on a head, as SVG and as a picture.

The chart is made from a head's own landmark positions (the shipped generic head's in the
annotation page and the README), so it always shows the numbering the workbench uses. Three
orthographic panels: the front (iBUG-68, viewed from +z), and below it the subject's right ear
(viewed from -x, on the left as in the front view) and left ear (viewed from +x). The head frame
is the generic head's: x towards the subject's left, y up, z forward, mm.

The SVG has one ``<circle class="lm" data-name=NAME>`` and one ``<text class="lm-label"
data-name=NAME>`` per landmark, so a page can highlight the current point by its name. Labels
are placed greedily where they cover no other point or label (:func:`place_labels`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from html import escape

import numpy as np
from scipy.spatial import ConvexHull

from workbench.landmarks.scheme import EARS, IBUG68, NAMES

FRONT_PX_PER_MM = 4.0
"""Front panel scale: the inner lips (2-3 mm apart on a closed mouth) stay apart."""
FRONT_BOX_MM = (-95.0, 45.0, 95.0, -125.0)
"""Front panel crop (x_left, y_top, x_right, y_bottom), mm: the face from brow to chin."""
SIDE_PX_PER_MM = 1.35
"""Ear panels' scale (the whole head's profile)."""
TITLE_PX = 26
LABEL_PX = 10
"""Label font size, px."""

FEATURE_LINES = (
    tuple(range(0, 17)), tuple(range(17, 22)), tuple(range(22, 27)), tuple(range(27, 31)), (30, 31, 32, 33, 34, 35, 30),
    (*range(36, 42), 36), (*range(42, 48), 42), (*range(48, 60), 48), (*range(60, 68), 60),
)
"""iBUG-68 index runs joined by lines in the front panel: jaw, brows, nose, eyes, outer and inner lips."""


@dataclass(frozen=True)
class Chart:
    """A laid-out chart in pixels (x right, y down).

    Attributes
    ----------
    size : (width, height), px.
    names : (N,) landmark names present, in the scheme's order.
    xy : (N, 2) each landmark's position, px.
    label_xy : (N, 2) each label's centre, px.
    lines : polylines (k, 2) px of the iBUG features (front) and the head outlines (closed).
    context : (M, 2) px, faint dots of the face points in the ear panels (for orientation).
    titles : (x, y, text) panel titles, px (x the left end, y the baseline).
    """

    size: tuple[int, int]
    names: tuple[str, ...]
    xy: np.ndarray
    label_xy: np.ndarray
    lines: list[np.ndarray] = field(default_factory=list)
    context: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    titles: list[tuple[float, float, str]] = field(default_factory=list)


def chart_layout(V: np.ndarray, landmarks: dict[str, np.ndarray]) -> Chart:
    """Lay out the chart of a head.

    Parameters
    ----------
    V : (#V, 3) head vertices, mm, head frame (x subject's left, y up, z forward): the outlines.
    landmarks : name -> (3,) position, mm; names of the scheme, any subset.

    Returns
    -------
    :class:`Chart`.
    """
    V = np.asarray(V, dtype=np.float64)
    x0, y0, x1, y1 = FRONT_BOX_MM
    fw, fh = (x1 - x0) * FRONT_PX_PER_MM, (y0 - y1) * FRONT_PX_PER_MM
    front = _Panel(np.array([[1.0, 0, 0], [0, -1.0, 0]]), np.array([-x0, y0]) * FRONT_PX_PER_MM + [0, TITLE_PX], FRONT_PX_PER_MM)
    side_w = fw / 2
    right = _side_panel(V, -1.0, (0.0, TITLE_PX + fh + TITLE_PX), side_w)
    left = _side_panel(V, 1.0, (side_w, TITLE_PX + fh + TITLE_PX), side_w)
    names = tuple(n for n in NAMES if n in landmarks)
    xy = np.zeros((len(names), 2))
    for i, n in enumerate(names):
        panel = front if n in IBUG68 else (right if n.startswith("ear_r_") else left)
        xy[i] = panel.map(np.asarray(landmarks[n], dtype=np.float64)[None])[0]
    ibug = [n for n in IBUG68 if n in landmarks]
    lines = [xy[[names.index(str(k)) for k in run]] for run in FEATURE_LINES if all(str(k) in landmarks for k in run)]
    lines += _front_outline(front, V) + [_outline(right, V), _outline(left, V)]
    face = np.array([landmarks[n] for n in ibug]).reshape(-1, 3)
    context = np.vstack([right.map(face), left.map(face)])
    height = int(np.ceil(TITLE_PX + fh + TITLE_PX + right.height))
    titles = [(6.0, TITLE_PX - 8.0, "front: iBUG-68 \"0\"..\"67\" (the subject's right on the left)"),
              (6.0, TITLE_PX + fh + TITLE_PX - 8.0, "subject's right ear (ear_r_*)"),
              (side_w + 6.0, TITLE_PX + fh + TITLE_PX - 8.0, "subject's left ear (ear_l_*)")]
    return Chart((int(fw), height), names, xy, place_labels(xy, [n for n in names]), lines, context, titles)


@dataclass(frozen=True)
class _Panel:
    """An orthographic view: ``px = (A @ X) * scale + offset`` with A (2, 3) the view's image axes."""

    A: np.ndarray
    offset: np.ndarray
    scale: float
    height: float = 0.0

    def map(self, X: np.ndarray) -> np.ndarray:
        return (X @ self.A.T) * self.scale + self.offset


def _side_panel(V: np.ndarray, side: float, corner: tuple[float, float], width: float) -> _Panel:
    """The profile seen from ``side`` * x (-1: the subject's right), fitted into ``width`` px, head centred."""
    A = np.array([[0.0, 0.0, -side], [0.0, -1.0, 0.0]])  # from -x the face (+z) points right; from +x, left
    P = V @ A.T * SIDE_PX_PER_MM
    lo, hi = P.min(axis=0), P.max(axis=0)
    offset = np.array(corner) + [(width - (hi[0] - lo[0])) / 2 - lo[0], 8.0 - lo[1]]
    return _Panel(A, offset, SIDE_PX_PER_MM, float(hi[1] - lo[1] + 16.0))


def _outline(panel: _Panel, V: np.ndarray) -> np.ndarray:
    """(k + 1, 2) px, the closed convex outline of the head in ``panel``."""
    P = panel.map(V)
    ring = P[ConvexHull(P).vertices]
    return np.vstack([ring, ring[:1]])


def _front_outline(panel: _Panel, V: np.ndarray) -> list[np.ndarray]:
    """The front panel's head outline: the convex outline of the vertices inside the crop's
    height, without its edges along the crop's top and bottom (polylines, px)."""
    _, y_top, _, y_bottom = FRONT_BOX_MM
    inside = V[(V[:, 1] <= y_top) & (V[:, 1] >= y_bottom)]
    ring = _outline(panel, inside)
    y = (ring[:, 1] - panel.offset[1]) / -panel.scale
    on_crop = (np.abs(y - y_top) < 1.0) | (np.abs(y - y_bottom) < 1.0)
    cut = on_crop[:-1] & on_crop[1:]  # segment k joins ring[k] and ring[k + 1]
    pieces, start = [], 0
    for k in np.flatnonzero(cut):
        pieces.append(ring[start:k + 1])
        start = k + 1
    pieces.append(ring[start:])
    return [p for p in pieces if len(p) >= 2]


def place_labels(xy: np.ndarray, names: list[str], distance: float = 9.0) -> np.ndarray:
    """(N, 2) label centres: for each point, of 16 candidate spots around it the one farthest from
    every other point and every label placed before it (ties: the spot pointing away from the
    centroid of the point's group), so the crowded lips and eyes stay readable."""
    xy = np.asarray(xy, dtype=np.float64)
    angles = np.linspace(0, 2 * np.pi, 16, endpoint=False)
    ring = np.column_stack([np.cos(angles), np.sin(angles)])
    groups = {n: (n[:5] if n.startswith("ear_") else _ibug_group(int(n))) for n in names}
    centroid = {g: xy[[i for i, n in enumerate(names) if groups[n] == g]].mean(axis=0) for g in set(groups.values())}
    out = np.zeros_like(xy)
    for i, n in enumerate(names):
        spots = xy[i] + distance * ring * [[1.4, 1.0]]  # labels are wider than tall
        others = np.vstack([np.delete(xy, i, axis=0), out[:i]])
        clearance = np.min(np.linalg.norm(spots[:, None] - others[None], axis=2), axis=1) if len(others) else np.zeros(16)
        away = xy[i] - centroid[groups[n]]
        away = away / (np.linalg.norm(away) or 1.0)
        score = np.minimum(clearance, 2 * distance) + 0.1 * (ring @ away)
        out[i] = spots[int(np.argmax(score))]
    return out


def _ibug_group(k: int) -> str:
    for name, stop in (("jaw", 17), ("brow", 27), ("nose", 36), ("eye_r", 42), ("eye_l", 48), ("lips", 68)):
        if k < stop:
            return name
    return "other"


def chart_svg(chart: Chart) -> str:
    """The chart as an SVG document (text): outlines, feature lines, one circle and one label per name."""
    w, h = chart.size
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" class="landmark-chart" width="{w}" height="{h}" viewBox="0 0 {w} {h}" '
           f'font-family="sans-serif" font-size="{LABEL_PX}">',
           f'<rect width="{w}" height="{h}" fill="#ffffff"/>']
    for line in chart.lines:
        pts = " ".join(f"{x:.1f},{y:.1f}" for x, y in line)
        out.append(f'<polyline class="feature" points="{pts}" fill="none" stroke="#9aa4b1" stroke-width="1"/>')
    for x, y in chart.context:
        out.append(f'<circle class="ctx" cx="{x:.1f}" cy="{y:.1f}" r="1" fill="#c3c9d1"/>')
    for n, (x, y), (lx, ly) in zip(chart.names, chart.xy, chart.label_xy):
        name = escape(n, quote=True)
        out.append(f'<circle class="lm" data-name="{name}" cx="{x:.1f}" cy="{y:.1f}" r="2.5" fill="#1f5fbf"><title>{name}</title></circle>')
        out.append(f'<text class="lm-label" data-name="{name}" x="{lx:.1f}" y="{ly + LABEL_PX * 0.35:.1f}" '
                   f'text-anchor="middle" fill="#202830">{escape(_short(n))}</text>')
    for x, y, text in chart.titles:
        out.append(f'<text class="title" x="{x:.1f}" y="{y:.1f}" font-size="13" fill="#202830">{escape(text)}</text>')
    out.append("</svg>")
    return "\n".join(out) + "\n"


def _short(name: str) -> str:
    """The label text: the iBUG number, or the ear part without the ``ear_<side>_`` prefix."""
    return name.split("_", 2)[2] if name in EARS else name


def chart_picture(chart: Chart, supersample: int = 2) -> np.ndarray:
    """(H, W, 3) uint8 RGB picture of the chart (OpenCV drawing at ``supersample`` x, then area-averaged)."""
    import cv2

    s = int(supersample)
    w, h = chart.size
    img = np.full((h * s, w * s, 3), 255, np.uint8)

    def pt(p):
        return (int(round(p[0] * s)), int(round(p[1] * s)))

    for line in chart.lines:
        cv2.polylines(img, [np.round(line * s).astype(np.int32)], False, (154, 164, 177), max(1, s // 2), cv2.LINE_AA)
    for p in chart.context:
        cv2.circle(img, pt(p), s, (195, 201, 209), -1, cv2.LINE_AA)
    scale = LABEL_PX * s / 30.0  # HERSHEY_SIMPLEX is ~30 px tall at scale 1
    for n, p, lp in zip(chart.names, chart.xy, chart.label_xy):
        cv2.circle(img, pt(p), int(2.5 * s), (31, 95, 191), -1, cv2.LINE_AA)
        text = _short(n)
        (tw, th), _ = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, scale, 1)
        cv2.putText(img, text, (int(lp[0] * s - tw / 2), int(lp[1] * s + th / 2)), cv2.FONT_HERSHEY_SIMPLEX, scale, (32, 40, 48),
                    max(1, s // 2), cv2.LINE_AA)
    for x, y, text in chart.titles:
        cv2.putText(img, text, pt((x, y)), cv2.FONT_HERSHEY_SIMPLEX, 13 * s / 30.0, (32, 40, 48), max(1, s // 2), cv2.LINE_AA)
    return cv2.resize(img, (w, h), interpolation=cv2.INTER_AREA)
