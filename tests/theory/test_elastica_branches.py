"""The two secondary elastica branches (rodsim.theory.branches): rigid clamp, frictionless walls.

(a) half-span: symmetric point contact past the point-to-line transition, kappa_A < 0;
(b) asymmetric one-contact branch, born at a fold below the transition.
"""
import inspect
import itertools

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from rodsim.theory import NOT_COMPUTED, elastica_curve
from rodsim.theory import branches as br
from rodsim.theory import patterns as pt

PI = np.pi
H = 0.05


@pytest.fixture(scope="module")
def right():
    return br.AsymmetricBranch(H, side=1)


@pytest.fixture(scope="module")
def left():
    return br.AsymmetricBranch(H, side=-1)


# ----------------------------------------------------------------------------- (a) half-span
@pytest.mark.parametrize("h", [0.005, 0.01, 0.02])
def test_half_span_matches_linear_asymptotics(h):
    """Linear theory: y = y_tr + c (1 - cos 4 pi x), kappa_A = -8 pi sqrt(e - e_tr), P = 16 pi^2;
    the elastica departs by O(h^2), so each ratio is checked to a multiple of h^2."""
    a = br.HalfSpanBranch(h)
    assert a.e_tr / h**2 == pytest.approx(3.0, abs=2.5 * h**2)  # linear 3 h^2; elastica O(h^2) off
    for de in (0.05, 0.2, 1.0):
        e = a.e_tr + de * h**2
        s = a.state(e)
        assert s.kappaA < 0 and s.info["curv_contact"] == pytest.approx(s.kappaA, rel=1e-9)
        assert s.kappaA / (-8 * PI * np.sqrt(e - a.e_tr)) == pytest.approx(1.0, abs=10 * h**2)
        assert s.PA / (16 * PI**2) == pytest.approx(1.0, abs=12 * h**2)


def test_half_span_P_tends_to_16pi2():
    e_of = [(h, br.HalfSpanBranch(h)) for h in (0.01, 0.02, 0.04)]
    dev = np.array([abs(a.state(a.e_tr + 0.5 * h**2).PA / (16 * PI**2) - 1) for h, a in e_of])
    print("P/16pi^2 - 1:", dev)
    assert dev[0] < 1e-3 and np.all(np.diff(dev) > 0)
    assert dev[1] / dev[0] == pytest.approx(4.0, rel=0.05) and dev[2] / dev[1] == pytest.approx(4.0, rel=0.05)


def test_half_span_curve_range_and_checks():
    d = np.array([2.0, 3.0, 3.5, 4.0, 5.0, 30.0]) * H**2
    c = br.half_span_curve(H, d)
    start, end = c.transition("point_to_line"), c.transition("other_wall")
    assert start["dlA"] == pytest.approx(elastica_curve(H, [0.0]).transition("point_to_line")["dlA"], rel=1e-12)
    assert 20 * H**2 < end["dlA"] < 25 * H**2  # the rod reaches y = -h at x = 1/4, 3/4
    ok = (d > start["dlA"]) & (d <= end["dlA"])
    assert np.array_equal(c.pattern != NOT_COMPUTED, ok) and np.all(np.isnan(c.FA[~ok]))
    assert np.all(c.kappaA[ok] < 0) and np.all(c.residual[ok] < 1e-9)
    assert np.all(c.penetration[ok] <= 1e-9 * H) and np.all(c.contact_x[ok, 0] == 0.5)
    # reference values at h = 0.05: F_A = 154.317 at 3.5 h^2, 153.648 at 4 h^2, N ~ 30.9
    assert c.FA[2] == pytest.approx(154.317, abs=1e-3) and c.FA[3] == pytest.approx(153.648, abs=1e-3)
    assert np.allclose(c.contact_N[ok, 0], 30.9, atol=0.2)
    a = br.HalfSpanBranch(H)
    assert a.other_wall_gap(end["dlA"]) == pytest.approx(0.0, abs=1e-12)


# ----------------------------------------------------------------------------- (b) asymmetric
def test_mirror_symmetry(right, left):
    """x_c <-> 1 - x_c: two independently continued branches give the same F_A, P_A, N and U."""
    d = np.linspace(2.95, 9.0, 13) * H**2
    r = br.asymmetric_curve(H, d, side=1, branch=right)
    m = br.asymmetric_curve(H, d, side=-1, branch=left)
    assert np.all(np.isfinite(r.FA)) and np.all(r.contact_x[:, 0] > 0.5)
    np.testing.assert_allclose(m.contact_x[:, 0], 1 - r.contact_x[:, 0], atol=1e-12)
    for f in ("FA", "PA", "energy"):
        np.testing.assert_allclose(getattr(m, f), getattr(r, f), rtol=1e-10)
    np.testing.assert_allclose(m.contact_N, r.contact_N, rtol=1e-9, equal_nan=True)
    assert left.e_fold == pytest.approx(right.e_fold, rel=1e-12)


