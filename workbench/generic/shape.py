"""The parametric head: identity parameters -> anatomical feature points -> a signed-distance sculpture.

In the spirit of Parke's parametric face: a base shape (cranium, face mass, jaw, neck) is
moulded by identity parameters and carries anatomical features (brow ridge, cheekbones, nose
with nostrils, orbits with eyelids, lips around a mouth slit opening into a mouth cavity,
ears). :class:`HeadParams` holds the identity (dimensionless factors, 1 = the generic head;
mm offsets where noted); :func:`anatomy` turns it into feature points in mm (head frame: +y up,
+z forward, +x subject's left, origin near the middle of the head); :func:`skin_sdf` is the
closed skin surface (negative inside) that the builder polygonises.

The default proportions are plain numbers, not copied geometry: the feature positions were
read off an adult head (eye, nose, mouth and jaw positions, mid-sagittal and transverse
profiles), and the centres, semi-axes, angles and blend radii of the masses in ``DESIGN`` were
then tuned once, by robust least squares, so that the generic head fitted by similarity + RBF
from 68 landmarks lies close to the ICT-FaceKit heads (the anthropometric check of
:mod:`workbench.generic.anthropometry`, residuals both ways, mass parameters kept near
hand-placed starting values). The eye region (lids, opening and the masses around them) was
tuned again the same way with the opening centred on the eyeball, on three of those heads
(``benchmarks/tune_generic_eyes.py``, see ``FISSURE_HALF``). Nothing of those heads is stored.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from workbench.generic import sdf
from workbench.generic.sdf import rot


@dataclass(frozen=True)
class HeadParams:
    """Identity parameters of a head (1.0 = the generic head; offsets in mm where named ``*_mm``).

    Attributes
    ----------
    head_width, head_height, head_depth : cranium scale along x, y, z.
    jaw_width : lower face width (gonial angles) scale.
    chin_height : vertical extent of mouth-to-chin scale.
    nose_length, nose_width, nose_projection : nose bridge length, alar width, tip projection scale.
    eye_spacing : inter-pupil distance scale.
    mouth_width : mouth corner distance scale.
    lip_fullness : lip thickness scale.
    brow_ridge : brow ridge prominence scale.
    cheekbones : zygomatic prominence scale.
    face_height : nasion-to-chin scale (moves the whole lower face).
    ear_size : ear scale.
    """

    head_width: float = 1.0
    head_height: float = 1.0
    head_depth: float = 1.0
    jaw_width: float = 1.0
    chin_height: float = 1.0
    nose_length: float = 1.0
    nose_width: float = 1.0
    nose_projection: float = 1.0
    eye_spacing: float = 1.0
    mouth_width: float = 1.0
    lip_fullness: float = 1.0
    brow_ridge: float = 1.0
    cheekbones: float = 1.0
    face_height: float = 1.0
    ear_size: float = 1.0

    def to_dict(self) -> dict[str, float]:
        return {f.name: float(getattr(self, f.name)) for f in fields(self)}


# Standard deviations of the identity factors for random subjects (adult spread, roughly).
_SPREAD = {
    "head_width": 0.04, "head_height": 0.04, "head_depth": 0.04, "jaw_width": 0.06, "chin_height": 0.08,
    "nose_length": 0.07, "nose_width": 0.08, "nose_projection": 0.08, "eye_spacing": 0.04,
    "mouth_width": 0.06, "lip_fullness": 0.12, "brow_ridge": 0.25, "cheekbones": 0.25,
    "face_height": 0.04, "ear_size": 0.06,
}


def random_subject(seed: int) -> HeadParams:
    """A random but plausible identity: each factor ~ N(1, spread) clipped to 2.2 spreads."""
    rng = np.random.default_rng(seed)
    vals = {}
    for name in (f.name for f in fields(HeadParams)):
        s = _SPREAD[name]
        vals[name] = float(1.0 + np.clip(rng.standard_normal(), -2.2, 2.2) * s)
    return HeadParams(**vals)


@dataclass(frozen=True)
class Anatomy:
    """Feature points and sizes of one head (mm, head frame). Left-side points have x > 0."""

    p: HeadParams
    cranium_c: np.ndarray
    cranium_r: np.ndarray
    eye_c: np.ndarray        # (3,) left eyeball centre (mirror for the right)
    eye_r: float
    nasion: np.ndarray
    nose_tip: np.ndarray
    subnasale: np.ndarray
    alar_half: float         # half alar width
    mouth_y: float           # mouth line height
    mouth_z: float           # mouth line depth (front of the slit)
    mouth_half: float        # half mouth width
    lip_th: float            # lip thickness (vertical half-height of each lip)
    chin: np.ndarray         # menton (lowest chin point on the midline)
    gonion: np.ndarray       # (3,) left jaw angle
    tmj: np.ndarray          # (3,) left temporomandibular joint
    ear_c: np.ndarray        # (3,) left ear centre
    ear_s: float


def anatomy(p: HeadParams) -> Anatomy:
    """Feature points of the head with identity ``p`` (mm)."""
    fh = p.face_height
    ch = p.chin_height
    cran_r = np.array([78.0 * p.head_width, 95.0 * p.head_height, 97.0 * p.head_depth])
    cran_c = np.array([0.0, 18.0, -2.0 - 97.0 * (p.head_depth - 1.0) * 0.5])
    eye_c = np.array([31.5 * p.eye_spacing, -0.5, 73.5])
    nasion = np.array([0.0, 2.0, 96.5])
    nose_len = 33.0 * p.nose_length * fh
    nose_tip = np.array([0.0, nasion[1] - nose_len, 96.0 + 24.0 * p.nose_projection])
    subnasale = np.array([0.0, nose_tip[1] - 15.5 * p.nose_length * fh, 105.0])
    mouth_y = subnasale[1] - 21.0 * fh
    lip_th = 6.5 * p.lip_fullness
    chin_y = mouth_y - 42.0 * ch * fh
    chin = np.array([0.0, chin_y, 93.0])
    gonion = np.array([57.0 * p.jaw_width, mouth_y - 14.0 * fh - 6.0 * (ch - 1.0), 30.0])
    tmj = np.array([56.0 * p.head_width, -18.0, 2.0])
    ear_c = np.array([77.0 * p.head_width, -22.0, -18.0])
    return Anatomy(p=p, cranium_c=cran_c, cranium_r=cran_r, eye_c=eye_c, eye_r=12.0, nasion=nasion,
                   nose_tip=nose_tip, subnasale=subnasale, alar_half=16.0 * p.nose_width,
                   mouth_y=mouth_y, mouth_z=102.5, mouth_half=25.0 * p.mouth_width, lip_th=lip_th,
                   chin=chin, gonion=gonion, tmj=tmj, ear_c=ear_c, ear_s=p.ear_size)


FOLD_MM = 3.0
"""Width of the rounded fold at the midline: x is folded as sqrt(x^2 + FOLD_MM^2), so the two
mirrored copies of a left-side primitive meet at x = 0 without a crease."""


def _fold(P: np.ndarray) -> np.ndarray:
    """(N, 3) points -> (3, N) with x folded onto the left side (the head is mirror-symmetric)."""
    X = np.array(np.asarray(P, dtype=np.float64).T, order="C")
    X[0] = np.sqrt(X[0] * X[0] + FOLD_MM * FOLD_MM)
    return X


def mouth_cavity_sdf(X: np.ndarray, a: Anatomy) -> np.ndarray:
    """The hollow behind the lips (removed from the skin solid); ``X`` (3, N) folded."""
    return sdf.ellipsoid(X, [0.0, a.mouth_y + 1.0, a.mouth_z - 30.0], [a.mouth_half * 0.95, 11.0, 24.0])


def mouth_slit_sdf(X: np.ndarray, a: Anatomy) -> np.ndarray:
    """The thin gap between the lips, from the face into the cavity (curved back at the corners)."""
    x = X[0] / a.mouth_half
    zc = a.mouth_z - 11.0 * x * x
    yc = a.mouth_y - 1.5 * x * x
    half_gap = 0.9 * np.sqrt(np.clip(1.0 - x * x, 0.0, 1.0)) + 0.05
    dy = np.abs(X[1] - yc) - half_gap
    dx = X[0] - a.mouth_half
    dz = X[2] - (zc + 12.0)
    dback = (zc - 28.0) - X[2]
    return np.maximum(np.maximum(dy, dx), np.maximum(dz, dback))


def eye_socket_sdf(X: np.ndarray, a: Anatomy) -> np.ndarray:
    """The hollow each eyeball sits in (1.2 mm clear of the eyeball)."""
    return sdf.sphere(X, a.eye_c, a.eye_r + EYE_GAP)


EYE_GAP = 1.2
"""Clearance between eyeball and socket wall, mm."""


LID_DOME = (2.46, 4.08, -1.38, -0.99)
"""The eyelids over each eyeball, a sphere blended into the face: (thickness over the eyeball,
blend radius, how far its centre lies medial of and in front of the eyeball centre), mm. With
the centre 1.4 mm lateral of and 1.0 mm behind the eyeball's, the lids are about 1.4 mm thick
over the front of the eyeball and 1 mm medially, fuller (3.8 mm) towards the lateral corner."""
FISSURE_TURN = (-0.06, -0.38, 1.95)
"""Yaw, pitch, roll (deg, :func:`workbench.generic.sdf.rot`) of the left eye's opening, centred on
the eyeball (x lateral, y up, z forward). Facing forward, so the opening sits over the eyeball;
rolled so that, with the corners projected onto the lids, the lateral canthus ends up 4 deg
above the medial one."""
FISSURE_HALF = (14.27, 5.03)
"""Half width and half height of the opening, mm.

