"""Waters vector muscles: per-vertex displacements of linear, sphincter and sheet muscles, Eq. (7)-(11).

A muscle is read from the generic model card (``workbench.generic.model``); these functions need
only its geometric attributes, so any object carrying them works:

- linear muscle: ``attachment`` V1 (3,) mm on the bone, ``insertion`` V2 (3,) mm in the skin,
  ``zone_deg`` Omega (full cone angle, degrees), ``rs_mm`` Rs and ``rf_mm`` Rf (mm, from V1);
- sphincter: ``center`` C (3,) mm, ``axes`` (3, 3) rows = major, minor, normal unit vectors,
  ``semi_axes_mm`` (l_M, l_m);
- sheet: ``attachment`` V1 and ``insertion`` V2 (3,) mm, the midpoints of the fibres' bony and
  skin edges, ``width_axis`` w (3,), ``width_mm`` W, ``rf_mm`` Rf, ``depth_mm``.

Choices the paper leaves open (Sec. 3.1; docs/method.md#open-choices)
--------------------------------------------------------------------
Sign and units of K.
    A positive K *contracts* every muscle: a linear muscle pulls skin towards its bone
    attachment V1, a sphincter pulls skin towards its centre C. Eq. (11) as printed pushes
    outwards for K > 0; we negate it so that both muscle types read the same way.
Linear form (``form``).
    ``"paper"``  P' = P + K A R (V1 - P): the unnormalised vector of Eq. (7). K is dimensionless
    (the fraction of the way to V1 at full weight); the pull grows with the distance from V1.
    ``"waters"`` P' = P + K A R (V1 - P) / |V1 - P|: Waters (1987)'s unit direction. K is a length
    in mm, the largest displacement the muscle can give (at D = Rs on its axis).
    Default ``"waters"``: K then means the same thing on every muscle (a long zygomatic and a
    short corrugator with equal K move their skin equally), presets are written in mm that read
    directly, and a bound on K (K < 2 Rs / pi) guarantees that no vertex is pulled past V1. The
    paper's form makes a long muscle's pull several times a short one's for the same K.
Zone.
    A vertex is inside a linear muscle's zone when its angle mu to the axis V2 - V1 is below
    Omega / 2 and its distance D from V1 is at most Rf; Eq. (8)-(10) give zero on that boundary,
    so the field is continuous. Outside the zone a vertex does not move.
Sphincter reach off its plane.
    Eq. (11) weighs a vertex by its in-plane coordinates (p_M, p_m) only. We limit it to a slab
    around the ellipse plane with a cosine taper cos(pi/2 |p_n| / depth), depth = min(l_M, l_m) by default
    (zero beyond), so the lips contract but the teeth, the nose and the back of the head behind
    the ellipse do not. The displacement direction is the in-plane part of P - C
    (p_M e_M + p_m e_m): it equals Eq. (11) exactly in the plane, and keeps the lips, which bulge
    in front of C, from being dragged back into the mouth as they contract. Outside the ellipse
    ((p_M/l_M)^2 + (p_m/l_m)^2 > 1) the weight is zero.
Sphincter bulge.
    Eq. (11) moves skin in the ellipse's plane only, so a contracting orbicularis oris narrows
    the mouth but cannot push the lips forward as a pucker does. Lips are nearly incompressible:
    gathered in, they bulge out. We add, per sphincter, an optional out-of-plane term: the skin
    moves along the normal e_n (out of the face) by ``bulge`` times the length of its in-plane
    travel, ``bulge K f t r`` with r = |p_M e_M + p_m e_m|. It is 0 at the centre and at the
    ellipse, largest on the lips between, linear in K like the rest; ``presets.yaml`` gives the
    orbicularis oris a bulge, the orbicularis oculi none.
Sheet muscles.
    The paper (Sec. 3.1) names the sheet muscle as the third type without equations; we follow Waters
    (1987): parallel fibres over a rectangle of width W from the bony edge (through V1) to the
    skin edge (through V2), all pulling along the one direction u = V2 -> V1 (not towards a
    point: that is what sets them apart from a linear muscle). The weight along the fibres is
    Eq. (9)-(10) with D the distance s from the bony edge and Rs = |V1 - V2| (the most pull at
    the skin edge, fading to 0 at Rf); across them a cosine from 1 on the centre line to 0 at
    the sides (|c| = W/2), the side fall-off of Waters' rectangular zone; off the sheet the
    sphincter's slab taper cos(pi/2 |h| / depth), so a curved face beneath a flat sheet moves
    only near the sheet. K is a length in mm as for the linear muscles (``"waters"``), or the
    fraction of s (``"paper"``). The card's sheet is the platysma (lip stretcher of fear, AU20).
Combining muscles.
    The displacements of all muscles of an expression are each computed from the *neutral*
    positions and summed. The result does not depend on the muscle order, is linear in the
    activations (so interpolating activations interpolates the shape), and is what Waters'
    model does when muscles act at once; applying muscles one after another would make each
    act on skin the previous ones had already moved.

References
----------
K. Waters, "A muscle model for animating three-dimensional facial expression", SIGGRAPH 1987.
"""

