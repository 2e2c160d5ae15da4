"""Mass-spring relaxation of the skin, Eq. (12)-(13): the triangle edges as springs (paper Sec. 3.2; docs/method.md#mass-spring).

Its purpose in the paper: when the jaw turns only the lower lip, the springs carry the stretch at
the lip corners into the surrounding skin.

    m x_i'' + gamma x_i' + g_i = f_i                                        (12)
    g_i = sum_j s_j,  s_j = c (|r_j| - l_j) / |r_j| r_j,  r_j = x_i - x_j    (13)

Springs are the mesh's unique edges (``igl.edges``) with rest lengths l_j from the neutral mesh.
The driven positions (muscles + jaw) are the start; pinned vertices stay where they were driven,
the free ones move under the spring forces until they come to rest. There are no external
forces f_i: the pinned vertices are what loads the network.

Choices the paper leaves open
-----------------------------
Units.
    Positions in mm, time in s, mass m in kg (per vertex), stiffness c in N/m = kg/s^2, damping
    gamma in kg/s; velocities come out in mm/s and the kinetic energy in kg mm^2/s^2 (= 1e-6 J).
    Only the ratios c/m and gamma/m matter for the rest shape; they set the time step.
Integrator.
    "Explicit Euler" is taken as semi-implicit (symplectic) Euler, still explicit (no solve):
    ``v += dt/m (-gamma v - g(x)); x += dt v``. The plain forward Euler step is unstable for an
    undamped spring at every dt, and needs much smaller steps with damping.
Stability bound (enforced).
    For one mode of angular frequency w, the symplectic step with a = gamma dt / m and
    b = (w dt)^2 has the update matrix [[1 - b, 1 - a], [-b, 1 - a]] (in x and v dt); it is
    stable iff 0 < a < 2 and b < 4 - 2a (Jury's test), i.e.
    ``dt < (sqrt((gamma/m)^2 + 4 w^2) - gamma/m) / w^2``, which is 2 / w without damping.
    The largest w: the Hessian of one spring's energy is c [r r^T + (1 - l/|r|)(I - r r^T)]
    (r unit), of norm <= c while |r| >= l / 2, so for a displacement x
    x^T H x <= sum_e c |x_i - x_j|^2 <= 2 sum_i |x_i|^2 sum_{e at i} c = 2 deg_c(i) |x|^2
    (Gershgorin in quadratic form), hence w_max^2 <= 2 max_i deg_c(i) / m over the free vertices,
    with deg_c(i) = c * (number of springs at i). The bound is attained by a straight chain
    (deg 2) vibrating in its highest mode, which the tests use: just above it the chain diverges,
    just below it settles. A configured dt beyond the bound is an error (``on_unstable="error"``)
    or is clamped to ``safety`` times the bound with a warning (``"clamp"``); no dt means
    ``safety`` times the bound.
Compression (``tension_only``).
    A net of springs has no bending stiffness: where the drive compresses it (skin bunching
    under a raised brow or a dropped chin) Eq. (13) pushes the vertices apart sideways and the
    free skin crumples into folds. Skin does not push, it wrinkles over tissue that holds it; with
    ``tension_only`` a spring shorter than its rest length is slack (s_j = 0), so the relaxation
    only pulls the over-stretched skin (the lip corners) back and leaves compressed skin where the
    muscles and the jaw put it. ``False`` is Eq. (13) as printed.
Folds.
    A net of springs has no notion of a triangle's orientation, so a free vertex can be pulled
    across its neighbours. Given the triangles and their neutral normals, :func:`relax` makes
    every step fold-free: a free vertex whose step would turn a triangle over (one not turned
    at the start) takes half the step, then a quarter, ... (its velocity scaled alike), and
    after 8 halvings stays where it was; the others move. The net then comes to rest against
    the fold, a constrained equilibrium. Our addition, like the fold
    guard of the muscles (``guard.py``). A step tests only the triangles a margin bound cannot
    clear (``fold_free.py``: the bound proves the others keep their orientation), so the result
    is that of testing every triangle every step.
Stopping rule.
    Stop when the mean kinetic energy per free vertex, 1/2 m |v|^2, falls below ``ke_tol``
    (checked after every step, so a network at rest stops after one step), or after
    ``max_steps`` steps (then ``converged`` is False).
Cost of a step.
    The springs' incidence on the vertices is one CSR matrix per mesh (:class:`SpringNetwork`),
    restricted once per relaxation to its free vertices and the springs touching them; a step
    is two gathers (the spring vectors), elementwise work per spring, one sparse product per
    coordinate (the forces) and the fold test of the few triangles near turning, over the free
    region only. Shapes of one mesh relax in one batched solve (:func:`relax_many`), each its own
    block with its own time step and stopping rule.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Literal

import numpy as np
import scipy.sparse as sp
from pydantic import BaseModel, ConfigDict, Field

from workbench.core.mesh import flipped
from workbench.expression.fold_free import FoldWatch


def spring_forces(X: np.ndarray, E: np.ndarray, rest: np.ndarray, stiffness: float) -> np.ndarray:
    """Internal spring forces g_i of Eq. (13), (#V, 3): ``sum_j c (|r_j| - l_j) / |r_j| r_j``.

    ``g_i`` is the force the springs *resist* with (Eq. (12) has ``+ g_i`` on the left), so the
    acceleration is ``-g / m``. Edges of zero length contribute nothing.
    """
    r = X[E[:, 0]] - X[E[:, 1]]
    L = np.linalg.norm(r, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        k = np.where(L > 0, stiffness * (L - rest) / L, 0.0)
    s = k[:, None] * r
    g = np.zeros_like(X)
    for d in range(3):
        g[:, d] = np.bincount(E[:, 0], s[:, d], len(X)) - np.bincount(E[:, 1], s[:, d], len(X))
    return g


def max_stable_dt(E: np.ndarray, n_vertices: int, stiffness: float, mass: float, damping: float,
                  free: np.ndarray | None = None) -> float:
    """Largest stable time step (s) of the symplectic Euler step for this network (see module doc).

    Parameters
    ----------
    E : (#E, 2) springs; n_vertices : #V; stiffness c (N/m), mass m (kg), damping gamma (kg/s).
    free : optional (#V,) bool, the vertices that move (the bound is over their spring degrees).
    """
    if stiffness <= 0 or mass <= 0 or damping < 0:
        raise ValueError("stiffness and mass must be > 0 and damping >= 0")
    deg = np.bincount(E.ravel(), minlength=n_vertices)
    if free is not None:
        deg = deg[np.asarray(free, dtype=bool)]
    dmax = int(deg.max()) if deg.size else 0
    if dmax == 0:
        return np.inf
    w2 = 2.0 * stiffness * dmax / mass
    g = damping / mass
    return float((np.sqrt(g * g + 4.0 * w2) - g) / w2)


@dataclass(frozen=True)
class Relaxation:
    """Result of :func:`relax`.

    Attributes
    ----------
    X : (#V, 3) relaxed positions, mm. steps : Euler steps taken. converged : the kinetic
    energy tolerance was met. kinetic_energy : final mean kinetic energy per free vertex
    (kg mm^2/s^2). dt : the time step used (s). dt_max : the stability bound (s).
    """

    X: np.ndarray
    steps: int
    converged: bool
    kinetic_energy: float
    dt: float
    dt_max: float


class SpringOptions(BaseModel):
    """Parameters of one relaxation (:func:`relax`): the mass-spring constants, the explicit
    Euler time step and the stopping rule. The expressions stage's ``rig.springs`` section holds
    them (with the rig's own spring settings, :class:`workbench.expression.pose.SpringSettings`)."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    stiffness: float = Field(10.0, gt=0, description="spring stiffness c, N/m")
    mass: float = Field(1e-3, gt=0, description="mass per vertex m, kg")
    damping: float = Field(0.02, ge=0, description="damping gamma, kg/s")
    dt: float | None = Field(None, gt=0, description="Euler time step, s (default: safety x the stability bound)")
    safety: float = Field(0.9, gt=0, le=1, description="fraction of the stability bound used when dt is unset or clamped")
    on_unstable: Literal["error", "clamp", "ignore"] = Field(
        "error", description="a dt beyond the stability bound is an error, or clamped with a warning (ignore: run it anyway, to demonstrate the bound)")
    ke_tol: float = Field(2e-6, ge=0, description="stop when the mean kinetic energy per free vertex is below this, kg mm^2/s^2")
    max_steps: int = Field(4000, ge=1, description="step limit of one relaxation")
    tension_only: bool = Field(True, description="compressed springs are slack (no crumpling); false = Eq. (13) as printed")


@dataclass(frozen=True)
class SpringNetwork:
    """The springs of one mesh, built once and restricted to each relaxation's free set.

    Attributes
    ----------
    E : (#E, 2) springs; rest : (#E,) rest lengths l_j, mm.
    incidence : (#V, #E) CSR, +1 at (E[e, 0], e) and -1 at (E[e, 1], e): ``g = incidence @ s``
        sums the spring forces s (#E, 3) of Eq. (13) onto the vertices.
    F, N0 : (#F, 3) the triangles a fold-free relaxation keeps from turning over and their
        reference normals, or None.
    """

    E: np.ndarray
    rest: np.ndarray
    incidence: sp.csr_matrix
    F: np.ndarray | None = None
    N0: np.ndarray | None = None


def spring_network(E: np.ndarray, rest: np.ndarray, n_vertices: int, F: np.ndarray | None = None,
                   N0: np.ndarray | None = None) -> SpringNetwork:
    """The :class:`SpringNetwork` of springs E (#E, 2) with rest lengths (#E,) mm over ``n_vertices``
    vertices; F, N0 (#F, 3): optional triangles and reference normals for fold-free steps."""
    E = np.asarray(E, dtype=np.int64)
    m = len(E)
    inc = sp.csr_matrix((np.concatenate([np.ones(m), -np.ones(m)]),
                         (E.T.ravel(), np.tile(np.arange(m), 2))), shape=(n_vertices, m))
    inc.sort_indices()
    tris = None if F is None else (np.asarray(F, dtype=np.int64), np.asarray(N0, dtype=np.float64))
    return SpringNetwork(E, np.asarray(rest, dtype=np.float64), inc, *(tris or (None, None)))


def relax(
    X0: np.ndarray,
    E: np.ndarray,
    rest: np.ndarray,
    pinned: np.ndarray,
    options: SpringOptions = SpringOptions(),
    F: np.ndarray | None = None,
    N0: np.ndarray | None = None,
) -> Relaxation:
    """Relax a mass-spring network (Eq. (12)-(13)) from driven positions to rest.

    Parameters
    ----------
    X0 : (#V, 3) start positions (the neutral mesh moved by muscles and jaw), mm.
    E : (#E, 2) springs (:func:`workbench.core.mesh.edges`); rest : (#E,) rest lengths l_j, mm (neutral mesh).
    pinned : (#V,) bool, vertices held at X0.
    options : :class:`SpringOptions` (constants, time step, stopping rule; ``tension_only``:
        springs shorter than their rest length exert no force, see module doc).
    F, N0 : optional (#F, 3) triangles and (#F, 3) their reference (neutral) normals: then no
        step may turn a triangle over that was not turned at X0 (see "Folds" in the module doc).

    Returns
    -------
    :class:`Relaxation`.

    Raises
    ------
    ValueError
        ``options.dt`` beyond the stability bound with ``on_unstable="error"``.
    """
    net = spring_network(E, rest, len(X0), F, N0)
    return relax_many(net, [X0], [pinned], options, fold_free=F is not None)[0]


def relax_many(net: SpringNetwork, X0s: list[np.ndarray], pinned: list[np.ndarray],
               options: SpringOptions = SpringOptions(), fold_free: bool = True) -> list[Relaxation]:
    """Relax several driven shapes of one mesh (Eq. (12)-(13)) in one batched solve.

    Each shape is its own block: its free vertices, the springs touching them, its time step
    (the stability bound of its free set) and its own stopping rule; the blocks share no
    vertex, so every step is one sparse product over all blocks' springs and each block's
    result is the one :func:`relax` gives it alone. A block that has stopped leaves the batch.

    Parameters
    ----------
    net : :class:`SpringNetwork` of the mesh (with its triangles for fold-free steps).
    X0s : per shape (#V, 3) start positions, mm; pinned : per shape (#V,) bool, the held vertices.
    options : :class:`SpringOptions`, shared by all shapes.
    fold_free : keep every step fold-free on ``net.F`` (ignored when the network has none).

    Returns
    -------
    One :class:`Relaxation` per shape, in order.

    Raises
    ------
    ValueError
        ``options.dt`` beyond a shape's stability bound with ``on_unstable="error"``.
    FloatingPointError
        A relaxation diverged.
    """
    watch = fold_free and net.F is not None
    out: list[Relaxation | None] = [None] * len(X0s)
    blocks = []
    for i, (X0, p) in enumerate(zip(X0s, pinned)):
        b = _Block.start(i, net, X0, p, options, watch)
        if b.fidx.size == 0:
            out[i] = Relaxation(b.X, 0, True, 0.0, b.dt, b.dt_max)
        else:
            blocks.append(b)
    steps = 0
    while blocks:
        batch = _Batch(net, blocks, watch)
        steps, done = batch.run(options, steps)
        for b, ke in done:
            out[b.index] = Relaxation(b.X, steps, ke < options.ke_tol, ke, b.dt, b.dt_max)
        blocks = [b for b in blocks if out[b.index] is None]
    return out


@dataclass
class _Block:
    """One relaxation of a batch: its free vertices ``fidx``, springs ``act`` (those with a free
    end), watched triangles ``tri`` (with a free corner, not turned at X0), the held vertices
    ``held`` those touch, its time step, and its state: positions X (#V, 3; the free rows are
    brought up to date when it leaves a batch) and the free vertices' velocities v."""

    index: int
    X: np.ndarray
    fidx: np.ndarray
    act: np.ndarray
    tri: np.ndarray
    held: np.ndarray
    dt: float
    dt_max: float
    v: np.ndarray

    @staticmethod
    def start(index: int, net: SpringNetwork, X0, pinned, o: SpringOptions, watch: bool) -> "_Block":
        X = np.array(X0, dtype=np.float64)
        free = ~np.asarray(pinned, dtype=bool)
        dt_max = max_stable_dt(net.E, len(X), o.stiffness, o.mass, o.damping, free)
        dt = float(_time_step(o, dt_max))
        fidx = np.flatnonzero(free)
        E = net.E
        act = np.flatnonzero(free[E[:, 0]] | free[E[:, 1]])
        tri = np.zeros(0, dtype=np.int64)
        if watch and fidx.size:
            cand = np.flatnonzero(free[net.F].any(axis=1))
            tri = cand[~flipped(net.N0[cand], X, net.F[cand])]
        touched = np.zeros(len(X), dtype=bool)
        touched[E[act].ravel()] = True
        if tri.size:
            touched[net.F[tri].ravel()] = True
        held = np.flatnonzero(touched & ~free)
        return _Block(index, X, fidx, act, tri, held, dt, dt_max, np.zeros((fidx.size, 3)))


class _Batch:
    """The blocks of one batched solve laid out in one position array: every block's free
    vertices first (block after block), then the held vertices their springs and triangles
    touch; springs and triangles in those rows, and the block-diagonal free incidence B."""

    def __init__(self, net: SpringNetwork, blocks: list[_Block], watch: bool):
        self.blocks = blocks
        nf = np.array([b.fidx.size for b in blocks])
        nh = np.array([b.held.size for b in blocks])
        self.starts = np.concatenate([[0], np.cumsum(nf)[:-1]])
        self.n_free = int(nf.sum())
        h0 = self.n_free + np.concatenate([[0], np.cumsum(nh)[:-1]])
        rows = np.full(len(blocks[0].X), -1, dtype=np.int64)
        a, b_, la, F, N, Bs = [], [], [], [], [], []
        for k, blk in enumerate(blocks):
            rows[blk.fidx] = self.starts[k] + np.arange(blk.fidx.size)
            rows[blk.held] = h0[k] + np.arange(blk.held.size)
            Ea = net.E[blk.act]
            a.append(rows[Ea[:, 0]])
            b_.append(rows[Ea[:, 1]])
            la.append(net.rest[blk.act])
            Bs.append(net.incidence[blk.fidx][:, blk.act])
            if watch:
                F.append(rows[net.F[blk.tri]])
                N.append(net.N0[blk.tri])
            rows[blk.fidx] = -1
            rows[blk.held] = -1
        self.a, self.b, self.rest = np.concatenate(a), np.concatenate(b_), np.concatenate(la)
        B = sp.block_diag(Bs, format="csr") if len(Bs) > 1 else sp.csr_matrix(Bs[0])
        B.sort_indices()  # each row sums its springs in mesh order, whatever the batch
        self.B = B
        # positions and velocities by coordinate, (3, #rows) and (3, #free): each step works on
        # contiguous coordinate rows
        self.X = np.ascontiguousarray(np.concatenate([blk.X[blk.fidx] for blk in blocks] + [blk.X[blk.held] for blk in blocks]).T)
        self.v = np.ascontiguousarray(np.concatenate([blk.v for blk in blocks]).T)
        self.watch = FoldWatch(self.X, np.concatenate(F), np.concatenate(N), self.n_free) if watch else None
        dts = np.array([blk.dt for blk in blocks])
        self.dt = float(dts[0]) if np.all(dts == dts[0]) else np.repeat(dts, nf)

    def run(self, o: SpringOptions, steps: int) -> tuple[int, list[tuple[_Block, float]]]:
        """Step every block until one or more stop (kinetic energy below ``o.ke_tol``) or the
        step limit; returns the step count and the (block, kinetic energy) of those that stopped,
        their positions written back.

        One step: the spring vectors r = x_a - x_b (two gathers), their lengths, the factors
        k = (|r| - l) / |r| (0 when slack with ``tension_only``), the forces g = B (k r) (one
        sparse product per coordinate), then Eq. (12)'s semi-implicit Euler update. ``|r|^2``
        adds the squares in the order (x^2 + z^2) + y^2, the order NumPy's ``einsum`` sums a
        contiguous row of three on this platform, so the lengths are those of an (#E, 3) einsum.
        """
        X, v, a, b, la, B, dt = self.X, self.v, self.a, self.b, self.rest, self.B, self.dt
        nf = self.n_free
        decay = 1.0 - dt * o.damping / o.mass
        kick = dt * o.stiffness / o.mass
        ends = list(zip(self.starts.tolist(), (self.starts[1:].tolist() + [nf])))
        g = np.empty_like(v)
        r, tmp = np.empty((3, a.size)), np.empty((3, a.size))  # per-spring buffers, reused every step
        L, k = np.empty(a.size), np.empty(a.size)
        while steps < o.max_steps:
            np.take(X, a, axis=1, out=r, mode="clip")  # indices are valid: "clip" writes into out directly
            r -= np.take(X, b, axis=1, out=tmp, mode="clip")
            np.multiply(r, r, out=tmp)
            np.add(tmp[0], tmp[2], out=L)
            L += tmp[1]
            np.sqrt(L, out=L)
            np.subtract(L, la, out=k)
            with np.errstate(invalid="ignore", divide="ignore"):
                k /= L
            if not L.all():  # a spring of zero length exerts nothing
                k[L == 0] = 0.0
            if o.tension_only:
                np.maximum(k, 0.0, out=k)
            r *= k
            for d in range(3):
                g[d] = B @ r[d]
            v *= decay
            v -= kick * g
            if self.watch is None:
                X[:, :nf] += dt * v
            else:
                self.watch.step(X, dt * v, v)
            steps += 1
            ke = [0.5 * o.mass * float(np.einsum("ij,ij->", v[:, s:e], v[:, s:e])) / (e - s) for s, e in ends]
            if not all(np.isfinite(ke)):
                raise FloatingPointError("spring relaxation diverged")
            if min(ke) < o.ke_tol or steps >= o.max_steps:
                break
        done = []
        for blk, (s, e), kb in zip(self.blocks, ends, ke):
            blk.X[blk.fidx] = X[:, s:e].T
            blk.v = v[:, s:e].T.copy()
            if kb < o.ke_tol or steps >= o.max_steps:
                done.append((blk, kb))
        return steps, done


def _time_step(o: SpringOptions, dt_max: float) -> float:
    """The Euler step (s): ``o.dt``, or ``o.safety * dt_max`` when unset (or clamped)."""
    if o.dt is None:
        return o.safety * dt_max
    if o.dt >= dt_max:
        if o.on_unstable == "clamp":
            warnings.warn(f"spring time step {o.dt:g} s is beyond the stability bound {dt_max:g} s; "
                          f"clamped to {o.safety * dt_max:g} s", stacklevel=3)
            return o.safety * dt_max
        if o.on_unstable != "ignore":
            raise ValueError(f"time step {o.dt:g} s is beyond the stability bound {dt_max:g} s "
                             f"(c={o.stiffness:g}, m={o.mass:g}, gamma={o.damping:g})")
    return o.dt
