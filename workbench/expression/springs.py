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
    guard of the muscles (``guard.py``).
Stopping rule.
    Stop when the mean kinetic energy per free vertex, 1/2 m |v|^2, falls below ``ke_tol``
    (checked after every step, so a network at rest stops after one step), or after
    ``max_steps`` steps (then ``converged`` is False).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import igl
import numpy as np
import scipy.sparse as sp


def spring_edges(F: np.ndarray) -> np.ndarray:
    """Unique undirected edges (#E, 2) int64 of a triangle mesh (libigl ``edges``)."""
    return np.asarray(igl.edges(np.asarray(F, dtype=np.int64)), dtype=np.int64)


def edge_lengths(X: np.ndarray, E: np.ndarray) -> np.ndarray:
    """Lengths (#E,) of edges E (#E, 2) on positions X (#V, 3)."""
    return np.linalg.norm(X[E[:, 0]] - X[E[:, 1]], axis=1)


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


def relax(
    X0: np.ndarray,
    E: np.ndarray,
    rest: np.ndarray,
    pinned: np.ndarray,
    stiffness: float = 10.0,
    mass: float = 1e-3,
    damping: float = 0.05,
    dt: float | None = None,
    safety: float = 0.9,
    ke_tol: float = 1e-6,
    max_steps: int = 5000,
    on_unstable: str = "error",
    tension_only: bool = False,
    F: np.ndarray | None = None,
    N0: np.ndarray | None = None,
) -> Relaxation:
    """Relax a mass-spring network (Eq. (12)-(13)) from driven positions to rest.

    Parameters
    ----------
    X0 : (#V, 3) start positions (the neutral mesh moved by muscles and jaw), mm.
    E : (#E, 2) springs (:func:`spring_edges`); rest : (#E,) rest lengths l_j, mm (neutral mesh).
    pinned : (#V,) bool, vertices held at X0.
    stiffness, mass, damping : c (N/m), m (kg per vertex), gamma (kg/s).
    dt : time step (s), or None for ``safety * max_stable_dt``.
    safety : fraction of the bound used when dt is None or clamped, in (0, 1].
    ke_tol : stop when the mean kinetic energy per free vertex is below this (kg mm^2/s^2).
    max_steps : step limit.
    on_unstable : ``"error"`` (ValueError) or ``"clamp"`` (warning) when dt exceeds the bound;
        ``"ignore"`` runs it anyway (for demonstrating the bound, never in a stage).
    tension_only : springs shorter than their rest length exert no force (see module doc).
    F, N0 : optional (#F, 3) triangles and (#F, 3) their reference (neutral) normals: then no
        step may turn a triangle over that was not turned at X0 (see "Folds" in the module doc).

    Returns
    -------
    :class:`Relaxation`.
    """
    X = np.array(X0, dtype=np.float64)
    pinned = np.asarray(pinned, dtype=bool)
    free = ~pinned
    dt_max = max_stable_dt(E, len(X), stiffness, mass, damping, free)
    if not 0 < safety <= 1:
        raise ValueError(f"safety must be in (0, 1], got {safety}")
    if dt is None:
        dt = safety * dt_max
    elif dt >= dt_max:
        if on_unstable == "clamp":
            warnings.warn(f"spring time step {dt:g} s is beyond the stability bound {dt_max:g} s; "
                          f"clamped to {safety * dt_max:g} s", stacklevel=2)
            dt = safety * dt_max
        elif on_unstable != "ignore":
            raise ValueError(f"time step {dt:g} s is beyond the stability bound {dt_max:g} s "
                             f"(c={stiffness:g}, m={mass:g}, gamma={damping:g})")
    fidx = np.flatnonzero(free)
    if fidx.size == 0:
        return Relaxation(X, 0, True, 0.0, float(dt), dt_max)

    # Springs touching a free vertex, and the signed incidence of the free vertices on them:
    # g_free = B @ s, with B[i, e] = +1 where i = E[e, 0] and -1 where i = E[e, 1].
    active = free[E[:, 0]] | free[E[:, 1]]
    Ea, la = E[active], np.asarray(rest, dtype=np.float64)[active]
    row = np.full(len(X), -1, dtype=np.int64)
    row[fidx] = np.arange(fidx.size)
    r0, r1 = row[Ea[:, 0]], row[Ea[:, 1]]
    cols = np.arange(len(Ea))
    keep0, keep1 = r0 >= 0, r1 >= 0
    B = sp.csr_matrix(
        (np.concatenate([np.ones(keep0.sum()), -np.ones(keep1.sum())]),
         (np.concatenate([r0[keep0], r1[keep1]]), np.concatenate([cols[keep0], cols[keep1]]))),
        shape=(fidx.size, len(Ea)),
    )
    a, b = Ea[:, 0], Ea[:, 1]
    v = np.zeros((fidx.size, 3))
    if F is not None:
        F = np.asarray(F, dtype=np.int64)
        watch = free[F].any(axis=1)
        Fw, Nw = F[watch], np.asarray(N0, dtype=np.float64)[watch]
        Fw_free = row[Fw]  # local free index of each corner, -1 for pinned corners
        Fw, Nw, Fw_free = Fw[~_turned(Nw, X, Fw)], Nw[~_turned(Nw, X, Fw)], Fw_free[~_turned(Nw, X, Fw)]
        corner = Fw_free >= 0  # free vertex -> its watched triangles
        tri_of = sp.csr_matrix((np.ones(int(corner.sum())), (Fw_free[corner], np.nonzero(corner)[0])),
                               shape=(fidx.size, len(Fw)))
    decay = 1.0 - dt * damping / mass
    kick = dt * stiffness / mass
    steps, ke, converged = 0, 0.0, False
    while steps < max_steps:
        r = X[a] - X[b]
        L = np.sqrt(np.einsum("ij,ij->i", r, r))
        with np.errstate(invalid="ignore", divide="ignore"):
            k = np.where(L > 0, (L - la) / L, 0.0)
        if tension_only:
            np.maximum(k, 0.0, out=k)
        g = B @ (k[:, None] * r)
        v *= decay
        v -= kick * g
        if F is None:
            X[fidx] += dt * v
        else:
            _fold_free_step(X, fidx, dt * v, v, Fw, Nw, Fw_free, tri_of)
        steps += 1
        ke = 0.5 * mass * float(np.einsum("ij,ij->", v, v)) / fidx.size
        if not np.isfinite(ke):
            raise FloatingPointError("spring relaxation diverged")
        if ke < ke_tol:
            converged = True
            break
    return Relaxation(X, steps, converged, ke, float(dt), dt_max)


