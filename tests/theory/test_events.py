"""Point contact with an elastic clamp: the state just after first contact, the end of the point
contact (point -> line, or a second contact) and the stick ratio at first contact, against an
independent direct shooting.

The reference integrates the elastica ODE numerically (DOP853, rtol 1e-12; rodsim.theory evaluates
spans in closed form) and solves its own residuals with fsolve, continuing from the clamped-clamped
buckling mode; it shares no code with rodsim.theory. Unknowns: kappa_A, P (left of the contact),
Q (left), s_c, N, f = P_left - P_right, l; conditions: y(s_c) = h, theta(s_c) = 0, x_B = 1, the clamp
springs Q_B + alpha y_B = 0 and m_B + beta theta_B = 0, and one closure: f = mu N (frictionless:
mu = 0; sliding toward B) or the frozen excess length of the span contact-B (stick).
"""
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import fsolve

from rodsim.theory import elastica_curve, linear_curve
from rodsim.theory import elastica as el
from rodsim.theory import patterns as pt
from rodsim.theory.curve import clamp_weights

PI = np.pi
H = 0.05
NAMES = ("kap", "P", "Q", "sc", "N", "f", "l")


# ----------------------------------------------------------------------------- direct shooting
def _rhs(s, u, P, Q):
    """u = (x, y, theta, m): x' = cos theta, y' = sin theta, theta' = m, m' = -(Q cos + P sin)."""
    c, sn = np.cos(u[2]), np.sin(u[2])
    return [c, sn, u[3], -(Q * c + P * sn)]


def _ends(v):
    """States at the contact and at B of the unknowns v (dict over NAMES)."""
    c = solve_ivp(_rhs, (0, v["sc"]), [0.0, 0.0, 0.0, v["kap"]], method="DOP853", rtol=1e-12,
                  atol=1e-14, args=(v["P"], v["Q"])).y[:, -1]
    e = solve_ivp(_rhs, (0, v["l"] - v["sc"]), c, method="DOP853", rtol=1e-12, atol=1e-14,
                  args=(v["P"] - v["f"], v["Q"] + v["N"])).y[:, -1]
    return c, e


def _solve(guess, unknowns, h, alpha, beta, extra):
    """Solve the point contact for `unknowns` (the other NAMES fixed at guess); extra: residuals
    g(v, c, e) closing the system. The spring conditions are divided by 1 + stiffness (rows of
    order 1 for stiff clamps). Returns the solution (dict) and its max-norm residual."""
    def residual(x):
        v = dict(guess, **dict(zip(unknowns, x)))
        c, e = _ends(v)
        QB = v["Q"] + v["N"]
        r = [c[1] - h, c[2], e[0] - 1.0, e[1] if np.isinf(alpha) else (QB + alpha * e[1]) / (1 + alpha),
             e[2] if np.isinf(beta) else (e[3] + beta * e[2]) / (1 + beta)]
        return r + [g(v, c, e) for g in extra]
    x = fsolve(residual, [guess[k] for k in unknowns], xtol=1e-13, full_output=True)[0]  # judged by res
    return dict(guess, **dict(zip(unknowns, x))), float(np.max(np.abs(residual(x))))


def _FA(v):
    return v["P"] - v["kap"] ** 2 / 2


def _first_contact(h, alpha, beta):
    """The free rod touching the wall (N = 0, l unknown), from the clamped-clamped mode
    y = h (1 - cos 2 pi x)/2 (the clamps below are stiff: their mode is close to it)."""
    guess = dict(kap=2 * PI**2 * h, P=4 * PI**2, Q=0.0, sc=0.5, N=0.0, f=0.0, l=1 + PI**2 * h**2 / 4)
    v, res = _solve(guess, ("kap", "P", "Q", "sc", "l"), h, alpha, beta, [])
    assert res < 1e-10
    return v


def _slide(mu):
    """Closure of a contact sliding toward B (f = mu N; frictionless: mu = 0)."""
    return lambda v, c, e: v["f"] - mu * v["N"]


def _stick(v0):
    """Closure of a contact that sticks from the first-contact state v0 on: the excess length of
    the span contact-B stays at its value there."""
    e2 = (v0["l"] - v0["sc"]) - (1 - _ends(v0)[0][0])
    return lambda v, c, e: (v["l"] - v["sc"]) - (1 - c[0]) - e2


