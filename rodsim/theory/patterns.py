"""Equilibria of the elastica per contact pattern (EI = 1, L = 1, walls y = +-h, rod toward +h).

Each solver takes the length l = 1 + dlA - dlB inside the channel and an initial guess for its
unknowns (continuation), and returns a State. Rigid clamp, frictionless: the free branch in closed
form (inflectional elastica, one full wave), symmetric point and line contact by shooting over the
half rod. Elastic clamp and/or friction: shooting over the whole rod with an off-centre contact.
Sign conventions: see shooting.py. Contact forces N >= 0 push the rod away from the wall.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq
from scipy.special import ellipe, ellipk

from .shooting import max_abs_y, newton, span, thrust

M_MAX = 0.8  # parameter m = p^2 of the free elastica: the wave stays well below self-contact
NAN2 = (np.nan, np.nan)


@dataclass
class State:
    """One equilibrium: forces in EI/L^2, energy in EI/L (see curve.TheoryCurve for the fields)."""

    FA: float
    PA: float
    kappaA: float
    FB: float
    PB: float
    U: float
    pattern: str
    cx: tuple = NAN2
    cN: tuple = NAN2
    f: float = 0.0
    res: float = 0.0
    ymax: float = 0.0
    z: np.ndarray = field(default_factory=lambda: np.zeros(0))
    info: dict = field(default_factory=dict)


def straight() -> State:
    return State(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, "none")


# ----------------------------------------------------------------------------- rigid, closed form
def _wave(m):
    K, E = ellipk(m), ellipe(m)
    return K, E, 2 * E - K


def rigid_free(dlA: float) -> State:
    """Free clamped-clamped elastica (one full inflectional wave, p^2 = m):
    span 1 = 4 (2E-K)/sqrt(P), l = 4K/sqrt(P), y_mid = p/(2E-K), kappa_A = 2 p sqrt(P),
    U = 8 sqrt(P) (E - (1-m) K)."""
    if dlA <= 0:
        return straight()
    m = brentq(lambda mm: 2 * (_wave(mm)[0] - _wave(mm)[1]) / _wave(mm)[2] - dlA, 0.0, M_MAX,
               xtol=1e-16, rtol=1e-15)
    K, E, s = _wave(m)
    P, kap = 16 * s**2, 8 * np.sqrt(m) * s
    FA = P - kap**2 / 2
    return State(FA, P, kap, FA, P, 32 * s * (E - (1 - m) * K), "none", ymax=np.sqrt(m) / s,
                 z=np.array([kap, P, 0.0]))


def rigid_first_contact(h: float) -> float:
    """dlA at which the free rigid-clamp elastica touches the wall (y_mid = h)."""
    m = brentq(lambda mm: np.sqrt(mm) / _wave(mm)[2] - h, 0.0, M_MAX, xtol=1e-16, rtol=1e-15)
    K, E, s = _wave(m)
    return 2 * (K - E) / s


# ----------------------------------------------------------------------------- rigid, symmetric
def _sym_point_res(z, l, h):
    kap, P, Q = z[:3]
    c = span([0, 0, 0, kap, 0], P, Q, l / 2)
    return np.array([c[0] - 0.5, c[1] - h, c[2]]), c


def sym_point(l, h, z0, label="rolling_sliding_point") -> State:
    """Symmetric point contact at x = 1/2: unknowns (kappa_A, P, Q); N = -2 Q."""
    z, res, ok = newton(lambda zz: _sym_point_res(zz, l, h)[0], z0)
    return _sym_point_state(z, l, h, res, label)


def _sym_point_state(z, l, h, res, label):
    kap, P, Q = z[:3]
    c = _sym_point_res(z, l, h)[1]
    FA = P - kap**2 / 2
    ymax = max_abs_y([([0, 0, 0, kap, 0], P, Q, l / 2)])
    return State(FA, P, kap, FA, P, 2 * c[4], label, (0.5, np.nan), (-2 * Q, np.nan), res=res,
                 ymax=ymax, z=z, info={"curv_contact": c[3]})


def point_to_line(h, z0) -> tuple[float, State]:
    """Symmetric point contact whose contact curvature vanishes. H conservation gives
    |kappa_c| = |kappa_A|, so the event is kappa_A = 0 (a simple root, unlike kappa_c = 0):
    unknowns (P, Q, l); conditions x = 1/2, y = h and m = 0 at l/2 (theta = 0 follows, as in
    _sym_line_res)."""
    def fun(zz):
        r, c = _sym_point_res(np.r_[0.0, zz[:2]], zz[2], h)
        return np.array([r[0], r[1], c[3]])
    z, res, ok = newton(fun, z0)
    return z[2] - 1, _sym_point_state(np.r_[0.0, z[:2]], z[2], h, res, "rolling_sliding_point")


def _sym_line_res(z, l, h):
    """Free span [0, s1] ending flat on the wall; unknowns z = (P, Q, s1).

    kappa_A = 0 exactly (H = -P on the flat segment). theta(s1) = 0 is a double root in s1 there
    (theta' = m = 0), so the simple condition m(s1) = 0 is imposed instead: with H = -P it means
    theta(s1) = 0 or the mid-span inflection angle, which y(s1) = h excludes."""
    P, Q, s1 = z[:3]
    c = span([0, 0, 0, 0.0, 0], P, Q, s1)
    return np.array([c[1] - h, c[3], s1 - c[0] - (l - 1) / 2]), c


def sym_line(l, h, z0, label="sliding_line") -> State:
    """Symmetric line contact: free spans [0, s1] and their mirror, flat segment on y = h between
    x1 and 1 - x1 (theta = m = 0 on it); unknowns (P, Q, s1); N at each flat end = -Q."""
    z, res, ok = newton(lambda zz: _sym_line_res(zz, l, h)[0], z0)
    return _sym_line_state(z, l, h, res, label)


def _sym_line_state(z, l, h, res, label):
    P, Q, s1 = z[:3]
    c = _sym_line_res(z, l, h)[1]
    ymax = max_abs_y([([0, 0, 0, 0.0, 0], P, Q, s1)])
    b = 1 - 2 * c[0]
    return State(P, P, 0.0, P, P, 2 * c[4], label, (c[0], 1 - c[0]), (-Q, -Q),
                 res=max(res, abs(c[2])), ymax=max(ymax, h), z=z,
                 info={"flat": b, "sb": P * b**2 - 4 * np.pi**2, "theta_end": c[2]})


def secondary_buckling(h, z0) -> tuple[float, State]:
    """Line contact at the clamped-clamped buckling of its flat segment, P b^2 = 4 pi^2;
    unknowns (P, Q, s1, l)."""
    def fun(zz):
        r, c = _sym_line_res(zz, zz[3], h)
        return np.append(r, zz[0] * (1 - 2 * c[0]) ** 2 - 4 * np.pi**2)
    z, res, ok = newton(fun, z0)
    return z[3] - 1, _sym_line_state(z[:3], z[3], h, res, "sliding_line")


# ----------------------------------------------------------------------------- general shooting
def _bc(e, Q, ta, tb):
    """Spring-clamp conditions at B: (Q + alpha y)/(1+alpha), (m + beta theta)/(1+beta)."""
    return [(1 - ta) * Q + ta * e[1], (1 - tb) * e[3] + tb * e[2]]


def _spring_energy(e, ta, tb):
    ea = 0.0 if ta == 1 else ta / (1 - ta) * e[1] ** 2 / 2
    eb = 0.0 if tb == 1 else tb / (1 - tb) * e[2] ** 2 / 2
    return ea + eb


def gen_free(l, ta, tb, z0) -> State:
    """No contact, any clamp: unknowns (kappa_A, P, Q)."""
    def fun(zz):
        e = span([0, 0, 0, zz[0], 0], zz[1], zz[2], l)
        return np.array([e[0] - 1] + _bc(e, zz[2], ta, tb))
    z, res, ok = newton(fun, z0)
    kap, P, Q = z
    u0 = [0, 0, 0, kap, 0]
    e, sol = span(u0, P, Q, l, dense=True)
    s = np.linspace(0, l, 401)
    y = sol.sol(s)[1]
    i = int(np.argmax(y))
    return State(P - kap**2 / 2, P, kap, thrust(e[3], e[2], P, Q), P * np.cos(e[2]) - Q * np.sin(e[2]),
                 e[4] + _spring_energy(e, ta, tb), "none", res=res, ymax=max_abs_y([(u0, P, Q, l)]),
                 z=z, info={"s_peak": s[i], "y_peak": y[i]})


def gen_point_res(z, l, h, ta, tb, closure):
    """Point contact at s_c, any clamp, friction f = P_left - P_right.
    z = (kappa_A, P1, Q1, s_c, N, f); closure: ("free",), ("stick", e2) (excess length e2 of the
    span from the contact to B frozen), ("stick_left", e1) (excess length e1 = s_c - x_c of the span
    from A to the contact frozen) or ("slide", sigma*mu)."""
    kap, P1, Q1, sc, N, f = z[:6]
    c = span([0, 0, 0, kap, 0], P1, Q1, sc)
    e = span(c, P1 - f, Q1 + N, l - sc)
    kind = closure[0]
    if kind == "free":
        close = f
    elif kind == "stick":
        close = (l - sc) - (1 - c[0]) - closure[1]
    elif kind == "stick_left":
        close = sc - c[0] - closure[1]
    else:
        close = f - closure[1] * N
    return np.array([c[1] - h, c[2], e[0] - 1] + _bc(e, Q1 + N, ta, tb) + [close]), c, e


def gen_point_state(z, l, h, ta, tb, closure, res, label) -> State:
    kap, P1, Q1, sc, N, f = z[:6]
    r, c, e = gen_point_res(z, l, h, ta, tb, closure)
    P2, Q2 = P1 - f, Q1 + N
    u0 = [0, 0, 0, kap, 0]
    ymax = max_abs_y([(u0, P1, Q1, sc), (c, P2, Q2, l - sc)])
    return State(P1 - kap**2 / 2, P1, kap, thrust(e[3], e[2], P2, Q2),
                 P2 * np.cos(e[2]) - Q2 * np.sin(e[2]), e[4] + _spring_energy(e, ta, tb), label,
                 (c[0], np.nan), (N, np.nan), f=f, res=res, ymax=ymax, z=z[:6],
                 info={"curv_contact": c[3], "e2": (l - sc) - (1 - c[0]), "e1": sc - c[0], "l": l})


def gen_point_solve(l, h, ta, tb, closure, z0):
    """Newton on the point contact at the inside length l from the guess z0: (z, residual)."""
    z, res, ok = newton(lambda zz: gen_point_res(zz, l, h, ta, tb, closure)[0], z0)
    return z, res


def gen_point(l, h, ta, tb, closure, z0, label) -> State:
    z, res = gen_point_solve(l, h, ta, tb, closure, z0)
    return gen_point_state(z, l, h, ta, tb, closure, res, label)


def gen_point_event(h, ta, tb, closure, z0, event) -> tuple[float, State]:
    """Point contact with l unknown at an event: 'contact' (N = 0: first contact, contact loss) or
    'line' (contact curvature 0 <=> kappa_A = 0, H being conserved on the span A-contact: a simple
    root, and the system is regular there, whereas at fixed l it is singular: with kappa_c = 0 the
    condition theta(s_c) = 0 no longer fixes the contact). z0 = (kappa_A, P1, Q1, s_c, N, f, l);
    returns (l - 1, state)."""
    k = {"contact": 4, "line": 0}[event]

    def fun(zz):
        return np.append(gen_point_res(zz, zz[6], h, ta, tb, closure)[0], zz[k])
    z, res, ok = newton(fun, z0)
    return z[6] - 1, gen_point_state(z, z[6], h, ta, tb, closure, res, "rolling_sliding_point")


def gen_point_slipB(h, ta, tb, closure, z0, FB, label) -> State:
    """Point contact while B slips: the inside length l is unknown and F_B = P_B - kappa_B^2/2 = FB
    (+-F_Bmax) closes the system. z0 = (kappa_A, P1, Q1, s_c, N, f, l); info["l"] is the length."""
    def fun(zz):
        r, _, e = gen_point_res(zz, zz[6], h, ta, tb, closure)
        return np.append(r, thrust(e[3], e[2], zz[1] - zz[5], zz[2] + zz[4]) - FB)
    z, res, _ = newton(fun, z0)
    return gen_point_state(z, z[6], h, ta, tb, closure, res, label)
