"""Invariants under random valid scenes (issue 7): hypothesis over the documented parameter ranges.

Ranges drawn: h in [0.01, 0.1], alpha and beta in [10, 1e4] or inf, F1 in [1, 200] or inf, mu_B in [0, 1],
mu1 in [0, 0.3], feed in [0.5, 3.5] h^2, segments 101 or 151, 10-20 load steps each way, method FIRE (the
default) or kinetic damping, solver.allow_unconverged = false. Small scenes: each run takes 0.01-1 s.

Every run either returns a converged curve or raises RelaxationError naming the step; a returned curve
keeps every node within 1e-3 h of the walls, the rod inextensible (max_strain < 1e-5), closes its energy
balance (the work done at A over the closed load-unload path is >= 0 and the stored energy is back to 0
on the straight rod), and with frictionless walls, B never slipping and a feed below 2.9 h^2 (before
the off-centre jump at 3 h^2) loading and unloading coincide. The sign and coincidence checks are
waived (and counted as hypothesis events) for soft transverse clamps, alpha < 100, and for runs that
flag a jump: those are multistable and switch branches within a load step (see check_invariants).
"""
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import rodsim

INF = math.inf
SETTINGS = dict(deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
SOFT_ALPHA = 100.0    # EI/L^3: below, the clamp allows sway buckling below 4 pi^2 and multistable contact
NO_JUMP_FEED = 2.9    # h^2: below the point -> off-centre transition at 3.00 h^2 (docs/branches.md)

stiffness = st.one_of(st.just(INF), st.floats(10.0, 1e4))
preload = st.one_of(st.just(INF), st.floats(1.0, 200.0))


@st.composite
def scenes(draw, mu1=None, preload_=None, feed_max=3.5):
    h = draw(st.floats(0.01, 0.1))
    changes = {
        "channel.h": h,
        "rod.segments": draw(st.sampled_from([101, 151])),
        "clamp.alpha": draw(stiffness),
        "clamp.beta": draw(stiffness),
        "clamp.preload": draw(preload) if preload_ is None else preload_,
        "clamp.mu": draw(st.floats(0.0, 1.0)),
        "walls.mu": draw(st.one_of(st.just(0.0), st.floats(0.0, 0.3))) if mu1 is None else mu1,
        "loading.feed": draw(st.floats(0.5, feed_max, exclude_max=feed_max < 3.5)) * h * h,
        "loading.steps": draw(st.integers(10, 20)),
        "solver.method": draw(st.sampled_from(["fire", "kinetic"])),
        "solver.allow_unconverged": False,
    }
    return rodsim.Scene().with_(**changes)


def _run(scene):
    """The result, or None after checking that the RelaxationError names the failed step."""
    try:
        result = rodsim.simulate(scene)
    except rodsim.RelaxationError as exc:
        rows = 2 * scene.loading.steps * scene.loading.cycles
        assert exc.step is not None and 1 <= exc.step <= rows, exc
        assert f"load step {exc.step} " in str(exc) and exc.method == scene.solver.method, exc
        event(f"RelaxationError ({scene.solver.method})")
        return None
    event(f"converged ({scene.solver.method})")
    return result


def _coincidence(h):
    """max |F_A(loading) - F_A(unloading)| at equal Delta_lA, relative to the range of F_A."""
    n = len(h["FA"]) // 2
    up, down = h["FA"][:n - 1], h["FA"][n:-1][::-1]
    assert np.allclose(h["dlA"][:n - 1], h["dlA"][n:-1][::-1], rtol=1e-12, atol=0)
    spread = np.max(h["FA"]) - np.min(h["FA"])
    return np.max(np.abs(up - down)) / spread if spread > 0 else 0.0


def check_invariants(scene, result):
    h = result.history
    hw = scene.channel.h
    assert np.all(h["converged"])
    for col in ("FA", "PA", "FB", "PB", "dlB", "energy", "work_A", "wall_work", "clamp_work"):
        assert np.all(np.isfinite(h[col])), col
    # walls and inextensibility
    assert np.max(h["max_penetration"]) <= 1e-3 * hw, np.max(h["max_penetration"]) / hw
    assert np.max(h["max_strain"]) < 1e-5
    # energy: closed path from the straight rest state (0, 0) through every row; the last row is back
    # at Delta_lA = 0, so closing the path adds nothing (zero width).
    dlA, FA = np.r_[0.0, h["dlA"]], np.r_[0.0, h["FA"]]
    assert h["dlA"][-1] == 0.0
    work = np.trapezoid(FA, dlA)
    scale = max(np.max(np.abs(h["FA"])) * scene.loading.feed, 1e-300)
    assert abs(work - h["work_A"][-1]) <= 1e-9 * scale
    assert np.all(np.diff(h["wall_work"]) >= -1e-12 * scale) and np.all(np.diff(h["clamp_work"]) >= 0)
    # straight again at the end (l = L + 0 - dlB <= L): no stored energy
    assert abs(h["energy"][-1]) <= 1e-9 * scale
    # Where a step jumps between branches (flagged `jump`; multistable soft clamps such as alpha = beta
    # = 10 at coarse steps) F_A is discontinuous within the step and the trapezoid of F_A is no measure
    # of the work (at load steps fine enough that the run does not jump, it closes to round-off). Those
    # runs are exempt from the sign check (not from the others).
    # A soft transverse clamp (alpha < 100) buckles in sway at F_A ~ 17 (alpha = 10), touches a wall
    # below 1 h^2 and has several stable equilibria; at 10-20 steps the run may switch branches within a
    # step by less than the jump flag's h/4, so unflagged. Same exemption for those runs.
    soft = scene.clamp.alpha < SOFT_ALPHA
    if soft:
        event("soft clamp (alpha < 100): sign and coincidence checks skipped")
        return
    if np.any(h["jump"][:-1]):
        event("jump between branches: closed-cycle sign check skipped")
    else:
        assert work >= -1e-7 * scale, f"a closed cycle created energy: work at A {work:.3g} (scale {scale:.3g})"
    # frictionless walls, B stuck throughout, before the jump: no hysteresis
    if scene.walls.mu == 0.0 and np.all(h["B_state"] == "stuck") and scene.loading.feed < NO_JUMP_FEED * hw ** 2:
        rigid = math.isinf(scene.clamp.alpha) and math.isinf(scene.clamp.beta)
        jumps = np.any(h["jump"][1:-1])       # the last row (back to straight) always moves by ~h
        if rigid:
            assert not jumps, "rigid clamp, frictionless: no jump below 2.9 h^2"
        if jumps:
            # A soft clamp (e.g. alpha = 10) buckles in sway at F_A ~ 18, touches a wall below 1 h^2 and
            # has more than one stable equilibrium (stability > 0 on both): the run jumps between them
            # and the two halves of the cycle differ. Physics, flagged by `jump`: no coincidence claim.
            event("elastic clamp: jump between stable branches, coincidence not checked")
            return
        event("coincidence checked")
        assert _coincidence(h) < 5e-3


def check_drawn_scenes(strategy, examples, min_completed):
    """Run ``examples`` scenes drawn from ``strategy``; every run that completes must keep the invariants
    (check_invariants), every run that stops must name its load step (_run), and at least the share
    ``min_completed`` of the runs must complete, so that a solver that fails everywhere fails the test."""
    stopped = []
    completed = 0

    @settings(max_examples=examples, **SETTINGS)
    @given(strategy)
    def run_and_check(scene):
        nonlocal completed
        result = _run(scene)
        if result is None:
            stopped.append(scene)
            return
        check_invariants(scene, result)
        completed += 1

    run_and_check()
    runs = completed + len(stopped)
    assert runs >= examples, f"{runs} runs drawn, {examples} asked for"
    assert completed >= min_completed * runs, (
        f"{completed} of {runs} runs completed, fewer than {min_completed:.0%}; the first that stopped: "
        + "; ".join(f"h = {c.channel.h:.4g}, feed = {c.loading.feed / c.channel.h ** 2:.3g} h^2, "
                    f"{c.loading.steps} steps, mu1 = {c.walls.mu:.3g}, method {c.solver.method}" for c in stopped[:5]))


# The default method (FIRE) can stop on a few scenes of these ranges, at coarse load steps past the
# off-centre jump at 3 h^2 or with strong wall friction, where kinetic damping or finer load steps
# converge: up to 5% of the runs may stop (and must name the step).
@pytest.mark.parametrize("examples", [40, pytest.param(200, marks=pytest.mark.slow)])
def test_random_scene_converges_or_names_the_step_and_keeps_invariants(examples):
    check_drawn_scenes(scenes(), examples, min_completed=0.95)


@pytest.mark.parametrize("examples", [20, pytest.param(60, marks=pytest.mark.slow)])
def test_frictionless_loading_and_unloading_coincide(examples):
    """mu1 = 0, F1 = inf (B never slips), feed below 2.9 h^2: every run completes, and F_A at equal
    Delta_lA is within 0.5% of its range for any h and mesh (rigid clamp: always checked, never a
    jump; elastic clamp: whenever the run does not jump between branches, see check_invariants). Clamp friction alone opens a loop (model.md: F_A stays at F_Bmax while B
    protrudes): test_clamp_friction_alone_opens_a_loop."""
    check_drawn_scenes(scenes(mu1=0.0, preload_=INF, feed_max=NO_JUMP_FEED), examples, min_completed=1.0)


def test_clamp_friction_alone_opens_a_loop():
    """Frictionless walls, rigid clamp, F_Bmax = 2 mu_B F1 = 30 below the buckling load 4 pi^2: the rod
    slides out straight at F_A = F_Bmax and is pulled back at F_A = -F_Bmax: a loop whose work at A is
    the clamp friction work, 2 F_Bmax feed."""
    scene = rodsim.Scene().with_(**{"loading.feed": 2.0 * 0.05 ** 2, "loading.steps": 20, "clamp.preload": 15.0})
    h = rodsim.simulate(scene).history
    assert np.all(h["B_state"] == "slipping")
    feed = scene.loading.feed
    assert np.allclose(h["clamp_work"][-1], 2 * 30.0 * feed) and h["work_A"][-1] > 0
    # trapezoid at the two load reversals (F_A jumps by 2 F_Bmax in one step) loses 2 x 30 x feed/steps
    assert abs(h["work_A"][-1] - h["clamp_work"][-1]) <= 2 * 30.0 * feed / 20 * (1 + 1e-9)


# Scenes of the property test's ranges that are hard for the default method (FIRE); in each, kinetic
# damping converges at every step, so the equilibrium exists. Comparison below 2.9 h^2 only: past the
# jump at 3 h^2 the two methods may land on different (stable) off-centre branches.
FIRE_CASES = [
    # coarse load steps past the off-centre jump, at the default and at a small clearance
    pytest.param({"loading.feed": 3.36 * 0.05 ** 2, "loading.steps": 20}, id="default-scene-20-steps"),
    pytest.param({"channel.h": 0.02, "loading.feed": 3.36 * 0.02 ** 2, "loading.steps": 20}, id="h0.02-20-steps"),

]


@pytest.mark.parametrize("changes", FIRE_CASES)
def test_default_method_converges_where_kinetic_damping_does(changes):
    base = rodsim.Scene().with_(**{"rod.segments": 101, **changes})
    kinetic = rodsim.simulate(base.with_(**{"solver.method": "kinetic"})).history
    fire = rodsim.simulate(base).history
    before = kinetic["dlA"] < NO_JUMP_FEED * base.channel.h ** 2
    assert np.allclose(fire["FA"][before], kinetic["FA"][before], rtol=1e-4, atol=1e-6)


def test_fire_converges_with_a_soft_clamp():
    """A soft clamp at a small clearance, where a first FIRE attempt can diverge on unloading and the
    retry with a smaller pseudo-time step (rodsim.equilibrium.RETRIES) converges. The soft clamp is
    multistable, so FIRE and kinetic damping may end on different stable branches (docs/validation.md,
    tested ranges): only convergence is checked."""
    scene = rodsim.Scene().with_(**{"rod.segments": 101, "channel.h": 0.01, "clamp.alpha": 10.0,
                                    "loading.feed": 1e-4, "loading.steps": 10})
    r = rodsim.simulate(scene)
    assert r.solver_stats["unconverged_steps"] == 0
    assert r.solver_stats["max_penetration"] < 1e-3 * 0.01
