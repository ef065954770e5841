"""Exact elastica along a quasi-static load path (continuation in Delta_lA).

Frictionless walls: the state depends only on the length l = 1 + dlA - dlB inside the channel.
Rigid clamp: free (closed form), symmetric point contact, symmetric line contact, up to the
clamped-clamped buckling of the flat segment (P b^2 = 4 pi^2, where the computed range ends).
Elastic clamp: free and off-centre point contact, up to its end: the start of line contact
(point_to_line, kappa_A = 0), a second contact where the rod reaches a wall away from the contact
(penetration: for soft transverse springs the clamped end B reaches the far wall first), or the
loss of the contact (contact_loss); none of what follows is computed. An end the continuation
cannot reach is reported as 'not_found' where the computed range stops.
Friction capacity F_Bmax at B, frictionless walls: B is stuck while F_B < F_Bmax; at F_B = F_Bmax
the rod slides out with a frozen shape (dlB grows one to one with dlA); pulled back in (tension
F_Bmax) once the straight rod would have to stretch.
Wall friction (_friction), any clamp, B stuck or slipping: point contact tracked incrementally by
a return mapping on the slip of the material at the contact (rolling_point: the slip u frozen;
rolling_sliding_point: f = sign(du) mu N) and on the slip of B (stuck: dlB frozen, |F_B| <= F_Bmax;
slipping: F_B = F_Bmax, the inside length l unknown); see the section "wall friction" below.
Validated against the simulator in tests/test_validation_friction.py (B stuck: rigid and elastic
clamp) and tests/test_validation_clamp_friction.py (B slipping); the energy balance with friction
(work at A = stored energy + wall and clamp dissipation) in tests/theory/test_friction_clamp.py.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from . import linear, patterns as pt
from .curve import NOT_COMPUTED, TheoryCurve, clamp_weights, empty_rows, transition

PI = np.pi
RES_MAX = 1e-8  # largest accepted shooting residual (max-norm of conditions in L, rad, EI/L^2)
TOL_F = 1e-7  # contact-force, friction-cone and slip-direction tolerances (EI/L^2, L)
TOL_PEN = 1e-9  # penetration tolerance (L)
TOL_B = 1e-9  # F_B = F_Bmax tolerance, relative to F_Bmax
MAX_SUBSTEP = 0.025  # continuation sub-step in l (units of h^2): keeps Newton on the tracked branch
SCAN_MIN_STEP = 1e-3  # the scan for the end of point contact halves a step down to this (h^2)
SCAN_MAX = 20.0  # the scan stops at this dlA (h^2): end of the point contact not found
LINE_SCAN_STEP = 0.1  # continuation step of the line contact toward secondary buckling (h^2)


class ElasticaStateError(RuntimeError):
    """A computed state fails its checks: shooting residual, penetration, N >= 0 (with wall
    friction also |f| <= mu N, the slip directions and |F_B| <= F_Bmax: FrictionStateError)."""


class FrictionStateError(ElasticaStateError):
    """A state tracked with wall friction fails its checks (see ElasticaStateError)."""


def _check(s, h, mu, where, FBmax=np.inf, B_slip=False):
    """Raise if the state s fails its checks (FrictionStateError if mu > 0, else
    ElasticaStateError). N and f are checked where there is a wall contact (N not nan)."""
    N, f = s.cN[0], s.f
    bad = []
    if not s.res < RES_MAX:
        bad.append(f"residual {s.res:.2e}")
    if s.ymax - h > TOL_PEN:
        bad.append(f"penetration {s.ymax - h:.2e}")
    if np.isfinite(N) and N < -TOL_F:
        bad.append(f"N = {N:.3e} < 0")
    if np.isfinite(N) and abs(f) > mu * N + TOL_F * (1 + abs(N)):
        bad.append(f"|f| = {abs(f):.6e} > mu N = {mu * N:.6e}")
    if B_slip and abs(s.FB - FBmax) > TOL_B * (1 + FBmax) * 10:
        bad.append(f"B slips with F_B = {s.FB:.9g} != F_Bmax = {FBmax:.9g}")
    if not B_slip and abs(s.FB) > FBmax * (1 + TOL_B) + TOL_F:
        bad.append(f"B stuck with |F_B| = {abs(s.FB):.9g} > F_Bmax = {FBmax:.9g}")
    if bad:
        raise (FrictionStateError if mu > 0 else ElasticaStateError)(f"{where}: " + ", ".join(bad))


def _solve(h, ta, tb, closure, z, l0, l1, label):
    """Point-contact state at l1 by continuation from the state z at l0 (sub-steps of at most
    MAX_SUBSTEP h^2: a full load step from a distant guess can converge to another equilibrium);
    its residual is the largest over the sub-steps, so a failed sub-step fails the state."""
    n = max(1, int(np.ceil(abs(l1 - l0) / (MAX_SUBSTEP * h**2))))
    res = 0.0
    for l in np.linspace(l0, l1, n + 1)[1:-1]:
        z, r = pt.gen_point_solve(l, h, ta, tb, closure, z)
        res = max(res, r)
    s = pt.gen_point(l1, h, ta, tb, closure, z, label)
    s.res = max(s.res, res)
    return s


def _label(closure):
    """Pattern of a point-contact closure: the material at the contact sticks or slips (free:
    frictionless, it slips freely)."""
    return "rolling_point" if closure[0].startswith("stick") else "rolling_sliding_point"


# ----------------------------------------------------------------------------- end of point contact
def _range_indicators(s, h):
    """Indicators of the point-contact range, >= 0 inside it; each end is the root of one:
    'point_to_line': kappa_A (H is conserved on the span A-contact, theta = 0 at both ends, so the
    contact curvature is -kappa_A and vanishes with it: a flat segment forms); 'contact_loss': N;
    'penetration': h + TOL_PEN/2 - max|y| (the rod reaches a wall away from the contact: a second
    contact, pattern 'multiple')."""
    return {"point_to_line": s.kappaA, "contact_loss": s.cN[0], "penetration": h + TOL_PEN / 2 - s.ymax}


def _range_end(h, ta, tb, closure, z0, l0, l1, s1):
    """The end of the point contact nearest to l0 on the branch `closure` between the inside
    lengths l0 (admissible state z0) and l1 (converged state s1, or ElasticaStateError), or None
    if s1 is inside the range; l1 < l0 is allowed. Returns (event, l, state).

    point_to_line is solved with l unknown and kappa_A = 0 imposed (pt.gen_point_event, regular
    there) from the guess interpolated between z0 and s1. The point-contact system at fixed l is
    singular at that event (theta(s_c) = 0 no longer fixes s_c), so the sign of kappa_A of a state
    next to it, and with it the bracket, is uncertain: the located l must lie within the step
    widened by its own length on either side. contact_loss and penetration are the roots of their
    indicators (_range_indicators, brentq on states continued from z0) inside the step, searched
    before the point_to_line end if that is crossed too. A located end must be converged and in
    that interval, or ElasticaStateError: never an end far from the step."""
    label = _label(closure)

    def at(l):
        q = _solve(h, ta, tb, closure, z0, l0, l, label)
        if not q.res < RES_MAX:
            raise ElasticaStateError(f"l = {l:.12g}: point contact not converged (residual {q.res:.2e}) "
                                     "while locating the end of the point contact")
        return q
    if not s1.res < RES_MAX:
        raise ElasticaStateError(f"l = {l1:.12g}: point contact not converged (residual {s1.res:.2e})")
    crossed = [k for k, g in _range_indicators(s1, h).items() if g < 0]
    if not crossed:
        return None
    end = None, l1, s1
    if "point_to_line" in crossed:
        w = z0[0] / (z0[0] - s1.z[0])
        guess = np.r_[z0 + w * (s1.z - z0), l0 + w * (l1 - l0)]
        d, se = pt.gen_point_event(h, ta, tb, closure, guess, "line")
        if not (se.res < RES_MAX and abs(1 + d - (l0 + l1) / 2) <= 1.5 * abs(l1 - l0)):
            raise ElasticaStateError(f"point -> line between l = {l0:.12g} and {l1:.12g} not located "
                                     f"(l = {1 + d:.12g}, residual {se.res:.2e})")
        se.pattern = label
        end = "point_to_line", 1 + d, se
    for k in crossed:
        if k == "point_to_line" or _range_indicators(end[2], h)[k] >= 0:
            continue

        def g(l, k=k, end=end):
            return _range_indicators(end[2] if l == end[1] else at(l), h)[k]
        l = l0 if g(l0) <= 0 else brentq(g, min(l0, end[1]), max(l0, end[1]), xtol=1e-15)
        end = k, l, at(l)
    return end


# ----------------------------------------------------------------------------- frictionless path
class _Path:
    """Frictionless equilibria as a function of the inside length; caches the transitions and, in
    z, the last state per pattern as the next guess (elastic clamp: with its e or l, to rescale or
    continue from it)."""

    def __init__(self, h, ta, tb):
        self.h, self.ta, self.tb = h, ta, tb
        self.rigid = ta == 1 and tb == 1
        self.events = self._rigid_events() if self.rigid else self._elastic_events()
        self.z = {}

    def _rigid_events(self):
        h = self.h
        d1 = pt.rigid_first_contact(h)
        d2, s2 = pt.point_to_line(h, [16 * PI**2, -32 * PI**2 * h, 1 + 3 * h**2])
        _check(s2, h, 0.0, f"point -> line at dlA = {d2:.6g}")
        d3, s3 = self._secondary_buckling(d2, s2)
        _check(s3, h, 0.0, f"secondary buckling at dlA = {d3:.6g}")
        FA1 = pt.rigid_free(d1).FA
        return [transition(d1, FA1, "none", "rolling_sliding_point", "first_contact"),
                transition(d2, s2.FA, "rolling_sliding_point", "sliding_line", "point_to_line"),
                transition(d3, s3.FA, "sliding_line", NOT_COMPUTED, "secondary_buckling")]

    def _secondary_buckling(self, d2, s2):
        """(dlA, state) where the symmetric line contact's flat buckles (P b^2 = 4 pi^2), from the
        linear theory's guess; where that misses (h >~ 0.2: the guess 1.5 d2 lies short of 4.8 h^2), from
        the line contact continued from the point-to-line state (d2, s2) in steps of LINE_SCAN_STEP h^2
        until its flat's indicator P b^2 - 4 pi^2 turns positive."""
        h = self.h
        d3g = 1.5 * d2
        d3, s3 = pt.secondary_buckling(h, [36 * PI**2, -108 * PI**2 * h, 1 / 3 + d3g / 2, 1 + d3g])
        if s3.res < RES_MAX:
            return d3, s3
        z, d = [s2.z[1], s2.z[2], (1 + d2) / 2], d2
        while d < SCAN_MAX * h**2:
            d += LINE_SCAN_STEP * h**2
            s = pt.sym_line(1 + d, h, z)
            _check(s, h, 0.0, f"line contact at dlA = {d:.6g}")
            z = s.z
            if s.info["sb"] > 0.0:
                return pt.secondary_buckling(h, [*z, 1 + d])
        raise ElasticaStateError(f"h = {h:g}: no secondary buckling of the line contact below {SCAN_MAX:g} h^2")

    def _elastic_events(self):
        h, ta, tb = self.h, self.ta, self.tb
        k, mode, e_mode = self._mode()
        d1g = h**2 * e_mode
        free = pt.gen_free(1 + d1g, ta, tb, self._free_guess(d1g))
        if free.info["s_peak"] == 1 + d1g:  # the highest sampled point of the rod is B (s = l)
            raise ElasticaStateError(f"clamp weights ({ta:.6g}, {tb:.6g}): the free rod sways and first "
                                     "reaches the wall at the clamp end B; contact at B is not computed")
        z0 = [free.kappaA, free.PA, free.z[2], free.info["s_peak"], 0.0, 0.0, 1 + d1g]
        d1, s1 = pt.gen_point_event(h, ta, tb, ("free",), z0, "contact")
        _check(s1, h, 0.0, f"first contact at dlA = {d1:.6g}")
        self.z_contact = s1.z
        return [transition(d1, s1.FA, "none", "rolling_sliding_point", "first_contact"),
                self._point_end(s1, d1)]

    def _point_end(self, s, d):
        """The transition that ends the frictionless point contact (elastic clamp; the line contact
        that may follow is not computed): scanned from first contact (state s at dlA = d) in steps
        of MAX_SUBSTEP h^2, located by _range_end (point_to_line, contact_loss or penetration).
        A step that does not converge is halved down to SCAN_MIN_STEP h^2; if it still fails, or
        SCAN_MAX h^2 is passed, the end is 'not_found' and the computed range stops at the last
        converged state."""
        h, ta, tb = self.h, self.ta, self.tb
        step = MAX_SUBSTEP * h**2
        while d < SCAN_MAX * h**2 and step >= SCAN_MIN_STEP * h**2:
            s1 = pt.gen_point(1 + d + step, h, ta, tb, ("free",), s.z, "rolling_sliding_point")
            if not s1.res < RES_MAX:
                step /= 2
                continue
            end = _range_end(h, ta, tb, ("free",), s.z, 1 + d, 1 + d + step, s1)
            if end is not None:
                event, le, se = end
                _check(se, h, 0.0, f"{event} at dlA = {le - 1:.6g}")
                return transition(le - 1, se.FA, "rolling_sliding_point", NOT_COMPUTED, event)
            s, d, step = s1, d + step, min(2 * step, MAX_SUBSTEP * h**2)
        return transition(d, s.FA, "rolling_sliding_point", NOT_COMPUTED, "not_found")

    def _mode(self):
        """Linear buckling mode of the elastic clamp: (k, coefficients with max |y| = 1,
        dlA per unit amplitude^2)."""
        k = linear.buckling_k(*(np.inf if t == 1 else t / (1 - t) for t in (self.ta, self.tb)))
        mode, _ = linear._free_mode(k, self.ta, self.tb)
        return k, mode, linear._span_integrals(k, mode, 1.0)[0]

    def _free_guess(self, dlA):
        k, mode, e_mode = self._mode()
        a = np.sqrt(dlA / e_mode)
        b0 = linear._basis(k, 0.0)
        return [a * b0[2] @ mode, k**2, -a * (b0[3] + k**2 * b0[1]) @ mode]

    def _free_predictor(self, e):
        """Guess (kappa_A, P, Q) for the free elastic-clamp state at excess length e: the last free
        state with its amplitude rescaled (kappa_A and Q grow as sqrt(e), P stays near the buckling
        load), or the linear mode. Reusing the last state as it is fails from a near-straight one:
        the straight rod then nearly solves the problem (residual e) and Newton stays there."""
        if "free" not in self.z:
            return self._free_guess(e)
        e0, z0 = self.z["free"]
        r = np.sqrt(e / e0)
        return [z0[0] * r, z0[1], z0[2] * r]

    def limits(self):
        return [t["dlA"] for t in self.events]

    def state(self, e):
        """Equilibrium at excess length e = l - 1 (continuation from the last call per pattern),
        checked (_check: ElasticaStateError if it fails); None beyond the computed range."""
        s = self._state(e)
        if s is not None:
            _check(s, self.h, 0.0, f"excess length {e:.6g} ({s.pattern})")
        return s

    def _state(self, e):
        """The unchecked equilibrium of state(e)."""
        h, lim = self.h, self.limits()
        if e <= 0:
            return pt.straight()
        if e > lim[-1]:
            return None
        l = 1 + e
        if e <= lim[0]:
            if self.rigid:
                return pt.rigid_free(e)
            s = pt.gen_free(l, self.ta, self.tb, self._free_predictor(e))
            self.z["free"] = (e, s.z)
            return s
        if e <= lim[1]:
            if self.rigid:
                s = pt.sym_point(l, h, self.z.get("point", self._lin_point_guess(e)))
                self.z["point"] = s.z
            else:  # continued from the last point-contact state (first: the first contact)
                l0, z0 = self.z.get("point", (1 + lim[0], self.z_contact))
                s = _solve(h, self.ta, self.tb, ("free",), z0, l0, l, "rolling_sliding_point")
                self.z["point"] = (l, s.z)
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
            rows["B_state"][i] = "slipping"
        elif e < 0:  # pulled back in while straight: tension F_Bmax
            e, dlB = 0.0, d
            rows["B_state"][i] = "slipping"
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
# Kinematics of the point contact. Material enters at A, so the material at arclength s from A has
# the label S = s - dlA (whether B is stuck or slips). With the contact at arclength s_c and
# abscissa x_c on the wall (theta = 0 there) the material at the contact moves along the wall with
#     v_slip = dx_c - dS_c = du,   u = x_c - s_c + dlA = dlA - e1 = e2 + dlB,
# where e1 = s_c - x_c and e2 = (l - s_c) - (1 - x_c) are the excess lengths of the spans A-contact
# and contact-B (e1 + e2 = l - 1 = dlA - dlB). Rolling without slip freezes u: with B stuck that is
# e2 frozen (closure ("stick", e2)), with B slipping e1 = dlA - u (closure ("stick_left", e1)).
# Rolling+sliding has f = sigma mu N with sigma = sign(du): the wall's friction on the rod is -f
# along x (shooting.py), so f > 0 opposes a slip toward B.
# Clamp B: stuck while |F_B| <= F_Bmax (l = 1 + dlA - dlB with dlB frozen); slipping, F_B = F_Bmax
# closes the system for the unknown l (gen_point_slipB) and dlB = 1 + dlA - l grows. A slipping
# clamp moves the material through the whole channel: with the contact sliding (f = mu N) both
# conditions fix the state, whose shape is then frozen (u grows one to one with dlA, like dlB).
# Tracking is a return mapping per load step: the stick trial (u frozen, B stuck) is accepted if
# |f| <= mu N and F_B <= F_Bmax; otherwise the contact slides with sigma = sign(f_trial), and the
# slide solution must then move u in the direction sigma. If F_B then exceeds F_Bmax, the point on
# the step's branch where F_B = F_Bmax is located and the rest of the step is tracked with B
# slipping (stick trial first, then slide). Events inside a step are located, not stepped.
# F_A = P1 - kappa_A^2/2 and F_B = P_B - kappa_B^2/2 (the thrusts: -H at A and B), so F_A - F_B = f.
def _stick_onset_ratio(h, ta, tb, z_c, l1, e2):
    """|f|/N of the stick branch as it leaves the first-contact state (N = 0 there), evaluated
    1e-6 h^2 past it (f and N both grow linearly from 0: the ratio is their slope ratio, to
    O(1e-6)); FrictionStateError unless that state converged with N > 0."""
    dl = 1e-6 * h**2
    s = pt.gen_point(l1 + dl, h, ta, tb, ("stick", e2), z_c, "rolling_point")
    if not (s.res < RES_MAX and s.cN[0] > 0):
        raise FrictionStateError(f"l = {l1 + dl:.12g}: stick branch at first contact not found "
                                 f"(residual {s.res:.2e}, N = {s.cN[0]:.3e})")
    return abs(s.f) / s.cN[0], s