def test_reference_values_at_4h2(right):
    """The branch the free default run follows (h = 0.05): x_c = 0.6132 (or 0.3868), F_A = 102.0011."""
    s = right.state_at_feed(4 * H**2)
    assert s.cx[0] == pytest.approx(0.6132, abs=1e-4) and s.FA == pytest.approx(102.0011, abs=1e-4)
    assert s.kappaA < 0 and s.info["curv_contact"] == pytest.approx(s.kappaA, rel=1e-9)
    assert s.FA == pytest.approx(s.FB, rel=1e-12)  # frictionless: H is conserved through the contact


def slope_error_bound(branch, n):
    """First-order bound on the error of branch.slope(n) = e_7^T J^-1 e_7 (J: the central-difference
    Jacobian, steps h_j = rel max(|z_j|, 1), of the x_c-constrained residual F at z = n.z); returns
    (total, parts). Its sources:

    - 'jacobian_roundoff': each evaluation of F carries an absolute error <= eps_F, so column j of
      J is off by <= eps_F / h_j per entry, and the slope by |w^T dJ v| <= ||w||_1 eps_F
      sum_j |v_j| / h_j, with v = J^-1 e_7 (= dz/dx_c) and w = e_7^T J^-1. eps_F is measured at
      z as the largest departure from linearity of F under one-ulp nudges of each unknown (the
      evaluation's own noise), at least machine eps (F's components are O(1) in L and rad);
    - 'truncation': O(h_j^2); with the steps 30 times longer it grows 900-fold, so it is at most
      (|s(30 rel) - s(rel)| + 2 round-off bound) / 899;
    - 'solve_residual': z is off the branch by dz = J^-1 F(z), which moves the slope by
      grad_z(s) . dz (grad_z(s) by central differences of the slope, steps 1e-4 max(|z_j|, 1))."""
    xc = 0.5 + branch.side * n.u
    F = lambda zz: br._xc_residual(zz, H, xc)  # noqa: E731
    z, rel = n.z, inspect.signature(br._central_jacobian).parameters["rel"].default

    def slope_at(zz, r=rel):
        return branch.side * np.linalg.solve(br._central_jacobian(F, zz, r), np.eye(7)[6])[6]
    J = br._central_jacobian(F, z)
    Jinv = np.linalg.inv(J)
    F0, eps_F = F(z), np.finfo(float).eps
    for j, toward in itertools.product(range(z.size), (np.inf, -np.inf)):
        zj = z.copy()
        zj[j] = np.nextafter(z[j], toward)
        eps_F = max(eps_F, np.max(np.abs(F(zj) - F0 - J[:, j] * (zj[j] - z[j]))))
    roundoff = np.sum(np.abs(Jinv[6])) * eps_F * np.sum(np.abs(Jinv[:, 6]) / (rel * np.maximum(np.abs(z), 1.0)))
    truncation = (abs(slope_at(z, 30 * rel) - slope_at(z)) + 2 * roundoff) / 899
    dz = 1e-4 * np.maximum(np.abs(z), 1.0) * np.eye(z.size)
    grad = np.array([(slope_at(z + d) - slope_at(z - d)) / (2 * d[k]) for k, d in enumerate(dz)])
    parts = {"eps_F": float(eps_F), "jacobian_roundoff": float(roundoff), "truncation": float(truncation),
             "solve_residual": float(np.abs(grad) @ (np.abs(Jinv) @ np.abs(F0)))}
    return roundoff + truncation + parts["solve_residual"], parts


