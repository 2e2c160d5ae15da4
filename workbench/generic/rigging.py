"""Jaw weights and the Waters muscle set, placed from landmark positions (works on any head).

Choices the paper leaves open (Sec. 3, 3.2):

- Jaw region: each vertex turns by ``w * angle`` about the jaw axis, which folds the skin
  wherever w falls along the way the skin moves faster than 1 / (r * angle) per mm (r the
  distance from the axis): in cylindrical coordinates about the axis the turn maps the angle
  phi to ``phi + angle * w``, one-to-one while dw/dphi > -1 / angle. So w falls (``trail``)
  only with the angle phi about the axis, over ``trail_deg`` = 40 degrees below the chin
  (fold-free up to ~30 degrees of opening; the iBUG 8 chin stays at 1), and every other
  change of w is one the opening stretches: 0 -> 1 downwards across the lips' parting line
  (``lead``; the mouth corners and the skin beside them widen that step upwards, since a
  weight that fell sideways below the line would fall along the cheek as the cheek curves
  back), and a fade down the neck. The parting line is the landmark lip line (iBUG 48, 60,
  61-67 pairs, 64, 54), level in depth like the slit; behind the slit (the mouth cavity) the
  step widens upwards too. The expressions stage reports the fold counts of the weighted
  rotation alone (:func:`workbench.generic.jaw.jaw_fold_counts`, ``jaw_folds_by_deg``).
- Muscles: the standard Waters set (zygomatic major, levator labii superioris, depressor
  anguli oris, frontalis inner/outer, corrugator, risorius, mentalis, left and right;
  orbicularis oris and oculi sphincters), the four that ARKit's shapes need beyond it
  (depressor labii inferioris: the lower lip down, AU16; buccinator: the mouth corner back,
  AU14; levator labii superioris alaeque nasi: the nose's wing and the upper lip beside it up,
  AU9; procerus: the skin between the brows down, AU4), and the platysma as a sheet muscle (parallel fibres
  from the skin below the mouth corner down and out over the neck, 34 mm wide, 45 mm long,
  Rf = 45 + ``falloff_mm``, a 12 mm slab). Insertions sit in the skin at landmark-derived
  points; attachments are moved ``bone_depth_mm`` into the head (towards the head centre) to
  lie on bone. Rs is the attachment-insertion distance (the muscle acts most at its
  insertion, Eq. (9)), Rf = Rs + ``falloff_mm``; a muscle whose insertion lies a few mm from
  skin it must leave still (the lower lip's from the upper lip, the nose's wing from the
  cheek) has its own shorter falloff (:class:`_Linear`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.core.mesh import face_cross, flipped
from workbench.generic.jaw import jaw_displacement
from workbench.generic.model import LinearMuscle, SheetMuscle, Sphincter
from workbench.landmarks.scheme import MIRROR


def _smoothstep(t: np.ndarray) -> np.ndarray:
    t = np.clip(t, 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def ramp(t: np.ndarray, e: float = 0.15) -> np.ndarray:
    """0 -> 1 over t in [0, 1]: linear with quadratic blends of length ``e`` at both ends (C1),
    steepest slope 1 / (1 - e) (a smoothstep's is 1.5)."""
    t = np.clip(t, 0.0, 1.0)
    s = 1.0 / (1.0 - e)
    return np.where(t < e, 0.5 * s * t * t / e, np.where(t > 1.0 - e, 1.0 - 0.5 * s * (1.0 - t) ** 2 / e, s * (t - 0.5 * e)))


def _mouth_frame(L: dict[str, np.ndarray], jaw_axis: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Origin (3,), axis (3,) towards +x, ``ref`` (3,) towards the mouth line and ``down`` (3,)
    = axis x ref (the way the mouth line moves when the jaw opens), all unit but the origin."""
    a0, a1 = np.asarray(jaw_axis[0], dtype=np.float64), np.asarray(jaw_axis[1], dtype=np.float64)
    axis = (a1 - a0) / np.linalg.norm(a1 - a0)
    if axis[0] < 0:
        axis = -axis
    mid = 0.5 * (a0 + a1)
    ref = 0.5 * (L["62"] + L["66"]) - mid
    ref -= (ref @ axis) * axis
    ref /= np.linalg.norm(ref)
    down = np.cross(axis, ref)
    if down @ (L["8"] - L["62"]) < 0:
        down, axis = -down, -axis
    return mid, axis, ref, down


def jaw_opening_angle(V: np.ndarray, L: dict[str, np.ndarray], jaw_axis: np.ndarray) -> np.ndarray:
    """(#V,) degrees each point lies below the plane through the jaw axis and the mouth line,
    measured about the axis in the direction the mandible turns when the mouth opens."""
    mid, _, ref, down = _mouth_frame(L, jaw_axis)
    q = np.asarray(V, dtype=np.float64) - mid
    return np.degrees(np.arctan2(q @ down, q @ ref))


def _lip_line(L: dict[str, np.ndarray]) -> np.ndarray:
    """(7, 3) the lips' parting line, sorted by x: the mouth corners (iBUG 48, 54), the inner
    corners (60, 64) and the midpoints of the inner-lip pairs 61/67, 62/66, 63/65."""
    pts = [L["48"], L["60"], 0.5 * (L["61"] + L["67"]), 0.5 * (L["62"] + L["66"]),
           0.5 * (L["63"] + L["65"]), L["64"], L["54"]]
    P = np.array([np.asarray(p, dtype=np.float64) for p in pts])
    return P[np.argsort(P[:, 0], kind="stable")]


def mouth_line_height(V: np.ndarray, L: dict[str, np.ndarray]) -> np.ndarray:
    """(#V,) mm each point lies above the lips' parting line (the head frame's +y is up).

    The line (:func:`_lip_line`) is interpolated linearly in x and keeps the corner heights
    beyond the corners; the slit between the lips is level from the face into the mouth.
    """
    P, V = _lip_line(L), np.asarray(V, dtype=np.float64)
    return V[:, 1] - np.interp(V[:, 0], P[:, 0], P[:, 1])


def mouth_line_depth(V: np.ndarray, L: dict[str, np.ndarray]) -> np.ndarray:
    """(#V,) mm each point lies behind the lips' parting line (along -z): how deep into the
    slit, and beyond it the mouth cavity, a point sits."""
    P, V = _lip_line(L), np.asarray(V, dtype=np.float64)
    return np.interp(V[:, 0], P[:, 0], P[:, 2]) - V[:, 2]


def even_out_folds(V: np.ndarray, F: np.ndarray, w: np.ndarray, jaw_axis: np.ndarray,
                   angles_deg=(5.0, 10.0, 15.0, 20.0, 25.0), max_rounds: int = 20) -> np.ndarray:
    """Weights with every triangle the jaw rotation still turns over made rigid: a repair for slivers.

    A sliver (a nearly flat triangle) turns over under any weight difference across its
    short side. Each round gives the corners of every triangle the weighted rotation
    (:func:`~workbench.generic.jaw.jaw_displacement`) turns over at one of ``angles_deg``
    the mean of their weights (a vertex shared by several gets the mean over them), until
    none does or ``max_rounds`` rounds have passed.

    Parameters
    ----------
    V : (#V, 3) mm; F : (#F, 3) faces; w : (#V,) weights in [0, 1]; jaw_axis : (2, 3).

    Returns
    -------
    (#V,) weights (only vertices of folding triangles change).
    """
    F = np.asarray(F, dtype=np.int64)
    w = np.asarray(w, dtype=np.float64).copy()
    n0 = face_cross(V, F)
    for _ in range(max_rounds):
        bad = np.zeros(len(F), bool)
        for a in angles_deg:
            X = V + jaw_displacement(V, w, jaw_axis, a)
            bad |= flipped(n0, X, F)
        if not bad.any():
            break
        Fb = F[bad]
        total, count = np.zeros(len(w)), np.zeros(len(w))
        np.add.at(total, Fb.ravel(), np.repeat(w[Fb].mean(axis=1), 3))
        np.add.at(count, Fb.ravel(), 1.0)
        hit = count > 0
        w[hit] = total[hit] / count[hit]
    return w


@dataclass(frozen=True)
class JawWeightShape:
    """The shape of the jaw weights' fall-off (:func:`jaw_weights`); lengths mm, slopes mm per mm.

    Attributes
    ----------
    corner_mm : length before each mouth corner over which the lead step widens.
    corner_top_mm, corner_bottom_mm : the widened step above and below the parting line at a corner.
    cheek_top, cheek_bottom : further widening beyond the corners, per mm (the cheeks stretch).
    slit_mm : depth behind the parting line where the mouth cavity starts.
    cavity_top : rise of the step's top per mm of depth in the cavity.
    trail_deg : ramp (degrees about the jaw axis) from the chin to weight 0 behind it.
    neck_fade_mm : (start, end) below the chin of the neck's smoothstep to 0.
    """

    corner_mm: float = 12.0
    corner_top_mm: float = 8.0
    corner_bottom_mm: float = 2.0
    cheek_top: float = 0.3
    cheek_bottom: float = 0.1
    slit_mm: float = 5.0
    cavity_top: float = 0.5
    trail_deg: float = 40.0
    neck_fade_mm: tuple[float, float] = (15.0, 55.0)


def jaw_weights(V: np.ndarray, L: dict[str, np.ndarray], jaw_axis: np.ndarray, F: np.ndarray | None = None,
                shape: JawWeightShape = JawWeightShape()) -> np.ndarray:
    """(#V,) weights in [0, 1] of the jaw region: how much of the jaw's turn each vertex makes.

    ``w = lead * trail * neck * below_joints`` (see the module docstring; the names below are
    the fields of ``shape``):

    - lead: 0 above the lips' parting line, 1 below it (:func:`mouth_line_height`), a 0.6 mm
      step between the lips; over the last ``corner_mm`` before each corner the step widens
      to ``corner_top_mm`` above and ``corner_bottom_mm`` below the line, and beyond the corners
      by ``cheek_top`` / ``cheek_bottom`` mm per mm (the cheeks stretch); deeper than
      ``slit_mm`` behind the line (the mouth cavity) its top rises by ``cavity_top`` mm per mm;
    - trail: 1 down to 1 degree below the chin (iBUG 8) about the jaw axis, then a ramp to 0
      over ``trail_deg`` degrees (:func:`jaw_opening_angle`): under the chin, behind the jaw
      angles, towards the ears and the neck;
    - neck: 1 down to ``neck_fade_mm[0]`` below the chin, smoothstep to 0 at ``neck_fade_mm[1]``;
    - below_joints: nothing above the joints moves.

    The weighted rotation folds no triangle at angles up to about ``0.8 * trail_deg``, see
    :func:`workbench.generic.jaw.jaw_fold_counts`.

    Parameters
    ----------
    V : (#V, 3) vertices, mm. L : landmark name -> (3,) position (needs "8" and "48"-"67").
    jaw_axis : (2, 3) the temporomandibular joints. F : (#F, 3) the mesh's faces, optional:
    with them, triangles that still turn over are repaired by :func:`even_out_folds`.
    shape : the fall-off's lengths and slopes.
    """
    s = shape
    corner_mm, corner_top_mm, corner_bottom_mm = s.corner_mm, s.corner_top_mm, s.corner_bottom_mm
    cheek_top, cheek_bottom, slit_mm, cavity_top = s.cheek_top, s.cheek_bottom, s.slit_mm, s.cavity_top
    trail_deg, neck_fade_mm = s.trail_deg, s.neck_fade_mm
    V = np.asarray(V, dtype=np.float64)
    mid, axis, _, _ = _mouth_frame(L, jaw_axis)
    h = mouth_line_height(V, L)
    centre = 0.25 * (L["48"] + L["54"] + L["62"] + L["66"])
    half = 0.5 * abs((L["54"] - L["48"]) @ axis)
    beyond = np.abs((V - centre) @ axis) - (half - corner_mm)
    grow, cheek = _smoothstep(beyond / corner_mm), np.maximum(0.0, beyond - corner_mm)
    inside = 1.0 - _smoothstep((beyond - corner_mm) / 10.0)
    depth = np.maximum(0.0, mouth_line_depth(V, L) - slit_mm) * inside
    top = 0.3 + (corner_top_mm - 0.3) * grow + cheek_top * cheek + cavity_top * depth
    bottom = 0.3 + (corner_bottom_mm - 0.3) * grow + cheek_bottom * cheek
    lead = _smoothstep((top - h) / (top + bottom))
    phi = jaw_opening_angle(V, L, jaw_axis)
    phi_chin = jaw_opening_angle(L["8"][None], L, jaw_axis)[0] + 1.0
    trail = ramp((phi_chin + trail_deg - phi) / trail_deg)
    y_chin = L["8"][1]
    neck = _smoothstep((V[:, 1] - (y_chin - neck_fade_mm[1])) / (neck_fade_mm[1] - neck_fade_mm[0]))
    w = lead * trail * neck
    # nothing above the joints moves with the jaw
    w *= _smoothstep((mid[1] - V[:, 1]) / 10.0)
    if F is not None:  # slivers: make the few triangles that still turn over rigid
        w = even_out_folds(V, F, np.clip(w, 0.0, 1.0), jaw_axis)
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


@dataclass(frozen=True)
class _Linear:
    """One left linear muscle before placement: skin points (mm, head frame) and its zone.

    ``falloff_mm`` (None: :func:`place_muscles`' own) is Rf - Rs, how far past the insertion the
    pull reaches.
    """

    name: str
    attachment: np.ndarray
    insertion: np.ndarray
    zone_deg: float
    falloff_mm: float | None = None


def _left_side(P: dict[str, np.ndarray]) -> list[_Linear]:
    """The subject's left linear muscles, from the (symmetric) landmarks.

    iBUG 54 is the left mouth corner, 45 the left outer eye corner, 35 the left end of the
    nostrils' base, 56 the lower lip's left, 22 the left brow's inner end (x > 0).
    """
    corner = P["54"]
    cheekbone = P["45"] + (P["14"] - P["45"]) * 0.45 + np.array([0.0, -4.0, 0.0])
    infraorb = 0.5 * (P["46"] + P["47"]) + np.array([0.0, -12.0, 0.0])
    mand = P["10"] + (P["11"] - P["10"]) * 0.3 + np.array([0.0, 4.0, 0.0])
    brow_in, brow_out = P["22"] + 0.3 * (P["23"] - P["22"]), P["25"]
    fore = np.array([0.0, 45.0, 0.0])
    masseter = P["13"] + (P["12"] - P["13"]) * 0.5 + np.array([-4.0, 0.0, 4.0])
    chin_bone = 0.5 * (P["56"] + P["57"]) + np.array([2.0, -6.0, 0.0])
    glabella = 0.5 * (P["21"] + P["22"])
    return [
        _Linear("zygomatic_major", cheekbone, corner + np.array([-2.0, 1.5, 0.0]), 40.0),
        _Linear("levator_labii_superioris", infraorb, 0.5 * (P["52"] + P["53"]) + np.array([0.0, 1.5, 0.0]), 35.0),
        _Linear("depressor_anguli_oris", mand, corner + np.array([-2.0, -2.5, 0.0]), 35.0),
        _Linear("frontalis_inner", brow_in + fore + np.array([0.0, 0.0, -8.0]), brow_in + np.array([0.0, 6.0, 0.0]), 40.0),
        _Linear("frontalis_outer", brow_out + fore + np.array([-4.0, 0.0, -12.0]), brow_out + np.array([0.0, 6.0, 0.0]), 40.0),
        _Linear("corrugator", P["27"] + np.array([6.0, 2.0, 0.0]), 0.5 * (P["23"] + P["24"]) + np.array([0.0, 1.0, 0.0]), 40.0),
        _Linear("risorius", masseter, corner + np.array([-1.0, 0.0, 0.0]), 30.0),
        _Linear("mentalis", chin_bone, P["9"] + (P["8"] - P["9"]) * 0.35 + np.array([0.0, 8.0, 0.0]), 45.0),
        # from the mandible below and beside the lower lip up into the lip, short of the lips' parting line
        _Linear("depressor_labii_inferioris", P["9"] + np.array([4.0, 3.0, 0.0]), P["56"] + np.array([0.0, -3.0, 0.0]), 35.0, 8.0),
        # from the molars' alveolar bone forwards to the mouth corner (the modiolus), deeper than risorius
        _Linear("buccinator", corner + np.array([18.0, 2.0, -28.0]), corner + np.array([-1.0, 0.0, 0.0]), 25.0, 10.0),
        # from the maxilla's frontal process beside the nose's bridge down to the wing of the nose
        _Linear("levator_labii_superioris_alaeque_nasi", 0.5 * (P["42"] + P["28"]) + np.array([0.0, -3.0, 0.0]),
                P["35"] + np.array([3.0, 2.0, -3.0]), 25.0, 8.0),
        # from the nasal bone up to the skin between the brows (a slip each side of the midline)
        _Linear("procerus", 0.5 * (P["27"] + P["28"]) + np.array([3.0, 0.0, 0.0]), glabella + np.array([3.0, 4.0, 0.0]), 20.0, 10.0),
    ]


def _frame(major: np.ndarray) -> np.ndarray:
    """(3, 3) rows major, minor, normal: the normal is +z made orthogonal to ``major``."""
    major = major / np.linalg.norm(major)
    n = np.array([0.0, 0.0, 1.0]) - major[2] * major
    n /= np.linalg.norm(n)
    return np.stack([major, np.cross(n, major), n])


def mirror_muscle(m: LinearMuscle | Sphincter, name: str) -> LinearMuscle | Sphincter:
    """The mirror image of a muscle in the plane x = 0, renamed ``name``.

    Points map x -> -x. A sphincter's axes are mirrored row by row, then the major axis is
    negated so the frame stays right-handed; Eq. (11) and its slab use the axes only through
    squares and absolute values of the coordinates and through ``p_M e_M + p_m e_m``, so the
    mirrored sphincter's field is exactly the mirror image of the original's.
    """
    flip = np.array([-1.0, 1.0, 1.0])
    if isinstance(m, SheetMuscle):
        return SheetMuscle(name, np.asarray(m.attachment) * flip, np.asarray(m.insertion) * flip,
                           np.asarray(m.width_axis) * flip, m.width_mm, m.rf_mm, m.depth_mm)
    if isinstance(m, Sphincter):
        axes = np.asarray(m.axes, dtype=np.float64) * flip
        axes[0] = -axes[0]
        return Sphincter(name, np.asarray(m.center) * flip, axes, np.array(m.semi_axes_mm, dtype=np.float64))
    return LinearMuscle(name, np.asarray(m.attachment) * flip, np.asarray(m.insertion) * flip, m.zone_deg, m.rs_mm, m.rf_mm)


def symmetric_landmarks(L: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Landmarks averaged with their mirror images (x -> -x, iBUG left <-> right): a mirror-symmetric set."""
    flip = np.array([-1.0, 1.0, 1.0])
    P = {k: np.asarray(v, dtype=np.float64) for k, v in L.items()}
    return {k: 0.5 * (v + P[MIRROR[k]] * flip) if MIRROR.get(k) in P else v for k, v in P.items()}


def place_muscles(L: dict[str, np.ndarray], head_centre: np.ndarray, bone_depth_mm: float = 6.0,
                  falloff_mm: float = 18.0, surface=None) -> list[LinearMuscle | Sphincter]:
    """The Waters muscle set of a head from its landmark positions (mm, head frame).

    Mirror-symmetric by construction: the subject's left muscles are placed on the
    :func:`symmetric_landmarks` (and the skin, when ``surface`` is given), and each right muscle
    is the :func:`mirror_muscle` of its left one; the orbicularis oris is centred on x = 0.
    On a card whose skin is symmetric but not symmetrically tessellated the right muscles'
    skin points are off the skin by the tessellation's asymmetry (< 0.1 mm on the generic
    head), which matters less than equal muscles do: mirrored activations give mirrored shapes.

    Parameters
    ----------
    L : landmark name -> (3,) skin position (iBUG-68 names are used).
    head_centre : (3,) a point well inside the head (its x is taken as 0); attachments move towards it.
    surface : optional map (N, 3) -> (N, 3) to the closest skin points; when given, the
        insertions and the skin points above the attachments are first put on the skin.

    Returns
    -------
    list of :class:`LinearMuscle` (``<name>_l`` then ``<name>_r``), the :class:`SheetMuscle`
    pair ``platysma_l/_r`` and the :class:`Sphincter` s.
    """
    P = symmetric_landmarks(L)
    centre = np.asarray(head_centre, dtype=np.float64) * [0.0, 1.0, 1.0]
    muscles: list[LinearMuscle | Sphincter] = []
    for row in _left_side(P):
        a, b = row.attachment, row.insertion
        if surface is not None:
            a, b = np.asarray(surface(np.stack([a, b])), dtype=np.float64)
        a = _inward(a, centre, bone_depth_mm)
        rs = float(np.linalg.norm(b - a))
        left = LinearMuscle(f"{row.name}_l", a, b, row.zone_deg, rs, rs + (falloff_mm if row.falloff_mm is None else row.falloff_mm))
        muscles += [left, mirror_muscle(left, f"{row.name}_r")]
    # platysma (a sheet): from the skin below the mouth corner and the jaw line down and out over the neck
    top = P["54"] + 0.15 * (P["11"] - P["54"])
    if surface is not None:
        top = np.asarray(surface(top[None]), dtype=np.float64)[0]
    pull = np.array([0.35, -1.0, -0.3])
    pull /= np.linalg.norm(pull)
    fibre = 45.0
    out = top - centre
    across = np.cross(pull, out / np.linalg.norm(out))
    across /= np.linalg.norm(across)
    left = SheetMuscle("platysma_l", top + fibre * pull, top, across, 34.0, fibre + falloff_mm, 12.0)
    muscles += [left, mirror_muscle(left, "platysma_r")]
    mouth_c = 0.25 * (P["48"] + P["54"] + P["51"] + P["57"]) * [0.0, 1.0, 1.0]
    width = np.linalg.norm(P["54"] - P["48"])
    muscles.append(Sphincter("orbicularis_oris", mouth_c + np.array([0.0, 0.0, -4.0]), _frame(P["54"] - P["48"]),
                             np.array([0.5 * width + 6.0, 0.5 * abs(P["51"][1] - P["57"][1]) + 8.0])))
    c = 0.5 * (P["45"] + P["42"])
    half = 0.5 * np.linalg.norm(P["45"] - P["42"])
    left = Sphincter("orbicularis_oculi_l", c + np.array([0.0, 0.0, -3.0]), _frame(P["45"] - P["42"]),
                     np.array([half + 9.0, abs(P["24"][1] - c[1]) + 4.0]))
    muscles += [left, mirror_muscle(left, "orbicularis_oculi_r")]
    return muscles