def _step_end(h, ta, tb, segs, s, B_slip, d):
    """Where the point contact ends inside a load step (_range_end: contact_loss, point_to_line or
    penetration), searched on the step's branch pieces in order; None if the step's state s stays
    in range. segs: (closure, z_start, l_start, l_end, z_end) as from _contact_step. While B slips
    the pieces follow F_B = F_Bmax, where an end is not located: FrictionStateError if s is out of
    range there."""
    if B_slip:
        out = [k for k, g in _range_indicators(s, h).items() if g < 0]
        if out:
            raise FrictionStateError(f"dlA = {d:.6g}: {', '.join(out)} while B slips (not computed)")
        return None
    for closure, z0, l0, l1, z1 in segs:
        s1 = pt.gen_point(l1, h, ta, tb, closure, z1, _label(closure))
        end = _range_end(h, ta, tb, closure, np.asarray(z0, float), l0, l1, s1)
        if end is not None:
            return end
    return None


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
    if g(ls[k - 1]) >= 0:  # on the cone already (a load step ending at the event)
        return ls[k - 1]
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


def _contact_step(h, ta, tb, mu, mode, sigma, z, e2, l_prev, l, rev, dlB):
    """One load step of the point contact with B stuck, from the state z at l_prev to l.

    Returns (state, mode, sigma, segments, events): segments are the branch pieces the step
    followed, (closure, z_start, l_start, l_end, z_end); events are (l, transition) inside the step."""
    events, segs = [], []
    st = _solve(h, ta, tb, ("stick", e2), z, l_prev, l, "rolling_point")
    if abs(st.f) <= mu * st.cN[0] + TOL_F * (1 + abs(st.cN[0])) and st.cN[0] >= -TOL_F:
        if mode == "slide":
            lx = _slip_stop_event(h, ta, tb, sigma, mu, z, l_prev, l, rev)
            sx = pt.gen_point(lx, h, ta, tb, ("slide", sigma * mu), z, "rolling_sliding_point")
            events.append((lx, transition(lx - 1 + dlB, sx.FA, "rolling_sliding_point", "rolling_point",
                                          "slip_to_stick")))
        return st, "stick", sigma, [(("stick", e2), z, l_prev, l, st.z)], events
    sig_new = float(np.sign(st.f))
    z0, l0 = z, l_prev
    if mode == "slide" and sigma != 0 and sig_new != sigma:  # the whole stick range lies in this step
        lx = _slip_stop_event(h, ta, tb, sigma, mu, z, l_prev, l, rev)
        sx = _solve(h, ta, tb, ("slide", sigma * mu), z, l_prev, lx, "rolling_sliding_point")
        events.append((lx, transition(lx - 1 + dlB, sx.FA, "rolling_sliding_point", "rolling_point",
                                      "slip_to_stick")))
        if lx != l_prev:
            segs.append((("slide", sigma * mu), z, l_prev, lx, sx.z))
        mode = "stick"
    if mode == "stick":  # slip starts where the stick branch meets the cone f = sigma mu N
        lx = _cone_event(h, ta, tb, e2, sig_new, mu, z, l_prev, l)
        sx = _solve(h, ta, tb, ("stick", e2), z, l_prev, lx, "rolling_point")
        events.append((lx, transition(lx - 1 + dlB, sx.FA, "rolling_point", "rolling_sliding_point",
                                      "stick_to_slip")))
        segs.append((("stick", e2), z, l_prev, lx, sx.z))
        z0, l0 = sx.z, lx
    s = _solve(h, ta, tb, ("slide", sig_new * mu), z0, l0, l, "rolling_sliding_point")
    segs.append((("slide", sig_new * mu), z0, l0, l, s.z))
    if sig_new * (s.info["e2"] - e2) < -TOL_F * 1e-3 and s.cN[0] >= 0:
        raise FrictionStateError(f"l = {l:.6g}: sliding with sigma = {sig_new:+.0f} moves the "
                                 f"contact material the other way (d e2 = {s.info['e2'] - e2:.3e})")
    return s, "slide", sig_new, segs, events


