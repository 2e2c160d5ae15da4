"""Posing a head: muscles + jaw drive the skin, the mass-spring network relaxes the rest.

:class:`ExpressionRig` holds what does not change between frames (springs, rest lengths, the
movable and pinned vertex sets); :meth:`ExpressionRig.pose` turns one :class:`Expression` into
vertex positions. The model is a ``workbench.generic.model.GenericModel`` (any object with
``V, F, jaw_weights, jaw_axis, regions, muscles, landmarks``).

Choices the paper leaves open
-----------------------------
Order. Muscle displacements (summed from the neutral mesh) and the jaw rotation (of the neutral
    mesh) are added: ``X = V + dV_muscles + dV_jaw``. Muscles act on the skin at rest, the jaw
    carries the skin, so a smile with the mouth open is the sum of both.
Lids. The orbicularis oculi's activation per side also turns that eye's lids closed
    (``lids.py``); the turn is added to the muscle field and guarded with it, so a blink closes
    as far as it can without folding, and the sphincter's own in-plane pull (gain factor 0.5)
    narrows the eye.
Mouth cavity. The muscles' cones reach through the lips into the mouth cavity behind them. The
    cavity's lining is not skin the muscles pull, and a pull there folds it (a zygomatic drags
    the lining behind the lips as far as the lip corner), after which the fold guard cuts the
    whole smile. So the muscle field fades out with the depth behind the lips' parting line: in
    full up to 1 mm, 0 from 4 mm (``cavity_fade_mm``). The fade must be short: a field taken in
    part over a long depth compresses the slit's flat upper and lower faces along the pull
    until they turn over near the corners.
Slivers (``sliver_quality``, default 0.13). The mesh's nearly collinear triangles are hinged in
    the fold guard (``guard.sliver_hinges``): a sliver turns over under any displacement that is
    not affine across it, and without the hinge one sliver near a mouth corner or on a lid
    squeezed flat at closure makes the guard hold that corner or that lid.
Which vertices move. Muscles act on every vertex outside ``excluded_regions`` (the eyeballs:
    they are rigid and turn, they do not stretch). The jaw moves every vertex with a weight > 0.
The jaw's own folds. A fit can squeeze a card's triangles (a mouth-corner crease) until the
    weighted turn alone folds slivers there. The rig poses with the weights evened out where the
    turn at ``jaw.CHECK_DEG`` folds a triangle (:func:`fold_free_jaw`); a model whose turn folds
    none keeps its weights as they are.
Pinned in the relaxation. The ``pinned_regions`` (skull, eyeballs), the vertices the jaw carries
    rigidly (weight >= ``pin_jaw_weight``), the vertices a muscle moved (``pin_muscle_driven``:
    the springs then spread their pull into the skin around them instead of undoing it), and
    every vertex farther than ``free_radius_mm`` from a spring the drive stretched by more than
    ``free_strain`` (a mass-spring net has no bending stiffness, so skin far from any load has
    nothing that holds it in place but its neighbours; freeing only the loaded neighbourhood
    keeps it where it was and lets the relaxation converge in far fewer steps).
Reach of the springs (``corner_reach_mm``). The paper's springs are there to stop the lip
    corners over-stretching when the jaw turns the lower lip alone. Left to themselves, the
    tension-only springs also drag every free vertex of the upper lip and cheeks down towards
    the turned jaw (a flat sheet ending in a step at the edge of the free region). The
    relaxation's displacement is therefore kept in full within ``r0`` mm of the mouth corners
    (iBUG 48/54) and tapered by a cosine to nothing at ``r1`` mm (default 10 / 25 mm): the
    corners relax, the upper lip's middle and the cheeks stay where muscles and jaw put them.
    The skin near a spring the muscles alone stretch (within ``free_radius_mm``) relaxes in full
    wherever it is (the edges of a raised brow, a pulled cheek): the reach limits the jaw's
    drag, not the muscles' relaxation.
    Vertices farther than ``r1 + reach_margin_mm`` (10 mm) from both corners are held: the
    margin is the free skin the tapered zone pulls against, and holding the rest keeps the
    relaxation short.
Folds. With ``fold_guard`` (default) the muscle displacement is scaled down locally where the
    combined shape ``V + dV_jaw + s dV_muscles`` would turn a triangle over (``guard.py``): the
    guard starts from the jaw-turned mesh, so folds that only the muscle push and the jaw turn
    make together (the lip corners inside the mouth slit, with the mouth open) are caught, while
    the jaw rotation itself is never scaled (the mouth opens by the full angle; the jaw's own
    folds come from the model's weights and are reported by ``jaw_fold_counts``, not hidden).
    The relaxation's displacement is then guarded from the driven shape the same way.
    With ``fold_free_steps`` (default) every Euler step is kept fold-free (``springs.py``) on
    every triangle but those inside the ``unwatched_regions`` (default the mouth cavity; the
    ring of its triangles that touch the lips stays watched), so the guard only has to mend
    the few folds the corner taper and the cavity make. The cavity's triangles are thin and
    compressed when the jaw opens: watching them all stops the lip-corner vertices they hang
    from; leaving the cavity's interior free lets the corners relax, and the final guard folds
    back the cavity triangles that turned. The lips' ring stays watched because freeing it
    lets a short cavity edge at a mouth corner stretch more than the jaw alone stretches it.
    How much strain the relaxation removes depends on how far it runs: stopping early (a larger
    ``ke_tol``) leaves the corners stretched. Relaxing freely and guarding afterwards
    (``fold_free_steps: False``) scales the relief away wherever the free net folded.
Metrics. Edge strain ``|l - l0| / l0``; the lip-corner edges are those with an end within
    ``corner_radius_mm`` of the mouth-corner landmarks (iBUG "48" and "54"); a triangle is
    inverted when its normal turned by more than 90 degrees from the neutral one.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field, is_dataclass, replace
from typing import Literal

import numpy as np
import scipy.sparse as sp
from pydantic import BaseModel, ConfigDict, Field
from scipy.spatial import cKDTree

from workbench.core.mesh import edge_lengths, edges, face_cross, flipped, vertex_adjacency
from workbench.expression.guard import SLIVER_QUALITY, fold_guard, sliver_hinges
from workbench.expression.lids import LidOptions, lid_displacement, lid_rigs
from workbench.expression.muscles import DEFAULT_FORM, muscle_displacement, muscle_support
from workbench.expression.presets import Expression, Gains, activations_for, contractions, load_presets
from workbench.expression.springs import Relaxation, SpringOptions, relax_many, spring_network
from workbench.generic.jaw import CHECK_DEG, jaw_displacement
from workbench.generic.rigging import even_out_folds, mouth_line_depth

MOUTH_CORNERS = ("48", "54")
LID_MUSCLE = "orbicularis_oculi"


class SpringSettings(SpringOptions):
    """The skin springs of an :class:`ExpressionRig`: the relaxation's own options
    (:class:`~workbench.expression.springs.SpringOptions`) and which vertices take part."""

    enabled: bool = Field(True, description="relax the skin with the mass-spring network after muscles and jaw")
    pinned_regions: tuple[str, ...] = Field(("skull", "eyeballs"), description="regions held in the relaxation")
    pin_jaw_weight: float = Field(1.0, ge=0, le=1, description="vertices with a jaw weight >= this are held (carried rigidly by the jaw)")
    pin_muscle_driven: bool = Field(True, description="hold the vertices a muscle moved")
    free_radius_mm: float = Field(25.0, gt=0, description="only vertices within this of an over-stretched spring relax, mm")
    free_strain: float = Field(0.02, ge=0, description="a spring stretched by more than this fraction loads the relaxation")
    fold_guard: bool = Field(True, description="scale the muscle field and the relaxation down locally where they would turn a triangle over")
    corner_reach_mm: tuple[float, float] | None = Field(
        (10.0, 25.0), description="the relaxation acts in full within r0 mm of the mouth corners, tapering to 0 at r1 mm (null: everywhere)")
    reach_margin_mm: float = Field(10.0, ge=0, description="vertices farther than r1 + this from both mouth corners are held in the relaxation, mm")
    fold_free_steps: bool = Field(True, description="keep every relaxation step fold-free (false: relax freely, then guard the result)")
    unwatched_regions: tuple[str, ...] = Field(
        ("mouth_cavity",), description="regions whose triangles the fold-free steps leave free to fold (the final fold guard mends them)")


class RigOptions(BaseModel):
    """How an :class:`ExpressionRig` poses a model (the expressions stage's ``rig`` section)."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    form: Literal["waters", "paper"] = Field(DEFAULT_FORM, description="linear muscle: Waters' unit direction (K in mm) or the paper's unnormalised V1 - P")
    excluded_regions: tuple[str, ...] = Field(("eyeballs",), description="model regions the muscles never move")
    sphincter_depth_mm: float | None = Field(None, gt=0, description="how far off its plane a sphincter reaches, mm (default: its smaller semi-axis)")
    springs: SpringSettings = Field(default_factory=SpringSettings, description="the skin springs")
    corner_radius_mm: float = Field(8.0, gt=0, description="lip-corner strain metric: edges within this of landmarks 48/54, mm")
    lids: bool = Field(True, description="the orbicularis oculi's activation also turns the lids closed (lids.py)")
    eyelids: LidOptions = Field(default_factory=LidOptions, description="how the lids close (workbench.expression.lids.LidOptions)")
    cavity_fade_mm: tuple[float, float] | None = Field(
        (1.0, 4.0), description="the muscle field fades out in the mouth cavity between these depths behind the lips' parting line, mm (null: full field)")
    sliver_quality: float | None = Field(
        SLIVER_QUALITY, ge=0, le=1, description="triangles below this quality (1 equilateral, 0 collinear) are hinged in the fold guard (null: none)")


@dataclass(frozen=True)
class Posed:
    """One posed frame: ``X`` (#V, 3) final positions (mm), ``driven`` before the relaxation,
    ``relaxation`` (None when the springs are off or nothing was free), ``missing`` preset
    muscle names the model lacks."""

    X: np.ndarray
    driven: np.ndarray
    relaxation: Relaxation | None
    missing: list[str] = field(default_factory=list)


def edge_strain(X: np.ndarray, E: np.ndarray, rest: np.ndarray) -> np.ndarray:
    """Engineering strain |l - l0| / l0 (#E,) of edges E on positions X against rest lengths."""
    return np.abs(edge_lengths(X, E) - rest) / rest


def fold_free_jaw(model):
    """``model`` with jaw weights the turn alone cannot fold at ``CHECK_DEG`` (itself when they are).

    The weights of triangles that fold are evened out (:func:`~workbench.generic.rigging.even_out_folds`):
    the jaw still opens by the full angle, only the slivers between moving and still skin turn
    with one weight.
    """
    w = np.asarray(model.jaw_weights, dtype=np.float64)
    even = even_out_folds(model.V, model.F, w, model.jaw_axis, angles_deg=CHECK_DEG, max_rounds=100)
    if np.array_equal(even, w):
        return model
    if is_dataclass(model):
        return replace(model, jaw_weights=even)
    out = copy.copy(model)  # any object with the model's attributes (the module docstring)
    out.jaw_weights = even
    return out


def inverted_triangles(V0: np.ndarray, X: np.ndarray, F: np.ndarray) -> int:
    """Number of triangles whose normal on X points away (> 90 deg) from its normal on V0."""
    return int(np.count_nonzero(flipped(face_cross(V0, F), X, F)))


class ExpressionRig:
    """A model ready to pose (springs, rest lengths and vertex sets computed once).

    Parameters
    ----------
    model : the (fitted) generic model.
    gains : K per activation (default: the shipped presets' gains).
    options : :class:`RigOptions`: the linear-muscle form (``muscles.py``), the regions muscles
        never move, the sphincters' slab half-thickness, the springs (:class:`SpringSettings`),
        the lip-corner strain radius, the lids (``lids.py``), the mouth cavity's fade and the
        sliver quality below which triangles are hinged in the fold guard (``guard.py``).
    """

    def __init__(self, model, gains: Gains | None = None, options: RigOptions = RigOptions()):
        o = options
        form, excluded_regions, sphincter_depth_mm, springs = o.form, o.excluded_regions, o.sphincter_depth_mm, o.springs
        corner_radius_mm, lids, cavity_fade_mm, sliver_quality = o.corner_radius_mm, o.lids, o.cavity_fade_mm, o.sliver_quality
        self.options = o
        self.model = model = fold_free_jaw(model)
        self.V = np.asarray(model.V, dtype=np.float64)
        self.F = np.asarray(model.F, dtype=np.int64)
        self.gains = gains or load_presets().gains
        self.form = form
        self.sphincter_depth_mm = sphincter_depth_mm
        self.springs = springs
        n = len(self.V)
        self.movable = np.ones(n, bool)
        for r in excluded_regions:
            self.movable[self._region(r)] = False
        self.basis = self._muscle_basis(sphincter_depth_mm)
        self.base_pinned = np.zeros(n, bool)
        for r in springs.pinned_regions:
            self.base_pinned[self._region(r)] = True
        w = np.asarray(model.jaw_weights, dtype=np.float64)
        self.base_pinned |= w >= springs.pin_jaw_weight
        self.fold_guard = springs.fold_guard
        self.adjacency = vertex_adjacency(self.F, n)
        self.hinges = sliver_hinges(self.V, self.F, sliver_quality) if sliver_quality else None
        self.N0 = face_cross(self.V, self.F)
        unwatched = np.zeros(n, bool)
        for r in springs.unwatched_regions:  # a region the model lacks leaves nothing unwatched
            if r in (getattr(model, "regions", {}) or {}):
                unwatched[self._region(r)] = True
        # the regions' interior (not the ring next to the rest of the mesh) is left unwatched
        unwatched &= ~(self.adjacency @ (~unwatched).astype(np.float64) > 0)
        self.watched = ~unwatched[self.F].all(axis=1)  # triangles the fold-free steps keep unfolded
        self.E = edges(self.F)
        self.rest = edge_lengths(self.V, self.E)
        self.network = spring_network(self.E, self.rest, n, self.F[self.watched], self.N0[self.watched])
        self.corner_edges = self._corner_edges(corner_radius_mm)
        self.spring_weight, self.reach_pinned = self._spring_weight(springs.corner_reach_mm, springs.reach_margin_mm)
        regions = getattr(model, "regions", {}) or {}
        self.muscle_share = self._cavity_fade(regions, cavity_fade_mm)
        self.lids = (lid_rigs(self.V, self.F, regions["eyeballs"], getattr(model, "landmarks", {}) or {}, o.eyelids)
                     if lids and "eyeballs" in regions else [])

    def _cavity_fade(self, regions: dict, fade: tuple[float, float] | None) -> np.ndarray | None:
        """(#V,) share of the muscle field each vertex takes: 1 outside the mouth cavity, inside it
        a smoothstep from 1 at ``fade[0]`` mm behind the lips' parting line to 0 at ``fade[1]``
        (``rigging.mouth_line_depth``); None without a cavity, the lip landmarks or ``fade``."""
        lm = getattr(self.model, "landmarks", {}) or {}
        need = ["48", "54"] + [str(i) for i in range(60, 68)]
        if fade is None or "mouth_cavity" not in regions or not all(k in lm for k in need):
            return None
        d0, d1 = (float(x) for x in fade)
        cav = np.asarray(regions["mouth_cavity"], dtype=np.int64)
        depth = mouth_line_depth(self.V[cav], {k: self.V[lm[k]] for k in need})
        t = np.clip((d1 - depth) / (d1 - d0), 0.0, 1.0)
        share = np.ones(len(self.V))
        share[cav] = t * t * (3.0 - 2.0 * t)
        return share

    def _muscle_basis(self, depth: float | None) -> sp.csr_matrix:
        """(3 #V, #muscles) sparse: column j = muscle j's displacement at K = 1, flattened.

        Both Waters fields are linear in K for fixed neutral positions, so a frame's muscle
        displacement is one sparse product ``basis @ K`` (the muscle sum of ``muscles.py``).
        """
        rows, cols, vals = [], [], []
        for j, m in enumerate(self.model.muscles):
            idx = muscle_support(self.V, m, depth)
            idx = idx[self.movable[idx]]
            if idx.size == 0:
                continue
            u = muscle_displacement(self.V[idx], m, 1.0, self.form, depth, self.gains.bulge_of(m.name))
            keep = np.any(u != 0, axis=1)
            idx, u = idx[keep], u[keep]
            rows.append((3 * idx[:, None] + np.arange(3)).ravel())
            cols.append(np.full(3 * idx.size, j))
            vals.append(u.ravel())
        n, k = 3 * len(self.V), len(self.model.muscles)
        if not rows:
            return sp.csr_matrix((n, k))
        return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, k))

    def _region(self, name: str) -> np.ndarray:
        regions = getattr(self.model, "regions", {}) or {}
        if name not in regions:
            raise KeyError(f"the model has no region {name!r} (has: {', '.join(sorted(regions))})")
        return np.asarray(regions[name], dtype=np.int64)

    def _corner_edges(self, radius: float) -> np.ndarray:
        lm = getattr(self.model, "landmarks", {}) or {}
        idx = [lm[k] for k in MOUTH_CORNERS if k in lm]
        if not idx:
            return np.zeros(0, dtype=np.int64)
        d = np.min(np.linalg.norm(self.V[:, None, :] - self.V[idx][None], axis=2), axis=1)
        return np.flatnonzero((d[self.E] <= radius).any(axis=1))

    def _spring_weight(self, reach: tuple[float, float] | None, margin: float):
        """(#V,) share of the relaxation kept: 1 within reach[0] mm of a mouth corner, a cosine
        taper to 0 at reach[1] mm (None: the whole relaxation, or no corner landmarks); and
        (#V,) bool the vertices held because they are farther than reach[1] + margin from both
        corners (None with the weight)."""
        lm = getattr(self.model, "landmarks", {}) or {}
        idx = [lm[k] for k in MOUTH_CORNERS if k in lm]
        if reach is None or not idx:
            return None, None
        r0, r1 = (float(x) for x in reach)
        if not 0 <= r0 < r1:
            raise ValueError(f"corner_reach_mm must be 0 <= r0 < r1, got {reach}")
        d = np.min(np.linalg.norm(self.V[:, None, :] - self.V[idx][None], axis=2), axis=1)
        u = np.clip((r1 - d) / (r1 - r0), 0.0, 1.0)
        return 0.5 - 0.5 * np.cos(np.pi * u), d > r1 + margin

    def muscle_displacement(self, expression: Expression) -> tuple[np.ndarray, list[str]]:
        """(#V, 3) summed muscle displacement of an expression (mm) and its preset names the model lacks."""
        acts, missing = activations_for(expression, [m.name for m in self.model.muscles])
        K = contractions(acts, self.model.muscles, self.gains, self.form)
        k = np.array([K.get(m.name, 0.0) for m in self.model.muscles])
        if not k.any():
            return np.zeros_like(self.V), missing
        return (self.basis @ k).reshape(-1, 3), missing

    def lid_displacement(self, expression: Expression) -> np.ndarray:
        """(#V, 3) mm: the lids turned closed by the orbicularis oculi's activation per side (``lids.py``)."""
        acts, _ = activations_for(expression, [m.name for m in self.model.muscles])
        closure = {side: acts.get(f"{LID_MUSCLE}_{side}", 0.0) for side in ("l", "r")}
        if not self.lids or not any(closure.values()):
            return np.zeros_like(self.V)
        return lid_displacement(self.V, self.lids, closure)

    def driven(self, expression: Expression) -> tuple[np.ndarray, np.ndarray, list[str]]:
        """Positions driven by muscles + jaw (#V, 3), the (guarded) muscle displacement, missing names.

        With ``fold_guard`` the muscle displacement is scaled down where the *combined* shape
        (jaw-turned skin + muscle push) would fold (``guard.py``); the jaw rotation is applied as
        it is, so the mouth opens by the full angle.
        """
        dM, missing = self.muscle_displacement(expression)
        dM = dM + self.lid_displacement(expression)  # guarded with the muscles
        if self.muscle_share is not None:  # the deep mouth cavity is not skin the muscles pull
            dM = dM * self.muscle_share[:, None]
        dJ = jaw_displacement(self.V, self.model.jaw_weights, self.model.jaw_axis, expression.jaw_deg)
        XJ = self.V + dJ
        if self.fold_guard and dM.any():
            # Guard the combined shape: the muscle field is scaled down on top of the jaw-turned
            # skin, so a fold that only muscle push + jaw turn make together is caught too, and
            # the jaw rotation itself is applied untouched.
            Xm, _, _ = fold_guard(self.V, self.F, XJ, dM, adjacency=self.adjacency, hinges=self.hinges)
            dM = Xm - XJ
        return XJ + dM, dM, missing

    def near_stretched(self, X: np.ndarray) -> np.ndarray:
        """(#V,) bool: vertices within ``free_radius_mm`` of a spring that X stretches by more
        than ``free_strain``."""
        s = self.springs
        strained = (edge_lengths(X, self.E) - self.rest) / self.rest > s.free_strain
        if not strained.any():
            return np.zeros(len(X), bool)
        mid = 0.5 * (self.V[self.E[strained, 0]] + self.V[self.E[strained, 1]])
        d, _ = cKDTree(mid).query(self.V, distance_upper_bound=s.free_radius_mm)
        return d <= s.free_radius_mm

    def pinned(self, X: np.ndarray, dM: np.ndarray, muscle_near: np.ndarray | None = None) -> np.ndarray:
        """(#V,) bool: the vertices held during the relaxation of driven positions X.

        ``muscle_near``: vertices near a spring the muscles alone stretch (:meth:`near_stretched`
        of ``V + dM``); the corner reach does not hold them.
        """
        s = self.springs
        pinned = self.base_pinned.copy()
        if self.reach_pinned is not None:
            pinned |= self.reach_pinned if muscle_near is None else self.reach_pinned & ~muscle_near
        if s.pin_muscle_driven:
            pinned |= np.einsum("ij,ij->i", dM, dM) > 1e-6
        near = self.near_stretched(X)
        if not near.any():
            return np.ones(len(X), bool)
        return pinned | ~near

    def pose(self, expression: Expression, springs: bool | None = None) -> Posed:
        """Pose the model: muscles + jaw, then (if enabled) the mass-spring relaxation."""
        return self.pose_many([expression], springs)[0]

    def pose_many(self, expressions: list[Expression], springs: bool | None = None,
                  extra: list[np.ndarray | None] | None = None) -> list[Posed]:
        """Pose several expressions (:meth:`pose` each); their relaxations run as one batched
        solve (``springs.relax_many``), each with its own free set, time step and stopping rule,
        so every pose is the one :meth:`pose` gives it alone. ``extra``: per expression, a
        displacement (#V, 3) mm added to the driven positions like the jaw's (relaxed by the
        springs, not guarded), or None."""
        use = self.springs.enabled if springs is None else springs
        out: list[Posed | None] = [None] * len(expressions)
        todo = []  # (index, driven X, missing, held vertices, muscle_near)
        for i, e in enumerate(expressions):
            X, dM, missing = self.driven(e)
            if extra is not None and extra[i] is not None:
                X = X + extra[i]
            if not use:
                out[i] = Posed(X, X, None, missing)
                continue
            muscle_near = self.near_stretched(self.V + dM) if self.spring_weight is not None and dM.any() else None
            pinned = self.pinned(X, dM, muscle_near)
            if pinned.all():
                out[i] = Posed(X, X, None, missing)
            else:
                todo.append((i, X, missing, pinned, muscle_near))
        if todo:
            fold_free = self.fold_guard and self.springs.fold_free_steps
            results = relax_many(self.network, [t[1] for t in todo], [t[3] for t in todo], self.springs, fold_free)
            for (i, X, missing, _, muscle_near), res in zip(todo, results):
                out[i] = Posed(self._relaxed(X, res.X, muscle_near), X, res, missing)
        return out

    def _relaxed(self, X: np.ndarray, XR: np.ndarray, muscle_near: np.ndarray | None) -> np.ndarray:
        """The final positions (#V, 3) from driven X and relaxed XR: the relaxation's displacement
        tapered by the corner reach (not near a muscle-stretched spring) and fold-guarded."""
        dR = XR - X
        if self.spring_weight is not None:  # the jaw's stretch is relaxed around the lip corners only
            w = self.spring_weight if muscle_near is None else np.maximum(self.spring_weight, muscle_near)
            dR = w[:, None] * dR
        Xr = X + dR
        if self.fold_guard:  # the springs must not fold what the drive left unfolded
            Xr, _, _ = fold_guard(self.V, self.F, X, dR, adjacency=self.adjacency)
        return Xr

    def lip_corner_strain(self, X: np.ndarray) -> np.ndarray:
        """Strain (#corner edges,) of the lip-corner edges on positions X."""
        return edge_strain(X, self.E[self.corner_edges], self.rest[self.corner_edges])
