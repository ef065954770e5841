"""The quasi-static load path: :func:`simulate` reads it top to bottom.

At every load step Delta_lA is prescribed. The rod length l between A and B follows from the state of
clamp B, which is decided exactly (an active set, no regularization): first B is tried stuck
(l = L + Delta_lA - Delta_lB of the last step); if the axial force it then carries exceeds F_Bmax,
B slips and l is found such that F_B(l) = +-F_Bmax (bracketed secant over solves). Each solve at
fixed l is rodsim.equilibrium.solve_at, which also derives the end forces. Friction history (stick
anchors and forces of the walls, Delta_lB) is advanced only when a load step is accepted.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from .accuracy import resolve as resolve_accuracy
from .contact import find_regions, pattern_label, transitions
from .equilibrium import (FIRE, JUMP_FRACTION, NEWTON, STRAIGHT_TOL, Equilibrium, History, initial_shape, solve_at,
                          straight, wall_dissipation)
from .errors import RelaxationError
from .kernels.forces import DISPERSION, friction_history
from .kernels.history import equilibrium_state, material_reference
from .kernels.newton import newton
from .kernels.params import MASSES, METHODS, RelaxParams, RodParams
from .kernels.jit import compile_notice
from .kernels.relax import relax
from .kernels.spectrum import lowest_eigenvalue
from .kernels.status import MAX_ITER, MESSAGES
from .result import Result
from .scene import DEFAULT_DT, Scene
from .stability import stability_margin

BRANCH_SWITCHES = 3     # at most this many kicks along an unstable mode in one load step
BRANCH_KICK = 0.02      # kick amplitude along the unstable mode: largest angle change, in units of h (rad)
UNSTABLE_TOL = 1e-5     # stability indicator below -UNSTABLE_TOL: unstable (tests/test_branches.py
                        # bounds the indicator's own error well below it)
PENETRATION_LIMIT = 0.02  # a converged state deeper in a wall than this fraction of h is an error
FIRE_BITZEK_2006 = (5, 1.1, 0.5, 0.1, 0.99)  # N_min, f_inc, f_dec, alpha_start, f_alpha (PRL 97, 170201)
PREDICTOR_POINTS = 3    # the starting guess of a load step extrapolates the last this many shapes (quadratic)
NEWTON_PREDICTOR_POINTS = 2  # ... linearly for Newton: a local corrector, whose basin a quadratic guess
                             # overshoots where the path has a kink (first contact)
MAX_STEP_H = 0.1        # largest angle change per relaxation iteration, in units of h (rad)
BLOWUP_ANGLE = 1.5      # rad: an angle beyond this in a channel means the relaxation diverged
B_FORCE_RTOL = 1e-6     # |F_B - F_Bmax| tolerance of the slip search, relative to max(F_Bmax, 4 pi^2)
B_MAX_EVALS = 40        # solves allowed in one slip search
MAX_SUBSTEP_DEPTH = 5   # a load step whose solve fails is halved, recursively, at most this many times
                        # (its smallest sub-step 1/32 of it)
SHAPE_KEYS = ("x", "y", "contact_x", "normal_force", "wall", "slipping", "theta_B", "B_slipping")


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


def _slip_search(trial: Equilibrium, target, dlA, hist: History, rod: RodParams, rp: RelaxParams):
    """Find l with F_B(l) = target (= +-F_Bmax); returns (equilibrium, solves used).

    F_B grows with l along a branch, and the root lies between the stuck trial and the last step's
    length (nearly frozen shape while B slips), so: bracket from there, expanding away from the trial,
    then Illinois regula falsi. A search that reaches l = L solves just past it, where F_B is the
    buckling load: a straight rod is an equilibrium under any axial force, so it is the answer only
    when that load is still above the target (F_Bmax below the buckling load: the rod stays straight
    while B slips); otherwise the root lies between there and the trial.
    """
    tol = B_FORCE_RTOL * max(abs(target), 4.0 * math.pi ** 2)
    L = rod.L
    retries = trial.retries
    a = (trial.l, trial.FB - target, trial)       # the trial end
    b = None                                      # the other end, once the sign changes
    width = max(abs(trial.l - hist.l), 1e-9)
    c = hist.l if hist.l != trial.l else trial.l - math.copysign(width, a[1])
    for k in range(1, B_MAX_EVALS + 1):
        at_straight = c <= L + STRAIGHT_TOL
        if at_straight:
            c = L + 2 * STRAIGHT_TOL
        guess = (b[2] if b is not None and abs(b[0] - c) < abs(a[0] - c) else a[2]).q
        eq = solve_at(guess, c, dlA, hist, rod, rp)
        retries += eq.retries
        eq = replace(eq, retries=retries)
        g = eq.FB - target
        if at_straight and eq.converged and a[1] > 0 and g > 0:   # too much force even at the buckling load
            return straight(solve_at(trial.q, L, dlA, hist, rod, rp), target), k + 1
        if not eq.converged or abs(g) <= tol:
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
    """Compile (or load from the cache) the kernels a run calls, on a small problem: the method's
    solver, the state at equilibrium, the friction history and, if ``stability``, the stability
    indicator's O(n) path (its dense fall-back, rarely needed, compiles when first used); returns the
    seconds it took."""
    t0 = time.perf_counter()
    small = rod._replace(n=16)
    q = initial_shape(16)
    zeros = np.zeros(17)
    relax(q, 1.001, small, rp._replace(max_iter=2), zeros, zeros)
    if rp.method == NEWTON:
        newton(q, 1.001, small, rp._replace(max_iter=2), zeros, zeros)
    equilibrium_state(q, 1.001, small, zeros, zeros)
    if stability:
        lowest_eigenvalue(q, 1.001, small, *friction_history(small, zeros, zeros), 0.0, 0.0)
    material_reference(np.linspace(0, 1, 17), zeros, 0.0, 16, 1.0, 1.001, 0.001, zeros.copy(), zeros.copy(), zeros.copy())
    return time.perf_counter() - t0


@dataclass
class _Path:
    """What the load path carries from one accepted step to the next."""
    hist: History                   # friction history of the last accepted step
    q: np.ndarray                   # its shape
    dlB: float = 0.0                # Delta_lB, L
    recent: list = field(default_factory=list)   # accepted (l, q) since the last jump, for _predict
    y_prev: np.ndarray | None = None             # node heights of the last accepted step
    work_A: float = 0.0             # work of F_A, wall friction and clamp friction, EI/L
    wall_work: float = 0.0
    clamp_work: float = 0.0
    FA_prev: float = 0.0
    dlA_prev: float = 0.0
    iterations: int = 0
    evaluations: int = 0
    relaxations: int = 0
    rows: list = field(default_factory=list)
    shapes: dict = field(default_factory=lambda: {k: [] for k in SHAPE_KEYS})


def _leave_unstable(eq: Equilibrium, dlA, hist: History, rod: RodParams, rp: RelaxParams):
    """Leave an unstable equilibrium (stability indicator < -UNSTABLE_TOL) along its unstable mode, so
    that the path follows a stable branch whatever the solver's dynamics; returns (equilibrium,
    switched, solves used). Leaving along the mode needs a descent method: Newton would return to the
    saddle, so it is replaced by FIRE here."""
    switched, solves = False, 0
    descent = rp._replace(method=FIRE) if rp.method == NEWTON else rp
    for _ in range(BRANCH_SWITCHES):
        if not eq.converged or eq.l - rod.L <= STRAIGHT_TOL:
            break
        lam, mode = stability_margin(eq.q, eq.l, rod, eq.xref, eq.tprev, eq.solution.reaction_x,
                                     eq.solution.reaction_y, mode=True)
        eq = replace(eq, stability=lam)
        if lam >= -UNSTABLE_TOL:
            break
        new = solve_at(eq.q + BRANCH_KICK * rod.h * mode, eq.l, dlA, hist, rod, descent)
        new = replace(new, retries=new.retries + eq.retries)
        solves += 1
        if not new.converged:
            break
        eq, switched = new, True
    return eq, switched, solves


def _load_step(scene: Scene, rod: RodParams, rp: RelaxParams, path: _Path, step: int, dlA: float):
    """Solve the load step to feed dlA from the path's last accepted state: B stuck, else slipping
    (the slip search), then (stability indicator on) off an unstable state. Returns (equilibrium,
    B slipping, solves used, switched branch, penetration (L) before any switch)."""
    L, FBmax = rod.L, scene.clamp.FBmax
    l_trial = L + dlA - path.dlB
    if l_trial < L - STRAIGHT_TOL:          # stuck would stretch the rod: B slips inward, taut rod
        eq = straight(solve_at(path.q, L, dlA, path.hist, rod, rp), -FBmax)
        slipping, solves = True, 0
    else:
        guess = _predict(path.recent, max(l_trial, L)) if path.recent else path.q
        eq = solve_at(guess, max(l_trial, L), dlA, path.hist, rod, rp, q_plain=path.q)
        solves = 1
        if l_trial - L <= STRAIGHT_TOL:
            eq = straight(eq, 0.0)
        slipping = eq.converged and abs(eq.FB) > FBmax
        if slipping:
            eq, k = _slip_search(eq, math.copysign(FBmax, eq.FB), dlA, path.hist, rod, rp)
            solves += k
    penetration = float(max(0.0, np.max(np.abs(eq.nodes.y)) - rod.h))
    if eq.converged and penetration > PENETRATION_LIMIT * rod.h:
        raise RelaxationError(
            f"load step {step} (Delta_lA = {dlA:.6g}): the rod passes a wall by {penetration / rod.h:.3g} h "
            f"(limit {PENETRATION_LIMIT} h): walls.stiffness = {rod.k_wall:g} is too low for this scene",
            step=step, method=scene.solver.method)
    switched = False
    if scene.solver.stability and scene.solver.symmetry == "none":
        eq, switched, k = _leave_unstable(eq, dlA, path.hist, rod, rp)
        solves += k
        if slipping and switched and abs(eq.FB) > FBmax * (1 + B_FORCE_RTOL):
            eq, k = _slip_search(eq, math.copysign(FBmax, eq.FB), dlA, path.hist, rod, rp)  # keeps retries
            solves += k
    return eq, slipping, solves, switched, penetration


def _check_converged(eq: Equilibrium, scene: Scene, step: int, dlA: float, target: float, depth: int):
    """Raise RelaxationError for a failed solve of load step ``step`` (to feed ``target``; ``dlA`` the
    feed of its sub-step at halving depth ``depth``), unless it only reached the iteration limit and the
    scene allows unconverged steps."""
    if eq.converged:
        return
    sol = eq.solution
    where = f", in its sub-step to Delta_lA = {dlA:.6g} (1/{2 ** depth} of the step)" if depth else ""
    message = (f"load step {step} (Delta_lA = {target:.6g}){where}: relaxation with method "
               f"'{scene.solver.method}' {MESSAGES.get(sol.status, 'failed')} after {sol.iterations} iterations "
               f"(residual {sol.residual:.3g}, tolerance {scene.solver.tol:g})")
    if sol.status != MAX_ITER or not scene.solver.allow_unconverged:
        raise RelaxationError(message, step=step, method=scene.solver.method)


@dataclass
class _StepLog:
    """What the accepted sub-steps (and the failed solves before them) of one load step add up to."""
    substeps: int = 0
    depth: int = 0
    solves: int = 0
    iterations: int = 0
    retries: int = 0
    jump: bool = False
    fallback: bool = False


def _advance(scene: Scene, rod: RodParams, rp: RelaxParams, path: _Path, step: int, target: float, dlA: float,
             depth: int, log: _StepLog):
    """Advance the path to feed dlA (the load step's ``target`` or a feed inside it) and accept it. A
    solve that fails splits the stretch from the path's feed to dlA into two halves (recursively, to
    MAX_SUBSTEP_DEPTH), each accepted in turn, so the friction history advances through the sub-steps
    as between load steps; only a failed smallest sub-step raises. Returns (equilibrium, B slipping,
    penetration, switched) of the last sub-step."""
    eq, slipping, solves, switched, penetration = _load_step(scene, rod, rp, path, step, dlA)
    log.solves += solves
    log.iterations += eq.solution.iterations
    if not eq.converged and depth < MAX_SUBSTEP_DEPTH:
        path.iterations += eq.solution.iterations
        path.evaluations += eq.solution.evaluations
        _advance(scene, rod, rp, path, step, target, 0.5 * (path.dlA_prev + dlA), depth + 1, log)
        return _advance(scene, rod, rp, path, step, target, dlA, depth + 1, log)
    _check_converged(eq, scene, step, dlA, target, depth)
    log.jump |= _accept(path, eq, slipping, switched, dlA, rod, scene.clamp.FBmax,
                        NEWTON_PREDICTOR_POINTS if rp.method == NEWTON else PREDICTOR_POINTS)
    log.substeps += 1
    log.depth = max(log.depth, depth)
    log.retries += eq.retries
    log.fallback |= eq.solution.fallback
    return eq, slipping, penetration, switched


def _accept(path: _Path, eq: Equilibrium, slipping: bool, switched: bool, dlA: float, rod: RodParams,
            FBmax: float, predictor_points: int) -> bool:
    """Advance the path to the accepted equilibrium: Delta_lB, the works, the friction history and
    the predictor's shapes; returns whether the step is a jump (a switched branch, or some node
    moved by more than JUMP_FRACTION h)."""
    new_dlB = dlA - (eq.l - rod.L) if slipping else path.dlB
    path.clamp_work += FBmax * abs(new_dlB - path.dlB) if slipping and math.isfinite(FBmax) else 0.0
    if rod.mu > 0.0:
        path.wall_work += wall_dissipation(eq, rod)
    path.work_A += 0.5 * (eq.FA + path.FA_prev) * (dlA - path.dlA_prev)
    path.FA_prev, path.dlA_prev = eq.FA, dlA
    path.dlB = new_dlB
    y = eq.nodes.y
    jump = switched or (path.y_prev is not None and float(np.max(np.abs(y - path.y_prev))) > JUMP_FRACTION * rod.h)
    path.recent = ([] if jump else path.recent[1 - predictor_points:]) + [(eq.l, eq.q)]
    path.hist = History(eq.nodes.x, eq.nodes.tfric, float(eq.q[rod.n]), eq.l, dlA)
    path.q, path.y_prev = eq.q, y
    path.iterations += eq.solution.iterations
    path.evaluations += eq.solution.evaluations
    return jump


def _stability(eq: Equilibrium, scene: Scene, rod: RodParams, switched: bool) -> float:
    """The stability indicator of an accepted state (NaN when off, or for a straight rod)."""
    if not scene.solver.stability or eq.l - rod.L <= STRAIGHT_TOL:
        return math.nan
    if eq.stability is not None and not switched:
        return eq.stability
    return stability_margin(eq.q, eq.l, rod, eq.xref, eq.tprev, eq.solution.reaction_x, eq.solution.reaction_y)


def _record(path: _Path, eq: Equilibrium, scene: Scene, rod: RodParams, step: int, dlA: float, slipping: bool,
            penetration: float, log: _StepLog, stability: float):
    """Append the output row and the shapes of an accepted load step (``log``: its sub-steps)."""
    nodes, n = eq.nodes, rod.n
    regions = find_regions(nodes.xcon, nodes.y, nodes.normal, nodes.wall, nodes.slip, rod.h, rod.mu,
                           scene.line_length, scene.contact.gap_tol)
    seg = np.hypot(np.diff(nodes.x), np.diff(nodes.y))
    path.rows.append({
        "step": step, "dlA": dlA, "dlB": path.dlB, "FA": eq.FA, "PA": eq.PA, "FB": eq.FB, "PB": eq.PB,
        "pattern": pattern_label(regions), "B_state": "slipping" if slipping else "stuck",
        "max_penetration": penetration,
        "residual": eq.solution.residual, "iterations": log.iterations,
        "converged": eq.converged, "relaxations": log.solves, "retries": log.retries,
        "substeps": log.substeps, "method": eq.solution.method, "fallback": log.fallback,
        "max_strain": float(np.max(np.abs(seg / (eq.l / n) - 1.0))),
        "energy": eq.energy, "work_A": path.work_A, "wall_work": path.wall_work, "clamp_work": path.clamp_work,
        "asymmetry": float(np.max(np.abs(nodes.y - nodes.y[::-1])) / rod.h), "jump": log.jump,
        "stability": stability,
        "n_regions": len(regions), "regions": ";".join(r.encode() for r in regions),
    })
    for key, value in zip(SHAPE_KEYS, (nodes.x, nodes.y, nodes.xcon, nodes.normal, nodes.wall, nodes.slip,
                                       float(eq.q[n]), slipping)):
        path.shapes[key].append(value)


def _result(scene: Scene, path: _Path, compile_s: float, solve_s: float) -> Result:
    """The Result of a finished load path, with the solver statistics."""
    history = {k: np.array([r[k] for r in path.rows]) for k in path.rows[0]}
    stats = {"method": scene.solver.method, "mass": scene.solver.mass, "tol": scene.solver.tol,
             "load_steps": len(path.rows), "relaxations": path.relaxations, "iterations": path.iterations,
             "force_evaluations": path.evaluations,
             "iterations_per_step": path.iterations / len(path.rows),
             "unconverged_steps": int(np.sum(~history["converged"])),
             "retried_steps": int(np.sum(history["retries"] > 0)),
             "substepped_steps": int(np.sum(history["substeps"] > 1)),
             "substeps": int(np.sum(history["substeps"])),
             "fallback_steps": int(np.sum(history["fallback"])),
             "max_residual": float(np.max(history["residual"])),
             "max_strain": float(np.max(history["max_strain"])),
             "max_penetration": float(np.max(history["max_penetration"])),
             "jumps": [{"step": int(history["step"][k]), "dlA": float(history["dlA"][k]),
                        "FA_before": float(history["FA"][k - 1]), "FA_after": float(history["FA"][k])}
                       for k in np.flatnonzero(history["jump"])]}
    return Result(scene=scene, history=history, shapes={k: np.array(v) for k, v in path.shapes.items()},
                  transitions=transitions(history["step"], history["dlA"], history["FA"], list(history["pattern"])),
                  timings={"compile_s": compile_s, "solve_s": solve_s}, solver_stats=stats)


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
    schedule = _schedule(scene)
    n, L = rod.n, rod.L
    path = _Path(History(np.linspace(0.0, L, n + 1), np.zeros(n + 1), 0.0, L, 0.0), np.zeros(n + 1))
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(schedule), desc="load steps", unit="step", leave=False)
    t0 = time.perf_counter()
    try:
        for step, dlA in enumerate(schedule, start=1):
            if stop is not None and stop():
                raise KeyboardInterrupt
            log = _StepLog()
            eq, slipping, penetration, switched = _advance(scene, rod, rp, path, step, dlA, dlA, 0, log)
            path.relaxations += log.solves
            _record(path, eq, scene, rod, step, dlA, slipping, penetration, log, _stability(eq, scene, rod, switched))
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    return _result(scene, path, compile_s, time.perf_counter() - t0)