def _B_onset(h, ta, tb, FBmax, segs):
    """First point of the step's branch pieces where F_B reaches F_Bmax: (piece index, l, state).

    F_B grows along a loading piece; the crossing is bracketed by the piece's ends and located by
    brentq, each trial continued from the piece's end state (the start may be the first contact,
    where the point-contact branch leaves the free one with an infinite slope)."""
    for k, (closure, z0, l0, l1, z1) in enumerate(segs):
        label = _label(closure)
        s1 = pt.gen_point(l1, h, ta, tb, closure, z1, label)
        if s1.FB <= FBmax:
            continue
        s0 = pt.gen_point(l0, h, ta, tb, closure, z0, label)
        if s0.FB >= FBmax * (1 - TOL_B):
            return k, l0, s0

        def state(l, closure=closure, z1=z1, l1=l1, label=label):
            q = _solve(h, ta, tb, closure, z1, l1, l, label)
            if not q.res < 1e-8:
                raise FrictionStateError(f"l = {l:.9g}: no converged state while locating F_B = F_Bmax")
            return q
        lx = brentq(lambda l: state(l).FB - FBmax, min(l0, l1), max(l0, l1), xtol=1e-15)
        return k, lx, state(lx)
    return None


def _solve_slipB(h, ta, tb, FBmax, closure_at, s0, d0, d1, label):
    """B slipping (F_B = F_Bmax, l unknown): continuation in dlA from the state s0 at d0 to d1;
    closure_at(d) gives the contact closure at dlA = d."""
    n = max(1, int(np.ceil(abs(d1 - d0) / (MAX_SUBSTEP * h**2))))
    s = s0
    for d in np.linspace(d0, d1, n + 1)[1:]:
        s = pt.gen_point_slipB(h, ta, tb, closure_at(d), np.r_[s.z, s.info["l"]], FBmax, label)
    return s


