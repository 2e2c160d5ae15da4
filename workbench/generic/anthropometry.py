"""The anthropometric check of a generic head: how well it takes the shape of a real head
when fitted by similarity + RBF from the 68 landmarks alone.

The generic head is aligned to the target's landmarks by a similarity (Umeyama), then warped
by an RBF interpolant of the landmark residuals (phi(r) = -r, SciPy's ``linear``, with an affine part, Eq. (2)-(5),
here via SciPy's ``RBFInterpolator``). The figure is the distance of the warped "inner face"
vertices (:func:`workbench.generic.skin.inner_face`: the skin within ``radius_mm`` of a landmark,
interior regions excluded) to the target surface. What it measures is the shape BETWEEN the landmarks.

:func:`eye_proportions` measures the eyes from the landmarks alone (intercanthal and biocular
widths, fissure length, canthal tilt, and where the opening sits over the eyeball), the
proportions a landmark detector trained on real faces expects (dlib's eye points slip
towards a human eye where the head's eye is not one). Adult references (Farkas,
Anthropometry of the Head and Face, 1994): intercanthal en-en about 32 mm, biocular ex-ex about
89 mm, fissure ex-en about 30 mm, lateral canthus a few degrees above the medial one.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import RBFInterpolator

from workbench.core.rayscene import RayScene
from workbench.core.similarity import umeyama
from workbench.generic.model import GenericModel
from workbench.generic.skin import inner_face
from workbench.landmarks.scheme import IBUG68

ICT_FACEKIT_IBUG68 = (
    1225, 1888, 1052, 367, 1719, 1722, 2199, 1447, 966, 3661, 4390, 3927, 3924, 2608, 3272, 4088,
    3443, 268, 493, 1914, 2044, 1401, 3615, 4240, 4114, 2734, 2509, 978, 4527, 4942, 4857, 1140,
    2075, 1147, 4269, 3360, 1507, 1542, 1537, 1528, 1518, 1511, 3742, 3751, 3756, 3721, 3725, 3732,
    5708, 5695, 2081, 0, 4275, 6200, 6213, 6346, 6461, 5518, 5957, 5841, 5702, 5711, 5533, 6216,
    6207, 6470, 5517, 5966,
)
"""ICT-FaceKit's vertex index of each iBUG-68 landmark, as its README lists them (the reference
heads of the anthropometric check; the meshes themselves are third-party data, never shipped)."""


def eyeball_centres(V: np.ndarray, ids: np.ndarray) -> np.ndarray:
    """(2, 3) mean of the eyeball vertices ``ids`` with x < 0 (subject's right) and x > 0 (left), mm."""
    E = V[ids]
    return np.array([E[E[:, 0] < 0].mean(axis=0), E[E[:, 0] > 0].mean(axis=0)])


def eye_proportions(L68: np.ndarray, eyeball_centres: np.ndarray | None = None) -> dict[str, float]:
    """Eye proportions of a head from its iBUG-68 landmarks, in the head frame (+x subject's left, +y up).

    Parameters
    ----------
    L68 : (68, 3) landmarks, mm (36-41 subject's right eye, 42-47 left).
    eyeball_centres : optional (2, 3) eyeball centres, mm (subject's right, left).

    Returns
    -------
    ``intercanthal_mm`` (en-en, |39 - 42|), ``biocular_mm`` (ex-ex, |36 - 45|), ``fissure_mm``
    (mean of |36 - 39| and |42 - 45|), ``canthal_tilt_deg`` (mean over the eyes of the angle of
    the medial -> lateral canthus line in the x-y plane; positive: lateral canthus higher), and
    with ``eyeball_centres`` ``fissure_offset_mm``: how far the centre of the opening (mean of
    the six points) lies lateral of the eyeball centre, mean over the eyes.
    """
    L = np.asarray(L68, dtype=np.float64)
    out = {"intercanthal_mm": float(np.linalg.norm(L[39] - L[42])), "biocular_mm": float(np.linalg.norm(L[36] - L[45])),
           "fissure_mm": float(0.5 * (np.linalg.norm(L[36] - L[39]) + np.linalg.norm(L[42] - L[45])))}
    tilt = []
    for med, lat in ((39, 36), (42, 45)):
        d = L[lat, :2] - L[med, :2]
        tilt.append(np.degrees(np.arctan2(d[1], abs(d[0]))))
    out["canthal_tilt_deg"] = float(np.mean(tilt))
    if eyeball_centres is not None:
        c = np.asarray(eyeball_centres, dtype=np.float64)
        right, left = L[36:42].mean(axis=0), L[42:48].mean(axis=0)
        out["fissure_offset_mm"] = float(0.5 * ((c[0, 0] - right[0]) + (left[0] - c[1, 0])))
    return out


def landmark_fit(model: GenericModel, target_landmarks: np.ndarray, names=IBUG68):
    """The similarity + RBF map taking the model's landmarks ``names`` onto ``target_landmarks`` (n, 3)."""
    return landmark_map(model.V[[model.landmarks[n] for n in names]], target_landmarks)


def landmark_map(P: np.ndarray, target_landmarks: np.ndarray):
    """The similarity + RBF map (a function of (N, 3) points, mm) taking landmarks ``P`` (n, 3) onto ``target_landmarks``."""

    S = umeyama(P, target_landmarks)
    Ps = S(P)
    rbf = RBFInterpolator(Ps, target_landmarks - Ps, kernel="linear", degree=1)

    def f(X: np.ndarray) -> np.ndarray:
        Xs = S(X)
        return Xs + rbf(Xs)

    return f


def inner_face_distances(model: GenericModel, target_V: np.ndarray, target_F: np.ndarray, target_landmarks: np.ndarray,
                         radius_mm: float = 25.0) -> np.ndarray:
    """(k,) distances (mm) of the fitted inner-face vertices to the target surface."""
    f = landmark_fit(model, target_landmarks)
    ids = np.flatnonzero(inner_face(model, radius_mm))
    return RayScene(target_V, target_F).distance(f(model.V[ids]))
