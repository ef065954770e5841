"""Long loading (issue 7): ten load-unload cycles in a row (loading.cycles = 10).

Frictionless, below the jump (2.8 h^2): the tenth cycle repeats the first within 0.1% in F_A.
With wall friction (mu1 = 0.2): the loop settles. Measured: the loop area is the same in every cycle to
the last bit (drift 0): each cycle ends at Delta_lA = 0 with the rod straight (l = L - Delta_lB <= L) and
out of contact, where the wall friction forces are zero, so no friction history survives into the next
cycle - the loop settles in its first cycle. The loop area (trapezoid of F_A over Delta_lA) is below the
friction work by a first-order quadrature error at the load reversals (F_A drops by twice the friction
within one step): the friction work exceeds it by 36% of it at 20 steps (printed), 6.7% at 40 and
1.8% at 80 (one-off runs)."""
import numpy as np

import rodsim

H = 0.05
CYCLES = 10


def _cycles(mu1, steps):
    scene = rodsim.Scene().with_(**{"channel.h": H, "walls.mu": mu1, "loading.feed": 2.8 * H ** 2,
                                    "loading.steps": steps, "loading.cycles": CYCLES, "rod.segments": 101})
    h = rodsim.simulate(scene).history
    rows = 2 * steps
    assert len(h["FA"]) == CYCLES * rows and np.all(h["converged"])
    split = {k: h[k].reshape(CYCLES, rows) for k in ("dlA", "FA", "wall_work", "work_A")}
    assert np.all(split["dlA"] == split["dlA"][0])
    return split


def test_frictionless_tenth_cycle_repeats_the_first():
    c = _cycles(0.0, 20)
    FA = c["FA"]
    assert np.max(np.abs(FA[-1] - FA[0])) <= 1e-3 * np.max(np.abs(FA[0]))
    assert np.max(np.abs(np.diff(c["work_A"][:, -1]))) <= 1e-9 * np.max(FA) * 2.8 * H ** 2


def test_friction_loop_settles():
    c = _cycles(0.2, 20)
    areas = np.array([np.trapezoid(np.r_[0.0, c["FA"][k]], np.r_[0.0, c["dlA"][k]]) for k in range(CYCLES)])
    friction = np.diff(np.r_[0.0, c["wall_work"][:, -1]])
    drift = np.diff(areas)
    print("\nloop area per cycle:", " ".join(f"{a:.6e}" for a in areas))
    print("drift per cycle:    ", " ".join(f"{d:+.2e}" for d in drift))
    print("friction work/cycle:", " ".join(f"{w:.6e}" for w in friction))
    assert np.all(areas > 0)
    assert abs(areas[9] - areas[8]) < 0.01 * areas[9]
    assert np.max(np.abs(drift)) < 0.01 * areas[0]
    # the tenth loop is the first: no history survives the straight, contact-free state at Delta_lA = 0
    assert np.max(np.abs(c["FA"][-1] - c["FA"][0])) <= 1e-3 * np.max(np.abs(c["FA"][0]))
    # loop area <= friction work; first-order quadrature gap at 20 steps (the work 36% above the area)
    assert np.all(areas <= friction * (1 + 1e-9)) and np.all(areas > 0.6 * friction)