def _slipB_step(h, ta, tb, mu, FBmax, mode, sigma, s0, d0, d):
    """From the state s0 at dlA = d0 (F_B = F_Bmax) to d with B slipping outward.

    Return mapping on the contact: stick trial (u = d0 - e1 frozen), else slide with
    sigma = sign(f_trial) from the cone point on. Returns (state, mode, sigma, events)."""
    events = []
    u0 = d0 - s0.info["e1"]
    stick = (lambda dd: ("stick_left", dd - u0))
    st = _solve_slipB(h, ta, tb, FBmax, stick, s0, d0, d, "rolling_point")
    dlB_step = (d - d0) - (st.info["l"] - s0.info["l"])
    if abs(st.f) <= mu * st.cN[0] + TOL_F * (1 + abs(st.cN[0])) and st.cN[0] >= -TOL_F:
        if dlB_step < -TOL_F:
            raise FrictionStateError(f"dlA = {d:.6g}: B would slip inward while loaded (F_B = F_Bmax)")
        if mode == "slide":  # the slip of the contact stops where B starts to slip
            events.append(transition(d0, s0.FA, "rolling_sliding_point", "rolling_point", "slip_to_stick"))
        return st, "stick", sigma, events
    sig = float(np.sign(st.f))
    sa, da = s0, d0
    if mode == "stick":  # locate the cone point f = sig mu N along the stick branch (in dlA)
        def g(q):
            return sig * q.f - mu * q.cN[0]
        n = max(1, int(np.ceil(abs(d - d0) / (MAX_SUBSTEP * h**2))))
        sp, dp = s0, d0
        for dd in np.linspace(d0, d, n + 1)[1:]:
            sq = _solve_slipB(h, ta, tb, FBmax, stick, sp, dp, dd, "rolling_point")
            if g(sq) > 0:
                if g(sp) >= 0:  # on the cone already
                    sa, da = sp, dp
                else:
                    da = brentq(lambda t, sp=sp, dp=dp: g(_solve_slipB(h, ta, tb, FBmax, stick, sp, dp, t, "")),
                                dp, dd, xtol=1e-15)
                    sa = _solve_slipB(h, ta, tb, FBmax, stick, sp, dp, da, "rolling_point")
                break
            sp, dp = sq, dd
        events.append(transition(da, sa.FA, "rolling_point", "rolling_sliding_point", "stick_to_slip"))
    slide = (lambda dd: ("slide", sig * mu))
    s = _solve_slipB(h, ta, tb, FBmax, slide, sa, da, d, "rolling_sliding_point")
    du = (d - s.info["e1"]) - (da - sa.info["e1"])
    dlB_step = (d - da) - (s.info["l"] - sa.info["l"])
    if sig * du < -TOL_F * 1e-3 or dlB_step < -TOL_F:
        raise FrictionStateError(f"dlA = {d:.6g}: with B slipping, sliding with sigma = {sig:+.0f} moves the "
                                 f"contact material by {du:.3e} and B by {dlB_step:.3e}")
    return s, "slide", sig, events


