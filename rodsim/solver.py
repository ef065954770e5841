"""The quasi-static load path: one function, read top to bottom (:func:`simulate`).

At every load step Delta_lA is prescribed. The rod length l between A and B follows from the state of
clamp B, which is decided exactly (an active set, no regularization): first B is tried stuck
(l = L + Delta_lA - Delta_lB of the last step); if the axial force it then carries exceeds F_Bmax,
B slips and l is found such that F_B(l) = +-F_Bmax (bracketed secant over relaxations). Each relaxation
is a kernel call (rodsim.kernels.relax) at fixed l. Friction history (stick anchors and forces of the
walls, Delta_lB) is advanced only when a load step is accepted.

Forces reported (compression positive, EI/L^2):
``FB`` the force conjugate to the length l at B: the clamp friction it takes, = P_B - EI kappa_B^2 / 2;
``FA = FB - sum_j T_j c_j``, the thrust that feeds the rod (work conjugate of Delta_lA), with T_j the wall
friction on the rod and c_j = dx/ds of the material it acts on (about 1);
``PA`` the internal axial force just inside A, = horizontal reaction at B minus the friction sum;
``PB`` the internal axial force at B along the clamp direction.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from .accuracy import resolve as resolve_accuracy
from .contact import find_regions, pattern_label, transitions
from .errors import RelaxationError
from .kernels.fillet import extremum_weight
from .kernels.forces import DISPERSION, stick_trial
from .kernels.history import equilibrium_state, material_reference
from .kernels.params import MASSES, METHODS, RelaxParams, RodParams
from .kernels.jit import compile_notice
from .kernels.newton import NO_DESCENT, newton
from .kernels.relax import CONSTRAINT_FAILED, CONVERGED, DIVERGED, MAX_ITER, relax
from .result import Result
from .scene import DEFAULT_DT, Scene
from .stability import stability_margin, tangent_stiffness

BRANCH_SWITCHES = 3     # at most this many kicks along an unstable mode in one load step
BRANCH_KICK = 0.02      # kick amplitude along the unstable mode: largest angle change, in units of h (rad)
UNSTABLE_TOL = 1e-5     # stability indicator below -UNSTABLE_TOL: unstable; the indicator agrees with a
                        # finite-difference one to 2e-8 (tests/test_branches.py); 1e-4 let Newton keep a
                        # saddle at -3e-5
PENETRATION_LIMIT = 0.02  # a converged state deeper in a wall than this fraction of h is an error
JUMP_FRACTION = 0.25    # a load step that moves some node by more than this fraction of h is a jump
RETRIES = 2             # a failed relaxation is tried again this many times ...
RETRY_DT_FACTOR = 0.25  # ... each time with the pseudo-time step scaled by this
FIRE_BITZEK_2006 = (5, 1.1, 0.5, 0.1, 0.99)  # N_min, f_inc, f_dec, alpha_start, f_alpha (PRL 97, 170201)
PREDICTOR_POINTS = 3    # the starting guess of a load step extrapolates the last this many shapes (quadratic)
NEWTON_PREDICTOR_POINTS = 2  # ... linearly for Newton: a local corrector, whose basin a quadratic guess
                             # overshoots where the path has a kink (first contact on test_newton's validation
                             # scene: 173 iterations, a fall-back to FIRE, against 14)
MAX_STEP_H = 0.1        # largest angle change per relaxation iteration, in units of h (rad)
BLOWUP_ANGLE = 1.5      # rad: an angle beyond this in a channel means the relaxation diverged
STRAIGHT_TOL = 1e-9     # l - L below this (L): the rod is straight (inextensible: F indeterminate)
B_FORCE_RTOL = 1e-6     # |F_B - F_Bmax| tolerance of the slip search, relative to max(F_Bmax, 4 pi^2)
B_MAX_EVALS = 40        # relaxations allowed in one slip search
NEWTON, FIRE = METHODS["newton"], METHODS["fire"]
FAR_SOLUTION = -1       # status of a Newton solution further from its guess than a jump (then retried)
_STATUS = {DIVERGED: "diverged", MAX_ITER: "did not converge", CONSTRAINT_FAILED: "lost the end constraints",
           NO_DESCENT: "found no step that lowers the residual (Newton)",
           FAR_SOLUTION: "converged to an equilibrium far from its guess"}


def kernel_params(scene: Scene) -> tuple[RodParams, RelaxParams]:
    """The scalar records the kernels take."""
    c, w, s, h = scene.clamp, scene.walls, scene.solver, scene.channel.h
    rod = RodParams(scene.rod.segments, h, w.stiffness, w.stick_stiffness, w.mu,
                    0.0 if math.isinf(c.alpha) else c.alpha, 0.0 if math.isinf(c.beta) else c.beta,
                    math.isinf(c.alpha), math.isinf(c.beta), 1.0,
                    DISPERSION if scene.rod.dispersion_correction else 0.0)
    dt = s.dt if s.dt > 0.0 else DEFAULT_DT[s.method]
    relax_params = RelaxParams(METHODS[s.method], MASSES[s.mass], dt, s.tol, s.max_iter, s.damping,
                               *FIRE_BITZEK_2006, s.symmetry == "mirror", MAX_STEP_H * h, BLOWUP_ANGLE)
    return rod, relax_params


@dataclass
class _History:
    """Friction history of the last accepted step: node x (L), wall friction (EI/L^2), theta_B, l, Delta_lA."""
    x: np.ndarray
    t: np.ndarray
    theta_b: float
    l: float
    dlA: float


@dataclass
class _Equilibrium:
    """A relaxed state at one length l, with the forces derived from it."""
    q: np.ndarray
    l: float
    status: int
    iterations: int
    evaluations: int
    residual: float
    FA: float
    PA: float
    FB: float
    PB: float
    x: np.ndarray
    y: np.ndarray
    xcon: np.ndarray
    normal: np.ndarray
    wall: np.ndarray
    tfric: np.ndarray
    slip: np.ndarray
    xref: np.ndarray
    tprev: np.ndarray
    energy: float
    mu: tuple
    stability: float | None = None
    retries: int = 0


def _initial_shape(n: int, amplitude: float = 0.05) -> np.ndarray:
    """First clamped-clamped buckling mode (upward), theta = a sin(2 pi s / l); scaled to length later."""
    q = np.zeros(n + 1)
    s = (np.arange(n) + 0.5) / n
    q[:n] = amplitude * np.sin(2.0 * np.pi * s)
    return q


def _moved(q, q_start, l, n) -> float:
    """Largest change of node height (L) between two angle vectors of a rod of length l."""
    ds = l / n
    return float(np.max(np.abs(np.cumsum(np.sin(q[:n]) - np.sin(q_start[:n])))) * ds)


def _solve(q, l, rod: RodParams, rp: RelaxParams, xref, tprev):
    """One equilibrium solve at length l by the method of ``rp`` (a relaxation or Newton)."""
    return (newton if rp.method == NEWTON else relax)(q, l, rod, rp, xref, tprev)


def _attempts(q, q_plain, rp: RelaxParams):
    """The (guess, parameters) of a solve and of its RETRIES retries.

    A failed relaxation is retried from the same guess with a smaller pseudo-time step: the
    equilibrium does not depend on it, only the transient's stability does. A failed Newton solve
    (from the prediction ``q``) is retried from the last shape ``q_plain`` itself, then with FIRE
    from the prediction (FIRE's own first attempt).
    """
    if rp.method == NEWTON:
        return [(q, rp), (q_plain, rp), (q, rp._replace(method=FIRE))][:RETRIES + 1]
    return [(q, rp._replace(dt=rp.dt * RETRY_DT_FACTOR ** k)) for k in range(RETRIES + 1)]


def _relax_at(q0, l, dlA, hist: _History, rod: RodParams, rp: RelaxParams, q_plain=None) -> _Equilibrium:
    """Relax at length l from the guess q0 (``q_plain``: a second guess for Newton's retry) and derive
    the end forces (see module docstring)."""
    n = rod.n
    xref, tprev, cref = np.empty(n + 1), np.empty(n + 1), np.empty(n + 1)
    material_reference(hist.x, hist.t, hist.theta_b, n, hist.l, l, dlA - hist.dlA, xref, tprev, cref)
    straight = l - rod.L <= STRAIGHT_TOL
    start = np.zeros(n + 1) if straight else (q0.copy() if np.any(q0[:n]) else _initial_shape(n))
    q, retries = start, 0
    if straight:
        status, iters, res, mux, muy, nev = CONVERGED, 0, 0.0, 0.0, 0.0, 0
    else:
        plain = start if q_plain is None or not np.any(q_plain[:n]) else q_plain
        iters = nev = 0
        for retries, (guess, attempt_rp) in enumerate(_attempts(start, plain, rp)):
            q = guess.copy()
            status, more, res, mux, muy, more_ev = _solve(q, l, rod, attempt_rp, xref, tprev)
            iters, nev = iters + more, nev + more_ev
            if attempt_rp.method == NEWTON and status == CONVERGED and _moved(q, guess, l, n) > JUMP_FRACTION * rod.h:
                status = FAR_SOLUTION   # Newton is a local corrector: a far equilibrium is left to FIRE to judge
            if status == CONVERGED:
                break
    x, y, normal, wall, xcon, ycon, tfric, slip, fx, fy, e_bend, e_total = equilibrium_state(q, l, rod, xref, tprev)
    j = np.arange(n + 1)
    FB = (-e_bend - np.dot(fy, ycon) - np.dot(fx, x - cref * j * l / n) + mux * x[n] + muy * y[n]) / l
    FA = FB - np.dot(fx, cref)
    PA = mux - tfric.sum()
    VB = muy if rod.rigid_y else rod.alpha * y[n]
    PB = mux * math.cos(q[n]) + VB * math.sin(q[n])
    if rod.mu > 0.0:   # the stick springs, stiffness w k_stick (forces.stick_trial)
        for c in np.flatnonzero(tfric):
            e_total += 0.5 * tfric[c] ** 2 / (extremum_weight(q, c, n) * rod.k_stick)
    return _Equilibrium(q, l, status, iters, nev, res, FA, PA, FB, PB, x, y, xcon, normal, wall, tfric, slip,
                        xref, tprev, e_total, (mux, muy), retries=retries)


def _wall_dissipation(eq: _Equilibrium, rod: RodParams) -> float:
    """Friction work of one load step at the walls: |T| times the plastic slip of each slipping
    contact, ``(|trial| - |T|) / (w k_stick)``."""
    work = 0.0
    for j in np.flatnonzero(eq.slip):
        w = extremum_weight(eq.q, j, rod.n)
        trial = stick_trial(eq.q, j, rod.n, eq.l / rod.n, w, eq.x, rod.k_stick, eq.xref, eq.tprev)[0]
        work += abs(eq.tfric[j]) * (abs(trial) - abs(eq.tfric[j])) / (w * rod.k_stick)
    return work


def _straight(eq: _Equilibrium, force: float) -> _Equilibrium:
    """A straight rod carrying the axial force ``force`` through (no wall contact, no moments)."""
    eq.FA = eq.FB = eq.PA = eq.PB = force
    return eq


def _slip_search(trial: _Equilibrium, target, dlA, hist: _History, rod: RodParams, rp: RelaxParams):
    """Find l with F_B(l) = target (= +-F_Bmax); returns (equilibrium, relaxations used).

    F_B grows with l along a branch, and the root lies between the stuck trial and the last step's
    length (nearly frozen shape while B slips), so: bracket from there, expanding away from the trial,
    then Illinois regula falsi. An outward search that reaches l = L means a straight rod slipping
    with F_Bmax below its buckling load.
    """
    tol = B_FORCE_RTOL * max(abs(target), 4.0 * math.pi ** 2)
    L = rod.L
    retries = trial.retries
    a = (trial.l, trial.FB - target, trial)       # the trial end
    b = None                                      # the other end, once the sign changes
    width = max(abs(trial.l - hist.l), 1e-9)
    c = hist.l if hist.l != trial.l else trial.l - math.copysign(width, a[1])
    for k in range(1, B_MAX_EVALS + 1):
        if c <= L + STRAIGHT_TOL:
            if a[1] > 0:       # still too much force at the straight limit
                return _straight(_relax_at(trial.q, L, dlA, hist, rod, rp), target), k
            c = L + 2 * STRAIGHT_TOL
        guess = (b[2] if b is not None and abs(b[0] - c) < abs(a[0] - c) else a[2]).q
        eq = _relax_at(guess, c, dlA, hist, rod, rp)
        retries += eq.retries
        eq.retries = retries
        g = eq.FB - target
        if eq.status != CONVERGED or abs(g) <= tol:
            return eq, k
        if b is None:
            if (g > 0) == (a[1] > 0):             # no sign change yet: move on, doubling the step
                a = (c, g, eq)
                width *= 2.0
                c = c - math.copysign(width, g)
                continue
            b = (c, g, eq)
        elif (g > 0) == (b[1] > 0):
            b = (c, g, eq)
            a = (a[0], 0.5 * a[1], a[2])          # Illinois: halve the stale end
        else:
            a, b = b, (c, g, eq)
        if abs(b[0] - a[0]) < 1e-14:
            return eq, k
        c = b[0] - b[1] * (b[0] - a[0]) / (b[1] - a[1])
    raise RelaxationError(f"the slip search at B did not reach F_B = {target:g} in {B_MAX_EVALS} relaxations")


def _predict(recent, l):
    """The shape predicted at length l (the starting guess of every method): the Lagrange polynomial
    in l through the last accepted shapes ``recent`` [(l_i, q_i)], oldest first (at most
    PREDICTOR_POINTS, or NEWTON_PREDICTOR_POINTS, since the last jump), taken newest first and
    skipping a repeated length (the turn of a load-unload cycle) or a straight rod; just the last
    shape if fewer than two are usable. It is only where the solve starts: the friction history is
    the last accepted step's whatever the guess."""
    pts = []
    for li, qi in reversed(recent):
        if np.any(qi[:-1]) and all(abs(li - lj) > STRAIGHT_TOL for lj, _ in pts):
            pts.append((li, qi))
    if len(pts) < 2:
        return recent[-1][1]
    guess = np.zeros_like(pts[0][1])
    for i, (li, qi) in enumerate(pts):
        guess += qi * math.prod((l - lj) / (li - lj) for j, (lj, _) in enumerate(pts) if j != i)
    return guess


def _schedule(scene: Scene) -> np.ndarray:
    ld = scene.loading
    up = ld.feed * np.arange(1, ld.steps + 1) / ld.steps
    one = up if not ld.unload else np.concatenate([up, ld.feed * np.arange(ld.steps - 1, -1, -1) / ld.steps])
    return np.tile(one, ld.cycles)


def _compile(rod: RodParams, rp: RelaxParams, stability: bool) -> float:
    """Compile (or load from the cache) the kernels on a small problem, with the stability indicator's
    tangent stiffness if ``stability``; returns the seconds it took."""
    t0 = time.perf_counter()
    small = rod._replace(n=16)
    q = _initial_shape(16)
    zeros = np.zeros(17)
    relax(q, 1.001, small, rp._replace(max_iter=2), zeros, zeros)
    if rp.method == NEWTON:
        newton(q, 1.001, small, rp._replace(max_iter=2), zeros, zeros)
    equilibrium_state(q, 1.001, small, zeros, zeros)
    if stability:
        tangent_stiffness(q, 1.001, small, zeros, zeros)
    material_reference(np.linspace(0, 1, 17), zeros, 0.0, 16, 1.0, 1.001, 0.001, zeros.copy(), zeros.copy(), zeros.copy())
    return time.perf_counter() - t0


def simulate(scene: Scene, progress: bool = False, stop=None) -> Result:
    """Run the load path of ``scene``; returns a :class:`~rodsim.result.Result`.

    ``progress``: a progress bar on stderr; ``stop``: a callable checked before every load step: when
    it returns true the run ends with KeyboardInterrupt (the CLI's signal flag).

    Raises :class:`~rodsim.errors.RelaxationError` (naming the step and the method) if a relaxation
    diverges, or does not converge and ``solver.allow_unconverged`` is false.
    """
    scene = resolve_accuracy(scene)
    rod, rp = kernel_params(scene)
    with compile_notice(progress):
        compile_s = _compile(rod, rp, scene.solver.stability)
    n, L, FBmax, method = rod.n, rod.L, scene.clamp.FBmax, scene.solver.method
    schedule = _schedule(scene)

    hist = _History(np.linspace(0.0, L, n + 1), np.zeros(n + 1), 0.0, L, 0.0)
    q = np.zeros(n + 1)
    dlB = 0.0
    recent = []      # the accepted (l, q) since the last jump, for _predict
    predictor_points = NEWTON_PREDICTOR_POINTS if rp.method == NEWTON else PREDICTOR_POINTS
    rows, shapes = [], {k: [] for k in ("x", "y", "contact_x", "normal_force", "wall", "slipping", "theta_B",
                                            "B_slipping")}
    work_A = wall_work = clamp_work = 0.0
    FA_prev, dlA_prev = 0.0, 0.0
    total_iters = total_evals = total_relax = 0

    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(schedule), desc="load steps", unit="step", leave=False)
    t0 = time.perf_counter()
    try:
        for step, dlA in enumerate(schedule, start=1):
            if stop is not None and stop():
                raise KeyboardInterrupt
            # 1. clamp B stuck
            l_trial = L + dlA - dlB
            if l_trial < L - STRAIGHT_TOL:          # stuck would stretch the rod: B slips inward, taut rod
                eq = _straight(_relax_at(q, L, dlA, hist, rod, rp), -FBmax)
                slipping, relaxations = True, 0
            else:
                guess = _predict(recent, max(l_trial, L)) if recent else q
                eq = _relax_at(guess, max(l_trial, L), dlA, hist, rod, rp, q_plain=q)
                relaxations = 1
                if l_trial - L <= STRAIGHT_TOL:
                    eq = _straight(eq, 0.0)
                slipping = eq.status == CONVERGED and abs(eq.FB) > FBmax
                # 2. clamp B slips: F_B = +-F_Bmax
                if slipping:
                    eq, k = _slip_search(eq, math.copysign(FBmax, eq.FB), dlA, hist, rod, rp)
                    relaxations += k
            penetration = float(max(0.0, np.max(np.abs(eq.y)) - rod.h))
            if eq.status == CONVERGED and penetration > PENETRATION_LIMIT * rod.h:
                raise RelaxationError(
                    f"load step {step} (Delta_lA = {dlA:.6g}): the rod passes a wall by {penetration / rod.h:.3g} h "
                    f"(limit {PENETRATION_LIMIT} h): walls.stiffness = {rod.k_wall:g} is too low for this scene",
                    step=step, method=method)
            # 3. an unstable equilibrium (stability indicator < 0) is left along its unstable mode, so
            #    that the path follows a stable branch whatever the relaxation's dynamics
            switched = False
            if scene.solver.stability and scene.solver.symmetry == "none":
                for _ in range(BRANCH_SWITCHES):
                    if eq.status != CONVERGED or eq.l - L <= STRAIGHT_TOL:
                        break
                    lam, mode = stability_margin(eq.q, eq.l, rod, eq.xref, eq.tprev, *eq.mu, mode=True)
                    eq.stability = lam
                    if lam >= -UNSTABLE_TOL:
                        break
                    # leaving along the mode needs a descent method: Newton would return to the saddle
                    kick = eq.q + BRANCH_KICK * rod.h * mode
                    new = _relax_at(kick, eq.l, dlA, hist, rod, rp._replace(method=FIRE) if rp.method == NEWTON else rp)
                    new.retries += eq.retries
                    relaxations += 1
                    if new.status != CONVERGED:
                        break
                    eq, switched = new, True
                if slipping and switched and abs(eq.FB) > FBmax * (1 + B_FORCE_RTOL):
                    eq, k = _slip_search(eq, math.copysign(FBmax, eq.FB), dlA, hist, rod, rp)  # keeps retries
                    relaxations += k
            total_relax += relaxations
            if eq.status != CONVERGED:
                message = (f"load step {step} (Delta_lA = {dlA:.6g}): relaxation with method '{method}' "
                           f"{_STATUS.get(eq.status, 'failed')} after {eq.iterations} iterations "
                           f"(residual {eq.residual:.3g}, tolerance {scene.solver.tol:g})")
                if eq.status != MAX_ITER or not scene.solver.allow_unconverged:
                    raise RelaxationError(message, step=step, method=method)
            # 3. accept the step: advance the friction history
            new_dlB = dlA - (eq.l - L) if slipping else dlB
            clamp_work += FBmax * abs(new_dlB - dlB) if slipping and math.isfinite(FBmax) else 0.0
            if rod.mu > 0.0:
                wall_work += _wall_dissipation(eq, rod)
            work_A += 0.5 * (eq.FA + FA_prev) * (dlA - dlA_prev)
            FA_prev, dlA_prev = eq.FA, dlA
            dlB = new_dlB
            jump = switched or (bool(rows) and float(np.max(np.abs(eq.y - shapes["y"][-1]))) > JUMP_FRACTION * rod.h)
            recent = ([] if jump else recent[1 - predictor_points:]) + [(eq.l, eq.q)]
            hist = _History(eq.x, eq.tfric, float(eq.q[n]), eq.l, dlA)
            q = eq.q
            total_iters += eq.iterations
            total_evals += eq.evaluations

            if not scene.solver.stability or eq.l - L <= STRAIGHT_TOL:
                stability = math.nan
            elif eq.stability is not None and not switched:
                stability = eq.stability
            else:
                stability = stability_margin(eq.q, eq.l, rod, eq.xref, eq.tprev, *eq.mu)
            regions = find_regions(eq.xcon, eq.y, eq.normal, eq.wall, eq.slip, rod.h, rod.mu,
                                   scene.line_length, scene.contact.gap_tol)
            seg = np.hypot(np.diff(eq.x), np.diff(eq.y))
            rows.append({
                "step": step, "dlA": dlA, "dlB": dlB, "FA": eq.FA, "PA": eq.PA, "FB": eq.FB, "PB": eq.PB,
                "pattern": pattern_label(regions), "B_state": "slipping" if slipping else "stuck",
                "max_penetration": penetration,
                "residual": eq.residual, "iterations": eq.iterations,
                "converged": eq.status == CONVERGED, "relaxations": relaxations, "retries": eq.retries,
                "max_strain": float(np.max(np.abs(seg / (eq.l / n) - 1.0))),
                "energy": eq.energy, "work_A": work_A, "wall_work": wall_work, "clamp_work": clamp_work,
                "asymmetry": float(np.max(np.abs(eq.y - eq.y[::-1])) / rod.h), "jump": jump,
                "stability": stability,
                "n_regions": len(regions), "regions": ";".join(r.encode() for r in regions),
            })
            for key, value in (("x", eq.x), ("y", eq.y), ("contact_x", eq.xcon), ("normal_force", eq.normal), ("wall", eq.wall),
                               ("slipping", eq.slip), ("theta_B", float(eq.q[n])), ("B_slipping", slipping)):
                shapes[key].append(value)
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    solve_s = time.perf_counter() - t0

    history = {k: np.array([r[k] for r in rows]) for k in rows[0]}
    shape_arrays = {k: np.array(v) for k, v in shapes.items()}
    stats = {"method": method, "mass": scene.solver.mass, "tol": scene.solver.tol,
             "load_steps": len(rows), "relaxations": total_relax, "iterations": total_iters,
             "force_evaluations": total_evals,
             "iterations_per_step": total_iters / len(rows),
             "unconverged_steps": int(np.sum(~history["converged"])),
             "retried_steps": int(np.sum(history["retries"] > 0)),
             "max_residual": float(np.max(history["residual"])),
             "max_strain": float(np.max(history["max_strain"])),
             "max_penetration": float(np.max(history["max_penetration"])),
             "jumps": [{"step": int(history["step"][k]), "dlA": float(history["dlA"][k]),
                        "FA_before": float(history["FA"][k - 1]), "FA_after": float(history["FA"][k])}
                       for k in np.flatnonzero(history["jump"])]}
    return Result(scene=scene, history=history, shapes=shape_arrays,
                  transitions=transitions(history["step"], history["dlA"], history["FA"], list(history["pattern"])),
                  timings={"compile_s": compile_s, "solve_s": solve_s}, solver_stats=stats)
