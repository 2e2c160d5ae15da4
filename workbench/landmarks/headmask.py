"""Head masks from one image and its landmarks: GrabCut seeded by the face, cut below the jaw.

For the silhouette warp and the texture bake a view needs the subject's head, not the shoulders
and not the background. With no mask files (a real capture) the mask is segmented here, by a
classical method seeded with the detected landmarks (no model download, no extra package):
OpenCV's GrabCut (colour GMMs + graph cut).

Seeds, in the face frame ``up = (p27 - p8) / L`` (chin to nose bridge, L = that distance, px):

- sure foreground: the convex hull of the inner landmarks (brows, nose, eyes, lips: 17-67)
  together with the jaw line pulled ``jaw_inset`` of the way towards the face centre (the
  contour points of a turned head lie on the silhouette itself, so they are not taken raw);
- sure background: a border band ``border_px`` wide, except below the chin line (the subject's
  neck and shoulders run out of the bottom of the image);
- probable background: above the nose bridge (along ``up``) and outside an ellipse around the
  skull, centred ``head_up * L`` above the nose bridge and shifted across by ``-back * s``
  (``s`` the offset, across the face, of the nose tip 30 from the middle of the jaw ends 0 and
  16: a turned head's skull lies behind its face), semi-axes ``head_width * L`` across and
  ``head_height * L`` along ``up``;
- probable foreground: the rest. Below the eyes nothing is seeded as background: ears, neck,
  shoulders and the back of a turned head are the subject, and seeding them as background teaches
  the background colour model the colours of (shaded) skin, which then eats the face.

After the graph cut everything more than ``neck * L`` below the chin along ``-up`` is removed
(the shoulders; the cut line is perpendicular to ``up``).

GrabCut runs on a copy scaled so the longer side is at most ``work_px`` (cost grows with pixels);
the foreground probability is scaled back with bilinear interpolation and thresholded at 1/2.
The result keeps the connected component that holds the sure foreground, with holes filled (eyes
and mouth may look like background to the colour model), and is cut below the neck line again.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np


@dataclass(frozen=True)
class MaskParams:
    """Seeding and cost parameters of :func:`head_mask` (lengths in units of L unless px)."""

    neck: float = 0.6
    jaw_inset: float = 0.15
    head_up: float = 0.35
    head_width: float = 1.6
    head_height: float = 1.5
    back: float = 1.0
    border_px: int = 4
    work_px: int = 512
    iterations: int = 5


def face_frame(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Chin (2,), unit ``up`` (2,) image direction chin -> nose bridge, and L (px) from (68, 2) iBUG points."""
    chin, bridge = points[8], points[27]
    if not (np.all(np.isfinite(chin)) and np.all(np.isfinite(bridge))):
        raise ValueError("the chin (8) and nose bridge (27) landmarks are needed for a head mask")
    d = bridge - chin
    L = float(np.linalg.norm(d))
    if L < 1.0:
        raise ValueError("chin and nose bridge coincide")
    return chin, d / L, L


def seeds(shape: tuple[int, int], points: np.ndarray, p: MaskParams = MaskParams()) -> np.ndarray:
    """(H, W) uint8 GrabCut label image (cv2.GC_BGD / GC_FGD / GC_PR_BGD / GC_PR_FGD) from (68, 2) points."""
    H, W = shape
    chin, up, L = face_frame(points)
    right = np.array([up[1], -up[0]])
    lab = np.full((H, W), cv2.GC_PR_FGD, dtype=np.uint8)
    centre = points[27] + p.head_up * L * up
    if np.all(np.isfinite(points[[0, 16, 30]])):
        s = (points[30] - 0.5 * (points[0] + points[16])) @ right
        centre = centre - p.back * s * right
    skull = np.zeros((H, W), dtype=np.uint8)
    axes = (max(1, int(round(p.head_width * L))), max(1, int(round(p.head_height * L))))
    angle = float(np.degrees(np.arctan2(right[1], right[0])))
    cv2.ellipse(skull, (int(round(centre[0])), int(round(centre[1]))), axes, angle, 0, 360, 1, -1)
    ys, xs = np.mgrid[0:H, 0:W]
    along = (xs - points[27][0]) * up[0] + (ys - points[27][1]) * up[1]
    lab[(along > 0) & (skull == 0)] = cv2.GC_PR_BGD
    inner = points[17:68][np.all(np.isfinite(points[17:68]), axis=1)]
    jaw = points[0:17][np.all(np.isfinite(points[0:17]), axis=1)]
    mid = np.mean(inner, axis=0) if len(inner) else np.mean(jaw, axis=0)
    core = np.vstack([inner, jaw + p.jaw_inset * (mid - jaw)])
    hull = cv2.convexHull(np.round(core).astype(np.int32))
    cv2.fillConvexPoly(lab, hull, int(cv2.GC_FGD))
    b = p.border_px
    if b > 0:
        border = np.zeros((H, W), dtype=bool)
        border[:b], border[-b:], border[:, :b], border[:, -b:] = True, True, True, True
        below_chin = ((xs - chin[0]) * up[0] + (ys - chin[1]) * up[1]) < 0
        lab[border & ~below_chin] = cv2.GC_BGD
    return lab