def _slips_before_contact(path, FBmax, d1):
    """True if F_B reaches F_Bmax on the straight or free rod (before the first wall contact)."""
    if FBmax <= path.state(1e-12 * path.h**2).FA:
        return True
    return any(path.state(e).FA >= FBmax for e in np.linspace(0, d1, 9)[1:])


@dataclass(frozen=True)
class _Setup:
    """What a load path with wall friction is tracked against, fixed along the path: the channel
    half-width h, the clamp weights (ta, tb), the wall friction coefficient mu, B's capacity FBmax
    (EI/L^2; inf: B never slips) and the frictionless continuation path (_Path), which gives the
    free rod.

    First contact of the free rod: at dlA - dlB = d1 (inside length l1 = 1 + d1, in L) with thrust
    FA1 (EI/L^2), shooting unknowns z_c and excess lengths e1_c (span A-contact) and e2_c (span
    contact-B); onset is the pattern the contact starts with: rolling_point if mu is at least the
    stick ratio |f|/N there, else rolling_sliding_point."""
    h: float
    ta: float
    tb: float
    mu: float
    FBmax: float
    path: _Path
    d1: float
    FA1: float
    z_c: np.ndarray
    l1: float
    e1_c: float
    e2_c: float
    onset: str


def _setup(h, ta, tb, mu, FBmax, path):
    """The _Setup of the path: the first contact of the free rod and the pattern it starts with."""
    d1 = path.events[0]["dlA"]
    if path.rigid:
        s = path.state(d1)
        z_c = np.r_[s.z, (1 + d1) / 2, 0.0, 0.0]
    else:
        z_c = np.asarray(path.z_contact[:6], float)
    l1 = 1 + d1
    s_c = pt.gen_point_state(z_c, l1, h, ta, tb, ("free",), 0.0, "")
    e2_c, e1_c = s_c.info["e2"], s_c.info["e1"]
    ratio, _ = _stick_onset_ratio(h, ta, tb, z_c, l1, e2_c)
    onset = "rolling_point" if ratio <= mu else "rolling_sliding_point"
    return _Setup(h, ta, tb, mu, FBmax, path, d1, path.events[0]["FA"], z_c, l1, e1_c, e2_c, onset)