from __future__ import annotations

from typing import Iterable, Literal, Mapping

import numpy as np

Form = Literal["paper", "waters"]
FORMS: tuple[str, ...] = ("paper", "waters")
DEFAULT_FORM: Form = "waters"


def angular_falloff(V: np.ndarray, attachment: np.ndarray, insertion: np.ndarray, zone_deg: float) -> np.ndarray:
    """Angular weight A of Eq. (8): cos(mu / (Omega/2) * pi/2) inside the cone, 0 outside.

    Parameters
    ----------
    V : (#V, 3) vertex positions P, mm.
    attachment, insertion : (3,) V1 and V2, mm.
    zone_deg : Omega, the full cone angle in degrees (0 < Omega < 360).

    Returns
    -------
    A : (#V,) in [0, 1]; 0 at V1 itself (the angle is undefined there).
    """
    V1 = np.asarray(attachment, dtype=np.float64)
    axis = np.asarray(insertion, dtype=np.float64) - V1
    axis = axis / np.linalg.norm(axis)
    d = V - V1
    D = np.linalg.norm(d, axis=1)
    half = np.deg2rad(zone_deg) / 2.0
    with np.errstate(invalid="ignore", divide="ignore"):
        cos_mu = np.clip((d @ axis) / D, -1.0, 1.0)
    mu = np.arccos(cos_mu)
    A = np.where((D > 0) & (mu < half), np.cos(mu / half * (np.pi / 2)), 0.0)
    return A


def radial_falloff(D: np.ndarray, rs: float, rf: float) -> np.ndarray:
    """Radial weight R of Eq. (9)-(10) for distances D = |P - V1| (mm).

    R = cos((1 - D/Rs) pi/2) for D <= Rs (0 at V1, 1 at Rs); cos((D - Rs)/(Rf - Rs) pi/2) for
    Rs < D <= Rf (1 at Rs, 0 at Rf); 0 beyond Rf. Returns (#V,) in [0, 1].
    """
    D = np.asarray(D, dtype=np.float64)
    inner = np.cos((1.0 - D / rs) * (np.pi / 2))
    outer = np.cos((D - rs) / (rf - rs) * (np.pi / 2))
    return np.where(D <= rs, inner, np.where(D <= rf, outer, 0.0))


def linear_muscle_displacement(V: np.ndarray, muscle, K: float, form: Form = DEFAULT_FORM) -> np.ndarray:
    """Displacement of every vertex by one contracting linear muscle, Eq. (7)-(10).

    Parameters
    ----------
    V : (#V, 3) neutral vertex positions P, mm.
    muscle : object with ``attachment``, ``insertion``, ``zone_deg``, ``rs_mm``, ``rf_mm``.
    K : contraction; > 0 pulls towards V1. Dimensionless for ``form="paper"``, mm for ``"waters"``.
    form : ``"paper"`` (unnormalised V1 - P, Eq. (7) as printed) or ``"waters"`` (unit direction).

    Returns
    -------
    dV : (#V, 3) float64, mm; P' = P + dV. Zero outside the muscle's zone.

    Notes
    -----
    ``dV = K A R (V1 - P)`` (paper) or ``K A R (V1 - P) / |V1 - P|`` (waters), with A from Eq. (8)
    and R from Eq. (9)-(10).
    """
    if form not in FORMS:
        raise ValueError(f"form must be one of {FORMS}, got {form!r}")
    V = np.asarray(V, dtype=np.float64)
    dV = np.zeros_like(V)
    if K == 0:
        return dV
    V1 = np.asarray(muscle.attachment, dtype=np.float64)
    rf = float(muscle.rf_mm)
    # Only vertices within Rf of V1 can move: evaluate the weights on those alone.
    near = np.flatnonzero(np.einsum("ij,ij->i", V - V1, V - V1) <= rf * rf)
    if near.size == 0:
        return dV
    P = V[near]
    toward = V1 - P
    D = np.linalg.norm(toward, axis=1)
    w = K * angular_falloff(P, V1, muscle.insertion, muscle.zone_deg) * radial_falloff(D, muscle.rs_mm, rf)
    if form == "waters":
        with np.errstate(invalid="ignore", divide="ignore"):
            w = np.where(D > 0, w / D, 0.0)
    dV[near] = w[:, None] * toward
    return dV


