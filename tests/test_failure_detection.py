"""Failure detection (issue 5, the stability map): each way an equilibrium solve can fail is reported,
as a RelaxationError naming the method and the load step or as a flagged step (``retries`` > 0,
``converged`` false, ``jump``), and never returned as a silently wrong curve.

"Silently wrong": a run that completes without any flag while some load step differs from a reference
run (FIRE at a quarter of its step and a tight tolerance; on frictionless snap-through paths also at
finer load steps, the quasi-static continuation) by more than 0.1% in F_A (the tolerance of
tests/test_core.py). The full map, with every method and many parameter values, is
benchmarks/stability_map.py (media/stability.png); these are its failure kinds on small scenes.

Every test runs every method of rodsim.kernels.params.METHODS, so a method added later is covered.
Contact is taken at the rod's fillet extrema (forces.walls): the contact point rolls continuously, so
no method and no coarse load step can end on a neighbouring equilibrium with the contact trapped at a
node.
"""
import numpy as np
import pytest

import rodsim
from rodsim.kernels.params import METHODS
from rodsim.metrics import compute as metrics
from rodsim.scene import DEFAULT_DT
from rodsim.theory.branches import asymmetric_curve

from tests.helpers import SCENARIOS, with_slow

H = 0.05
RTOL, ATOL = 1e-3, 1e-6
RELAXATIONS = ("fire", "kinetic", "viscous")   # dynamic relaxations: dt is their pseudo-time step


def frictionless(**changes):
    """N = 51, rigid clamp, frictionless, 2.8 h^2 in 7 load steps (first contact at the last one)."""
    n = 51
    scene = rodsim.Scene(channel=rodsim.Channel(H), rod=rodsim.Rod(n),
                         loading=rodsim.Loading(feed=2.8 * H * H, steps=7, unload=False),
                         contact=rodsim.Contact.for_segments(n))
    return scene.with_(**changes)


def friction(**changes):
    """mu1 = 0.2, N = 101, 2.9 h^2 in 56 load steps and back."""
    n = 101
    scene = rodsim.Scene(channel=rodsim.Channel(H), rod=rodsim.Rod(n), walls=rodsim.Walls(mu=0.2),
                         loading=rodsim.Loading(feed=2.9 * H * H, steps=56, unload=True),
                         contact=rodsim.Contact.for_segments(n))
    return scene.with_(**changes)


def off_centre(**changes):
    """The rod of scenarios/secondary_buckling.toml (N = 100, frictionless, rigid clamp), fed to 3.6 h^2
    in 18 steps and back, stability indicator on: the snap to one off-centre contact at 3 h^2 and back."""
    scene = rodsim.Scene(channel=rodsim.Channel(H), rod=rodsim.Rod(100),
                         loading=rodsim.Loading(feed=3.6 * H * H, steps=18, unload=True),
                         solver=rodsim.Solver(stability=True))
    return scene.with_(**changes)