def _turned(N0: np.ndarray, X: np.ndarray, F: np.ndarray) -> np.ndarray:
    n = np.cross(X[F[:, 1]] - X[F[:, 0]], X[F[:, 2]] - X[F[:, 0]])
    return np.einsum("ij,ij->i", N0, n) < 0


def _fold_free_step(X, fidx, step, v, Fw, Nw, Fw_free, tri_of, halvings: int = 8) -> None:
    """Move the free vertices by ``step``; a vertex whose step would turn a watched triangle
    over takes half of it (and half its velocity), again and again, and after ``halvings``
    halvings stays where it was (velocity 0). At worst every vertex stays, and the previous
    positions were fold-free, so the result is too."""
    prev = X[fidx].copy()
    X[fidx] += step
    bad = _turned(Nw, X, Fw)
    if not bad.any():
        return
    frac = np.ones(len(fidx))
    bad = np.flatnonzero(bad)
    while bad.size:
        loc = Fw_free[bad].ravel()
        loc = np.unique(loc[loc >= 0])
        frac[loc] = np.where(frac[loc] > 0.5 ** halvings, 0.5 * frac[loc], 0.0)
        X[fidx[loc]] = prev[loc] + frac[loc, None] * step[loc]
        check = np.unique(tri_of[loc].indices)  # only triangles at a vertex just moved back
        bad = check[_turned(Nw[check], X, Fw[check])]
    v *= frac[:, None]