def _point(v, l, h, alpha, beta, closure):
    """Point contact at the inside length l, from the state v: (state, residual)."""
    return _solve(dict(v, l=l), ("kap", "P", "Q", "sc", "N", "f"), h, alpha, beta, [closure])


def _event(h, alpha, beta, event, closure=lambda v0: _slide(0.0), max_step=0.1):
    """Continue the point contact from first contact (closure(first-contact state): its closing
    residual) in l, in steps up to max_step h^2 halved where the solve fails, until the event's
    indicator, extrapolated linearly, would change sign within the next step; then solve for the
    event with l unknown from the interpolated guess. (Not stepping past it: beyond point -> line
    the fixed-l problem is near singular and the solver may jump to another branch.) Indicators:
    point_to_line kappa_A (the contact curvature is -kappa_A), penetration y_B + h (B at the far
    wall)."""
    indicator = {"point_to_line": lambda v, c, e: v["kap"], "penetration": lambda v, c, e: e[1] + h}[event]
    v = _first_contact(h, alpha, beta)
    close, step = closure(v), max_step
    while True:
        assert step > 1e-3 and v["l"] - 1 < 20 * h**2, f"{event} not reached"
        w, res = _point(v, v["l"] + step * h**2, h, alpha, beta, close)
        if not res < 1e-10:
            step /= 2
            continue
        g0, g1 = indicator(v, *_ends(v)), indicator(w, *_ends(w))
        if g1 <= 0 or 2 * g1 - g0 <= 0:
            break
        v, step = w, min(2 * step, max_step)
    a, b = (v, w) if g1 <= 0 else (w, {k: 2 * w[k] - v[k] for k in NAMES})
    ga, gb = (g0, g1) if g1 <= 0 else (g1, 2 * g1 - g0)
    guess = {k: a[k] + ga / (ga - gb) * (b[k] - a[k]) for k in NAMES}
    v, res = _solve(guess, ("kap", "P", "Q", "sc", "N", "f", "l"), h, alpha, beta, [close, indicator])
    assert res < 1e-10
    return v


# ----------------------------------------------------------------------------- the Newton step
def test_newton_leaves_the_first_contact_state():
    """The first-contact state carries round-off small unknowns, N ~ 1e-33, f ~ 1e-37 and
    (beta = inf) Q1 ~ 1e-15, so MINPACK's difference step relative to |z_j| (hybr: 1.5e-8 |z_j|)
    gives zero Jacobian columns and hybr stays at that guess just past contact. Newton from it must
    reach the contact state at l."""
    ta, tb = clamp_weights(200.0, np.inf)
    path = el._Path(H, ta, tb)
    z_c, l1 = np.asarray(path.z_contact[:6]), 1 + path.events[0]["dlA"]
    assert abs(z_c[4]) < 1e-20  # the round-off small contact force of the guess
    for dl in (1e-4, 3e-3, 1e-2):
        s = pt.gen_point(l1 + dl * H**2, H, ta, tb, ("free",), z_c, "rolling_sliding_point")
        assert s.res < 1e-12 and s.cN[0] > 0


# ----------------------------------------------------------------------------- defect 1
def test_elastic_clamp_state_just_after_first_contact():
    """alpha = 200, beta = inf, h = 0.05: F_A stayed frozen at the first-contact value (38.6385) for
    about 0.011 h^2 of feed. Against the direct shooting at the same feeds; tolerance 1e-8 relative
    (both solve to residuals ~1e-13; the direct integration is accurate to ~1e-11)."""
    alpha, d = 200.0, np.array([2.465, 2.47]) * H**2
    c = elastica_curve(H, d, alpha=alpha)
    v = _first_contact(H, alpha, np.inf)
    assert c.transition("first_contact")["dlA"] == pytest.approx(v["l"] - 1, rel=1e-9)
    for i in range(d.size):
        v, res = _point(v, 1 + d[i], H, alpha, np.inf, _slide(0.0))
        assert res < 1e-10
        assert c.pattern[i] == "rolling_sliding_point" and c.residual[i] < 1e-9
        assert c.FA[i] == pytest.approx(_FA(v), rel=1e-8)
        assert c.contact_N[i, 0] == pytest.approx(v["N"], rel=1e-6)
        assert c.contact_x[i, 0] == pytest.approx(_ends(v)[0][0], rel=1e-8)
    fine = elastica_curve(H, np.linspace(2.46, 2.48, 21) * H**2, alpha=alpha)
    past = fine.pattern == "rolling_sliding_point"
    assert past.sum() >= 18 and np.all(np.diff(fine.FA[past]) > 0)  # no frozen stretch past contact


