import numpy as np
import pytest
from scipy.optimize import brentq

from rodsim.theory import buckling_load, characteristic, linear_curve

PI = np.pi


def test_clamped_column_buckles_at_4pi2():
    assert buckling_load() == pytest.approx(4 * PI**2, rel=1e-12)


def test_characteristic_limits():
    k_cp = brentq(lambda k: np.tan(k) - k, 4.0, 4.6)  # clamped-pinned: tan k = k
    assert buckling_load(np.inf, 0.0) == pytest.approx(k_cp**2, rel=1e-10)
    assert buckling_load(np.inf, 0.0) == pytest.approx(20.19, abs=5e-3)
    assert buckling_load(0.0, np.inf) == pytest.approx(PI**2, rel=1e-10)  # clamped-guided
    assert buckling_load(0.0, 0.0) == pytest.approx(PI**2 / 4, rel=1e-10)  # clamped-free
    assert buckling_load(1e9, 1e9) == pytest.approx(4 * PI**2, rel=1e-6)


def test_characteristic_equals_direct_determinant():
    """The closed-form determinant against a numeric 4x4 determinant of the boundary conditions."""
    alpha, beta = 300.0, 7.0

    def det(k):
        c, s = np.cos(k), np.sin(k)
        rows = [[1, 0, 1, 0], [0, 1, 0, k],
                [0, beta, -k**2 * c - beta * k * s, -k**2 * s + beta * k * c],
                [-alpha, -alpha, -alpha * c, -k**3 - alpha * s]]  # y''' + k^2 y' - alpha y
        return np.linalg.det(np.array(rows, float))
    k = np.sqrt(buckling_load(alpha, beta))
    assert abs(det(k)) < 1e-8 * abs(det(0.9 * k))
    assert characteristic(k, alpha, beta) == pytest.approx(0.0, abs=1e-12)


def test_buckling_load_monotone_in_stiffness():
    F = [buckling_load(a, 10.0) for a in (1, 10, 100, 1e4)]
    assert np.all(np.diff(F) > 0)
    F = [buckling_load(100.0, b) for b in (0.1, 1, 10, 1e4)]
    assert np.all(np.diff(F) > 0)


@pytest.mark.parametrize("h", [0.01, 0.05, 0.1])
def test_rigid_transitions_scale_with_h2(h):
    c = linear_curve(h, [0.0])
    t = {tr["event"]: tr for tr in c.transitions}
    assert t["first_contact"]["dlA"] == pytest.approx(PI**2 * h**2 / 4)
    assert t["first_contact"]["FA"] == pytest.approx(4 * PI**2)
    assert t["point_to_line"]["dlA"] == pytest.approx(3 * h**2)
    assert t["point_to_line"]["FA"] == pytest.approx(16 * PI**2)
    assert t["secondary_buckling"]["dlA"] == pytest.approx(4.5 * h**2)
    assert t["secondary_buckling"]["FA"] == pytest.approx(36 * PI**2)


@pytest.mark.parametrize("ab", [(np.inf, np.inf), pytest.param((500.0, 20.0), marks=pytest.mark.slow)])
def test_energy_identity_F_is_dU_ddlA(ab):
    """dU/d(dlA) = F at points in each pattern (central differences, U includes clamp springs)."""
    h = 0.05
    d = np.array([1.0, 2.6, 2.8, 3.5, 4.2]) * h**2
    eps = 1e-6 * h**2
    up, dn, mid = (linear_curve(h, d + s, *ab) for s in (eps, -eps, 0.0))
    ok = np.isfinite(up.energy) & np.isfinite(dn.energy)
    assert ok.sum() >= 3
    dU = (up.energy - dn.energy) / (2 * eps)
    assert np.allclose(dU[ok], mid.FA[ok], rtol=1e-5)


def test_rigid_curve_monotone():
    h = 0.05
    c = linear_curve(h, np.linspace(0.1, 4.4, 60) * h**2)
    assert np.all(np.diff(c.FA) >= -1e-9)


@pytest.mark.slow
def test_elastic_clamp_first_contact_at_buckling_load_and_rigid_limit():
    h = 0.05
    for ab in [(500.0, 20.0), (np.inf, 5.0), (1e4, 1e2)]:
        c = linear_curve(h, np.linspace(0.2, 3.0, 8) * h**2, *ab)
        assert c.transition("first_contact")["FA"] == pytest.approx(buckling_load(*ab))
        pc = c.pattern == "rolling_sliding_point"
        assert np.all(c.contact_N[pc, 0] >= 0)
    stiff = linear_curve(h, np.linspace(0.5, 4.4, 9) * h**2, 1e9, 1e9)
    rigid = linear_curve(h, np.linspace(0.5, 4.4, 9) * h**2)
    assert np.allclose(stiff.FA, rigid.FA, rtol=1e-5)
