"""The dlib backend: HOG face detector + the 68-point iBUG shape predictor (ensemble of regression trees).

Models: dlib's own ``get_frontal_face_detector()`` (built into the ``dlib-bin`` wheel) and
``shape_predictor_68_face_landmarks.dat`` shipped inside the ``face_recognition_models`` package
(read from the installed package folder: no network, ever). Both install with the ``detect``
extra (``pip install .[detect]``). The predictor was trained on the iBUG 300-W data set, whose
licence excludes commercial use: the same holds for the model file.

Choices (dlib leaves them to the caller):

- The face is found on a copy scaled so its longer side is at most ``detect_px`` (HOG cost grows
  with the pixel count; a head filling a 1024 px view is still ~300 px there, far above the
  detector's 80 px window); when nothing is found, once more at full size with one 2x
  upsampling (small faces). The shape is predicted on the full-resolution image.
- Several faces: the one with the largest box wins (the rig's subject fills the view).
- dlib returns integer pixel positions whose (0, 0) is the centre of the top-left pixel, the
  workbench's convention, so no offset is applied (quantisation: +-0.5 px).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from workbench.landmarks.detect import Detection, DetectorUnavailable


@lru_cache(maxsize=1)
def _models():
    try:
        import dlib
        import face_recognition_models
    except ImportError as e:
        raise DetectorUnavailable(
            f"the dlib landmark detector needs the 'detect' extra (pip install '.[detect]'): {e}"
        ) from None
    return dlib, dlib.get_frontal_face_detector(), dlib.shape_predictor(face_recognition_models.pose_predictor_model_location())


def detect(image: np.ndarray, detect_px: int = 640) -> Detection | None:
    """68 iBUG points of the largest face in an RGB image, or None when no face is found.

    Parameters
    ----------
    image : (H, W, 3) uint8 RGB.
    detect_px : longest side (px) of the copy the face box is searched in.
    """
    dlib, detector, predictor = _models()
    img = np.ascontiguousarray(image)
    H, W = img.shape[:2]
    scale = min(1.0, detect_px / max(H, W))
    boxes, scores = _find(dlib, detector, img, scale, 0)
    if not boxes and scale < 1.0:
        scale = 1.0
        boxes, scores = _find(dlib, detector, img, 1.0, 0)
    if not boxes:
        boxes, scores = _find(dlib, detector, img, 1.0, 1)
    if not boxes:
        return None
    k = int(np.argmax([(b[2] - b[0]) * (b[3] - b[1]) for b in boxes]))
    l, t, r, b = boxes[k]
    rect = dlib.rectangle(int(round(l)), int(round(t)), int(round(r)), int(round(b)))
    shape = predictor(img, rect)
    pts = np.array([[shape.part(i).x, shape.part(i).y] for i in range(shape.num_parts)], dtype=np.float64)
    return Detection(points=pts, score=float(scores[k]), box=(float(l), float(t), float(r), float(b)), backend="dlib")


def _find(dlib, detector, img, scale, upsample):
    if scale < 1.0:
        import cv2

        small = cv2.resize(img, (max(1, round(img.shape[1] * scale)), max(1, round(img.shape[0] * scale))), interpolation=cv2.INTER_AREA)
    else:
        small = img
    rects, scores, _ = detector.run(small, upsample, 0.0)
    # box corners back to full-resolution pixel centres
    s = img.shape[1] / small.shape[1]
    boxes = [((r.left() + 0.5) * s - 0.5, (r.top() + 0.5) * s - 0.5, (r.right() + 0.5) * s - 0.5, (r.bottom() + 0.5) * s - 0.5) for r in rects]
    return boxes, list(scores)
