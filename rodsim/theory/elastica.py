"""Exact elastica along a quasi-static load path (continuation in Delta_lA).

Frictionless walls: the state depends only on the length l = 1 + dlA - dlB inside the channel.
Rigid clamp: free (closed form), symmetric point contact, symmetric line contact, up to the
clamped-clamped buckling of the flat segment (P b^2 = 4 pi^2, where the computed range ends).
Elastic clamp: free and off-centre point contact, up to the start of line contact (line contact
with an elastic clamp is not computed). Wall friction (_friction, DRAFT, not reachable from the
public entry): point contact tracked incrementally (stick = rolling_point with the excess length
e2 of the span beyond the contact frozen; slip = rolling_sliding_point with f = +-mu1 N); its
stick/slip switching gives inconsistent slip directions and is not validated.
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
def _friction(h, path_dlA, ta, tb, mu):
    """Point contact with Coulomb friction mu, tracked step by step along the given dlA path."""
    path = _Path(h, ta, tb)
    rows = empty_rows(path_dlA.size)
    d1 = path.events[0]["dlA"]
    trans = [transition(d1, path.events[0]["FA"], "none", "rolling_point", "first_contact")]
    if path.rigid:
        s = path.state(d1)
        z_c = np.r_[s.z, (1 + d1) / 2, 0.0, 0.0]
    else:
        z_c = path.z_contact
    mode, z, e2f, prev, closure = "free", z_c, None, None, None
    for i, d in enumerate(path_dlA):
        l = 1 + d
        if mode == "free":
            if d <= d1:
                _fill(rows, i, path.state(d), h)
                continue
            mode, z, e2f = "stick", z_c, pt.gen_point_state(z_c, 1 + d1, h, ta, tb, ("free",), 0,
                                                            "").info["e2"]
        closure = ("stick", e2f) if mode == "stick" else ("slide", sigma * mu)
        label = "rolling_point" if mode == "stick" else "rolling_sliding_point"
        s = pt.gen_point(l, h, ta, tb, closure, z, label)
        if mode == "stick" and abs(s.f) > mu * s.cN[0] + TOL_N:
            dslip, se = pt.gen_point_event(h, ta, tb, closure, np.r_[z, 1 + path_dlA[i - 1]], ("slip", mu))
            sigma = np.sign(s.f)
            trans.append(transition(dslip, se.FA, "rolling_point", "rolling_sliding_point", "stick_to_slip"))
            mode, closure, label = "slide", ("slide", sigma * mu), "rolling_sliding_point"
            s = pt.gen_point(l, h, ta, tb, closure, se.z, label)
        elif mode == "slide" and sigma * (s.info["e2"] - prev.info["e2"]) < 0:
            trans.append(transition(path_dlA[i - 1], prev.FA, "rolling_sliding_point", "rolling_point",
                                    "slip_to_stick"))
            mode, e2f, label = "stick", prev.info["e2"], "rolling_point"
            closure = ("stick", e2f)
            s = pt.gen_point(l, h, ta, tb, closure, prev.z, label)
        if s.cN[0] < -TOL_N:
            dl, se = pt.gen_point_event(h, ta, tb, closure, np.r_[z, 1 + path_dlA[i - 1]], "contact")
            trans.append(transition(dl, se.FA, label, "none", "contact_loss"))
            mode = "free"
            _fill(rows, i, path.state(d), h)
            continue
        if s.kappaA < 0:  # the contact curvature has crossed zero: line contact (not computed)
            dl, se = pt.gen_point_event(h, ta, tb, closure, np.r_[z, 1 + path_dlA[i - 1]], "line")
            trans.append(transition(dl, se.FA, label, NOT_COMPUTED, "point_to_line"))
            break
        _fill(rows, i, s, h)
        z, prev = s.z, s
    return rows, trans


# ----------------------------------------------------------------------------- public entry
def elastica_curve(h: float, dlA, alpha: float = np.inf, beta: float = np.inf, mu1: float = 0.0,
                   FBmax: float = np.inf, unload: bool = False) -> TheoryCurve:
    """Exact elastica F_A(Delta_lA) along the path dlA (nondimensional, EI = L = 1).

    h: half channel width (walls y = +-h); dlA: fed lengths in path order (unload=True appends the
    reversed path back to the first value); alpha, beta: clamp spring stiffnesses (EI/L^3, EI/L;
    inf = rigid); mu1: wall friction coefficient; FBmax = 2 mu_B F1: friction capacity of the clamp
    (EI/L^2; frictionless walls only). Forces are compressive positive, in EI/L^2.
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
    if mu1 > 0:  # _friction is a draft: its stick/slip switching is not validated yet
        raise NotImplementedError("wall friction (mu1 > 0) is not validated yet")
    else:
        rows, trans = _frictionless(h, path, ta, tb, FBmax)
    return TheoryCurve(dlA=path, transitions=sorted(trans, key=lambda t: t["dlA"]) if mu1 == 0
                       else trans, **rows)
