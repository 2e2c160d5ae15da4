"""Head masks from one image and its landmarks: GrabCut seeded by the face, cut below the jaw.

For the silhouette warp and the texture bake a view needs the subject's head, not the shoulders
and not the background. With no mask files (a real capture) the mask is segmented here, by a
classical method seeded with the detected landmarks (no model download, no extra package):
OpenCV's GrabCut (colour GMMs + graph cut).

Everything is placed in the face frame of the view: ``up = (p27 - p8) / L`` (chin 8 to nose
bridge 27, L = that distance in px) and ``across`` perpendicular to it. Choices (ours):

- **Corridor**: where the head can be. The union of an ellipse around the skull (centred
  ``head_up * L`` above the nose bridge, shifted across by ``-back * s`` with ``s`` the offset,
  across the face, of the nose tip 30 from the middle of the jaw ends 0 and 16, because a turned
  head's skull lies behind its face; semi-axes ``head_width * L`` across, ``head_height * L``
  along ``up``) and a neck band ``neck_band * L`` either side of the point halfway between the
  chin and the skull centre (a turned head's neck lies behind its chin), from the chin down.
- **Cut**: everything more than ``neck * L`` below the chin along ``-up`` is not head (the
  shoulders; the line is perpendicular to ``up``). The default 0.35 matches the synthetic rigs'
  masks (a little neck under the chin).
- **Seeds**: sure foreground = the convex hull of the inner landmarks (brows, nose, eyes, lips:
  17-67) and of the jaw line pulled ``jaw_inset`` of the way to the face centre (a turned head's
  contour points lie on the silhouette itself); probable foreground = the rest of the corridor,
  and the neck band below the cut (neck and shoulders are the subject: seeding them as background
  would teach the background model the colours of shaded skin, which then eats the face); sure
  background = everything else. GrabCut only sees a face-aligned crop (an affine warp: rotated
  so ``up`` is up, scaled so the longer side is at most ``work_px``) around the corridor,
  ``margin * L`` wider, that ends at the neck cut, so the shoulders below the cut never enter
  the colour models.
- **Result**: the foreground probability is scaled back with bilinear interpolation and
  thresholded at 1/2, cut below the neck line, reduced to the connected component under the
  face, holes filled (eyes and mouth may look like background to the colour model).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np


@dataclass(frozen=True)
class MaskParams:
    """Parameters of :func:`head_mask` (lengths in units of L, the chin-to-nose-bridge distance)."""

    neck: float = 0.35
    neck_band: float = 0.9
    jaw_inset: float = 0.15
    head_up: float = 0.3
    head_width: float = 1.15
    head_height: float = 1.0
    back: float = 1.5
    margin: float = 0.3
    work_px: int = 512
    iterations: int = 5


@dataclass(frozen=True)
class FaceFrame:
    """The face frame of one view: ``chin`` (2,), ``bridge`` (2,), unit ``up`` and ``across`` (2,), ``L`` px."""

    chin: np.ndarray
    bridge: np.ndarray
    up: np.ndarray
    across: np.ndarray
    L: float

    def coords(self, xs: np.ndarray, ys: np.ndarray, origin: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(along up, across) of pixel coordinates relative to ``origin``, px."""
        dx, dy = xs - origin[0], ys - origin[1]
        return dx * self.up[0] + dy * self.up[1], dx * self.across[0] + dy * self.across[1]


def face_frame(points: np.ndarray) -> FaceFrame:
    """The :class:`FaceFrame` of (68, 2) iBUG points (needs the chin 8 and the nose bridge 27)."""
    chin, bridge = np.asarray(points[8], float), np.asarray(points[27], float)
    if not (np.all(np.isfinite(chin)) and np.all(np.isfinite(bridge))):
        raise ValueError("the chin (8) and nose bridge (27) landmarks are needed for a head mask")
    d = bridge - chin
    L = float(np.linalg.norm(d))
    if L < 1.0:
        raise ValueError("chin and nose bridge coincide")
    up = d / L
    return FaceFrame(chin, bridge, up, np.array([up[1], -up[0]]), L)


def below_neck(shape: tuple[int, int], points: np.ndarray, neck: float) -> np.ndarray:
    """(H, W) bool: pixels more than ``neck * L`` below the chin along ``-up`` (the shoulders)."""
    f = face_frame(points)
    ys, xs = np.mgrid[0 : shape[0], 0 : shape[1]]
    along, _ = f.coords(xs, ys, f.chin)
    return along < -neck * f.L