def test_unconverged_state_is_rejected(monkeypatch):
    """A state whose shooting did not converge raises instead of being returned: here Newton is
    made to stall at its guess, the failure of defect 1 (residual 2e-6 to 4.5e-5)."""
    ta, tb = clamp_weights(200.0, np.inf)
    path = el._Path(H, ta, tb)

    def stalled(l, h, ta, tb, closure, z0):
        return np.asarray(z0, float), float(np.max(np.abs(pt.gen_point_res(z0, l, h, ta, tb, closure)[0])))
    monkeypatch.setattr(pt, "gen_point_solve", stalled)
    with pytest.raises(el.ElasticaStateError, match="residual"):
        path.state(2.465 * H**2)


# ----------------------------------------------------------------------------- defect 2
@pytest.mark.parametrize("ab", [(100.0, 100.0), pytest.param((50.0, 1000.0), marks=pytest.mark.slow)])
def test_point_contact_ends_where_the_clamped_end_reaches_the_far_wall(ab):
    """These clamps let B sway until it reaches y = -h (a second contact) while the contact curvature
    is still far from 0: there is no point -> line (reported before anyway, from a guess far off the
    branch: at 0.75 h^2, before first contact, or at -1e8 h^2, depending on h). The end against the
    direct shooting: 1e-6 relative (observed 1e-8; located by brentq to 1e-15 in l)."""
    c = elastica_curve(H, np.array([4.0, 7.0]) * H**2, *ab)
    assert [t["event"] for t in c.transitions] == ["first_contact", "penetration"]
    t = c.transition("penetration")
    ref = _event(H, *ab, "penetration")
    assert t["dlA"] == pytest.approx(ref["l"] - 1, rel=1e-6)
    assert t["FA"] == pytest.approx(_FA(ref), rel=1e-6)
    assert c.transition("first_contact")["dlA"] < t["dlA"]
    assert c.pattern[0] == "rolling_sliding_point" and c.pattern[1] == "not_computed"


@pytest.mark.parametrize("ab, event", [pytest.param((2000.0, 2000.0), "point_to_line", marks=pytest.mark.slow), ((1e4, 100.0), "point_to_line")])
def test_point_to_line_against_direct_shooting(ab, event):
    """Stiff clamps: point -> line (kappa_A = 0). The point-contact system at fixed l is singular
    there (theta(s_c) = 0 no longer fixes s_c), so kappa_A near the event is only known to
    ~1e-7; the event itself is solved with l unknown and agrees to 1e-6 relative."""
    c = elastica_curve(H, [0.0], *ab)
    assert [t["event"] for t in c.transitions] == ["first_contact", event]
    ref = _event(H, *ab, event)
    assert c.transition(event)["dlA"] == pytest.approx(ref["l"] - 1, rel=1e-6)
    assert c.transition(event)["FA"] == pytest.approx(_FA(ref), rel=1e-6)


@pytest.mark.parametrize("ab, mu, sticks, event", [((1e4, 100.0), 0.2, False, "point_to_line"),
                                                  pytest.param((100.0, 100.0), 0.2, False, "penetration", marks=pytest.mark.slow),
                                                  pytest.param((1e4, 100.0), 5.0, True, "point_to_line", marks=pytest.mark.slow)])
