"""The simulator core against the facts of docs/model.md (issue 2, 'Done when')."""
import math

import numpy as np
import pytest

import rodsim

from tests.helpers import FOUR_PI2, scene


def _loading(result):
    d = np.diff(np.r_[0.0, result.history["dlA"]])
    return d > 0


def test_free_buckling_and_first_contact(default_result):
    """h = 0.05, frictionless, rigid clamp stuck. Before contact P_A is within 1% of 4 pi^2; the thrust
    F_A = P_A - kappa_A^2/2 starts at 4 pi^2 and falls as the buckle grows: the post-buckled clamped
    elastica of length l = L + Delta_lA between fixed ends has H = 4 pi^2 (1 - 1.5 Delta_lA/L) and
    kappa_A^2/2 = 2 (4 pi^2) Delta_lA/L to first order, so F_A = 4 pi^2 (1 - 3.5 Delta_lA/L): 2.2% low by
    first contact. First contact near Delta_lA = pi^2 h^2 / 4, then a rolling point contact."""
    h = default_result.history
    free = (h["pattern"] == "none") & (h["dlA"] > 0)
    assert free.sum() > 20
    assert np.all(np.abs(h["PA"][free] / FOUR_PI2 - 1.0) < 0.01)
    expected = FOUR_PI2 * (1.0 - 3.5 * h["dlA"][free])
    assert np.all(np.abs(h["FA"][free] / expected - 1.0) < 1e-3)
    early = free & (h["dlA"] < 0.0028)
    assert np.all(np.abs(h["FA"][early] / FOUR_PI2 - 1.0) < 0.01)
    first = default_result.transitions[0]
    assert (first["from"], first["to"]) == ("none", "rolling_point")
    dlA_contact = math.pi ** 2 * 0.05 ** 2 / 4
    assert abs(first["dlA"] - dlA_contact) < 0.05 * dlA_contact
    assert set(h["B_state"]) == {"stuck"}


def test_inextensible_and_within_the_walls(default_result):
    st = default_result.solver_stats
    assert st["max_strain"] < 1e-5
    assert st["max_penetration"] < 1e-3 * 0.05
    assert st["unconverged_steps"] == 0


def test_frictionless_force_balance(default_result):
    """Frictionless walls: the energetic forces at A and B are equal (the elastica Hamiltonian), and
    F_A = P_A - kappa_A^2/2 (the sleeve's configurational force) to discretization accuracy."""
    h = default_result.history
    assert np.allclose(h["FA"], h["FB"], rtol=1e-9, atol=1e-9)
    sh = default_result.shapes
    ds = np.hypot(np.diff(sh["x"][:, :2], axis=1), np.diff(sh["y"][:, :2], axis=1))[:, 0]
    theta0 = np.arcsin(np.diff(sh["y"][:, :2], axis=1)[:, 0] / ds)
    kappa_A = 2.0 * theta0 / ds
    buckled = h["dlA"] > 1e-3
    assert np.allclose(h["FA"][buckled], (h["PA"] - kappa_A ** 2 / 2)[buckled], rtol=2e-3)
    assert np.all(h["PA"][buckled] > h["FA"][buckled])


def test_frictionless_load_unload_coincide():
    """No hysteresis without friction along a unique path (here: up to the end of point contact)."""
    r = rodsim.simulate(scene(**{"loading.feed": 2.8 * 0.05 ** 2, "loading.steps": 70}))
    h = r.history
    n = len(h["dlA"]) // 2
    up, down = h["FA"][:n - 1], h["FA"][n:-1][::-1]
    assert np.allclose(h["dlA"][:n - 1], h["dlA"][n:-1][::-1])
    assert np.max(np.abs(up - down)) < 0.005 * (np.max(h["FA"]) - np.min(h["FA"]))


def test_protrusion_at_FBmax():
    """Rigid clamp, frictionless, F_Bmax = 100: F_A plateaus at F_Bmax once B slips, with
    d(Delta_lB)/d(Delta_lA) = 1 (frozen shape)."""
    r = rodsim.simulate(scene(**{"clamp.preload": 50.0, "clamp.mu": 1.0, "loading.feed": 0.01, "loading.steps": 80}))
    h = r.history
    slip = (h["B_state"] == "slipping") & _loading(r)
    assert slip.sum() > 10
    assert np.all(np.abs(h["FA"][slip] / 100.0 - 1.0) < 0.01)
    k = np.flatnonzero(slip)
    rate = np.diff(h["dlB"][k]) / np.diff(h["dlA"][k])
    assert np.all(np.abs(rate - 1.0) < 0.02)
    # before slipping the clamp holds: Delta_lB = 0 exactly
    assert np.all(h["dlB"][: k[0]] == 0.0)