@dataclass
class _Tracked:
    """The history the load path carries from step to step.

    mode: "free" (no wall contact), "stick" (rolling: u frozen) or "slide" (f = sigma mu N);
    z, e2: shooting unknowns and excess length of the span contact-B of the last contact state;
    sigma: slip direction of the last slide (+1: material toward B); d_prev: dlA of the last step;
    dlB: protruded length at B (L); B_slip: B slipped in the last step (outward in contact,
    inward when pulled in); slip: cumulative slip of the contact material (L, + toward B);
    u = dlA - e1: slip coordinate of the contact material (L), valid while in contact."""
    mode: str
    z: np.ndarray
    e2: float
    sigma: float = 0.0
    d_prev: float | None = None
    dlB: float = 0.0
    B_slip: bool = False
    slip: float = 0.0
    u: float = np.nan


@dataclass
class _Step:
    """One load step in point contact, step i, to dlA = d: the inside length goes from l_prev to
    l (l = 1 + dlA - dlB with the dlB at the step's start) and ends in the state s with the contact
    in mode / sigma; segs are the branch pieces followed with B stuck (as from _contact_step);
    events are (l, transition) inside the step in path order (l = inf once B slips: those are
    located in dlA); B_slip, dlB: the state of B at the step's end."""
    i: int
    d: float
    l_prev: float
    l: float
    s: pt.State
    mode: str
    sigma: float
    segs: list
    events: list
    B_slip: bool
    dlB: float


