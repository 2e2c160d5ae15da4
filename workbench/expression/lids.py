"""Eyelids: the palpebral part of the orbicularis oculi closes the lids by turning them over the eye.

The paper's sphincter (Eq. (11)) pulls the skin towards the ring's centre in its plane: it narrows
the eye and raises the cheek (the orbital part, AU6/7), but it cannot close the lids: they would
have to slide over the eyeball, and pulling them together in a plane folds the thin lid skin
long before they meet (the fold guard then stops them apart). Real lids close by turning about
the eye's centre, so this module turns them.

Choices the paper leaves open (it has no lid model)
---------------------------------------------------
Drive. The activation a of ``orbicularis_oculi_<side>`` closes that eye's lids by the fraction a
    (1 = closed); the sphincter acts as well, on the orbital ring.
Geometry. Per eye: centre c = the mean of its eyeball's vertices (the ``eyeballs`` region on
    that side of x = 0), the axis through c along +x (the head frame's left), so both eyes
    mirror each other. A vertex's angle about the axis is phi = atan2(y - c_y, z - c_z). The lid
    margins are found on the neutral mesh as the front sees them (:func:`_margins`): per 0.5 mm
    column across the eye, the skin just above and just below the eyeball showing between the
    lids (rays along -z); their angles are interpolated linearly in x and meet at the eye
    corners (iBUG 36, 39 / 42, 45). The iBUG lid landmarks alone (two per lid) miss the margin's
    curve by enough to leave a gap. Where the opening is still wide next to a corner (an eye
    facing forward, whose corner lies just beyond the last column that sees the eyeball), the meeting point is moved out along x so
    the margins close by at most ``corner_rate_deg_mm`` (4 deg per mm) towards it; a steeper
    closure shears the corner's skin until it folds and the fold guard holds the blink open.
    Closed, the margins meet at phi_low + ``meet`` (phi_up - phi_low) (meet = 0.3: the upper
    lid travels most of the way), up to ``closure`` = 0.995 of the way (a 0.5 % seam keeps the
    socket lining between the margins from collapsing to a line).
Weights. Above the upper margin the turn fades to 0 over ``span_up_deg`` (50 degrees) of phi,
    below the lower one over ``span_low_deg`` (30), with the C1 ramp of the jaw weights; between
    the margins (the socket lining behind the eye) it is interpolated linearly in phi between the
    two margin turns. Beyond the corners the turn is 0 (the two margins' turns vanish there);
    away from the eye it fades by a smoothstep of the distance from c, from ``r0`` to ``r1`` mm
    beyond the eyeball radius (6 / 14 mm). Every fade either runs across the motion (a shear) or
    makes the turn grow in the direction of travel (a stretch), so the turn folds nothing: the
    map phi -> phi + turn(phi) is increasing while the margins stay ``closure`` < 1 apart.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.expression.jaw import rotate_about_axis
from workbench.generic.rigging import ramp
from workbench.render.scene import RayScene

LIDS = {"r": (("36", "37", "38", "39"), ("36", "41", "40", "39")),
        "l": (("42", "43", "44", "45"), ("42", "47", "46", "45"))}
AXIS = np.array([1.0, 0.0, 0.0])


@dataclass(frozen=True)
class LidRig:
    """One eye's lid turn: ``idx`` (N,) the vertices that turn, ``turn`` (N,) their full-closure
    angle (radians, right-handed about +x through ``centre`` (3,))."""

    side: str
    centre: np.ndarray
    idx: np.ndarray
    turn: np.ndarray


def lid_rigs(V: np.ndarray, F: np.ndarray, eyeball_vertices: np.ndarray, landmarks: dict[str, int], meet: float = 0.3,
             closure: float = 0.995, span_up_deg: float = 50.0, span_low_deg: float = 30.0,
             r0: float = 6.0, r1: float = 14.0, corner_rate_deg_mm: float = 4.0) -> list[LidRig]:
    """The lid rigs of both eyes of a head (see the module docstring); an eye whose landmarks or
    eyeball are missing is left out.

    Parameters
    ----------
    V : (#V, 3) neutral positions, mm. F : (#F, 3) triangles. eyeball_vertices : the ``eyeballs`` region's indices.
    landmarks : iBUG name -> vertex index.
    """
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    eye = np.zeros(len(V), bool)
    eye[np.asarray(eyeball_vertices, dtype=np.int64)] = True
    out = []
    for side, (up, low) in LIDS.items():
        if not all(n in landmarks for n in up + low):
            continue
        sign = 1.0 if side == "l" else -1.0
        ball = np.flatnonzero(eye & (sign * V[:, 0] > 0))
        if ball.size == 0:
            continue
        c = V[ball].mean(axis=0)
        radius = float(np.linalg.norm(V[ball] - c, axis=1).max())
        phi = np.arctan2(V[:, 1] - c[1], V[:, 2] - c[2])

        xu, au, al = _margins(V, F, eye, c, V[[landmarks[n] for n in up + low]], radius + r0, corner_rate_deg_mm)
        x = V[:, 0]
        phi_u = np.interp(x, xu, au)
        phi_l = np.interp(x, xu, al)
        # the margins' turns: the upper one down (< 0), the lower one up (> 0), 0 beyond the corners
        du = np.interp(x, xu, -closure * (1 - meet) * (au - al), left=0.0, right=0.0)
        dl = np.interp(x, xu, closure * meet * (au - al), left=0.0, right=0.0)
        t_up = ramp(1.0 - (phi - phi_u) / np.deg2rad(span_up_deg))
        t_low = ramp(1.0 - (phi_l - phi) / np.deg2rad(span_low_deg))
        with np.errstate(invalid="ignore", divide="ignore"):
            u = np.clip((phi - phi_l) / (phi_u - phi_l), 0.0, 1.0)
        turn = np.where(phi >= phi_u, du * t_up, np.where(phi <= phi_l, dl * t_low, (1 - u) * dl + u * du))
        d = np.linalg.norm(V - c, axis=1) - radius
        s = np.clip((r1 - d) / (r1 - r0), 0.0, 1.0)
        turn = turn * s * s * (3.0 - 2.0 * s)
        turn[eye] = 0.0
        # phi grows from +z towards +y, the opposite way to the right-handed turn about +x
        idx = np.flatnonzero(turn != 0)
        out.append(LidRig(side, c, idx, -turn[idx]))
    return out


def _margins(V, F, eye, c, P, reach, corner_rate: float, step: float = 0.1, col: float = 0.5, margin: float = 2.0):
    """The lid margins as seen from the front: per column x (every ``col`` mm across the eye's
    landmark box P (N, 3)), the skin just above and just below the eyeball showing between the
    lids (rays along -z every ``step`` mm). Returns x (K,) sorted, and the angles about the eye
    centre c of the upper and lower margin points (K,), radians; the columns at either end where
    no eyeball shows are replaced by the eye corners (the first and last of the upper margin's
    landmarks in P), where the margins meet. A column whose skin above or below lies
    farther than ``reach`` mm from c is dropped; a lower margin more than 1.2 times the median
    opening below the upper one is raised to it (the ray slipped past the lid into the socket).
    A corner closer to the last column than its opening (deg) / ``corner_rate`` mm is moved out
    to that distance, along x."""
    lo, hi = P.min(axis=0) - margin, P.max(axis=0) + margin
    xs = np.arange(lo[0], hi[0] + col / 2, col)
    ys = np.arange(lo[1] - 4 * margin, hi[1] + 4 * margin + step / 2, step)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    z0 = V[:, 2].max() + 10.0
    O = np.stack([gx.ravel(), gy.ravel(), np.full(gx.size, z0)], axis=1)
    h = RayScene(V, F).cast(O, np.tile([0.0, 0.0, -1.0], (len(O), 1)))
    ok = h.prim >= 0
    sees = np.zeros(len(O), bool)
    sees[ok] = eye[F[h.prim[ok]]].all(axis=1)
    hitp = O + np.where(ok, h.t, 0.0)[:, None] * np.array([0.0, 0.0, -1.0])
    phi = np.arctan2(hitp[:, 1] - c[1], hitp[:, 2] - c[2]).reshape(gx.shape)
    near = (ok & (np.linalg.norm(hitp - c, axis=1) < reach)).reshape(gx.shape)
    sees = sees.reshape(gx.shape)
    X, AU, AL = [], [], []
    for i in np.flatnonzero(sees.any(axis=1)):
        rows = np.flatnonzero(sees[i])
        top, bot = min(rows[-1] + 1, len(ys) - 1), max(rows[0] - 1, 0)
        if near[i, top] and near[i, bot]:  # a lid above and below, not the socket behind the eye
            X.append(xs[i]); AU.append(phi[i, top]); AL.append(phi[i, bot])
    X, AU, AL = np.array(X), np.array(AU), np.array(AL)
    AL = np.maximum(AL, AU - 1.2 * np.median(AU - AL))  # a ray that slipped past the lower lid
    # the eye corners (the first and last landmark of P's upper margin) close the margins
    corners = P[[0, 3]][np.argsort(P[[0, 3], 0])]
    ca = np.arctan2(corners[:, 1] - c[1], corners[:, 2] - c[2])
    # inside the corners, and both margins in front of the eye's centre (not the socket behind it)
    inside = (X > corners[0, 0]) & (X < corners[1, 0]) & (np.abs(AU) < np.pi / 2) & (np.abs(AL) < np.pi / 2) & (AU > AL)
    X, AU, AL = X[inside], AU[inside], AL[inside]
    if len(X):  # the margins close no faster than corner_rate (deg per mm) towards each corner
        reach_x = np.degrees(AU[[0, -1]] - AL[[0, -1]]) / corner_rate
        corners[0, 0] = min(corners[0, 0], X[0] - reach_x[0])
        corners[1, 0] = max(corners[1, 0], X[-1] + reach_x[1])
    return (np.concatenate([[corners[0, 0]], X, [corners[1, 0]]]), np.concatenate([[ca[0]], AU, [ca[1]]]),
            np.concatenate([[ca[0]], AL, [ca[1]]]))


def lid_displacement(V: np.ndarray, rigs: list[LidRig], closure: dict[str, float]) -> np.ndarray:
    """(#V, 3) mm: each eye's lids turned by ``closure[side]`` (0 open .. 1 closed) of their full turn."""
    V = np.asarray(V, dtype=np.float64)
    dV = np.zeros_like(V)
    for r in rigs:
        a = float(closure.get(r.side, 0.0))
        if a == 0.0 or r.idx.size == 0:
            continue
        P = V[r.idx]
        dV[r.idx] = rotate_about_axis(P, r.centre, AXIS, a * r.turn) - P
    return dV
