"""rodsim.metrics against known cases: frictionless loops close, a rigid clamp transmits 1:1 while B slips,
and wall friction work balances the work done at A."""
import math

import numpy as np
import pytest

import rodsim
from rodsim.metrics import COLUMNS, compute, flatten

from tests.helpers import FOUR_PI2, scene

H = 0.05


@pytest.fixture(scope="module")
def frictionless():
    """Rigid clamp that never slips, frictionless walls, fed to 2.8 h^2 (below the branch jump at 3 h^2)."""
    return rodsim.simulate(scene(**{"rod.segments": 101, "loading.feed": 2.8 * H * H, "loading.steps": 40}))


@pytest.fixture(scope="module")
def protrusion():
    """F_Bmax = 2 mu_B F1 = 100, frictionless walls: B slips once F_A reaches 100."""
    return rodsim.simulate(scene(**{"clamp.preload": 50.0, "clamp.mu": 1.0, "loading.feed": 0.01,
                                    "loading.steps": 80}))


def _friction_run(steps):
    return rodsim.simulate(scene(**{"rod.segments": 101, "walls.mu": 0.2, "loading.feed": 2.8 * H * H,
                                    "loading.steps": steps, "solver.max_iter": 40000}))


def test_frictionless_loop_area_is_zero(frictionless):
    m = compute(frictionless)
    peak = float(np.max(frictionless.history["energy"]))
    assert abs(m["loop_area"]) < 1e-6 * peak
    assert m["wall_work"] == 0.0 and m["clamp_work"] == 0.0
    assert abs(m["energy_imbalance"]) < 1e-6 * peak
    assert m["lost_motion"] is None and m["transmission"] is None and m["backlash"] is None
    # inextensible rod: F_A(0+) is the clamped-clamped buckling load 4 pi^2
    assert m["buckling_load"] == pytest.approx(FOUR_PI2, rel=2e-3)
    # first contact at pi^2 h^2 / 4 (one load step resolution), F_A there near 4 pi^2
    assert abs(m["first_contact_dlA"] - math.pi ** 2 * H * H / 4) <= 2.8 * H * H / 40 + 1e-12
    assert m["transitions"][0]["from"] == "none" and m["transitions"][0]["to"] == "rolling_point"
    assert m["max_thrust_dlA"] == pytest.approx(2.8 * H * H)


def test_transmission_is_one_while_B_slips(protrusion):
    m = compute(protrusion)
    # 1 up to the slip search's tolerance on F_B = F_Bmax (solver.B_FORCE_RTOL)
    assert m["transmission"] == pytest.approx(1.0, abs=1e-3)
    assert m["slip_FA"] == pytest.approx(100.0, rel=1e-4)        # F_A = F_Bmax (no wall friction)
    assert m["max_thrust"] == pytest.approx(100.0, rel=1e-4)
    assert m["slip_row_dlA"] - 0.01 / 80 - 1e-12 <= m["lost_motion"] <= m["slip_row_dlA"]
    # frozen shape: dlB = dlA - lost motion at the end of loading
    assert m["max_dlB"] == pytest.approx(m["max_dlA"] - m["lost_motion"], abs=1e-5)
    assert m["pattern_at_protrusion"] == "rolling_point"
    assert m["backlash"] is not None and 0.0 < m["backlash"] <= m["max_dlA"]
    # the loop is the clamp's friction work (the closing segment and the buckling step aside)
    assert m["clamp_work"] > 0 and m["wall_work"] == 0.0
    assert abs(m["energy_imbalance_rel"]) < 0.02


def test_history_dict_and_flatten(protrusion):
    a = compute(protrusion)
    b = compute(protrusion.history, protrusion.scene)
    assert flatten(a) == flatten(b)
    row = flatten(a)
    assert list(row) == COLUMNS
    assert all(v is None or isinstance(v, (int, float, str, bool)) for v in row.values())


@pytest.mark.parametrize("steps", [56, 84])
def test_energy_balance_with_wall_friction(steps):
    """Work at A = stored energy + wall friction work over a load-unload cycle with mu1 = 0.2. The
    per-step imbalances of loading and unloading cancel; what is left is the trapezoidal rule of work_A
    across the turn-around (the rolling step and the first sliding step after it), where F_A drops
    from the loading to the unloading branch. It depends on where the turn-around falls within a load
    step rather than falling steadily with the step count, so the bound is one on its size: a few per
    cent of the wall work at most."""
    m = compute(_friction_run(steps))
    assert m["wall_work"] > 0 and m["clamp_work"] == 0.0
    assert m["energy_change"] == pytest.approx(0.0, abs=1e-12)   # back to the straight rod
    assert m["loop_area"] == pytest.approx(m["work_A"], rel=1e-9)
    assert abs(m["energy_imbalance_rel"]) < 0.02
    assert m["loop_area"] > 0                                   # dissipated work is never negative


def test_the_energy_of_a_snap_is_reported_apart_from_the_imbalance():
    """A frictionless load-unload cycle with a snap between branches: the loop encloses the energy the
    snap releases (physics, ``snap_energy``), not an error of the energy balance. What is left once the
    flagged jump step is set apart is the trapezoidal rule's error over the other steps: a few per cent
    of work_A, where the snap alone is nearly all of it."""
    m = compute(rodsim.simulate(scene(**{"loading.steps": 200})))
    assert m["wall_work"] == m["clamp_work"] == 0.0 and m["snaps"] >= 1
    assert m["snap_energy"] > 0.9 * m["work_A"] > 0
    assert m["snap_energy"] + m["energy_imbalance"] == pytest.approx(m["work_A"] - m["energy_change"], rel=1e-12)
    assert abs(m["energy_imbalance_rel"]) < 0.05


def test_metrics_read_from_history_csv_equal_those_in_memory(protrusion, tmp_path):
    """compute() takes the history as written (bool columns as "true"/"false") as well as in memory."""
    from rodsim.render import load_run

    run = protrusion.write(tmp_path / "run", plot=False)
    history = load_run(run).history
    assert flatten(compute(history, protrusion.scene)) == flatten(compute(protrusion))
    history["converged"][3] = "false"                       # as history.csv writes an unconverged step
    assert compute(history)["converged"] is False
