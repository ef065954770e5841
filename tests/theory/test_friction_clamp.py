"""Wall friction with a slipping clamp B, and the energy balance with friction (rodsim.theory).

While B slips (F_B = F_Bmax) the material moves through the whole channel, so a sliding contact
(f = mu N) and the slipping clamp fix the state together: the shape is frozen and the material
at the contact slips one to one with Delta_lA, like Delta_lB. Energy: along any tracked path the
work at A (integral of F_A dDelta_lA) equals the change of stored energy plus the wall friction
work (integral of |f| dslip) plus the clamp's (F_Bmax |dDelta_lB|), up to the quadrature error
of the path's steps, which falls as the path is refined.
"""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rodsim.theory import elastica_curve, shooting

H = 0.05
MU = 0.2
FBMAX = 100.0


def _loop(lo, top, step, down_to=None):
    """dlA path (in h^2) from lo up to top and back down to down_to (default lo), in steps <= step."""
    up = np.linspace(lo, top, int(np.ceil((top - lo) / step)) + 1)
    dn = np.linspace(down_to if down_to is not None else lo, top, int(np.ceil((top - lo) / step)) + 1)
    return np.r_[up, dn[::-1][1:]] * H**2


@pytest.fixture(scope="module")
def slip_cycle():
    """Rigid clamp, F_Bmax = 100: B slips in point contact; unloaded until the rod is pulled back."""
    d = np.r_[0.0, 0.1, 0.2, 0.3, 2.3, np.arange(2.35, 3.0001, 0.05)]
    return elastica_curve(H, np.r_[d, d[::-1][1:]] * H**2, mu1=MU, FBmax=FBMAX)


def test_slipping_clamp_states_admissible(slip_cycle):
    c = slip_cycle
    con = c.pattern != "none"
    N, f = c.contact_N[con, 0], c.friction[con]
    assert np.all(c.residual[con] < 1e-9) and np.all(c.penetration[con] < 1e-9)
    assert np.all(N >= 0) and np.all(np.abs(f) <= MU * N + 1e-8)
    np.testing.assert_allclose(c.FA[con] - c.FB[con], f, atol=1e-8)  # H jumps by f at the contact
    slip = c.B_state == "slipping"
    assert np.all(c.FB[~slip] <= FBMAX * (1 + 1e-9))
    np.testing.assert_allclose(c.FB[slip & con], FBMAX, rtol=1e-8)
    pulled = slip & ~con
    assert pulled.sum() >= 3  # straight, pulled back in at the end of the cycle
    np.testing.assert_allclose(c.FA[pulled], -FBMAX)
    np.testing.assert_allclose(c.dlB[pulled], c.dlA[pulled])
    assert c.dlB[-1] == 0.0


def test_slipping_clamp_frozen_shape_and_slip_directions(slip_cycle):
    c = slip_cycle
    assert [t["event"] for t in c.transitions] == ["first_contact", "protrusion", "B_stick", "slip_to_stick",
                                                   "stick_to_slip", "contact_loss", "pull_in"]
    k = int(np.argmax(c.dlA))
    out = np.flatnonzero((c.B_state == "slipping") & (c.pattern != "none"))
    assert out.size >= 5 and np.all(out <= k)
    for field in (c.FA, c.energy, c.contact_x[:, 0], c.contact_N[:, 0]):
        np.testing.assert_allclose(field[out], field[out[0]], rtol=1e-8)
    np.testing.assert_allclose(c.friction[out], MU * c.contact_N[out, 0], rtol=1e-9)  # slides toward B
    d_out = np.diff(c.dlA[out])
    np.testing.assert_allclose(np.diff(c.dlB[out]), d_out, rtol=1e-8, atol=1e-14)
    np.testing.assert_allclose(np.diff(c.slip[out]), d_out, rtol=1e-8, atol=1e-14)
    t = c.transition("protrusion")
    assert t["FA"] == pytest.approx(FBMAX + MU * c.contact_N[out[0], 0], rel=1e-9)
    # unloading: B sticks at once, the contact rolls (slip frozen), then slides back toward A
    back = np.arange(k + 1, c.dlA.size)
    roll = back[c.pattern[back] == "rolling_point"]
    slide = back[c.pattern[back] == "rolling_sliding_point"]
    assert slide.size >= 2 and np.all(c.B_state[np.r_[roll, slide]] == "stuck")
    np.testing.assert_allclose(c.friction[slide], -MU * c.contact_N[slide, 0], rtol=1e-9)
    assert np.all(np.diff(c.slip[np.r_[k, slide]]) < 0)
    assert c.dlB[k] > 0.3 * H**2


def test_slip_onset_lies_on_the_stuck_curve_and_does_not_depend_on_the_step(slip_cycle):
    """Where B starts to slip, the B-stuck curve (F_Bmax = inf) carries exactly F_B = F_Bmax."""
    t = slip_cycle.transition("protrusion")
    stuck = elastica_curve(H, np.r_[0.0, 2.3 * H**2, np.linspace(2.4 * H**2, t["dlA"], 6)], mu1=MU)
    assert stuck.FB[-1] == pytest.approx(FBMAX, rel=1e-7)
    assert stuck.FA[-1] == pytest.approx(t["FA"], rel=1e-7)
    other = elastica_curve(H, np.r_[0.0, np.linspace(2.4, 2.9, 4)] * H**2, mu1=MU, FBmax=FBMAX)
    assert other.transition("protrusion")["dlA"] == pytest.approx(t["dlA"], rel=1e-9)