def test_fold_is_a_fold(right):
    """At u_fold = |x_c - 1/2| the feed e(u) is stationary (de/du = 0, a minimum), the fixed-feed
    Jacobian is singular, and the outer and inner parts meet."""
    u, e = right.u_fold, right.e_fold
    # de/du by central differences of the branch itself (independent of the implicit slope)
    slope = [(right.feed(u + du) - right.feed(u - du)) / (2 * du) for du in (1e-3, 1e-4)]
    print(f"fold: x_c = {0.5 + u:.8f}, e = {e / H**2:.8f} h^2, FD slopes {slope}")
    # u_fold is brentq's root of the computed slope s(u) = s_true(u) + noise, |noise| <= err: it
    # ends on a bracket [a, b] of width <= XTOL + 4 eps u (brentq's default rtol) with s(a) s(b)
    # <= 0, so |s(u_fold)| <= |s(a) - s(b)| <= |ds/du| (XTOL + 4 eps u) + 2 err.
    err, parts = slope_error_bound(right, right.solve(u))
    d2e = (right.slope(right.solve(u + 1e-4)) - right.slope(right.solve(u - 1e-4))) / 2e-4
    tol = abs(d2e) * (br.XTOL + 4 * np.finfo(float).eps * u) + 2 * err
    print(f"slope error bound {err:.2e} {parts}; d2e/du2 {d2e:.4f}; tolerance {tol:.2e}")
    assert right.slope(right.solve(u)) == pytest.approx(0.0, abs=tol)
    assert abs(d2e) * 1e-6 > 10 * tol  # so a fold misplaced by 1e-6 in x_c fails the assertion
    assert abs(slope[1]) < 1e-7 and abs(slope[0]) < 1e-5
    assert right.slope(right.solve(u + 0.01)) > 2e-3 and right.slope(right.solve(u - 0.01)) < -2e-3
    curv = (right.feed(u + 1e-3) + right.feed(u - 1e-3) - 2 * e) / 1e-6
    assert curv > 0.1  # a quadratic minimum: d2e/du2 bounded away from 0

    def sv_ratio(n):
        J = br._central_jacobian(lambda z: pt.gen_point_res(z, n.z[6], H, 1.0, 1.0, ("free",))[0], n.z[:6])
        sv = np.linalg.svd(J, compute_uv=False)
        return sv[-1] / sv[0]
    assert sv_ratio(right.solve(u)) < 1e-10 < 1e-7 < sv_ratio(right.solve(u + 0.01))
    # the curve: nothing below the fold, the two parts meet at it, outer F_A below inner F_A
    d = np.array([e * (1 - 1e-6), e, e * (1 + 1e-6)])
    out, inn = br.asymmetric_curve(H, d, branch=right), br.asymmetric_curve(H, d, part="inner", branch=right)
    assert np.isnan(out.FA[0]) and np.isnan(inn.FA[0]) and out.pattern[0] == NOT_COMPUTED
    assert out.FA[1] == pytest.approx(inn.FA[1], rel=1e-6)
    assert out.FA[2] < inn.FA[2] and out.contact_x[2, 0] > inn.contact_x[2, 0]
    t = out.transition("fold")
    assert t["dlA"] == e and t["x_c"] == pytest.approx(0.5 + u, abs=1e-12)


def test_fold_and_range_at_h005(right):
    """Reference values at h = 0.05: fold at 2.93296 h^2 (x_c = 0.52238, F_A = 142.138), below the
    point-to-line transition 2.99533 h^2; the branch ends at 10.2527 h^2 (x_c = 0.69691, F_A = 73.636)."""
    assert right.e_fold / H**2 == pytest.approx(2.932958, abs=1e-6)
    assert right.e_fold < right.e_tr
    assert right.e_end / H**2 == pytest.approx(10.25271, abs=1e-5)
    assert right.end_event == "contact_loss+other_wall"


def test_end_is_the_antisymmetric_free_mode():
    """N = 0 and min y = -h meet: at N = 0 the rod is one free clamped-clamped elastica with a
    transverse force, the antisymmetric (second) mode, point-symmetric about (1/2, 0), so its crest
    at x_c touches y = +h when its trough touches y = -h. As h -> 0: F_A -> k^2 with
    tan(k/2) = k/2 (80.763), x_c -> 2 pi/k (crest of w = sin k xi - 2 sin(k/2) xi, xi = x - 1/2),
    dlA -> h^2 (1/2) int w'^2 / max(w)^2."""
    k = 2 * brentq(lambda t: np.tan(t) - t, 4.4, 4.6)
    xi_c = 2 * PI / k - 0.5
    w = lambda xi: np.sin(k * xi) - 2 * np.sin(k / 2) * xi  # noqa: E731
    dw = lambda xi: k * np.cos(k * xi) - 2 * np.sin(k / 2)  # noqa: E731
    e_lin = 0.5 * quad(lambda xi: dw(xi) ** 2, -0.5, 0.5)[0] / w(xi_c) ** 2
    for h in (0.005, 0.01):
        b = br.AsymmetricBranch(h)
        t = b.transitions()[1]
        n = b.solve(b.u_end)
        ind = b.indicators(n)
        assert t["event"] == "contact_loss+other_wall"
        assert abs(ind["contact_loss"]) < 1e-9 and abs(ind["other_wall"]) < 1e-12
        # each departs from its h -> 0 limit by O(h^2)
        assert t["FA"] / k**2 == pytest.approx(1.0, abs=40 * h**2)
        assert t["x_c"] == pytest.approx(0.5 + xi_c, abs=1.0 * h**2)
        assert t["dlA"] / h**2 == pytest.approx(e_lin, rel=4 * h**2)  # e_lin = 10.3263


