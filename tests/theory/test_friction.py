"""Wall friction in point contact (rodsim.theory.elastica._friction): rigid clamp, B stuck.

Kinematics: the material at the contact slips with velocity d e2 (e2 = excess length of the span
between the contact and B); rolling freezes e2, rolling+sliding has f = sign(d e2) mu N.
"""
import numpy as np
import pytest

from rodsim.theory import elastica_curve
from rodsim.theory import elastica as el

H = 0.05


def _cycle(mu, h=H, steps=28):
    d = np.linspace(0.0, 2.8 * h * h, steps + 1)
    return elastica_curve(h, d, mu1=mu, unload=True)


@pytest.fixture(scope="module")
def cyc():
    return _cycle(0.2)


def test_every_state_admissible(cyc):
    """Residual, no penetration, N >= 0, |f| <= mu N; F_A - F_B = f (H jumps by f at the contact)."""
    c = cyc.pattern != "none"
    assert c.any()
    N, f = cyc.contact_N[c, 0], cyc.friction[c]
    assert np.all(cyc.residual[c] < 1e-9)
    assert np.all(cyc.penetration[c] < 1e-9)
    assert np.all(N >= 0)
    assert np.all(np.abs(f) <= 0.2 * N + 1e-8)
    np.testing.assert_allclose(cyc.FA[c] - cyc.FB[c], f, atol=1e-8)


def test_slip_directions_and_events(cyc):
    """Loading: slides from first contact (stick would need |f|/N ~ 2.2 at h = 0.05) with f = +mu N
    (material slips toward B); the turn-around sticks; unloading slides back with f = -mu N."""
    ev = [t["event"] for t in cyc.transitions]
    assert ev == ["first_contact", "slip_to_stick", "stick_to_slip", "contact_loss"]
    assert cyc.transition("first_contact")["to"] == "rolling_sliding_point"
    n = (cyc.dlA.size + 1) // 2
    load, unload = np.arange(n), np.arange(n, cyc.dlA.size)
    for idx, sign in ((load, 1.0), (unload, -1.0)):
        sl = idx[cyc.pattern[idx] == "rolling_sliding_point"]
        assert sl.size >= 3
        np.testing.assert_allclose(cyc.friction[sl], sign * 0.2 * cyc.contact_N[sl, 0], rtol=1e-9)
    # loading: the contact moves toward A; unloading (mirror state): toward B of mid-span
    assert np.all(cyc.contact_x[load][cyc.pattern[load] != "none", 0] < 0.5)
    t = cyc.transition("stick_to_slip")
    assert 2.70 * H**2 < t["dlA"] < 2.8 * H**2


def test_sliding_unloading_mirrors_loading(cyc):
    """Rigid clamps: the slide state with f = -mu N is the mirror of the one with +mu N, so on
    unloading F_A equals the loading F_B at the same Delta_lA (while both slide)."""
    n = (cyc.dlA.size + 1) // 2
    for j in range(n, cyc.dlA.size):
        i = int(np.argmin(np.abs(cyc.dlA[:n] - cyc.dlA[j])))
        if cyc.pattern[j] == cyc.pattern[i] == "rolling_sliding_point":
            assert cyc.FA[j] == pytest.approx(cyc.FB[i], rel=1e-8)


def test_event_located_not_stepped(cyc):
    """The stick -> slip point does not depend on the load step (located by root finding)."""
    a = cyc.transition("stick_to_slip")["dlA"]
    b = el.elastica_curve(H, np.r_[np.linspace(0, 2.5 * H**2, 6), np.linspace(2.6, 2.8, 5) * H**2],
                          mu1=0.2, unload=True).transition("stick_to_slip")["dlA"]
    assert a == pytest.approx(b, rel=1e-9)


def test_hysteresis_loop_positive_and_small_mu_limit(cyc):
    """The loop area (friction work) is positive; mu -> 0 recovers the frictionless curve."""
    assert np.trapezoid(cyc.FA, cyc.dlA) > 0
    d = np.linspace(0, 2.8 * H**2, 15)
    a = elastica_curve(H, d, mu1=1e-7)
    b = elastica_curve(H, d)
    m = b.pattern != "none"
    np.testing.assert_allclose(a.FA[m], b.FA[m], rtol=1e-5)


def test_large_mu_sticks_reversibly():
    """mu above the stick ratio |f|/N of the onset: rolling only, loading and unloading coincide."""
    c = _cycle(3.0, steps=14)
    assert set(c.pattern) == {"none", "rolling_point"}
    n = (c.dlA.size + 1) // 2
    np.testing.assert_allclose(c.FA[n:], c.FA[:n - 1][::-1], rtol=1e-7)


def test_clamp_capacity_above_the_forces_reached_never_slips():
    """A finite F_Bmax above every F_B of the cycle gives the B-stuck curve (slipping B: see
    test_friction_clamp.py)."""
    c = _cycle(0.2, steps=14)
    big = elastica_curve(H, np.linspace(0.0, 2.8 * H * H, 15), mu1=0.2, FBmax=1.01 * np.nanmax(c.FB),
                         unload=True)
    assert np.all(big.B_state == "stuck") and np.all(big.dlB == 0)
    np.testing.assert_allclose(big.FA, c.FA, rtol=1e-9)
