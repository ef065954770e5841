"""Exact elastica along a quasi-static load path (continuation in Delta_lA).

Frictionless walls: the state depends only on the length l = 1 + dlA - dlB inside the channel.
Rigid clamp: free (closed form), symmetric point contact, symmetric line contact, up to the
clamped-clamped buckling of the flat segment (P b^2 = 4 pi^2, where the computed range ends).
Elastic clamp: free and off-centre point contact, up to the start of line contact (line contact
with an elastic clamp is not computed). Wall friction (_friction; B stuck, FBmax = inf): point
contact tracked incrementally by a return mapping on the slip of the material at the contact
(rolling_point: e2, the excess length of the span between the contact and B, frozen;
rolling_sliding_point: f = sign(d e2) mu N); see the section "wall friction" below. Validated for
the rigid clamp (tests/theory/test_friction.py, tests/test_validation_friction.py).
Friction capacity F_Bmax at B (frictionless walls only): B is stuck while F_B < F_Bmax; at
F_B = F_Bmax the rod slides out with a frozen shape (dlB grows one to one with dlA).
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from . import linear, patterns as pt
from .curve import NOT_COMPUTED, TheoryCurve, clamp_weights, empty_rows, transition

PI = np.pi
TOL_N = 1e-9  # contact force / friction-cone tolerance relative to the force scale 1/h^0 (EI/L^2)


# ----------------------------------------------------------------------------- frictionless path
class _Path:
    """Frictionless equilibria as a function of the inside length; caches the transitions."""

    def __init__(self, h, ta, tb):
        self.h, self.ta, self.tb = h, ta, tb
        self.rigid = ta == 1 and tb == 1
        self.events = self._rigid_events() if self.rigid else self._elastic_events()
        self.z = {}

    def _rigid_events(self):
        h = self.h
        d1 = pt.rigid_first_contact(h)
        d2, s2 = pt.point_to_line(h, [16 * PI**2, -32 * PI**2 * h, 1 + 3 * h**2])
        d3g = 1.5 * d2
        d3, s3 = pt.secondary_buckling(h, [36 * PI**2, -108 * PI**2 * h, 1 / 3 + d3g / 2, 1 + d3g])
        FA1 = pt.rigid_free(d1).FA
        return [transition(d1, FA1, "none", "rolling_sliding_point", "first_contact"),
                transition(d2, s2.FA, "rolling_sliding_point", "sliding_line", "point_to_line"),
                transition(d3, s3.FA, "sliding_line", NOT_COMPUTED, "secondary_buckling")]

    def _elastic_events(self):
        h, ta, tb = self.h, self.ta, self.tb
        lin = linear._elastic_table(h, ta, tb)
        d1g = h**2 * lin["e_mode"]
        free = pt.gen_free(1 + d1g, ta, tb, self._free_guess(d1g))
        z0 = [free.kappaA, free.PA, free.z[2], free.info["s_peak"], 0.0, 0.0, 1 + d1g]
        d1, s1 = pt.gen_point_event(h, ta, tb, ("free",), z0, "contact")
        self.z_contact = s1.z
        # continue the point contact until kappa_A changes sign, then locate kappa_A = 0
        z, d, step = s1.z, d1, 0.25 * h**2
        while True:
            s = pt.gen_point(1 + d + step, h, ta, tb, ("free",), z, "rolling_sliding_point")
            if s.kappaA < 0 or s.cN[0] < 0 or d > 20 * h**2:
                break
            z, d = s.z, d + step
        d2, s2 = pt.gen_point_event(h, ta, tb, ("free",), np.r_[z, 1 + d + step / 2], "line")
        return [transition(d1, s1.FA, "none", "rolling_sliding_point", "first_contact"),
                transition(d2, s2.FA, "rolling_sliding_point", NOT_COMPUTED, "point_to_line")]

    def _free_guess(self, dlA):
        k = linear.buckling_k(*(np.inf if t == 1 else t / (1 - t) for t in (self.ta, self.tb)))
        mode, _ = linear._free_mode(k, self.ta, self.tb)
        a = np.sqrt(dlA / linear._span_integrals(k, mode, 1.0)[0])
        b0 = linear._basis(k, 0.0)
        return [a * b0[2] @ mode, k**2, -a * (b0[3] + k**2 * b0[1]) @ mode]

    def limits(self):
        return [t["dlA"] for t in self.events]

    def state(self, e):
        """Equilibrium at excess length e = l - 1 (continuation from the last call per pattern)."""
        h, lim = self.h, self.limits()
        if e <= 0:
            return pt.straight()
        if e > lim[-1]:
            return None
        l = 1 + e
        if e <= lim[0]:
            if self.rigid:
                return pt.rigid_free(e)
            s = pt.gen_free(l, self.ta, self.tb, self.z.get("free", self._free_guess(e)))
            self.z["free"] = s.z
            return s
        if e <= lim[1]:
            if self.rigid:
                s = pt.sym_point(l, h, self.z.get("point", self._lin_point_guess(e)))
            else:
                s = pt.gen_point(l, h, self.ta, self.tb, ("free",), self.z.get("point", self.z_contact),
                                 "rolling_sliding_point")
            self.z["point"] = s.z
            return s
        s = pt.sym_line(l, h, self.z.get("line", self._lin_line_guess(e)))
        self.z["line"] = s.z
        return s

    def _lin_point_guess(self, e):
        h = self.h
        phi = linear._rigid_point_phi(h, min(max(e * PI**2 * h**2 / 4 / self.limits()[0], 0),
                                             3 * h**2))
        k = 4 * phi
        C = h / (2 * (np.sin(phi) - phi * np.cos(phi)))
        return [C * k**2 * np.sin(phi), k**2, C * k**3 * np.cos(phi)]

    def _lin_line_guess(self, e):
        h = self.h
        k = min(4 * PI * e / (3 * h**2), 6 * PI)
        return [k**2, -k**3 * h / (2 * PI), 2 * PI / k + e / 2]


def _fill(rows, i, s: pt.State, h):
    rows["FA"][i], rows["PA"][i], rows["kappaA"][i] = s.FA, s.PA, s.kappaA
    rows["FB"][i], rows["PB"][i], rows["energy"][i] = s.FB, s.PB, s.U
    rows["pattern"][i], rows["contact_x"][i], rows["contact_N"][i] = s.pattern, s.cx, s.cN
    rows["friction"][i], rows["residual"][i], rows["penetration"][i] = s.f, s.res, s.ymax - h


def _frictionless(h, path_dlA, ta, tb, FBmax):
    path = _Path(h, ta, tb)
    rows = empty_rows(path_dlA.size)
    trans = list(path.events)
    if np.isinf(FBmax):
        order = np.argsort(path_dlA, kind="stable")  # reversible: continuation in sorted order
        for i in order:
            s = path.state(path_dlA[i])
            if s is not None:
                _fill(rows, i, s, h)
        return rows, trans
    e_star = _protrusion_excess(path, FBmax)
    dlB, e_prev = 0.0, 0.0
    for i, d in enumerate(path_dlA):
        e = d - dlB
        if e >= e_star:  # B slips out: the shape is frozen at e_star
            if e_prev < e_star:
                trans.append(transition(dlB + e_star, FBmax, "stuck", "slipping", "protrusion"))
            e = e_star
            dlB = d - e_star
        elif e < 0:  # pulled back in while straight: tension F_Bmax
            e, dlB = 0.0, d
        s = path.state(e)
        if s is not None:
            if e == 0 and d < path_dlA[max(i - 1, 0)]:
                s.FA = s.FB = s.PA = s.PB = -FBmax
            elif e == e_star and e_star == 0:
                s.FA = s.FB = s.PA = s.PB = FBmax
            _fill(rows, i, s, h)
        rows["dlB"][i], e_prev = dlB, e
    return rows, trans


def _protrusion_excess(path, FBmax):
    """Smallest e with F(e) = F_Bmax on the loading path (0 if the straight rod slips first)."""
    Fcr = path.state(1e-12 * path.h**2).FA
    if FBmax <= Fcr:
        return 0.0
    es = np.linspace(0, path.limits()[-1], 41)[1:]
    F = np.array([path.state(e).FA for e in es])
    j = np.flatnonzero(F >= FBmax)
    if j.size == 0:
        return np.inf
    j = j[0]
    lo = es[j - 1] if j > 0 else 1e-12
    return brentq(lambda e: path.state(e).FA - FBmax, lo, es[j], xtol=1e-14)


# ----------------------------------------------------------------------------- wall friction
# Kinematics of the point contact (B stuck, dlB = 0). Material enters at A, so the material at
# arclength s from A has the label S = s - dlA. With the contact at arclength s_c and abscissa x_c
# on the wall (theta = 0 there) the material at the contact moves along the wall with velocity
#     v_slip = dx_c - dS_c = d(x_c - s_c + dlA) = d e2,   e2 = (l - s_c) - (1 - x_c),
# the excess length of the span between the contact and B. Rolling without slip freezes e2
# (closure ("stick", e2)); rolling+sliding has f = sigma mu N with sigma = sign(d e2): the wall's
# friction on the rod is -f along x (shooting.py), so f > 0 opposes a slip toward B.
# Tracking is a return mapping per load step: the stick trial (e2 frozen at its value at the end
# of the previous step) is accepted if |f| <= mu N; otherwise the contact slides with
# sigma = sign(f_trial), and the slide solution must then move e2 in the direction sigma.
# F_A = P1 - kappa_A^2/2, F_B = P2 - kappa_B^2/2 (rigid clamp), so F_A - F_B = f.
TOL_F = 1e-7  # friction-cone and slip-direction tolerances (EI/L^2, L)
TOL_PEN = 1e-9  # penetration tolerance (L)


class FrictionStateError(RuntimeError):
    """A tracked state violates residual, penetration, N >= 0, |f| <= mu N or the slip direction."""


def _check(s, h, mu, where):
    N, f = s.cN[0], s.f
    bad = []
    if not s.res < 1e-8:
        bad.append(f"residual {s.res:.2e}")
    if s.ymax - h > TOL_PEN:
        bad.append(f"penetration {s.ymax - h:.2e}")
    if N < -TOL_F:
        bad.append(f"N = {N:.3e} < 0")
    if abs(f) > mu * N + TOL_F * (1 + abs(N)):
        bad.append(f"|f| = {abs(f):.6e} > mu N = {mu * N:.6e}")
    if bad:
        raise FrictionStateError(f"{where}: " + ", ".join(bad))


def _stick_onset_ratio(h, ta, tb, z_c, l1, e2):
    """|f|/N of the stick branch as it leaves the first-contact state (N = 0 there)."""
    dl = 1e-6 * h**2
    s = pt.gen_point(l1 + dl, h, ta, tb, ("stick", e2), z_c, "rolling_point")
    return abs(s.f) / s.cN[0], s


def _cone_event(h, ta, tb, e2, sigma, mu, z, l0, l1):
    """l between l0 and l1 where the stick branch (e2 frozen, continued from z at l0) reaches
    f = sigma mu N (signed: no trivial root at N = f = 0); bracketed on g = sigma f - mu N."""
    ls = np.linspace(l0, l1, max(2, int(np.ceil(abs(l1 - l0) / (MAX_SUBSTEP * h**2))) + 1))
    zs, gs = [np.asarray(z, float)], []
    for l in ls:
        s = pt.gen_point(l, h, ta, tb, ("stick", e2), zs[-1], "rolling_point")
        zs.append(s.z)
        gs.append(sigma * s.f - mu * s.cN[0])
        if gs[-1] > 0:
            break
    k = len(gs) - 1
    if k == 0 or gs[-1] <= 0:
        return ls[k]
    za = zs[k]  # the state at ls[k - 1]

    def g(l):
        s = pt.gen_point(l, h, ta, tb, ("stick", e2), za, "rolling_point")
        return sigma * s.f - mu * s.cN[0]
    return brentq(g, min(ls[k - 1], ls[k]), max(ls[k - 1], ls[k]), xtol=1e-15)


def _slip_stop_event(h, ta, tb, sigma, mu, z, l0, l1, reversed_path):
    """Where the slip velocity vanishes between l0 and l1 while sliding: at a reversal of the load
    path it is the turning point l0; otherwise the extremum of e2 along the slide branch."""
    if reversed_path:
        return l0
    from scipy.optimize import minimize_scalar

    def neg(l):
        return -sigma * pt.gen_point(l, h, ta, tb, ("slide", sigma * mu), z, "").info["e2"]
    return minimize_scalar(neg, bounds=(min(l0, l1), max(l0, l1)), method="bounded",
                           options={"xatol": 1e-14}).x


MAX_SUBSTEP = 0.025  # continuation sub-step in l (units of h^2): keeps Newton on the tracked branch


def _solve(h, ta, tb, closure, z, l0, l1, label):
    """Point-contact state at l1 by continuation from the state z at l0 (sub-steps of at most
    MAX_SUBSTEP h^2: a full load step from a distant guess can converge to another equilibrium)."""
    n = max(1, int(np.ceil(abs(l1 - l0) / (MAX_SUBSTEP * h**2))))
    for l in np.linspace(l0, l1, n + 1)[1:]:
        s = pt.gen_point(l, h, ta, tb, closure, z, label)
        z = s.z
    return s


def _friction(h, path_dlA, ta, tb, mu):
    """Point contact with Coulomb friction mu (B stuck), tracked step by step along the dlA path."""
    path = _Path(h, ta, tb)
    rows = empty_rows(path_dlA.size)
    d1 = path.events[0]["dlA"]
    if path.rigid:
        s = path.state(d1)
        z_c = np.r_[s.z, (1 + d1) / 2, 0.0, 0.0]
    else:
        z_c = np.asarray(path.z_contact[:6], float)
    l1 = 1 + d1
    e2_c = pt.gen_point_state(z_c, l1, h, ta, tb, ("free",), 0.0, "").info["e2"]
    ratio, _ = _stick_onset_ratio(h, ta, tb, z_c, l1, e2_c)
    onset = "rolling_point" if ratio <= mu else "rolling_sliding_point"
    trans = []
    mode, z, e2, sigma, d_prev = "free", z_c, e2_c, 0.0, None
    for i, d in enumerate(path_dlA):
        l = 1 + d
        rev = i >= 2 and (path_dlA[i - 1] - path_dlA[i - 2]) * (d - path_dlA[i - 1]) < 0
        if mode == "free" or d <= d1:
            if d > d1 and mode == "free":  # contact made within this step
                trans.append(transition(d1, path.events[0]["FA"], "none", onset, "first_contact"))
                mode, z, e2, l_prev, sigma = ("stick" if onset == "rolling_point" else "slide"), z_c, e2_c, l1, 0.0
            else:
                if mode != "free":  # contact lost within this step (N reached 0 at d1)
                    label = "rolling_point" if mode == "stick" else "rolling_sliding_point"
                    trans.append(transition(d1, path.events[0]["FA"], label, "none", "contact_loss"))
                    mode = "free"
                _fill(rows, i, path.state(d), h)
                d_prev = d
                continue
        else:
            l_prev = 1 + d_prev
        # stick trial: the material at the contact does not move along the wall
        st = _solve(h, ta, tb, ("stick", e2), z, l_prev, l, "rolling_point")
        if abs(st.f) <= mu * st.cN[0] + TOL_F * (1 + abs(st.cN[0])) and st.cN[0] >= -TOL_F:
            if mode == "slide":
                lx = _slip_stop_event(h, ta, tb, sigma, mu, z, l_prev, l, rev)
                sx = pt.gen_point(lx, h, ta, tb, ("slide", sigma * mu), z, "rolling_sliding_point")
                trans.append(transition(lx - 1, sx.FA, "rolling_sliding_point", "rolling_point",
                                        "slip_to_stick"))
            mode, s = "stick", st
        else:
            sig_new = float(np.sign(st.f))
            z0 = z
            l0 = l_prev
            if mode == "slide" and sigma != 0 and sig_new != sigma:  # the whole stick range lies in this step
                lx = _slip_stop_event(h, ta, tb, sigma, mu, z, l_prev, l, rev)
                sx = _solve(h, ta, tb, ("slide", sigma * mu), z, l_prev, lx, "rolling_sliding_point")
                trans.append(transition(lx - 1, sx.FA, "rolling_sliding_point", "rolling_point",
                                        "slip_to_stick"))
                mode = "stick"
            if mode == "stick":  # slip starts where the stick branch meets the cone f = sigma mu N
                lx = _cone_event(h, ta, tb, e2, sig_new, mu, z, l_prev, l)
                sx = _solve(h, ta, tb, ("stick", e2), z, l_prev, lx, "rolling_point")
                trans.append(transition(lx - 1, sx.FA, "rolling_point", "rolling_sliding_point",
                                        "stick_to_slip"))
                z0, l0 = sx.z, lx
            sigma = sig_new
            s = _solve(h, ta, tb, ("slide", sigma * mu), z0, l0, l, "rolling_sliding_point")
            if sigma * (s.info["e2"] - e2) < -TOL_F * 1e-3 and s.cN[0] >= 0:
                raise FrictionStateError(f"dlA = {d:.6g}: sliding with sigma = {sigma:+.0f} moves the "
                                         f"contact material the other way (d e2 = {s.info['e2'] - e2:.3e})")
            mode = "slide"
        label = s.pattern
        if s.cN[0] < -TOL_F:  # contact lost inside the step
            closure = ("stick", e2) if mode == "stick" else ("slide", sigma * mu)
            dl, se = pt.gen_point_event(h, ta, tb, closure, np.r_[z, l_prev], "contact")
            trans.append(transition(dl, se.FA, label, "none", "contact_loss"))
            mode = "free"
            _fill(rows, i, path.state(d), h)
            d_prev = d
            continue
        if s.kappaA < 0:  # the contact curvature has crossed zero: line contact (not computed)
            closure = ("stick", e2) if mode == "stick" else ("slide", sigma * mu)
            dl, se = pt.gen_point_event(h, ta, tb, closure, np.r_[z, l_prev], "line")
            trans.append(transition(dl, se.FA, label, NOT_COMPUTED, "point_to_line"))
            break
        _check(s, h, mu, f"dlA = {d:.6g} ({label})")
        _fill(rows, i, s, h)
        z, e2, d_prev = s.z, s.info["e2"], d
    return rows, trans


# ----------------------------------------------------------------------------- public entry
def elastica_curve(h: float, dlA, alpha: float = np.inf, beta: float = np.inf, mu1: float = 0.0,
                   FBmax: float = np.inf, unload: bool = False) -> TheoryCurve:
    """Exact elastica F_A(Delta_lA) along the path dlA (nondimensional, EI = L = 1).

    h: half channel width (walls y = +-h); dlA: fed lengths in path order (unload=True appends the
    reversed path back to the first value); alpha, beta: clamp spring stiffnesses (EI/L^3, EI/L;
    inf = rigid); mu1: wall friction coefficient; FBmax = 2 mu_B F1: friction capacity of the clamp
    (EI/L^2; frictionless walls only: mu1 > 0 with finite FBmax raises NotImplementedError).
    With mu1 > 0 the path is tracked in the given order (history dependent); a state violating
    the checks (residual, penetration, N >= 0, |f| <= mu1 N, slip direction) raises
    FrictionStateError. Forces are compressive positive, in EI/L^2.
    States beyond the computed range (secondary buckling of the flat segment; line contact with
    an elastic clamp or with friction) have pattern NOT_COMPUTED and nan values.
    """
    if not h > 0:
        raise ValueError(f"h must be > 0, got {h}")
    if mu1 < 0:
        raise ValueError(f"mu1 must be >= 0, got {mu1}")
    ta, tb = clamp_weights(alpha, beta)
    path = np.atleast_1d(np.asarray(dlA, dtype=float))
    if unload:
        path = np.r_[path, path[::-1][1:]]
    if mu1 > 0:
        if not np.isinf(FBmax):
            raise NotImplementedError("wall friction with a slipping clamp (finite FBmax) is not computed")
        rows, trans = _friction(h, path, ta, tb, mu1)
    else:
        rows, trans = _frictionless(h, path, ta, tb, FBmax)
    return TheoryCurve(dlA=path, transitions=sorted(trans, key=lambda t: t["dlA"]) if mu1 == 0
                       else trans, **rows)