def test_end_of_point_contact_with_wall_friction(ab, mu, sticks, event):
    """Wall friction. mu1 = 0.2, below the stick ratio (2.97 and 9.68): the contact slides toward B
    from first contact (f = mu N). mu1 = 5 above it: the contact sticks from first contact on (the
    excess length of the span contact-B frozen). Both closures are then free of history, so the
    direct shooting needs no path. The end of the point contact is located inside its load step
    (coarse steps of 0.25 h^2) and matches to 1e-6 relative (observed 2e-8)."""
    d = np.arange(0.0, 7.01, 0.25) * H**2
    c = elastica_curve(H, d, *ab, mu1=mu)
    assert [t["event"] for t in c.transitions] == ["first_contact", event]
    t = c.transition(event)
    assert t["from"] == ("rolling_point" if sticks else "rolling_sliding_point")
    ref = _event(H, *ab, event, closure=_stick if sticks else (lambda v0: _slide(mu)))
    assert t["dlA"] == pytest.approx(ref["l"] - 1, rel=1e-6)
    assert t["FA"] == pytest.approx(_FA(ref), rel=1e-6)
    done = c.pattern != "not_computed"
    assert np.all(d[done] < t["dlA"]) and np.all(d[~done] > t["dlA"])


@pytest.mark.parametrize("h, ab", [(0.05, (1e4, 100.0)), pytest.param(0.05, (2000.0, 2000.0), marks=pytest.mark.slow),
                                   pytest.param(0.03, (2000.0, 2000.0), marks=pytest.mark.slow)])
def test_stick_ratio_at_first_contact(h, ab):
    """|f|/N of the sticking contact as it forms (came out negative or wrong from the same stalled
    Newton as defect 1: -11.3 at h = 0.03, 8.31 instead of 5.08 at h = 0.05 for (2000, 2000)).
    Reference: the stick branch (excess length of the span contact-B frozen at its first-contact
    value) at N = 1e-4 and 2e-4, extrapolated linearly to N = 0; tolerance 1e-5 relative (the
    extrapolation error is ~1e-9, the solves are converged to ~1e-13)."""
    v = _first_contact(h, *ab)
    ratio = []
    for N in (1e-4, 2e-4):
        w, res = _solve(dict(v, N=N), ("kap", "P", "Q", "sc", "f", "l"), h, *ab, [_stick(v)])
        assert res < 1e-10
        ratio.append(abs(w["f"]) / N)
    ref = 2 * ratio[0] - ratio[1]
    ta, tb = clamp_weights(*ab)
    path = el._Path(h, ta, tb)
    d1, z_c = path.events[0]["dlA"], np.asarray(path.z_contact[:6])
    e2_c = pt.gen_point_state(z_c, 1 + d1, h, ta, tb, ("free",), 0.0, "").info["e2"]
    r, _ = el._stick_onset_ratio(h, ta, tb, z_c, 1 + d1, e2_c)
    assert r > 0 and r == pytest.approx(ref, rel=1e-5)
    for mu, onset in ((0.99 * ref, "rolling_sliding_point"), (1.01 * ref, "rolling_point")):
        c = elastica_curve(h, np.array([0.0, 2.0, 2.6]) * h**2, *ab, mu1=mu)
        assert c.transition("first_contact")["to"] == onset


@pytest.mark.slow
def test_linear_theory_reports_the_earliest_end_of_point_contact():
    """Linear theory, alpha = 500, beta = 20: B reaches the far wall (7.166 h^2) just before the
    contact curvature vanishes (7.199 h^2); both checks fail within one scan step, and the earlier
    event must be reported, not the first in dict order (point_to_line). Just before the reported end
    kappa_A is still > 0."""
    h = 0.01
    li = linear_curve(h, [0.0], 500.0, 20.0)
    t = li.transitions[1]
    assert t["event"] == "penetration" and t["to"] == "not_computed"
    before = linear_curve(h, [t["dlA"] * (1 - 1e-4)], 500.0, 20.0)
    assert before.pattern[0] == "rolling_sliding_point" and before.kappaA[0] > 0


@pytest.mark.parametrize("ab", [(30.0, np.inf), (10.0, 10.0)])
def test_sway_mode_contact_at_the_clamp_is_flagged(ab):
    """Soft transverse springs: the lowest mode sways and the rod first reaches the wall at B itself
    (x = 1), where the point-contact solver, built for an interior contact, found a 'contact' past
    the end of the rod and reported point -> line at 0.75 h^2 (30, inf). Not computed: it raises."""
    with pytest.raises(el.ElasticaStateError, match="clamp end B"):
        elastica_curve(H, [0.0], *ab)