The eye constants and the orbit, cheek, brow, cheek_low and face_mid masses of ``DESIGN`` were
tuned together (``benchmarks/tune_generic_eyes.py``): the anthropometric objective of
the other masses, with the eye proportions held at published adult values (Farkas, *Anthropometry
of the Head and Face*, 1994: en-en about 32-35 mm, ex-ex about 87-91 mm, canthal tilt +3..+5
deg), which ``tests/generic/test_eye_proportions.py`` checks on the card
(:func:`workbench.generic.anthropometry.eye_proportions`). A detector trained on human faces
finds such eyes where the card's landmarks are."""


def eye_fissure_sdf(X: np.ndarray, a: Anatomy) -> np.ndarray:
    """The almond-shaped opening between the eyelids, in front of each eyeball (``FISSURE_TURN``, ``FISSURE_HALF``)."""
    q = sdf.local(X, a.eye_c, rot(*FISSURE_TURN))
    w, h = FISSURE_HALF
    rr = (w * w + h * h) / (2 * h)
    up = np.sqrt(q[0] * q[0] + (q[1] - (h - rr)) ** 2) - rr
    dn = np.sqrt(q[0] * q[0] + (q[1] + (h - rr)) ** 2) - rr
    front = a.eye_r * 0.55 - q[2]
    return np.maximum(np.maximum(up, dn), front)


