"""Jaw weights and the Waters muscle set, placed from landmark positions (works on any head).

Choices the paper leaves open (Sec. 3, 3.2):

- Jaw region: a vertex's weight is 1 below the plane through the jaw axis and the mouth line
  (iBUG 60, 64 and the midpoint of 62/66), blended to 0 over ``blend_deg`` degrees above it,
  and faded out behind the jaw angle (towards the neck and ears) and below the chin (the
  throat), so only the mandible's skin turns with it.
- Muscles: the standard Waters set (zygomatic major, levator labii superioris, depressor
  anguli oris, frontalis inner/outer, corrugator, risorius, mentalis, left and right;
  orbicularis oris and oculi sphincters). Insertions sit in the skin at landmark-derived
  points; attachments are moved ``bone_depth_mm`` into the head (towards the head centre) to
  lie on bone. Rs is the attachment-insertion distance (the muscle acts most at its
  insertion, Eq. (9)), Rf = Rs + ``falloff_mm``.
"""

from __future__ import annotations

import numpy as np

from workbench.generic.model import LinearMuscle, Sphincter


def _smoothstep(t: np.ndarray) -> np.ndarray:
    t = np.clip(t, 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def jaw_weights(V: np.ndarray, L: dict[str, np.ndarray], jaw_axis: np.ndarray, corner_softness: float = 1.0) -> np.ndarray:
    """(#V,) weights in [0, 1] of the jaw region.

    The mouth plane contains the jaw axis and the mouth line (midpoint of iBUG 62 and 66).
    Between the mouth corners the step across it is sharp (0.3 mm: the lips are separate);
    beyond the corners it softens by ``corner_softness`` mm per mm, so the cheeks stretch.

    Parameters
    ----------
    V : (#V, 3) vertices, mm. L : landmark name -> (3,) position (needs "4", "8", "12", "48",
    "54", "62", "66"). jaw_axis : (2, 3) the temporomandibular joints.
    """
    a0, a1 = jaw_axis
    axis = (a1 - a0) / np.linalg.norm(a1 - a0)
    mid = 0.5 * (a0 + a1)
    mouth = 0.5 * (L["62"] + L["66"])
    ref = mouth - mid
    ref -= (ref @ axis) * axis
    ref /= np.linalg.norm(ref)
    down = np.cross(axis, ref)
    if down @ (L["8"] - mouth) < 0:
        down = -down
    q = V - mid
    a, b = q @ ref, q @ down
    below_mm = np.arctan2(b, a) * np.hypot(a, b)        # arc length below the mouth plane
    half = 0.5 * abs((L["54"] - L["48"]) @ axis)
    lateral = np.abs((V - mouth) @ axis)
    soft = 0.3 + corner_softness * np.maximum(0.0, lateral - half)
    w = _smoothstep((below_mm + soft) / (2.0 * soft))
    # fade behind the jaw angles (neck, ears) and below the chin (throat)
    gon_z = 0.5 * (L["4"][2] + L["12"][2])
    w *= _smoothstep((V[:, 2] - (gon_z - 25.0)) / 20.0)
    w *= _smoothstep((V[:, 1] - (L["8"][1] - 30.0)) / 20.0)
    # nothing above the joints moves with the jaw
    w *= _smoothstep((mid[1] - V[:, 1]) / 10.0)
    return np.clip(w, 0.0, 1.0)


def estimate_jaw_axis(L: dict[str, np.ndarray]) -> np.ndarray:
    """(2, 3) approximate temporomandibular joints (right, left) from the jaw-line landmarks 0 and 16.

    The joint sits about 18 mm below and 25 mm behind the top of the jaw line, 22 % nearer
    the midline (adult proportions); for heads whose card gives no axis.
    """
    out = []
    for n in ("0", "16"):
        p = np.asarray(L[n], dtype=np.float64)
        out.append([0.78 * p[0], p[1] - 18.0, p[2] - 25.0])
    return np.array(out)


def _inward(p: np.ndarray, centre: np.ndarray, depth: float) -> np.ndarray:
    d = centre - p
    return p + depth * d / np.linalg.norm(d)


def _left_side(P: dict[str, np.ndarray]) -> list[tuple[str, np.ndarray, np.ndarray, float]]:
    """(name, attachment on the skin, insertion, zone_deg) of the subject's left linear muscles.

    iBUG 54 is the left mouth corner, 45 the left outer eye corner (x > 0).
    """
    corner = P["54"]
    cheekbone = P["45"] + (P["14"] - P["45"]) * 0.45 + np.array([0.0, -4.0, 0.0])
    infraorb = 0.5 * (P["46"] + P["47"]) + np.array([0.0, -12.0, 0.0])
    mand = P["10"] + (P["11"] - P["10"]) * 0.3 + np.array([0.0, 4.0, 0.0])
    brow_in, brow_out = P["22"] + 0.3 * (P["23"] - P["22"]), P["25"]
    fore = np.array([0.0, 45.0, 0.0])
    masseter = P["13"] + (P["12"] - P["13"]) * 0.5 + np.array([-4.0, 0.0, 4.0])
    chin_bone = 0.5 * (P["56"] + P["57"]) + np.array([2.0, -6.0, 0.0])
    return [
        ("zygomatic_major", cheekbone, corner + np.array([-2.0, 1.5, 0.0]), 40.0),
        ("levator_labii_superioris", infraorb, 0.5 * (P["52"] + P["53"]) + np.array([0.0, 1.5, 0.0]), 35.0),
        ("depressor_anguli_oris", mand, corner + np.array([-2.0, -2.5, 0.0]), 35.0),
        ("frontalis_inner", brow_in + fore + np.array([0.0, 0.0, -8.0]), brow_in + np.array([0.0, 6.0, 0.0]), 40.0),
        ("frontalis_outer", brow_out + fore + np.array([-4.0, 0.0, -12.0]), brow_out + np.array([0.0, 6.0, 0.0]), 40.0),
        ("corrugator", P["27"] + np.array([6.0, 2.0, 0.0]), 0.5 * (P["23"] + P["24"]) + np.array([0.0, 1.0, 0.0]), 40.0),
        ("risorius", masseter, corner + np.array([-1.0, 0.0, 0.0]), 30.0),
        ("mentalis", chin_bone, P["9"] + (P["8"] - P["9"]) * 0.35 + np.array([0.0, 8.0, 0.0]), 45.0),
    ]


def _frame(major: np.ndarray) -> np.ndarray:
    """(3, 3) rows major, minor, normal: the normal is +z made orthogonal to ``major``."""
    major = major / np.linalg.norm(major)
    n = np.array([0.0, 0.0, 1.0]) - major[2] * major
    n /= np.linalg.norm(n)
    return np.stack([major, np.cross(n, major), n])


def place_muscles(L: dict[str, np.ndarray], head_centre: np.ndarray, bone_depth_mm: float = 6.0,
                  falloff_mm: float = 18.0, surface=None) -> list[LinearMuscle | Sphincter]:
    """The Waters muscle set of a head from its landmark positions (mm, head frame).

    The right side is placed by the same rules on the mirror image of the landmarks, so an
    asymmetric head gets muscles that follow each side.

    Parameters
    ----------
    L : landmark name -> (3,) skin position (iBUG-68 names are used).
    head_centre : (3,) a point well inside the head; attachments move towards it.
    surface : optional map (N, 3) -> (N, 3) to the closest skin points; when given, the
        insertions and the skin points above the attachments are first put on the skin.

    Returns
    -------
    list of :class:`LinearMuscle` (``<name>_l`` then ``<name>_r``) and :class:`Sphincter`.
    """
    from workbench.landmarks.scheme import MIRROR

    P = {k: np.asarray(v, dtype=np.float64) for k, v in L.items()}
    flip = np.array([-1.0, 1.0, 1.0])
    Pm = {MIRROR[k]: v * flip for k, v in P.items()}
    left, right = _left_side(P), _left_side(Pm)
    muscles: list[LinearMuscle | Sphincter] = []
    for (name, a, b, zone), (_, am, bm, _) in zip(left, right):
        for side, aa, bb in (("l", a, b), ("r", am * flip, bm * flip)):
            if surface is not None:
                aa, bb = np.asarray(surface(np.stack([aa, bb])), dtype=np.float64)
            aa = _inward(aa, head_centre, bone_depth_mm)
            rs = float(np.linalg.norm(bb - aa))
            muscles.append(LinearMuscle(f"{name}_{side}", aa, bb, zone, rs, rs + falloff_mm))
    mouth_c = 0.25 * (P["48"] + P["54"] + P["51"] + P["57"])
    width = np.linalg.norm(P["54"] - P["48"])
    muscles.append(Sphincter("orbicularis_oris", mouth_c + np.array([0.0, 0.0, -4.0]), _frame(P["54"] - P["48"]),
                             np.array([0.5 * width + 6.0, 0.5 * abs(P["51"][1] - P["57"][1]) + 8.0])))
    for side, (o, i, top) in (("l", ("45", "42", "24")), ("r", ("36", "39", "19"))):
        c = 0.5 * (P[o] + P[i])
        major = P[o] - P[i] if side == "l" else P[i] - P[o]
        half = 0.5 * np.linalg.norm(P[o] - P[i])
        muscles.append(Sphincter(f"orbicularis_oculi_{side}", c + np.array([0.0, 0.0, -3.0]), _frame(major),
                                 np.array([half + 9.0, abs(P[top][1] - c[1]) + 4.0])))
    return muscles
