import numpy as np
import pytest

from rodsim.theory import elastica_curve, linear_curve
from rodsim.theory import patterns as pt

PI = np.pi
H = 0.05


@pytest.fixture(scope="module")
def rigid_curve():
    return elastica_curve(H, np.linspace(0, 4.6, 24) * H**2)


def test_closed_form_free_branch_matches_shooting():
    s = pt.rigid_free(0.02)
    g = pt.gen_free(1.02, 1.0, 1.0, s.z)
    assert g.res < 1e-10
    assert g.PA == pytest.approx(s.PA, rel=1e-9) and g.kappaA == pytest.approx(s.kappaA, rel=1e-9)
    assert g.U == pytest.approx(s.U, rel=1e-9) and g.ymax == pytest.approx(s.ymax, rel=1e-7)


def test_every_state_is_checked(rigid_curve):
    c = rigid_curve
    ok = c.pattern != "not_computed"
    assert np.all(c.residual[ok] < 1e-9)
    assert np.all(c.penetration[ok] <= 1e-9 * H)
    assert np.all(np.nan_to_num(c.contact_N[ok], nan=0.0) >= 0)
    assert np.allclose(c.FA[ok], c.FB[ok])  # frictionless: Hamiltonian conserved


def test_hamiltonian_relations(rigid_curve):
    c = rigid_curve
    line = c.pattern == "sliding_line"
    assert line.sum() >= 3 and np.allclose(c.FA[line], c.PA[line])  # kappa_A = 0 in line contact
    free = c.pattern == "none"
    assert np.allclose(c.FA[free], c.PA[free] - c.kappaA[free] ** 2 / 2)


@pytest.mark.parametrize("ab", [(np.inf, np.inf), (500.0, 20.0)])
def test_energy_identity_FA_is_dU_ddlA(ab):
    """F_A = dU/d(dlA) (U includes the clamp springs): checks F_A = P_A - kappa_A^2/2."""
    d = np.array([1.5, 2.7, 2.9, 3.6, 4.3]) * H**2
    eps = 1e-5 * H**2
    c = elastica_curve(H, np.concatenate([d + eps, d - eps, d]), *ab)  # one call: one continuation
    U_up, U_dn, FA, PA = c.energy[:5], c.energy[5:10], c.FA[10:], c.PA[10:]
    ok = np.isfinite(U_up) & np.isfinite(U_dn) & np.isfinite(FA)
    assert ok.sum() >= 3
    dU = (U_up - U_dn) / (2 * eps)
    assert np.allclose(dU[ok], FA[ok], rtol=1e-6)
    assert np.max(np.abs(dU[ok] / PA[ok] - 1)) > 1e-3  # P_A alone would fail the identity


def test_linear_limit_h_001():
    h = 0.01
    d = np.linspace(0.2, 4.4, 15) * h**2
    e, li = elastica_curve(h, d), linear_curve(h, d)
    ok = np.isfinite(e.FA) & np.isfinite(li.FA)
    assert ok.sum() == d.size
    assert np.max(np.abs(e.FA / li.FA - 1)) < 0.01
    for ev in ("first_contact", "point_to_line", "secondary_buckling"):
        te, tl = e.transition(ev), li.transition(ev)
        assert te["dlA"] == pytest.approx(tl["dlA"], rel=0.01)
        assert te["FA"] == pytest.approx(tl["FA"], rel=0.01)


def test_departure_from_linear_theory_at_h_01():
    """Documented departure at h = 0.1: the elastica's transitions fall below the linear loads
    (first contact F_A about -7%, point -> line -7%, secondary buckling -11%)."""
    h = 0.1
    e, li = elastica_curve(h, [0.0]), linear_curve(h, [0.0])
    rel = {ev: e.transition(ev)["FA"] / li.transition(ev)["FA"] - 1
           for ev in ("first_contact", "point_to_line", "secondary_buckling")}
    print({k: round(v, 4) for k, v in rel.items()})
    assert all(-0.15 < v < -0.03 for v in rel.values())


@pytest.mark.slow
def test_elastic_clamp_first_contact_tends_to_linear():
    """First contact and the end of point contact (for this clamp the clamped end reaches the far
    wall, 'penetration', just before the contact curvature vanishes: 7.166 h^2 against 7.199 h^2
    in the linear theory) tend to the linear theory."""
    h = 0.01
    e = elastica_curve(h, [0.0], 500.0, 20.0)
    li = linear_curve(h, [0.0], 500.0, 20.0)
    assert [t["event"] for t in e.transitions] == ["first_contact", "penetration"]
    for ev in ("first_contact", "penetration"):
        assert e.transition(ev)["FA"] == pytest.approx(li.transition(ev)["FA"], rel=0.01)
        assert e.transition(ev)["dlA"] == pytest.approx(li.transition(ev)["dlA"], rel=0.01)


def test_elastic_clamp_off_centre_contact():
    c = elastica_curve(H, np.linspace(2.5, 5.0, 6) * H**2, 500.0, 20.0)
    pc = c.pattern == "rolling_sliding_point"
    assert pc.sum() >= 4
    assert np.all(np.abs(c.contact_x[pc, 0] - 0.5) > 1e-3)
    assert np.allclose(c.FA[pc], c.FB[pc], rtol=1e-9)
    assert np.all(c.penetration[pc] <= 1e-9 * H) and np.all(c.residual[pc] < 1e-9)


def test_protrusion_plateau():
    FBmax = 120.0
    c = elastica_curve(H, np.linspace(0, 4.0, 30) * H**2, FBmax=FBmax)
    slip = c.dlB > 0
    assert slip.sum() >= 5
    assert np.allclose(c.FA[slip][1:], FBmax)
    assert np.allclose(np.diff(c.dlB[slip][1:]), np.diff(c.dlA[slip][1:]))
    assert np.all(c.FA[~slip] <= FBmax + 1e-9)


def test_secondary_buckling_at_the_widest_channel(monkeypatch):
    """At h = 0.2 (channel.h's upper bound) the linear theory's guess for secondary buckling
    (1.5 x the point-to-line feed) misses and the event is found by continuing the line contact, so
    elastica_curve gives a state at every feed there (benchmarks/accuracy_model.py fits up to this h).
    The continuation is checked where the guess works: at h = 0.15 both give the same state."""
    t = {e["event"]: e for e in elastica_curve(0.2, [0.0]).transitions}
    assert 4.5 < t["secondary_buckling"]["dlA"] / 0.2**2 < 5.0          # 4.825 h^2
    direct = elastica_curve(0.15, [0.0]).transition("secondary_buckling")
    solve = pt.secondary_buckling
    calls = []

    def first_guess_fails(h, z0):
        calls.append(z0)
        d, s = solve(h, z0)
        if len(calls) == 1:
            s.res = np.inf
        return d, s
    monkeypatch.setattr(pt, "secondary_buckling", first_guess_fails)
    continued = elastica_curve(0.15, [0.0]).transition("secondary_buckling")
    assert len(calls) == 2
    assert continued["dlA"] == pytest.approx(direct["dlA"], rel=1e-9)
    assert continued["FA"] == pytest.approx(direct["FA"], rel=1e-9)