# The sculpture's masses: name -> (operation, blend k mm, anchor, spec). spec = centre (3),
# semi-axes (3), yaw, pitch, roll (degrees) on the generic head; the anchor says which feature
# the primitive follows for other identities (see ``_place``). Symmetric parts are written
# once for the subject's left (x >= 0); entries centred at x = 0 are midline masses.
DESIGN: dict[str, tuple[str, float, str, tuple[float, ...]]] = {
    "vault": ("union", 0.00, "head", (0.00, 17.19, -1.83, 75.15, 100.85, 93.85, 0.00, 3.46, 0.00)),
    "cranium": ("union", 10.52, "head", (0.00, 9.24, 6.98, 72.48, 80.89, 89.96, 0.00, -11.91, 0.00)),
    "face_mid": ("union", 20.09, "face", (0.00, -15.72, 38.75, 64.93, 23.17, 67.50, 0.00, 0.95, 0.00)),
    "maxilla": ("union", 7.92, "sub", (0.00, -52.12, 66.74, 51.86, 23.21, 35.52, 0.00, -2.01, 0.00)),
    "lower_face": ("union", 13.59, "jaw", (0.00, -70.11, 64.50, 48.48, 36.78, 31.39, 0.00, 8.68, 0.00)),
    "jaw_body": ("union", 10.74, "jaw", (27.79, -94.83, 53.33, 26.91, 11.92, 19.37, 68.92, -28.93, 7.05)),
    "ramus": ("union", 5.83, "jaw", (49.91, -46.67, 4.56, 6.25, 38.17, 7.39, 3.35, -2.83, -9.26)),
    "masseter": ("union", 12.36, "jaw", (47.68, -52.11, 18.97, 16.43, 35.66, 23.02, 6.56, -19.26, -9.09)),
    "jaw_angle": ("union", 7.88, "jaw", (37.99, -81.22, 24.16, 12.79, 12.38, 23.22, -1.59, -4.01, 0.15)),
    "chin": ("union", 15.55, "jaw", (0.00, -97.29, 77.28, 24.46, 15.96, 23.28, 0.00, -2.62, 0.00)),
    "cheek": ("union", 15.40, "cheek", (38.74, -30.67, 73.79, 26.19, 13.52, 17.33, 36.03, 11.89, -3.40)),
    "cheek_low": ("union", 18.83, "jaw", (44.81, -53.28, 47.83, 15.39, 31.69, 13.07, 47.58, 8.58, -9.86)),
    "brow": ("union", 16.40, "brow", (26.77, 13.39, 72.75, 27.63, 10.88, 19.05, 14.67, -19.08, -12.39)),
    "orbit": ("subtract", 15.08, "eye", (33.43, -5.82, 97.16, 22.44, 18.02, 7.68, -0.37, -5.93, -28.15)),
    "nose_tip": ("nose", 6.14, "nose", (0.00, -30.38, 111.74, 13.57, 11.66, 6.65, 0.00, -14.99, 0.00)),
    "ala": ("nose", 8.98, "ala", (11.34, -38.43, 103.34, 8.82, 4.94, 6.31, 19.10, -14.76, -13.95)),
    "upper_lip": ("lips", 8.24, "mouth", (0.00, -59.28, 99.22, 20.88, 9.85, 6.65, 0.00, -7.87, 0.00)),
    "lower_lip": ("lips", 5.00, "mouth", (0.00, -78.92, 92.23, 21.43, 4.78, 14.30, 0.00, -15.00, 0.00)),
}