def sphincter_displacement(V: np.ndarray, sphincter, K: float, depth_mm: float | None = None,
                           bulge: float = 0.0) -> np.ndarray:
    """Displacement of every vertex by one contracting sphincter muscle, Eq. (11).

    Parameters
    ----------
    V : (#V, 3) neutral vertex positions P, mm.
    sphincter : object with ``center`` C (3,), ``axes`` (3, 3) rows e_M, e_m, e_n (unit),
        ``semi_axes_mm`` (l_M, l_m).
    K : contraction, dimensionless; > 0 pulls towards C (a fraction of the in-plane offset).
    depth_mm : half-thickness of the slab around the ellipse plane the sphincter reaches;
        ``None`` -> min(l_M, l_m).
    bulge : the gathered skin moves out along the normal e_n by ``bulge`` times its in-plane
        travel (0: Eq. (11) alone; see "Sphincter bulge" in the module docstring).

    Returns
    -------
    dV : (#V, 3) float64, mm.

    Notes
    -----
    With (p_M, p_m, p_n) = P's coordinates in the ellipse frame,
    ``f = 1 - sqrt(l_M^2 p_m^2 + l_m^2 p_M^2) / (l_M l_m)`` (Eq. (11)), clipped at 0 outside the
    ellipse, ``t = cos(pi/2 |p_n| / depth)`` (0 for |p_n| >= depth) and
    ``dV = -K f t (p_M e_M + p_m e_m) + bulge K f t |p_M e_M + p_m e_m| e_n``: in the plane and
    without bulge this is Eq. (11) with the sign of K flipped.
    """
    V = np.asarray(V, dtype=np.float64)
    dV = np.zeros_like(V)
    if K == 0:
        return dV
    C = np.asarray(sphincter.center, dtype=np.float64)
    axes = np.asarray(sphincter.axes, dtype=np.float64)
    lM, lm = (float(x) for x in sphincter.semi_axes_mm)
    depth = min(lM, lm) if depth_mm is None else float(depth_mm)
    q = (V - C) @ axes.T  # (#V, 3): p_M, p_m, p_n
    f = 1.0 - np.sqrt(lM**2 * q[:, 1] ** 2 + lm**2 * q[:, 0] ** 2) / (lM * lm)
    inside = (f > 0) & (np.abs(q[:, 2]) < depth)
    if not inside.any():
        return dV
    qi = q[inside]
    t = np.cos(np.pi / 2 * np.abs(qi[:, 2]) / depth)
    w = -K * f[inside] * t
    dV[inside] = w[:, None] * (qi[:, :1] * axes[0] + qi[:, 1:2] * axes[1])
    if bulge:
        dV[inside] += (-bulge * w * np.hypot(qi[:, 0], qi[:, 1]))[:, None] * axes[2]
    return dV


def sheet_muscle_displacement(V: np.ndarray, sheet, K: float, form: Form = DEFAULT_FORM) -> np.ndarray:
    """Displacement of every vertex by one contracting sheet muscle (Waters 1987's third type).

    Parameters
    ----------
    V : (#V, 3) neutral vertex positions P, mm.
    sheet : object with ``attachment`` V1, ``insertion`` V2 (3,) (the midpoints of the fibres'
        bony and skin edges), ``width_axis`` w (3,) unit across the fibres, ``width_mm`` W,
        ``rf_mm`` Rf and ``depth_mm`` (see :class:`workbench.generic.model.SheetMuscle`).
    K : contraction, > 0 pulls along the fibres towards the bony edge; mm for ``"waters"``,
        dimensionless (a fraction of the distance s to the bony edge) for ``"paper"``.

    Returns
    -------
    dV : (#V, 3) float64, mm.

    Notes
    -----
    With u = (V1 - V2) / |V1 - V2| (the pull), n = u x w and, for P - V1, the coordinates
    s = -(P - V1) . u along the fibres from the bony edge, c = (P - V1) . w across and
    h = (P - V1) . n off the sheet: ``X = cos(pi/2 |c| / (W/2))`` (0 for |c| >= W/2), R(s) of
    Eq. (9)-(10) with Rs = |V1 - V2| (0 for s <= 0), ``t = cos(pi/2 |h| / depth)`` (0 beyond), and
    ``dV = K X R t u`` (waters) or ``K X R t s u`` (paper).
    """
    if form not in FORMS:
        raise ValueError(f"form must be one of {FORMS}, got {form!r}")
    V = np.asarray(V, dtype=np.float64)
    dV = np.zeros_like(V)
    if K == 0:
        return dV
    V1 = np.asarray(sheet.attachment, dtype=np.float64)
    d = V1 - np.asarray(sheet.insertion, dtype=np.float64)
    rs = float(np.linalg.norm(d))
    u = d / rs
    w = np.asarray(sheet.width_axis, dtype=np.float64)
    n = np.cross(u, w)
    q = V - V1
    s_, c, h = -(q @ u), q @ w, q @ n
    half, depth, rf = 0.5 * float(sheet.width_mm), float(sheet.depth_mm), float(sheet.rf_mm)
    inside = (s_ > 0) & (s_ < rf) & (np.abs(c) < half) & (np.abs(h) < depth)
    if not inside.any():
        return dV
    si = s_[inside]
    wgt = K * np.cos(np.pi / 2 * np.abs(c[inside]) / half) * radial_falloff(si, rs, rf) * np.cos(np.pi / 2 * np.abs(h[inside]) / depth)
    if form == "paper":
        wgt = wgt * si
    dV[inside] = wgt[:, None] * u
    return dV


