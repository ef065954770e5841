"""A load step whose solve fails is split into sub-steps (rodsim.solver._advance), with the friction
history carried through them as between load steps; only a failed smallest sub-step raises.

The sweep of issue 14 (item 6): rod.segments = 100, 30 load steps to feed 0.02 and back, h in
0.02..0.05, walls.mu in 0, 0.1, 0.2, the default scenario's stability indicator. Each point must
complete, and its rows agree with the same point at 4x the load steps within the F_A accuracy the
error model of rodsim.accuracy (docs/performance.md, accuracy on request) gives for its mesh and
tolerance: both runs share that mesh, so their difference is the load-path discretization alone, and
it must not exceed the error the mesh is said to carry. Rows that either run flags as a jump are
left out: F_A there depends on where inside the step the path left its branch, which no load-step
size resolves. With wall friction at h <= 0.04 the coarse path is known to take another stable
branch than 4x the steps (PATH_DEPENDENT): those points must complete, and their comparison is an
expected failure.
"""
import numpy as np
import pytest

import rodsim
from rodsim.accuracy import predicted_error

from tests.helpers import SCENARIOS

GRID_H = (0.02, 0.03, 0.04, 0.05)
GRID_MU = (0.0, 0.1, 0.2)


def _grid_scene(h, mu, steps):
    return rodsim.load_scenario(SCENARIOS / "default.toml", [f"channel.h={h}", f"walls.mu={mu}",
                                                              f"loading.steps={steps}", "loading.feed=0.02"])


class PathDifference(AssertionError):
    """The coarse path's F_A leaves the fine path's by more than the mesh's accuracy."""


def _compare_with_4x(h, mu):
    coarse = rodsim.simulate(_grid_scene(h, mu, 30))
    fine = rodsim.simulate(_grid_scene(h, mu, 120))
    c, f = coarse.history, fine.history
    rows = np.arange(3, len(f["FA"]), 4)
    np.testing.assert_allclose(c["dlA"], f["dlA"][rows], rtol=1e-12, atol=1e-15)
    assert np.all(c["converged"]) and np.all(f["converged"])
    fine_jump = f["jump"].reshape(-1, 4).any(axis=1)     # a jump anywhere inside the coarse step
    keep = ~(c["jump"] | fine_jump) & (f["FA"][rows] != 0.0)
    rel = np.abs(c["FA"][keep] - f["FA"][rows][keep]) / np.abs(f["FA"][rows][keep])
    tol = predicted_error(fine.scene)
    if np.max(rel) > tol:
        raise PathDifference(f"h = {h}, mu1 = {mu}: F_A differs by {np.max(rel):.3g} from 4x the steps (> {tol:.3g})")
    return coarse


def test_a_coarse_friction_step_is_sub_stepped_and_agrees_with_4x_the_steps():
    """h = 0.05, mu1 = 0.1: FIRE's single solve fails at the snap onto the off-centre branch (load
    step 12); the step is split and the run completes."""
    coarse = _compare_with_4x(0.05, 0.1)
    assert coarse.solver_stats["substepped_steps"] >= 1
    assert np.max(coarse.history["substeps"]) > 1


#: Grid points where the coarse path with wall friction is known to leave the fine one: a 30-step
#: load step there either leaves the symmetric point contact for the off-centre one before finer
#: steps do (both states are stable at that feed), or, on unloading from two contacts on each wall,
#: releases the stronger of two mirror-image end contacts first. Each point completes (every load
#: step converges); the comparison with 4x the steps is expected to fail there, strictly, so that a
#: fix that makes it pass is noticed and the mark removed.
PATH_DEPENDENT = {(0.02, 0.1), (0.02, 0.2), (0.03, 0.1), (0.03, 0.2), (0.04, 0.1)}


def _grid_point(h, mu):
    if (h, mu) not in PATH_DEPENDENT:
        return pytest.param(h, mu)
    return pytest.param(h, mu, marks=pytest.mark.xfail(
        strict=True, raises=PathDifference,
        reason="with wall friction a 30-step path picks another stable branch than 4x the steps"))


@pytest.mark.slow
@pytest.mark.parametrize("h, mu", [_grid_point(h, mu) for h in GRID_H for mu in GRID_MU])
def test_coarse_step_sweep_completes_and_agrees_with_4x_the_steps(h, mu):
    _compare_with_4x(h, mu)


