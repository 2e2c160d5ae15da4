"""The parametric head: identity parameters -> anatomical feature points -> a signed-distance sculpture.

In the spirit of Parke's parametric face: a base shape (cranium, face mass, jaw, neck) is
moulded by identity parameters and carries anatomical features (brow ridge, cheekbones, nose
with nostrils, orbits with eyelids, lips around a mouth slit opening into a mouth cavity,
ears). :class:`HeadParams` holds the identity (dimensionless factors, 1 = the generic head;
mm offsets where noted); :func:`anatomy` turns it into feature points in mm (head frame: +y up,
+z forward, +x subject's left, origin near the middle of the head); :func:`skin_sdf` is the
closed skin surface (negative inside) that the builder polygonises.

The default proportions were measured on an adult head (eye, nose, mouth and jaw positions,
mid-sagittal and transverse profiles) and are plain numbers here, not copied geometry.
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


def _fold(P: np.ndarray) -> np.ndarray:
    """(N, 3) points -> (3, N) with x folded onto the left side (the head is mirror-symmetric)."""
    X = np.array(np.asarray(P, dtype=np.float64).T, order="C")
    np.abs(X[0], out=X[0])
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


def eye_fissure_sdf(X: np.ndarray, a: Anatomy) -> np.ndarray:
    """The almond-shaped opening between the eyelids, in front of each eyeball."""
    q = sdf.local(X, a.eye_c, rot(yaw_deg=18.0, roll_deg=-6.0))
    w, h = 14.0, 4.6
    rr = (w * w + h * h) / (2 * h)
    up = np.sqrt(q[0] * q[0] + (q[1] - (h - rr)) ** 2) - rr
    dn = np.sqrt(q[0] * q[0] + (q[1] + (h - rr)) ** 2) - rr
    front = a.eye_r * 0.55 - q[2]
    return np.maximum(np.maximum(up, dn), front)


def skin_sdf(P: np.ndarray, a: Anatomy) -> np.ndarray:
    """Signed distance (approximate, mm) to the closed skin surface at ``P`` (N, 3); negative inside."""
    X = _fold(P)
    p = a.p
    E = sdf.ellipsoid
    S = sdf.Sculpture(X)
    # --- base: cranium, face mass, jaw, neck
    S.union(lambda Y: E(Y, a.cranium_c, a.cranium_r, rot(pitch_deg=-8.0)), 0.0, a.cranium_c, a.cranium_r.max())
    fm_c, fm_r = [0.0, -28.0, 50.0], [60.0 * p.head_width, 46.0, 52.0]
    S.union(lambda Y: E(Y, fm_c, fm_r), 12.0, fm_c, max(fm_r))
    mx_c, mx_r = [0.0, a.subnasale[1] - 6.0, 66.0], [40.0 * p.mouth_width, 26.0, 38.0]
    S.union(lambda Y: E(Y, mx_c, mx_r), 10.0, mx_c, max(mx_r))
    g = a.gonion
    chin_c = np.array([12.0, a.chin[1] + 9.0, a.chin[2] - 9.0])
    ram_a = np.array([g[0] + 3.0, a.tmj[1] - 2.0, a.tmj[2] + 2.0])
    lf_c, lf_r = [0.0, a.mouth_y - 14.0, 58.0], [44.0 * p.jaw_width, 32.0 * p.chin_height, 42.0]
    cb_c, cb_r = [0.0, a.chin[1] + 12.0, a.chin[2] - 8.0], [19.0, 13.0, 14.0]

    def jaw(Y):
        j = np.minimum(sdf.capsule(Y, g, chin_c, 11.0, 10.0), sdf.capsule(Y, ram_a, g, 12.0, 11.0))
        j = sdf.smooth_union(j, E(Y, lf_c, lf_r), 14.0)
        return sdf.smooth_union(j, E(Y, cb_c, cb_r), 8.0)

    S.union(jaw, 14.0, [30.0, a.mouth_y - 20.0, 50.0], 95.0)

    def neck(Y):
        n = sdf.capsule(Y, [0.0, -40.0, -22.0], [0.0, -150.0, -28.0], 52.0, 56.0)
        return sdf.smooth_intersect(n, -(Y[1] + 165.0), 4.0)

    S.union(neck, 16.0, [0.0, -100.0, -25.0], 125.0)
    # --- cheekbones and brow ridge
    ck_c = [48.0, -22.0, 60.0]
    S.union(lambda Y: E(Y, ck_c, [18.0, 14.0, 20.0], rot(yaw_deg=35.0)) + 3.0 * (1.0 - p.cheekbones), 12.0, ck_c, 20.0)
    br_c = [28.0, a.eye_c[1] + 18.0, 84.0]
    S.union(lambda Y: E(Y, br_c, [26.0, 8.0, 12.0], rot(yaw_deg=25.0)) + 2.5 * (1.0 - p.brow_ridge), 9.0, br_c, 26.0)
    # --- orbits: recess, lid dome
    ob_c = a.eye_c + [1.0, 0.0, 15.0]
    S.subtract(lambda Y: E(Y, ob_c, [19.0, 14.0, 11.0]), 6.0, ob_c, 19.0)
    S.union(lambda Y: sdf.sphere(Y, a.eye_c, a.eye_r + 3.2), 4.0, a.eye_c, a.eye_r + 3.2)
    # --- nose: bridge, tip, alae, nostrils
    nt = a.nose_tip
    b0, b1 = a.nasion + [0.0, 0.0, -4.0], nt + [0.0, 3.0, -7.0]
    tip_c, tip_r = nt + [0.0, 0.0, -9.0], [10.0 * p.nose_width, 8.5, 9.5]
    al_c = [a.alar_half * 0.72, a.subnasale[1] + 4.0, a.subnasale[2] - 6.0]

    def nose(Y):
        n = sdf.smooth_union(sdf.capsule(Y, b0, b1, 6.0, 8.0), E(Y, tip_c, tip_r), 6.0)
        return sdf.smooth_union(n, E(Y, al_c, [7.5, 7.0, 9.0], rot(yaw_deg=30.0)), 5.0)

    S.union(nose, 5.0, (a.nasion + nt) / 2, 0.5 * np.linalg.norm(a.nasion - nt) + 25.0)
    ns_c = [a.alar_half * 0.38, a.subnasale[1] + 2.0, nt[2] - 11.0]
    S.subtract(lambda Y: E(Y, ns_c, [3.0, 2.2, 5.5], rot(yaw_deg=15.0, pitch_deg=-25.0)), 1.0, ns_c, 5.5)
    # --- lips
    up_c = [0.0, a.mouth_y + a.lip_th * 0.7, a.mouth_z - 4.0]
    up_r = [a.mouth_half, a.lip_th, 7.5 + a.lip_th * 0.3]
    lo_c = [0.0, a.mouth_y - a.lip_th * 0.75, a.mouth_z - 5.0]
    lo_r = [a.mouth_half * 0.9, a.lip_th * 1.05, 7.5 + a.lip_th * 0.3]
    S.union(lambda Y: np.minimum(E(Y, up_c, up_r), E(Y, lo_c, lo_r)), 5.0, [0.0, a.mouth_y, a.mouth_z - 4.0], a.mouth_half + 2.0)
    # --- ears: a tilted plate with a bowl, joined to the head side
    ec, s = a.ear_c, a.ear_s
    Re = rot(yaw_deg=-25.0, pitch_deg=-8.0)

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