def test_wall_friction_opens_a_loop():
    """mu1 = 0.2: the load-unload cycle has positive area, F_A > F_B while loading in contact, and the
    dissipated work is never negative."""
    r = rodsim.simulate(scene(**{"walls.mu": 0.2, "rod.segments": 101, "loading.feed": 2.8 * 0.05 ** 2,
                                 "loading.steps": 70}))
    h = r.history
    area = np.trapezoid(np.r_[0.0, h["FA"]], np.r_[0.0, h["dlA"]])  # closed path: the work done at A
    assert area > 0.0
    assert h["work_A"][-1] == pytest.approx(area, rel=1e-9)
    contact = (h["pattern"] != "none") & _loading(r)
    assert contact.sum() > 5
    assert np.all(h["FA"][contact] > h["FB"][contact])
    assert np.all(np.diff(h["wall_work"]) >= 0.0) and h["wall_work"][-1] > 0.0


@pytest.mark.parametrize("change", [{"solver.method": "kinetic"}, {"solver.method": "viscous"},
                                    {"solver.dt": 0.5}, {"solver.mass": "diagonal", "solver.dt": 1.0}])
def test_result_does_not_depend_on_the_relaxation(change):
    """Method, pseudo-time step and fictitious mass change F_A by less than 0.1% everywhere, on a path
    without bifurcation: frictionless, mirror-symmetric, through point contact to 2.9 h^2 (the symmetric
    path bifurcates at about 3 h^2, where the stability margin vanishes; see docs/branches.md)."""
    base = {"solver.symmetry": "mirror", "loading.feed": 2.9 * 0.05 ** 2, "loading.steps": 40, "solver.tol": 1e-8}
    ref = rodsim.simulate(scene(**base)).history["FA"]
    other = rodsim.simulate(scene(**base, **change)).history["FA"]
    assert np.all(np.abs(other - ref) <= 1e-3 * np.abs(ref) + 1e-12)


def test_result_does_not_depend_on_the_relaxation_with_friction():
    base = {"walls.mu": 0.2, "rod.segments": 101, "loading.feed": 2.6 * 0.05 ** 2, "loading.steps": 40,
            "solver.tol": 1e-8}
    ref = rodsim.simulate(scene(**base)).history["FA"]
    for change in ({"solver.dt": 0.5}, {"solver.method": "kinetic"}):
        other = rodsim.simulate(scene(**base, **change)).history["FA"]
        assert np.all(np.abs(other - ref) <= 1e-3 * np.abs(ref) + 1e-12)


def test_kinetic_damping_converges_on_a_friction_cycle():
    """mu1 = 0.2, 28 load steps to 2.8 h^2 and back (the friction cycle of
    benchmarks/speed_accuracy.py): no step retried, FIRE's curve, no crawl. The mass changes with the
    stuck contacts' stick springs, so kinetic damping takes both kinetic energies it compares in the
    current iteration's mass (kernels.relax._kinetic_step); compared across masses, a change of the
    mass would pass for a peak and restart the rod from rest, and the run would crawl to the iteration
    limit. (Adaptive viscous damping converges here too: docs/performance.md, speed against
    accuracy.)"""
    method = "kinetic"
    base = {"walls.mu": 0.2, "loading.feed": 2.8 * 0.05 ** 2, "loading.steps": 28}
    fire = rodsim.simulate(scene(**base)).history
    r = rodsim.simulate(scene(**base, **{"solver.method": method}))
    assert r.solver_stats["retried_steps"] == 0 and r.solver_stats["unconverged_steps"] == 0
    np.testing.assert_allclose(r.history["FA"], fire["FA"], rtol=1e-5, atol=1e-9)
    assert r.solver_stats["iterations_per_step"] < 500


def test_a_failing_relaxation_raises_with_step_and_method():
    with pytest.raises(rodsim.RelaxationError, match=r"load step \d+ .*method 'fire'") as info:
        rodsim.simulate(scene(**{"solver.max_iter": 3}))
    assert info.value.step >= 1 and info.value.method == "fire"


def test_unconverged_steps_can_be_allowed_and_are_flagged():
    """One iteration per solve: even the smallest sub-steps and the Newton fallback stop unconverged
    on some steps, which are then kept and flagged."""
    r = rodsim.simulate(scene(**{"solver.max_iter": 1, "solver.allow_unconverged": True,
                                 "loading.steps": 10, "loading.feed": 0.008}))
    assert r.solver_stats["unconverged_steps"] > 0
    assert not np.all(r.history["converged"])