def test_sub_steps_carry_the_friction_history_as_load_steps_do(monkeypatch):
    """Every solve across more than 0.3 of a load step is made to fail: each load step then takes four
    quarter sub-steps, and its rows are those of the run with 4x the load steps (same solves, same
    friction history), to round-off in the sub-steps' feeds."""
    import rodsim.solver as solver
    scene = rodsim.load_scenario(SCENARIOS / "hysteresis.toml", ["loading.steps=6", "solver.stability=false"])
    step = scene.loading.feed / scene.loading.steps
    real = solver.solve_at

    def coarse_fails(q0, l, dlA, hist, rod, rp, q_plain=None):
        eq = real(q0, l, dlA, hist, rod, rp, q_plain=q_plain)
        if abs(dlA - hist.dlA) > 0.3 * step:
            return type(eq)(**{**eq.__dict__, "solution": type(eq.solution)(
                **{**eq.solution.__dict__, "status": rodsim.kernels.status.MAX_ITER})})
        return eq

    monkeypatch.setattr(solver, "solve_at", coarse_fails)
    split = rodsim.simulate(scene)
    monkeypatch.setattr(solver, "solve_at", real)
    fine = rodsim.simulate(scene.with_(**{"loading.steps": 4 * scene.loading.steps}))
    s, f = split.history, fine.history
    rows = np.arange(3, len(f["FA"]), 4)
    assert np.all(s["substeps"] == 4) and split.solver_stats["substepped_steps"] == len(s["FA"])
    for key in ("dlA", "FA", "PA", "FB", "dlB", "energy", "wall_work", "work_A"):
        np.testing.assert_allclose(s[key], f[key][rows], rtol=1e-9, atol=1e-12, err_msg=key)
    assert np.array_equal(s["pattern"], f["pattern"][rows])


def test_a_failed_smallest_sub_step_raises_naming_the_step():
    """solver.max_iter = 3: no sub-step converges; the error names the load step and the sub-step."""
    with pytest.raises(rodsim.RelaxationError, match=r"load step \d+ .*sub-step .*1/32 of the step"):
        rodsim.simulate(rodsim.load_scenario(SCENARIOS / "default.toml", ["solver.max_iter=3",
                                                                           "solver.stability=false"]))


def test_a_failing_method_falls_back_and_the_step_records_it(monkeypatch):
    """With every relaxation failing, FIRE's solves fall back to Newton (equilibrium.FALLBACKS): the run
    completes on Newton's equilibria, and every row says so (method, fallback, summary)."""
    import rodsim.equilibrium as equilibrium
    from rodsim.kernels.status import MAX_ITER, Outcome
    scene = rodsim.load_scenario(SCENARIOS / "default.toml", ["loading.steps=8", "loading.feed=0.005",
                                                               "solver.stability=false"])
    newton = rodsim.simulate(scene.with_(**{"solver.method": "newton"})).history
    monkeypatch.setattr(equilibrium, "relax", lambda *args: Outcome(MAX_ITER, 1, 1.0, 0.0, 0.0, 1))
    r = rodsim.simulate(scene)
    h = r.history
    moving = h["dlA"] > 0
    assert np.all(h["method"][moving] == "newton") and np.all(h["fallback"][moving])
    assert r.solver_stats["fallback_steps"] == np.sum(moving)
    np.testing.assert_allclose(h["FA"], newton["FA"], rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize("preload, buckles", [(30.0, True), (15.0, False)])
def test_a_load_step_past_the_buckling_load_with_b_slipping_ends_where_fine_steps_do(preload, buckles):
    """A rigid clamp with F_Bmax = 2 mu_B F1 = 60 EI/L^2, above the buckling load 4 pi^2: fed to
    4 h^2 in one load step from the straight rod, B slips at a buckled rod in contact with
    F_B = F_Bmax, the state fine steps reach (frictionless walls: the state does not depend on the
    path). The straight rod slipping at F_B = F_Bmax is an equilibrium too (any axial force is), but
    an unstable one above the buckling load: it is the answer only for F_Bmax = 30 EI/L^2, below it."""
    base = rodsim.load_scenario(SCENARIOS / "default.toml").with_(**{
        "clamp.preload": preload, "clamp.mu": 1.0, "solver.stability": False, "loading.unload": False,
        "loading.feed": 0.01})
    coarse = rodsim.simulate(base.with_(**{"loading.steps": 1})).history
    fine = rodsim.simulate(base.with_(**{"loading.steps": 20})).history
    assert coarse["B_state"][-1] == fine["B_state"][-1] == "slipping"
    assert coarse["FB"][-1] == pytest.approx(2 * preload, rel=1e-5)          # the slip search's tolerance
    assert (coarse["pattern"][-1] != "none") == buckles and coarse["pattern"][-1] == fine["pattern"][-1]
    # the slip length is where F_B(l) = F_Bmax: both runs solve that to the slip search's F_B tolerance
    # over the slope dF_B/dl of the contact branch (~ 1e4 EI/L^3), far below 1e-6 L
    assert coarse["dlB"][-1] == pytest.approx(fine["dlB"][-1], abs=1e-6)