def test_checks_reject_bad_states(right):
    h = H
    e_tr, s_tr = br.transition_state(h)
    e = e_tr + 0.5 * h**2
    # the symmetric point contact continued past e_tr with kappa_A > 0: kappa_c = -kappa_A > 0,
    # the rod crosses the wall next to the contact
    wrong = pt.sym_point(1 + e, h, [+8 * PI * np.sqrt(e - e_tr), s_tr.PA, s_tr.z[2]])
    assert wrong.res < 1e-12 and wrong.kappaA > 0
    bad = br.state_problems(wrong, h)
    assert any("kappa_c" in b for b in bad) and any("penetration" in b for b in bad)
    # the half-span state there is admissible
    assert br.state_problems(br.HalfSpanBranch(h).state(e), h) == []
    # beyond the end of (b): N < 0 and the far wall crossed
    beyond = right.solve(right.u_end + 0.005)
    bad = br.state_problems(beyond.state, h)
    assert any("N =" in b for b in bad) and any("penetration" in b for b in bad)
    # an unconverged state (perturbed unknowns)
    good = right.solve(0.1)
    z = good.z.copy()
    z[1] += 1e-3
    r = np.max(np.abs(br._xc_residual(z, h, 0.6)))
    off = pt.gen_point_state(z[:6], z[6], h, 1.0, 1.0, ("free",), r, "x")
    assert any("residual" in b for b in br.state_problems(off, h))
    assert br.state_problems(good.state, h) == []
    # every state of the computed curves passes them
    d = np.linspace(2.9, 11, 30) * h**2
    c = br.asymmetric_curve(h, d, branch=right)
    ok = c.pattern != NOT_COMPUTED
    assert np.array_equal(ok, (d >= right.e_fold) & (d <= right.e_end))
    assert np.all(c.residual[ok] < 1e-9) and np.all(c.penetration[ok] <= 1e-9 * h)
    assert np.all(c.contact_N[ok, 0] >= 0)


@pytest.mark.parametrize("which", ["half_span", "asymmetric"])
def test_FA_is_dU_ddlA(which, right):
    """F_A = dU/d(dlA) along each branch (F_A = P_A - kappa_A^2/2, not P_A)."""
    d = np.array([3.3, 4.0, 6.0]) * H**2
    eps = 1e-5 * H**2
    curve = (lambda x: br.half_span_curve(H, x)) if which == "half_span" else \
        (lambda x: br.asymmetric_curve(H, x, branch=right))
    c = curve(np.concatenate([d + eps, d - eps, d]))
    dU = (c.energy[:3] - c.energy[3:6]) / (2 * eps)
    np.testing.assert_allclose(dU, c.FA[6:], rtol=1e-6)
    assert np.max(np.abs(dU / c.PA[6:] - 1)) > 1e-3


def test_energy_ordering():
    """Measured at h = 0.05: below the Maxwell point 2.9395 h^2 (between the fold 2.9330 and the
    transition 2.9953) the symmetric point contact has the lowest energy, above it the asymmetric
    branch; past the transition U_asymmetric < U_half-span < U_line; the inner part (saddle) lies
    above both stable states."""
    d = np.array([2.935, 2.937, 2.95, 2.99, 3.2, 4.0, 5.0]) * H**2
    E = br.energy_comparison(H, d)
    U = E.energy
    print("maxwell", E.maxwell / H**2, {k: np.round(v, 6) for k, v in U.items()}, E.lowest)
    assert 2.9330 < E.maxwell / H**2 < 2.9953
    assert E.maxwell / H**2 == pytest.approx(2.93952, abs=1e-5)
    below, above = d < E.maxwell, d > E.maxwell
    assert np.all(E.lowest[below] == "symmetric") and np.all(E.lowest[above] == "asymmetric")
    saddle = np.isfinite(U["saddle"])
    assert saddle.sum() >= 3
    assert np.all(U["saddle"][saddle] > np.fmax(U["asymmetric"][saddle], U["symmetric"][saddle]))
    past = d > br.transition_state(H)[0]
    assert np.all(U["asymmetric"][past] < U["half_span"][past])
    line = past & np.isfinite(U["symmetric"])  # line contact, computed up to secondary buckling
    assert line.sum() >= 2 and np.all(U["half_span"][line] < U["symmetric"][line])
    assert np.isnan(U["symmetric"][-1]) and E.lowest[-1] == "asymmetric"  # lowest of those computed
    # at the Maxwell point the energies agree
    m = br.energy_comparison(H, [E.maxwell])
    assert m.energy["asymmetric"][0] == pytest.approx(m.energy["symmetric"][0], rel=1e-9)