def _B_sticks(t, rows, i):
    """The transition of B from slipping to stuck at the previous step (dlA = t.d_prev): B sticks
    as soon as the load path no longer drives it, so the event is at the start of step i."""
    return transition(t.d_prev, rows["FA"][i - 1], "slipping", "stuck", "B_stick")


def _free_step(p, t, rows, trans, i, d):
    """Step i to dlA = d without wall contact (dlA - dlB <= d1): the free rod of the frictionless
    path at the excess length e = dlA - dlB.

    A contact still tracked is lost here (N reached 0 at the first-contact state, e = d1); the slip
    of the contact material up to that state is added. With a finite FBmax a straight rod that
    would have to stretch (e < 0) pulls B in instead: e = 0, dlB = dlA, the rod in tension
    F_A = F_B = -F_Bmax. B sticks again once e >= 0."""
    e = d - t.dlB
    pulled = e < 0 and np.isfinite(p.FBmax)
    if t.B_slip and not pulled:
        trans.append(_B_sticks(t, rows, i))
    if t.mode != "free":
        label = "rolling_point" if t.mode == "stick" else "rolling_sliding_point"
        trans.append(transition(p.d1 + t.dlB, p.FA1, label, "none", "contact_loss"))
        t.slip += (p.d1 + t.dlB - p.e1_c) - t.u
        t.mode = "free"
    if pulled:
        if not t.B_slip:
            trans.append(transition(t.dlB, 0.0, "stuck", "slipping", "pull_in"))
        t.dlB, e = d, 0.0
    st = p.path.state(e)
    if pulled:
        st.FA = st.FB = st.PA = st.PB = -p.FBmax
    _fill(rows, i, st, p.h)
    rows["dlB"][i], rows["slip"][i] = t.dlB, t.slip
    rows["B_state"][i] = "slipping" if pulled else "stuck"
    t.B_slip, t.d_prev = pulled, d


def _make_contact(p, t, trans):
    """The free rod reaches the wall within this step: the contact starts from the first-contact
    state (at dlA = d1 + dlB) in the onset pattern, with the slip coordinate u of its material."""
    trans.append(transition(p.d1 + t.dlB, p.FA1, "none", p.onset, "first_contact"))
    t.mode = "stick" if p.onset == "rolling_point" else "slide"
    t.z, t.e2, t.sigma = p.z_c, p.e2_c, 0.0
    t.u = p.d1 + t.dlB - p.e1_c


def _B_slips(p, t, step):
    """F_B exceeds F_Bmax at the end of the B-stuck step: B starts to slip outward where F_B =
    F_Bmax on the step's branch, and the rest of the step is tracked with B slipping.

    The contact events past the onset are dropped (they belong to the B-stuck branch beyond it);
    the contact continues in the mode of the branch piece the onset lies on. B's own onset is an
    event unless B was slipping already (its slip is then only continued)."""
    onset = _B_onset(p.h, p.ta, p.tb, p.FBmax, step.segs)
    if onset is None:
        raise FrictionStateError(f"dlA = {step.d:.6g}: F_B > F_Bmax but no crossing located")
    k, lB, sB = onset
    direction = np.sign(step.l - step.l_prev)
    step.events = [ev for ev in step.events if direction * (ev[0] - lB) <= 0]
    closure = step.segs[k][0]
    mode = "slide" if closure[0] == "slide" else "stick"
    sigma = float(np.sign(closure[1])) if mode == "slide" else t.sigma
    dB = lB - 1 + t.dlB  # dlA at the onset
    if not t.B_slip:
        step.events.append((lB, transition(dB, sB.FA, "stuck", "slipping", "protrusion")))
    step.s, step.mode, step.sigma, ev = _slipB_step(p.h, p.ta, p.tb, p.mu, p.FBmax, mode, sigma, sB, dB,
                                                    step.d)
    step.events += [(np.inf, tr) for tr in ev]
    step.B_slip, step.dlB = True, 1 + step.d - step.s.info["l"]


def _contact_ends(p, t, rows, trans, step, end):
    """The point contact ends inside the step (end = (event, l, state) from _step_end): the events
    of the step up to the end and the end itself are recorded. Returns True if the computed range
    stops there (point_to_line, penetration: NOT_COMPUTED beyond). On contact_loss the step ends on
    the free rod, with the slip of the contact material up to the end added, and B stuck."""
    event, le, se = end
    direction = np.sign(step.l - step.l_prev)
    trans.extend(tr for lx, tr in step.events if direction * (lx - le) <= 0)
    trans.append(transition(le - 1 + t.dlB, se.FA, se.pattern,
                            "none" if event == "contact_loss" else NOT_COMPUTED, event))
    if event != "contact_loss":
        return True
    t.slip += (le - 1 + t.dlB - se.info["e1"]) - t.u
    t.mode = "free"
    _fill(rows, step.i, p.path.state(step.d - t.dlB), p.h)
    rows["dlB"][step.i], rows["slip"][step.i] = t.dlB, t.slip
    t.d_prev, t.B_slip = step.d, False
    return False


