"""The equilibrium at one rod length l: the solve and its retries, the end forces, the recorded state.

:func:`solve_at` relaxes (or solves by Newton) from a guess at fixed l with the friction history of
the last accepted load step, retries a failed solve (:func:`_attempts`), and derives from the
equilibrium the forces at the ends (compression positive, EI/L^2):

``FB`` the force conjugate to the length l at B: the clamp friction it takes, = P_B - EI kappa_B^2 / 2;
``FA = FB - sum_j T_j c_j``, the thrust that feeds the rod (work conjugate of Delta_lA), with T_j the wall
friction on the rod and c_j = dx/ds of the material it acts on (about 1);
``PA`` the internal axial force just inside A, = horizontal reaction at B minus the friction sum;
``PB`` the internal axial force at B along the clamp direction.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .kernels.fillet import extremum_weight
from .kernels.forces import stick_trial
from .kernels.history import NodalState, equilibrium_state, material_reference
from .kernels.newton import newton
from .kernels.params import METHODS, RelaxParams, RodParams
from .kernels.relax import relax
from .kernels.status import CONVERGED, FAR_SOLUTION, MESSAGES, Outcome

RETRIES = 2             # a failed relaxation is tried again this many times ...
RETRY_DT_FACTOR = 0.25  # ... each time with the pseudo-time step scaled by this
JUMP_FRACTION = 0.25    # a change of some node's height by more than this fraction of h is a jump
STRAIGHT_TOL = 1e-9     # l - L below this (L): the rod is straight (inextensible: F indeterminate)
NEWTON, FIRE, KINETIC, VISCOUS = METHODS["newton"], METHODS["fire"], METHODS["kinetic"], METHODS["viscous"]
# the methods tried, in this order, once a method and its retries have failed (a different integrator
# or a local corrector often converges where one gets stuck)
FALLBACKS = {FIRE: (NEWTON,), KINETIC: (FIRE, NEWTON), VISCOUS: (FIRE, NEWTON), NEWTON: ()}
METHOD_NAMES = {v: k for k, v in METHODS.items()}


@dataclass(frozen=True)
class History:
    """Friction history of the last accepted step: node x (L), wall friction (EI/L^2), theta_B (rad),
    rod length l (L), Delta_lA (L)."""
    x: np.ndarray
    t: np.ndarray
    theta_b: float
    l: float
    dlA: float


@dataclass(frozen=True)
class SolveResult:
    """The outcome of the solves at one length (as scipy's OptimizeResult): the status and reactions
    of the last attempt, the iterations and force evaluations of all of them."""
    status: int            # kernels.status code
    iterations: int
    evaluations: int
    residual: float        # EI/L^2, see kernels.status.Outcome
    reaction_x: float      # force of the rod on the clamp, EI/L^2, compression positive
    reaction_y: float
    method: str            # the method of the last attempt
    retries: int = 0       # attempts after the first
    fallback: bool = False  # the last attempt used another method than the one asked for

    @property
    def success(self) -> bool:
        return self.status == CONVERGED

    @property
    def message(self) -> str:
        return MESSAGES.get(self.status, "failed")


@dataclass(frozen=True)
class Equilibrium:
    """A solved state at one length l, with the forces derived from it."""
    q: np.ndarray          # angles (n+1), rad
    l: float               # rod length between A and B, L
    solution: SolveResult
    nodes: NodalState      # positions, contacts, friction at q
    xref: np.ndarray       # friction history of the solve (kernels.history.material_reference)
    tprev: np.ndarray
    FA: float
    PA: float
    FB: float
    PB: float
    energy: float          # elastic energy, stick springs included, EI/L
    stability: float | None = None   # the stability indicator, once computed
    retries: int = 0       # retried solves of the load step up to this state

    @property
    def converged(self) -> bool:
        return self.solution.status == CONVERGED


def initial_shape(n: int, amplitude: float = 0.05) -> np.ndarray:
    """First clamped-clamped buckling mode (upward), theta = a sin(2 pi s / l); scaled to length later."""
    q = np.zeros(n + 1)
    s = (np.arange(n) + 0.5) / n
    q[:n] = amplitude * np.sin(2.0 * np.pi * s)
    return q


def moved(q, q_start, l, n) -> float:
    """Largest change of node height (L) between two angle vectors of a rod of length l."""
    ds = l / n
    return float(np.max(np.abs(np.cumsum(np.sin(q[:n]) - np.sin(q_start[:n])))) * ds)


def _solve(q, l, rod: RodParams, rp: RelaxParams, xref, tprev) -> Outcome:
    """One equilibrium solve at length l by the method of ``rp`` (a relaxation or Newton)."""
    if rp.method == NEWTON:
        return Outcome(*newton(q, l, rod, rp, xref, tprev))
    return relax(q, l, rod, rp, xref, tprev)


def _attempts(q, q_plain, rp: RelaxParams):
    """The (guess, parameters) of a solve, of its retries and of its fallbacks, in order.

    A failed relaxation is retried RETRIES times from the same guess with a smaller pseudo-time step:
    the equilibrium does not depend on it, only the transient's stability does; then the methods of
    FALLBACKS take over from the guess. A failed Newton solve (from the prediction ``q``) is retried
    from the last shape ``q_plain`` itself, then with FIRE from the prediction (FIRE's own first
    attempt).
    """
    if rp.method == NEWTON:
        return [(q, rp), (q_plain, rp), (q, rp._replace(method=FIRE))][:RETRIES + 1]
    own = [(q, rp._replace(dt=rp.dt * RETRY_DT_FACTOR ** k)) for k in range(RETRIES + 1)]
    return own + [(q, rp._replace(method=m)) for m in FALLBACKS[rp.method]]


def _solve_with_retries(start, plain, l, rod: RodParams, rp: RelaxParams, xref, tprev):
    """Run the attempts of :func:`_attempts` until one converges; returns (q, SolveResult).

    Newton is a local corrector: an equilibrium further from its guess than a jump is marked
    FAR_SOLUTION and left to the next attempt to judge."""
    iters = nev = 0
    for retries, (guess, attempt) in enumerate(_attempts(start, plain, rp)):
        q = guess.copy()
        out = _solve(q, l, rod, attempt, xref, tprev)
        iters, nev = iters + out.iterations, nev + out.evaluations
        status = out.status
        if attempt.method == NEWTON and status == CONVERGED and moved(q, guess, l, rod.n) > JUMP_FRACTION * rod.h:
            status = FAR_SOLUTION
        if status == CONVERGED:
            break
    return q, SolveResult(status, iters, nev, out.residual, out.reaction_x, out.reaction_y,
                          METHOD_NAMES[attempt.method], retries, attempt.method != rp.method)


def solve_at(q0, l, dlA, hist: History, rod: RodParams, rp: RelaxParams, q_plain=None) -> Equilibrium:
    """The equilibrium at length l and feed dlA from the guess q0 (``q_plain``: a second guess for
    Newton's retry), with the friction history ``hist``; a rod at l = L is straight."""
    n = rod.n
    xref, tprev, cref = np.empty(n + 1), np.empty(n + 1), np.empty(n + 1)
    material_reference(hist.x, hist.t, hist.theta_b, n, hist.l, l, dlA - hist.dlA, xref, tprev, cref)
    if l - rod.L <= STRAIGHT_TOL:
        q = np.zeros(n + 1)
        sol = SolveResult(CONVERGED, 0, 0, 0.0, 0.0, 0.0, METHOD_NAMES[rp.method])
    else:
        start = q0.copy() if np.any(q0[:n]) else initial_shape(n)
        plain = start if q_plain is None or not np.any(q_plain[:n]) else q_plain
        q, sol = _solve_with_retries(start, plain, l, rod, rp, xref, tprev)
    nodes = equilibrium_state(q, l, rod, xref, tprev)
    FA, PA, FB, PB = _end_forces(q, l, rod, sol, nodes, cref)
    return Equilibrium(q, l, sol, nodes, xref, tprev, FA, PA, FB, PB, _energy(q, rod, nodes), retries=sol.retries)


def _end_forces(q, l, rod: RodParams, sol: SolveResult, nodes: NodalState, cref):
    """(FA, PA, FB, PB) of the module docstring; ``cref`` the slope dx/ds of the material under each node
    at the last accepted step."""
    n = rod.n
    x, y, fx = nodes.x, nodes.y, nodes.fx
    rx, ry = sol.reaction_x, sol.reaction_y
    j = np.arange(n + 1)
    FB = (-nodes.e_bend - np.dot(nodes.fy, nodes.ycon) - np.dot(fx, x - cref * j * l / n) + rx * x[n] + ry * y[n]) / l
    FA = FB - np.dot(fx, cref)
    PA = rx - nodes.tfric.sum()
    VB = ry if rod.rigid_y else rod.alpha * y[n]
    PB = rx * math.cos(q[n]) + VB * math.sin(q[n])
    return FA, PA, FB, PB


def _energy(q, rod: RodParams, nodes: NodalState) -> float:
    """Elastic energy (EI/L): bending, clamp springs, wall penalty and the stick springs, stiffness
    w k_stick (forces.stick_trial)."""
    e_total = nodes.e_total
    if rod.mu > 0.0:
        for c in np.flatnonzero(nodes.tfric):
            e_total += 0.5 * nodes.tfric[c] ** 2 / (extremum_weight(q, c, rod.n) * rod.k_stick)
    return e_total


def straight(eq: Equilibrium, force: float) -> Equilibrium:
    """A straight rod carrying the axial force ``force`` through (no wall contact, no moments)."""
    return replace(eq, FA=force, FB=force, PA=force, PB=force)


def wall_dissipation(eq: Equilibrium, rod: RodParams) -> float:
    """Friction work of one load step at the walls: |T| times the plastic slip of each slipping
    contact, ``(|trial| - |T|) / (w k_stick)``."""
    work = 0.0
    t = eq.nodes.tfric
    for j in np.flatnonzero(eq.nodes.slip):
        w = extremum_weight(eq.q, j, rod.n)
        trial = stick_trial(eq.q, j, rod.n, eq.l / rod.n, w, eq.nodes.x, rod.k_stick, eq.xref, eq.tprev)[0]
        work += abs(t[j]) * (abs(trial) - abs(t[j])) / (w * rod.k_stick)
    return work