def _crop_frame(f: FaceFrame, points: np.ndarray, p: MaskParams) -> tuple[np.ndarray, tuple[int, int], float, float]:
    """Affine (2, 3) image -> face-aligned crop, crop size (w, h), skull centre across (crop px), scale.

    Crop axes: u to the image-right side of the face (``-across``), v down (``-up``); the crop spans
    the corridor plus ``margin * L`` and ends at the neck cut.
    """
    shift = 0.0
    if np.all(np.isfinite(points[[0, 16, 30]])):
        shift = -p.back * float((points[30] - 0.5 * (points[0] + points[16])) @ f.across)
    cu = -shift  # skull centre along u (px, relative to the chin)
    half = p.head_width * f.L
    u0 = min(cu - half, -p.neck_band * f.L) - p.margin * f.L
    u1 = max(cu + half, p.neck_band * f.L) + p.margin * f.L
    v_centre = -(f.L + p.head_up * f.L)
    v0 = v_centre - p.head_height * f.L - p.margin * f.L
    v1 = p.neck * f.L
    k = min(1.0, p.work_px / max(u1 - u0, v1 - v0))
    w, h = max(8, int(np.ceil((u1 - u0) * k))), max(8, int(np.ceil((v1 - v0) * k)))
    eu, ev = -f.across, -f.up
    # crop (u', v') = k * (R (x - chin) - (u0, v0))
    R = np.stack([eu, ev])
    M = np.hstack([k * R, (-k * (R @ f.chin) - k * np.array([u0, v0]))[:, None]])
    return M, (w, h), k * (cu - u0), k


def seeds_crop(points_crop: np.ndarray, size: tuple[int, int], centre_u: float, k: float, L: float, p: MaskParams) -> np.ndarray:
    """(h, w) uint8 GrabCut labels in the face-aligned crop (see the module docstring)."""
    w, h = size
    chin = points_crop[8]
    vs, us = np.mgrid[0:h, 0:w].astype(np.float64)
    v_centre = chin[1] - k * (L + p.head_up * L)
    skull = ((us - centre_u) / (k * p.head_width * L)) ** 2 + ((vs - v_centre) / (k * p.head_height * L)) ** 2 <= 1.0
    neck_u = 0.5 * (chin[0] + centre_u)
    neck = (vs > chin[1] - 0.5 * k * L) & (np.abs(us - neck_u) < k * p.neck_band * L)
    lab = np.full((h, w), cv2.GC_BGD, dtype=np.uint8)
    lab[skull | neck] = cv2.GC_PR_FGD
    inner = points_crop[17:68][np.all(np.isfinite(points_crop[17:68]), axis=1)]
    jaw = points_crop[0:17][np.all(np.isfinite(points_crop[0:17]), axis=1)]
    mid = np.mean(inner, axis=0) if len(inner) else np.mean(jaw, axis=0)
    core = np.vstack([inner, jaw + p.jaw_inset * (mid - jaw)])
    cv2.fillConvexPoly(lab, cv2.convexHull(np.round(core).astype(np.int32)), int(cv2.GC_FGD))
    return lab


def head_mask(image: np.ndarray, points: np.ndarray, params: MaskParams = MaskParams()) -> np.ndarray:
    """Segment the head in one view.

    Parameters
    ----------
    image : (H, W, 3) uint8 RGB.
    points : (68, 2) iBUG-68 landmarks in this view, px (NaN = not detected; 8 and 27 required).
    params : see the module docstring.

    Returns
    -------
    (H, W) bool head mask.
    """
    img = np.ascontiguousarray(np.asarray(image, dtype=np.uint8))
    H, W = img.shape[:2]
    points = np.asarray(points, dtype=np.float64)
    f = face_frame(points)
    M, (w, h), centre_u, k = _crop_frame(f, points, params)
    crop = cv2.warpAffine(img, M, (w, h), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    pc = points @ M[:, :2].T + M[:, 2]
    lab = seeds_crop(pc, (w, h), centre_u, k, f.L, params)
    bgd, fgd = np.zeros((1, 65), np.float64), np.zeros((1, 65), np.float64)
    cv2.setRNGSeed(0)
    cv2.grabCut(cv2.cvtColor(crop, cv2.COLOR_RGB2BGR), lab, None, bgd, fgd, params.iterations, cv2.GC_INIT_WITH_MASK)
    fg = ((lab == cv2.GC_FGD) | (lab == cv2.GC_PR_FGD)).astype(np.float32)
    back = cv2.warpAffine(fg, M, (W, H), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP, borderMode=cv2.BORDER_CONSTANT, borderValue=0)
    mask = (back >= 0.5) & ~below_neck((H, W), points, params.neck)
    return _clean(mask, points)


def _clean(mask: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Keep the component under the face, fill its holes."""
    n, lab = cv2.connectedComponents(mask.astype(np.uint8), connectivity=8)
    if n <= 1:
        return mask
    H, W = mask.shape
    inner = points[27:68][np.all(np.isfinite(points[27:68]), axis=1)]
    votes = np.zeros(n, dtype=np.int64)
    for x, y in np.round(inner).astype(int):
        if 0 <= x < W and 0 <= y < H:
            votes[lab[y, x]] += 1
    votes[0] = 0
    if votes.max() == 0:
        return mask
    keep = lab == int(np.argmax(votes))
    n2, lab2 = cv2.connectedComponents((~keep).astype(np.uint8), connectivity=4)
    border = np.unique(np.concatenate([lab2[0], lab2[-1], lab2[:, 0], lab2[:, -1]]))
    holes = (lab2 > 0) & ~np.isin(lab2, border)
    return keep | holes


def iou(a: np.ndarray, b: np.ndarray) -> float:
    """Intersection over union of two (H, W) bool masks (1.0 when both are empty)."""
    a, b = np.asarray(a, bool), np.asarray(b, bool)
    u = np.count_nonzero(a | b)
    return 1.0 if u == 0 else np.count_nonzero(a & b) / u