def is_sheet(muscle) -> bool:
    """True for a sheet muscle (has a width axis)."""
    return hasattr(muscle, "width_axis")


def is_sphincter(muscle) -> bool:
    """True for a sphincter (has a centre and semi-axes), False for a linear muscle."""
    return hasattr(muscle, "semi_axes_mm")


def muscle_displacement(V: np.ndarray, muscle, K: float, form: Form = DEFAULT_FORM,
                        sphincter_depth_mm: float | None = None, bulge: float = 0.0) -> np.ndarray:
    """Displacement (#V, 3) mm by one muscle of either type (see the two functions above;
    ``bulge`` applies to sphincters only)."""
    if is_sphincter(muscle):
        return sphincter_displacement(V, muscle, K, sphincter_depth_mm, bulge)
    if is_sheet(muscle):
        return sheet_muscle_displacement(V, muscle, K, form)
    return linear_muscle_displacement(V, muscle, K, form)


def muscle_support(V: np.ndarray, muscle, sphincter_depth_mm: float | None = None) -> np.ndarray:
    """Indices of the vertices a muscle can move at all (a superset of its zone), for caching.

    Linear: within Rf of V1. Sheet: within Rf + W/2 + depth of V1. Sphincter: inside the ellipse's bounding box in its plane and within
    its slab. Evaluating a muscle on these alone gives the same displacements as on every vertex.
    """
    V = np.asarray(V, dtype=np.float64)
    if is_sheet(muscle):
        r = float(muscle.rf_mm) + 0.5 * float(muscle.width_mm) + float(muscle.depth_mm)
        d = V - np.asarray(muscle.attachment, dtype=np.float64)
        return np.flatnonzero(np.einsum("ij,ij->i", d, d) <= r * r)
    if is_sphincter(muscle):
        lM, lm = (float(x) for x in muscle.semi_axes_mm)
        depth = min(lM, lm) if sphincter_depth_mm is None else float(sphincter_depth_mm)
        q = np.abs((V - np.asarray(muscle.center, dtype=np.float64)) @ np.asarray(muscle.axes, dtype=np.float64).T)
        return np.flatnonzero((q[:, 0] < lM) & (q[:, 1] < lm) & (q[:, 2] < depth))
    d = V - np.asarray(muscle.attachment, dtype=np.float64)
    return np.flatnonzero(np.einsum("ij,ij->i", d, d) <= float(muscle.rf_mm) ** 2)


def expression_displacement(
    V: np.ndarray,
    muscles: Iterable,
    contractions: Mapping[str, float],
    form: Form = DEFAULT_FORM,
    movable: np.ndarray | None = None,
    sphincter_depth_mm: float | None = None,
    supports: Mapping[str, np.ndarray] | None = None,
    bulge: Mapping[str, float] | None = None,
) -> np.ndarray:
    """Summed displacement of the muscles of one expression, each computed from the neutral mesh.

    Parameters
    ----------
    V : (#V, 3) neutral vertex positions, mm.
    muscles : the model's muscles (each with a ``name``).
    contractions : muscle name -> K (see :func:`linear_muscle_displacement`,
        :func:`sphincter_displacement`); muscles not named do not act.
    form : linear-muscle form, ``"paper"`` or ``"waters"``.
    movable : optional (#V,) bool; vertices where it is False (e.g. the eyeballs) never move.
    supports : optional muscle name -> :func:`muscle_support` indices (already restricted to the
        movable vertices), computed once per mesh; then only those vertices are evaluated.
    bulge : optional muscle name -> a sphincter's bulge (see :func:`sphincter_displacement`).

    Returns
    -------
    dV : (#V, 3) float64, mm.
    """
    V = np.asarray(V, dtype=np.float64)
    dV = np.zeros_like(V)
    for m in muscles:
        K = float(contractions.get(m.name, 0.0))
        if K == 0.0:
            continue
        if supports is not None:
            idx = supports[m.name]
        else:
            idx = muscle_support(V, m, sphincter_depth_mm)
            if movable is not None:
                idx = idx[np.asarray(movable, dtype=bool)[idx]]
        if idx.size:
            dV[idx] += muscle_displacement(V[idx], m, K, form, sphincter_depth_mm, (bulge or {}).get(m.name, 0.0))
    return dV