_G = None  # the generic anatomy (reference for _place), computed on first use


def _place(name: str, a: Anatomy, design=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Centre, semi-axes and rotation of a DESIGN primitive on the head with anatomy ``a``."""
    global _G
    if _G is None:
        _G = anatomy(HeadParams())
    g, p = _G, a.p
    _, _, anchor, spec = (design or DESIGN)[name]
    c0, r0 = np.array(spec[0:3]), np.array(spec[3:6])
    R = rot(*spec[6:9])
    fh = p.face_height
    if anchor == "head":
        s = np.array([p.head_width, p.head_height, p.head_depth])
        c, r = c0 * s, r0 * s
    elif anchor == "face":
        c, r = c0 * [p.head_width, 1.0, 1.0] + [0.0, (c0[1] - g.nasion[1]) * (fh - 1.0), 0.0], r0 * [p.head_width, fh, 1.0]
    elif anchor == "sub":
        c, r = c0 * [p.mouth_width, 1.0, 1.0] + (a.subnasale - g.subnasale) * [0, 1, 1], r0 * [p.mouth_width, 1.0, 1.0]
    elif anchor == "jaw":
        k = p.chin_height * fh
        c = np.array([c0[0] * p.jaw_width, a.mouth_y + (c0[1] - g.mouth_y) * k, c0[2] + (a.chin[2] - g.chin[2])])
        r = r0 * [p.jaw_width, k, 1.0]
    elif anchor == "cheek":
        c, r = c0 * [p.head_width, 1.0, 1.0], r0 * (0.8 + 0.2 * p.cheekbones)
    elif anchor == "brow":
        c = c0 * [p.eye_spacing, 1.0, 1.0] + [0.0, a.eye_c[1] - g.eye_c[1], 2.0 * (p.brow_ridge - 1.0)]
        r = r0
    elif anchor == "eye":
        c, r = c0 + (a.eye_c - g.eye_c), r0
    elif anchor == "nose":
        c, r = c0 + (a.nose_tip - g.nose_tip), r0 * [p.nose_width, p.nose_length, p.nose_projection]
    elif anchor == "ala":
        c = np.array([c0[0] * p.nose_width, c0[1] + a.subnasale[1] - g.subnasale[1], c0[2] + a.subnasale[2] - g.subnasale[2]])
        r = r0 * [p.nose_width, 1.0, 1.0]
    elif anchor == "mouth":
        c = np.array([c0[0] * p.mouth_width, a.mouth_y + (c0[1] - g.mouth_y) * p.lip_fullness, c0[2] + a.mouth_z - g.mouth_z])
        r = r0 * [p.mouth_width, p.lip_fullness, 0.8 + 0.2 * p.lip_fullness]
    else:
        raise ValueError(anchor)
    return c, r, R


def _prim(name: str, a: Anatomy, design=None):
    c, r, R = _place(name, a, design)
    return (lambda Y: sdf.ellipsoid(Y, c, r, R)), c, float(r.max())


def skin_sdf(P: np.ndarray, a: Anatomy, design=None) -> np.ndarray:
    """Signed distance (approximate, mm) to the closed skin surface at ``P`` (N, 3); negative inside."""
    D = design or DESIGN
    X = _fold(P)
    S = sdf.Sculpture(X)

    def put(name):
        op, k = D[name][0], D[name][1]
        f, c, rmax = _prim(name, a, D)
        (S.subtract if op == "subtract" else S.union)(f, k, c, rmax)

    # --- base masses
    for name in ("vault", "cranium", "face_mid", "maxilla", "lower_face", "jaw_body", "ramus", "masseter", "jaw_angle", "chin"):
        put(name)

    def neck(Y):
        n = sdf.capsule(Y, [0.0, -40.0, -22.0], [0.0, -150.0, -28.0], 52.0, 56.0)
        return sdf.smooth_intersect(n, -(Y[1] + 165.0), 4.0)

    S.union(neck, 16.0, [0.0, -100.0, -25.0], 125.0)
    for name in ("cheek", "cheek_low", "brow", "orbit"):
        put(name)
    # --- eyelid domes
    lid_t, lid_k, lid_medial, lid_forward = LID_DOME
    lid_c = a.eye_c + [-lid_medial, 0.0, lid_forward]
    S.union(lambda Y: sdf.sphere(Y, lid_c, a.eye_r + lid_t), lid_k, lid_c, a.eye_r + lid_t)
    # --- nose: bridge from the nasion to the tip, tip and alae; nostrils
    nt = a.nose_tip
    b0, b1 = a.nasion + [0.0, 0.0, -4.0], nt + [0.0, 3.0, -7.0]
    f_tip, _, _ = _prim("nose_tip", a, D)
    f_ala, _, _ = _prim("ala", a, D)

    def nose(Y):
        n = sdf.smooth_union(sdf.capsule(Y, b0, b1, 6.0, 8.0), f_tip(Y), D["nose_tip"][1])
        return sdf.smooth_union(n, f_ala(Y), D["ala"][1])

    S.union(nose, 5.0, (a.nasion + nt) / 2, 0.5 * np.linalg.norm(a.nasion - nt) + 25.0)
    ns_c = [a.alar_half * 0.41, a.subnasale[1] + 6.0, nt[2] - 13.0]
    S.subtract(lambda Y: sdf.ellipsoid(Y, ns_c, [3.0, 3.0, 4.5], rot(yaw_deg=15.0, pitch_deg=-10.0)), 1.0, ns_c, 4.5)
    # --- lips
    f_up, c_up, r_up = _prim("upper_lip", a, D)
    f_lo, c_lo, r_lo = _prim("lower_lip", a, D)
    S.union(lambda Y: np.minimum(f_up(Y), f_lo(Y)), D["upper_lip"][1], 0.5 * (c_up + c_lo), max(r_up, r_lo) + 8.0)
    # --- ears: a tilted plate with a bowl, joined to the head side
    ec, s = a.ear_c, a.ear_s
    Re = rot(yaw_deg=-25.0, pitch_deg=-8.0)
    E = sdf.ellipsoid

    def ear(Y):
        e = sdf.smooth_union(E(Y, ec + [4.0, 0.0, -4.0], [5.0 * s, 31.0 * s, 17.0 * s], Re),
                             E(Y, ec + [-6.0, -3.0, 6.0], [8.0, 14.0 * s, 9.0 * s]), 5.0)
        return sdf.smooth_subtract(e, E(Y, ec + [9.0, -4.0, -1.0], [4.0, 12.0 * s, 8.0 * s], Re), 2.0)

    S.union(ear, 3.0, ec, 36.0 * s)
    # --- carve the openings (sharp enough to keep the lips and lids apart)
    S.subtract(lambda Y: eye_socket_sdf(Y, a), 0.0, a.eye_c, a.eye_r + EYE_GAP)
    S.subtract(lambda Y: eye_fissure_sdf(Y, a), 0.6, a.eye_c + [0.0, 0.0, 14.0], 16.0)
    cav_c = [0.0, a.mouth_y + 1.0, a.mouth_z - 30.0]
    S.subtract(lambda Y: mouth_cavity_sdf(Y, a), 3.0, cav_c, 25.0)
    S.subtract(lambda Y: mouth_slit_sdf(Y, a), 0.0, [0.0, a.mouth_y, a.mouth_z - 10.0], a.mouth_half + 25.0)
    return S.d