def reference(scene, tol=1e-9, refine=1, residual_cap=None):
    """FIRE at a quarter of its default step (``refine`` x finer load steps, compared at the scene's):
    (F_A at the scene's load steps, the steps with a jump, the run). ``residual_cap``: a step may stop
    unconverged (at FIRE's iteration limit) with a residual below the cap, EI/L^2."""
    fine = scene.with_(**{"solver.method": "fire", "solver.dt": 0.25 * DEFAULT_DT["fire"], "solver.tol": tol,
                          "solver.damping": 0.0, "loading.steps": refine * scene.loading.steps,
                          "solver.allow_unconverged": residual_cap is not None})
    r = rodsim.simulate(fine)
    assert residual_cap is None or np.max(r.history["residual"]) < residual_cap
    rows = np.arange(refine - 1, len(r.history["FA"]), refine)
    jumps = {(j["step"] - 1) // refine + 1 for j in r.solver_stats["jumps"]}
    return r.history["FA"][rows], jumps, r


def solve(scene):
    """The result, or the RelaxationError after checking that it names the step and the method."""
    method = scene.solver.method
    try:
        return rodsim.simulate(scene)
    except rodsim.RelaxationError as exc:
        assert exc.method == method, str(exc)
        assert exc.step is not None and exc.step >= 1, str(exc)
        assert f"load step {exc.step} " in str(exc) and f"method '{method}'" in str(exc), str(exc)
        return exc


def unflagged_deviations(result, ref_FA, ref_jumps=()):
    """Stretches of consecutive load steps whose F_A differs from the reference, and whose first step
    carries no flag (retried, unconverged, or a jump the reference does not have)."""
    h = result.history
    flag = (h["retries"] > 0) | ~h["converged"] | (h["jump"] & ~np.isin(h["step"], list(ref_jumps)))
    off = np.abs(h["FA"] - ref_FA) > RTOL * np.abs(ref_FA) + ATOL
    silent = []
    for k in np.flatnonzero(off):
        if (k == 0 or not off[k - 1]) and not flag[k]:
            silent.append(f"step {h['step'][k]} (Delta_lA = {h['dlA'][k] / H ** 2:.3f} h^2): F_A {h['FA'][k]:.4f}, "
                          f"reference {ref_FA[k]:.4f}")
    return silent


def assert_not_silent(out, ref_FA, ref_jumps=(), *_, may_fail=False):
    """``out`` (a run, or the RelaxationError that solve returned) is not silently wrong: a curve whose
    every stretch of load steps off the reference starts at a flagged step. A RelaxationError is a
    report only where the test expects this method may stop on this scene (``may_fail``); anywhere else
    it fails the test, so a solver that never converges cannot pass."""
    if isinstance(out, rodsim.RelaxationError):
        assert may_fail, f"the run stopped, no curve to compare: {out}"
        return
    silent = unflagged_deviations(out, ref_FA, ref_jumps)
    assert not silent, f"silently wrong ({out.scene.solver.method}): " + "; ".join(silent)


@pytest.fixture(scope="module")
def frictionless_ref():
    return reference(frictionless())


# --- pseudo-time step far beyond the stable limit -------------------------------------------------
@pytest.mark.parametrize("method", with_slow(METHODS, "newton"))
def test_pseudo_time_step_far_beyond_the_stable_limit_is_reported(method, frictionless_ref):
    """64 x the default step: a relaxation retries the step with 4x and 16x smaller steps (flagged
    ``retries``) or stops with a RelaxationError; it never returns another curve."""
    out = solve(frictionless(**{"solver.method": method, "solver.dt": 64 * DEFAULT_DT.get(method, 1.0)}))
    if method in RELAXATIONS:
        assert isinstance(out, rodsim.RelaxationError) or out.solver_stats["retried_steps"] > 0
    assert_not_silent(out, *frictionless_ref, may_fail=method != "fire")


# --- penalty stiffness too high for the step --------------------------------------------------------
@pytest.mark.parametrize("method", METHODS)
def test_penalty_too_stiff_for_the_step_is_reported(method):
    """walls.stiffness = 1e11 (1e4 x the default): round-off in the penalty force (1e11 x 1e-16) can keep
    the residual above the tolerance once the rod touches the wall: then a RelaxationError at that step;
    a method that converges (FIRE and viscous damping do on this scene) must give the curve of the
    stiffest penalty that can converge (F_A changes by < 1e-5 from 1e9 on)."""
    out = solve(frictionless(**{"solver.method": method, "walls.stiffness": 1e11}))
    if isinstance(out, rodsim.RelaxationError):
        contact_steps = [k + 1 for k in range(7) if (k + 1) / 7 * 2.8 >= 2.45]   # first contact at 2.46 h^2
        assert out.step in contact_steps, str(out)
        return
    assert_not_silent(out, *reference(frictionless(**{"walls.stiffness": 1e9}), tol=1e-8))


# --- the result must not depend on the damping ------------------------------------------------------
@pytest.mark.parametrize("damping", [1e-3, 1.0, 100.0])
@pytest.mark.parametrize("method", METHODS)
def test_fixed_damping_changes_nothing_or_is_reported(method, damping, frictionless_ref):
    """solver.damping fixes the viscous coefficient (too small: too slow, too large: overdamped, both
    beyond max_iter); F_A must not depend on it where the run converges, and a method without a
    damping parameter must be unaffected."""
    out = solve(frictionless(**{"solver.method": method, "solver.damping": damping}))
    if method != "viscous" and method in RELAXATIONS:
        assert not isinstance(out, rodsim.RelaxationError), str(out)
        plain = rodsim.simulate(frictionless(**{"solver.method": method}))
        np.testing.assert_array_equal(out.history["FA"], plain.history["FA"])
    assert_not_silent(out, *frictionless_ref, may_fail=method == "viscous")


# --- too sharp a friction regularization ------------------------------------------------------------
@pytest.fixture(scope="module")
def friction_refs():
    # at 1e10 (1000 x the wall penalty) the reference itself ends the turn-around step at a residual just
    # above its tolerance 1e-8 (residual_cap 5e-8), a change of F_A far inside the 0.1% compared
    return {k: reference(friction(**{"walls.stick_stiffness": k}), tol=1e-8, residual_cap=5e-8) for k in (1e9, 1e10)}


@pytest.mark.parametrize("method", with_slow(METHODS, "newton"))
def test_stick_slip_chatter_is_reported(method, friction_refs):
    """mu1 = 0.2 with walls.stick_stiffness = 1e9: chatter between stick and slip at the turn-around is
    a RelaxationError naming the step, or steps retried (with the reference's curve); a run that
    completes unretried has the reference curve, a positive loop area and the reference's wall friction
    work."""
    out = solve(friction(**{"solver.method": method, "walls.stick_stiffness": 1e9}))
    assert_not_silent(out, *friction_refs[1e9], may_fail=method == "viscous")
    if not isinstance(out, rodsim.RelaxationError) and not np.any(out.history["retries"] > 0):
        ref, got = metrics(friction_refs[1e9][2]), metrics(out)
        assert got["loop_area"] > 0.0
        assert got["wall_work"] == pytest.approx(ref["wall_work"], rel=1e-2)


@pytest.mark.parametrize("method", with_slow(METHODS, "kinetic", "viscous"))
def test_sharp_friction_regularization_is_not_silent(method, friction_refs):
    """walls.stick_stiffness = 1e10 (sharper than the penalty by 1000)."""
    out = solve(friction(**{"solver.method": method, "walls.stick_stiffness": 1e10}))
    assert_not_silent(out, *friction_refs[1e10], may_fail=method == "viscous")
    if not isinstance(out, rodsim.RelaxationError) and not np.any(out.history["retries"] > 0):
        ref, got = metrics(friction_refs[1e10][2]), metrics(out)
        assert got["loop_area"] > 0.0
        assert got["wall_work"] == pytest.approx(ref["wall_work"], rel=1e-2)


# --- snap-through --------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def off_centre_ref():
    return reference(off_centre(), refine=2)


@pytest.mark.parametrize("method", METHODS)
def test_snap_through_is_flagged_as_a_jump(method):
    """Loading past 3 h^2 the rod snaps from the symmetric point contact to one off-centre contact
    (F_A 155 -> 121): the load step where it leaves the symmetric branch is a ``jump`` in the history
    and in solver_stats['jumps'], with F_A falling across it."""
    out = solve(off_centre(**{"solver.method": method}))
    if isinstance(out, rodsim.RelaxationError):
        return
    h = out.history
    loading = np.arange(len(h["dlA"])) < out.scene.loading.steps
    off = np.flatnonzero(loading & (h["asymmetry"] > 0.1))
    assert off.size, "the rod never left the symmetric branch"
    k = off[0]
    assert 2.9 <= h["dlA"][k] / H ** 2 <= 3.5
    assert h["jump"][k], (f"{method}: left the symmetric branch at step {h['step'][k]} (asymmetry "
                          f"{h['asymmetry'][k]:.2f} h, F_A {h['FA'][k - 1]:.1f} -> {h['FA'][k]:.1f}) without a jump flag")
    jump = next(j for j in out.solver_stats["jumps"] if j["step"] == h["step"][k])
    assert jump["FA_after"] < jump["FA_before"]


@pytest.mark.parametrize("method", METHODS)
def test_return_from_the_off_centre_branch_is_not_silent(method, off_centre_ref):
    """Unloading from the off-centre contact back to the symmetric branch: every load step is the
    quasi-static continuation (reference at 2x finer load steps) or flagged."""
    out = solve(off_centre(**{"solver.method": method}))
    assert_not_silent(out, *off_centre_ref)


def coarse_end_of_point_contact(**changes):
    return frictionless(**{"loading.feed": 3.4 * H * H, "loading.steps": 17, "solver.stability": True, **changes})


@pytest.fixture(scope="module")
def coarse_ref():
    return reference(coarse_end_of_point_contact(), refine=2)


@pytest.mark.parametrize("method", METHODS)
def test_end_of_point_contact_on_a_coarse_mesh_is_not_silent(method, coarse_ref):
    """N = 51, fed to 3.4 h^2 in 17 steps (0.2 h^2 each), stability on: the symmetric point contact
    becomes unstable near 2.9 h^2 and the stability indicator kicks the rod off it (a flagged jump), in
    the reference as in every method; no stable symmetric line contact appears beside it for a method
    to land on unflagged."""
    assert_not_silent(solve(coarse_end_of_point_contact(**{"solver.method": method})), *coarse_ref)


def test_reference_is_the_continuation(off_centre_ref):
    """The off-centre reference is not one method's opinion: kinetic damping at a quarter step and 4x
    finer load steps (0.05 h^2) gives the same curve; and on unloading from one off-centre contact it is
    the elastica's off-centre branch (rodsim.theory.branches), to 0.2% at N = 100."""
    fire_FA = off_centre_ref[0]
    kin = rodsim.simulate(off_centre(**{"solver.method": "kinetic", "solver.dt": 0.25 * DEFAULT_DT["kinetic"],
                                        "solver.tol": 1e-9, "loading.steps": 72}))
    kin_FA = kin.history["FA"][3::4]
    assert np.all(np.abs(kin_FA - fire_FA) <= RTOL * np.abs(fire_FA) + ATOL)
    run = off_centre_ref[2].history
    rows = [i for i in range(len(run["FA"])) if i >= len(run["FA"]) // 2 and run["dlA"][i] >= 3.05 * H * H]
    side = 1 if float(run["regions"][rows[0]].split(":")[1]) > 0.5 else -1
    theory = asymmetric_curve(H, run["dlA"][rows], side=side)
    assert np.all(np.abs(run["FA"][rows] / theory.FA - 1.0) < 2e-3), (run["FA"][rows], theory.FA)


def test_newton_leaves_the_near_neutral_saddle_on_unloading():
    """scenarios/secondary_buckling.toml at 60 load steps each way, Newton: unloading from the
    two-contact state near 10.2 h^2 Newton, a local corrector, converges to the contact-free S shape,
    a saddle whose stability indicator is only -3e-5. With the neutral band of the indicator at 1e-4 the
    branch switch never fired and the run returned the S shape's F_A unflagged (the stability map's two
    silent cells); with the band at 1e-5, far above the indicator's error (it agrees with a
    finite-difference one to 2e-8), the step is a flagged jump onto FIRE's curve."""
    scene = rodsim.load_scenario(SCENARIOS / "secondary_buckling.toml").with_(**{"solver.stability": True})
    ref = reference(scene, tol=1e-7)
    assert_not_silent(solve(scene.with_(**{"solver.method": "newton"})), *ref)