def test_elastic_clamp_slips_with_the_contact_sliding():
    c = elastica_curve(H, _loop(2.3, 2.8, 0.05), 1000.0, 10.0, mu1=MU, FBmax=60.0)
    out = np.flatnonzero((c.B_state == "slipping") & (c.pattern != "none"))
    assert out.size >= 2
    np.testing.assert_allclose(c.FB[out], 60.0, rtol=1e-8)
    np.testing.assert_allclose(c.friction[out], MU * c.contact_N[out, 0], rtol=1e-9)
    np.testing.assert_allclose(c.FA[out], c.FA[out[0]], rtol=1e-8)
    np.testing.assert_allclose(np.diff(c.dlB[out]), np.diff(c.dlA[out]), rtol=1e-8)
    con = c.pattern != "none"
    assert np.all(c.residual[con] < 1e-9) and np.all(c.penetration[con] < 1e-9)
    assert np.all(np.abs(c.friction[con]) <= MU * c.contact_N[con, 0] + 1e-8)


def test_closed_form_span_matches_numerical_integration():
    """The closed-form span (pendulum: libration, rotation, tension) against DOP853 at rtol 1e-13."""
    rng = np.random.default_rng(0)
    worst, kinds = 0.0, set()
    for _ in range(60):
        P, Q = rng.uniform(-50, 400), rng.uniform(-60, 60)
        u0 = [rng.uniform(0, 1), rng.uniform(-H, H), rng.uniform(-0.5, 0.5), rng.uniform(-25, 25), 0.0]
        length = rng.uniform(0.01, 1.0)
        cf = shooting.ClosedFormSpan(u0, P, Q)
        kinds.add(cf.k2 < 1)
        ref = solve_ivp(shooting._rhs, (0, length), u0, method="DOP853", rtol=1e-13, atol=1e-15,
                        args=(P, Q)).y[:, -1]
        worst = max(worst, np.max(np.abs(shooting.span(u0, P, Q, length) - ref) / (1 + np.abs(ref))))
    assert kinds == {True, False}
    assert worst < 1e-11


def _work_residual(c, FBmax):
    """Cumulative work at A minus (stored energy change + wall friction work + clamp work)."""
    W = np.r_[0.0, np.cumsum(0.5 * (c.FA[1:] + c.FA[:-1]) * np.diff(c.dlA))]
    af = np.abs(c.friction)
    D_wall = np.r_[0.0, np.cumsum(0.5 * (af[1:] + af[:-1]) * np.abs(np.diff(c.slip)))]
    D_clamp = np.r_[0.0, np.cumsum(np.abs(np.diff(c.dlB)))] * (FBmax if np.isfinite(FBmax) else 0.0)
    return W - (c.energy - c.energy[0]) - D_wall - D_clamp, D_wall[-1], D_clamp[-1]


@pytest.mark.parametrize("ab, FBmax, top", [((np.inf, np.inf), np.inf, 2.8), ((np.inf, np.inf), FBMAX, 3.0),
                                            pytest.param((1000.0, 10.0), 60.0, 2.8, marks=pytest.mark.slow)])
def test_work_at_A_is_stored_energy_plus_friction_dissipation(ab, FBmax, top):
    """From a free state (2 h^2) up to `top` and back: the residual of the work identity at every
    node falls with the step like a second-order quadrature (the events, located exactly, are
    inserted as nodes so that the integrands are smooth between nodes)."""
    lo = 2.0
    base = elastica_curve(H, _loop(lo, top, 0.0625), *ab, mu1=MU, FBmax=FBmax)
    ev = {t["event"]: t["dlA"] / H**2 for t in base.transitions}
    assert ("protrusion" in ev) == np.isfinite(FBmax) and "stick_to_slip" in ev and "contact_loss" in ev
    up = [ev[k] for k in ("first_contact", "protrusion") if k in ev]
    down = [ev[k] for k in ("stick_to_slip", "contact_loss")]
    res = []
    for n in (16, 32, 64):
        a = np.union1d(np.linspace(lo, top, n + 1), up)
        b = np.union1d(np.linspace(lo, top, n + 1), down)[::-1][1:]
        c = elastica_curve(H, np.r_[a, b] * H**2, *ab, mu1=MU, FBmax=FBmax)
        r, D_wall, D_clamp = _work_residual(c, FBmax)
        res.append(np.max(np.abs(r)))
    print(f"{ab} FBmax={FBmax}: max |residual| {[f'{v:.2e}' for v in res]}, wall {D_wall:.4e}, "
          f"clamp {D_clamp:.4e}")
    assert D_wall > 0 and D_wall > 20 * res[-1]  # the friction work is resolved, not noise
    assert res[1] < res[0] / 3 and res[2] < res[1] / 3
    assert res[-1] < 0.01 * (D_wall + D_clamp)