def below_neck(shape: tuple[int, int], points: np.ndarray, neck: float) -> np.ndarray:
    """(H, W) bool: pixels more than ``neck * L`` below the chin along ``-up`` (the shoulders)."""
    chin, up, L = face_frame(points)
    H, W = shape
    ys, xs = np.mgrid[0:H, 0:W]
    return ((xs - chin[0]) * up[0] + (ys - chin[1]) * up[1]) < -neck * L


def head_mask(image: np.ndarray, points: np.ndarray, params: MaskParams = MaskParams()) -> np.ndarray:
    """Segment the head in one view.

    Parameters
    ----------
    image : (H, W, 3) uint8 RGB.
    points : (68, 2) iBUG-68 landmarks in this view, px (NaN = not detected; 8 and 27 required).
    params : seeding parameters (see the module docstring).

    Returns
    -------
    (H, W) bool head mask.
    """
    img = np.ascontiguousarray(np.asarray(image, dtype=np.uint8))
    H, W = img.shape[:2]
    s = min(1.0, params.work_px / max(H, W))
    w, h = max(1, round(W * s)), max(1, round(H * s))
    small = cv2.resize(img, (w, h), interpolation=cv2.INTER_AREA) if s < 1 else img
    pts = (points + 0.5) * np.array([w / W, h / H]) - 0.5
    small_params = MaskParams(**{**params.__dict__, "border_px": max(1, round(params.border_px * s))})
    lab = seeds((h, w), pts, small_params)
    bgd, fgd = np.zeros((1, 65), np.float64), np.zeros((1, 65), np.float64)
    cv2.setRNGSeed(0)
    cv2.grabCut(cv2.cvtColor(small, cv2.COLOR_RGB2BGR), lab, None, bgd, fgd, params.iterations, cv2.GC_INIT_WITH_MASK)
    fg = ((lab == cv2.GC_FGD) | (lab == cv2.GC_PR_FGD)).astype(np.float32)
    if s < 1:
        fg = cv2.resize(fg, (W, H), interpolation=cv2.INTER_LINEAR)
    mask = fg >= 0.5
    mask &= ~below_neck((H, W), points, params.neck)
    return _clean(mask, points)


def _clean(mask: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Keep the component under the face centre, fill its holes."""
    m = mask.astype(np.uint8)
    n, lab = cv2.connectedComponents(m, connectivity=8)
    if n <= 1:
        return mask
    inner = points[27:68][np.all(np.isfinite(points[27:68]), axis=1)]
    H, W = mask.shape
    votes = np.zeros(n, dtype=np.int64)
    for x, y in np.round(inner).astype(int):
        if 0 <= x < W and 0 <= y < H:
            votes[lab[y, x]] += 1
    votes[0] = 0
    keep = (lab == int(np.argmax(votes))) if votes.max() > 0 else m.astype(bool)
    # fill holes: background reachable from the border stays background
    inv = (~keep).astype(np.uint8)
    n2, lab2 = cv2.connectedComponents(inv, connectivity=4)
    border = np.unique(np.concatenate([lab2[0], lab2[-1], lab2[:, 0], lab2[:, -1]]))
    holes = (lab2 > 0) & ~np.isin(lab2, border)
    return keep | holes


def iou(a: np.ndarray, b: np.ndarray) -> float:
    """Intersection over union of two (H, W) bool masks (1.0 when both are empty)."""
    a, b = np.asarray(a, bool), np.asarray(b, bool)
    u = np.count_nonzero(a | b)
    return 1.0 if u == 0 else np.count_nonzero(a & b) / u