def _accept(p, t, rows, trans, step):
    """The step ends in point contact: its events are recorded, its state checked
    (FrictionStateError if it fails) and filled in, and it becomes the tracked state; the slip of
    the contact material is the increment of u = dlA - e1."""
    s = step.s
    trans.extend(tr for _, tr in step.events)
    _check(s, p.h, p.mu, f"dlA = {step.d:.6g} ({s.pattern}, B {'slipping' if step.B_slip else 'stuck'})",
           p.FBmax, step.B_slip)
    u_new = step.d - s.info["e1"]
    t.slip += u_new - t.u
    _fill(rows, step.i, s, p.h)
    rows["dlB"][step.i], rows["slip"][step.i] = step.dlB, t.slip
    rows["B_state"][step.i] = "slipping" if step.B_slip else "stuck"
    t.mode, t.sigma, t.z, t.e2, t.d_prev, t.u = step.mode, step.sigma, s.z, s.info["e2"], step.d, u_new
    t.dlB, t.B_slip = step.dlB, step.B_slip


def _friction(h, path_dlA, ta, tb, mu, FBmax=np.inf):
    """Point contact with Coulomb friction mu, tracked step by step along the dlA path; clamp B
    with friction capacity FBmax (inf: never slips).

    Each step is either free (no contact, B pulled in if the straight rod would stretch) or a
    contact step: the return mapping with B stuck (_contact_step), then with B slipping from where
    F_B reaches F_Bmax (_B_slips), then the end of the point contact if it lies inside the step.
    A step is a reversal of the path if its direction differs from the previous one's."""
    path = _Path(h, ta, tb)
    if np.isfinite(FBmax) and _slips_before_contact(path, FBmax, path.events[0]["dlA"]):
        return _frictionless(h, path_dlA, ta, tb, FBmax)  # no wall contact ever: friction never acts
    p = _setup(h, ta, tb, mu, FBmax, path)
    t = _Tracked("free", p.z_c, p.e2_c)
    rows, trans = empty_rows(path_dlA.size), []
    for i, d in enumerate(path_dlA):
        e = d - t.dlB
        rev = i >= 2 and (path_dlA[i - 1] - path_dlA[i - 2]) * (d - path_dlA[i - 1]) < 0
        if t.mode == "free" and e > p.d1:  # contact made within this step
            _make_contact(p, t, trans)
            l_prev = p.l1
        elif t.mode == "free" or e <= p.d1:
            _free_step(p, t, rows, trans, i, d)
            continue
        else:
            l_prev = 1 + t.d_prev - t.dlB
        l = 1 + e
        step = _Step(i, d, l_prev, l, *_contact_step(h, ta, tb, mu, t.mode, t.sigma, t.z, t.e2, l_prev, l,
                                                     rev, t.dlB), B_slip=False, dlB=t.dlB)
        if np.isfinite(FBmax) and step.s.cN[0] >= -TOL_F and step.s.FB > FBmax * (1 + TOL_B):
            _B_slips(p, t, step)
        elif t.B_slip:
            step.events.insert(0, (l_prev, _B_sticks(t, rows, i)))
        step.s.pattern = _label(("slide",) if step.mode == "slide" else ("stick",))
        end = _step_end(h, ta, tb, step.segs, step.s, step.B_slip, d)
        if end is not None:  # contact lost, or the point contact ends (not computed beyond)
            if _contact_ends(p, t, rows, trans, step, end):
                break
            continue
        _accept(p, t, rows, trans, step)
    return rows, trans


# ----------------------------------------------------------------------------- public entry
def elastica_curve(h: float, dlA, alpha: float = np.inf, beta: float = np.inf, mu1: float = 0.0,
                   FBmax: float = np.inf, unload: bool = False) -> TheoryCurve:
    """Exact elastica F_A(Delta_lA) along the path dlA (nondimensional, EI = L = 1).

    h: half channel width (walls y = +-h); dlA: fed lengths in path order (unload=True appends the
    reversed path back to the first value); alpha, beta: clamp spring stiffnesses (EI/L^3, EI/L;
    inf = rigid); mu1: wall friction coefficient; FBmax = 2 mu_B F1: friction capacity of the clamp
    (EI/L^2; inf: B never slips).
    Every returned state passes its checks (shooting residual < RES_MAX, penetration <= TOL_PEN,
    N >= 0); one that fails raises ElasticaStateError. With mu1 > 0 the path is tracked in the
    given order (history dependent) and the checks add |f| <= mu1 N, the slip directions of the
    contact and of B, |F_B| <= F_Bmax and F_B = F_Bmax while B slips (FrictionStateError, a
    subclass). Forces are compressive positive, in EI/L^2. The curve's ``slip`` (cumulative slip
    of the contact material) and ``dlB`` give the dissipation: integral of |f| d(slip) at the
    wall, F_Bmax |d dlB| at B. States beyond the computed range (secondary buckling of the flat
    segment; with an elastic clamp or with friction, whatever follows point contact) have pattern
    NOT_COMPUTED and nan values; the last transition's event names how the range ends
    (secondary_buckling, point_to_line, penetration, contact_loss, or not_found).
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
        rows, trans = _friction(h, path, ta, tb, mu1, FBmax)
    else:
        rows, trans = _frictionless(h, path, ta, tb, FBmax)
    return TheoryCurve(dlA=path, transitions=sorted(trans, key=lambda t: t["dlA"]) if mu1 == 0
                       else trans, **rows)
