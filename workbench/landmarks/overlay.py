"""Landmark overlays: marked points, their reprojections and magnified residual vectors on a view.

Colours (RGB): marked landmark = green ring, reprojection of the triangulated point = red
cross, residual ``reprojection - marked`` magnified ``magnify`` times = yellow line from the
marked point. An observation not used (dropped as an outlier, or the point is seen in one view
only) = magenta ring, with its unmagnified residual in magenta when the point has a 3D
position. A legend on the right (:mod:`workbench.render.legend`) names every colour and states
the magnification.
"""

from __future__ import annotations

import cv2
import numpy as np

from workbench.render.legend import legend, with_key

GREEN, RED, YELLOW, MAGENTA, WHITE = (0, 220, 0), (255, 40, 40), (255, 230, 0), (255, 0, 255), (255, 255, 255)


def draw_residuals(
    image: np.ndarray,
    observed: np.ndarray,
    reprojected: np.ndarray,
    used: np.ndarray,
    magnify: float = 20.0,
    labels: list[str] | None = None,
) -> np.ndarray:
    """Draw one view's landmarks and residuals.

    Parameters
    ----------
    image : (H, W, 3) uint8 RGB view (not modified).
    observed : (N, 2) marked pixels, NaN where not marked.
    reprojected : (N, 2) reprojected pixels, NaN where there is no 3D point.
    used : (N,) bool, the observation took part in the triangulation (False: dropped / unused).
    magnify : residual vector scale.
    labels : optional N names drawn beside the marked points.

    Returns
    -------
    (H, W + PANEL_W, 3) uint8 RGB (:data:`workbench.render.legend.PANEL_W`): a copy with the overlay, and its legend on the right.
    """
    out = np.ascontiguousarray(image.copy())
    H, W = out.shape[:2]
    s = max(1, round(max(H, W) / 800))  # line width / marker size scale
    shift = 4  # sub-pixel drawing: coordinates are multiplied by 2**shift
    f = float(1 << shift)

    def p(xy):
        return (int(round(xy[0] * f)), int(round(xy[1] * f)))

    for n in range(len(observed)):
        o, r = observed[n], reprojected[n]
        if not np.all(np.isfinite(o)):
            continue
        colour = GREEN if used[n] else MAGENTA
        if np.all(np.isfinite(r)):
            end = o + (magnify if used[n] else 1.0) * (r - o)  # an outlier is drawn at true length
            cv2.line(out, p(o), p(end), YELLOW if used[n] else MAGENTA, s, cv2.LINE_AA, shift)
            cv2.drawMarker(out, (int(round(r[0])), int(round(r[1]))), RED, cv2.MARKER_CROSS, 6 * s, s, cv2.LINE_AA)
        cv2.circle(out, p(o), int(4 * s * f), colour, s, cv2.LINE_AA, shift)
        if labels is not None:
            at = (int(o[0]) + 5 * s, int(o[1]) - 5 * s)
            cv2.putText(out, labels[n], at, cv2.FONT_HERSHEY_SIMPLEX, 0.3 * s, WHITE, 1, cv2.LINE_AA)
    key = [("marked", GREEN), ("reprojected", RED), (f"residual x{magnify:g}", YELLOW), ("dropped / 1 view", MAGENTA)]
    return with_key(out, legend(key, H, "landmarks"))
