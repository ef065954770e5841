"""Secondary equilibrium branches of the elastica in the channel (rigid clamp, frictionless walls,
B never slips): the branches a quasi-static simulator follows where elastica_curve's symmetric
path (free -> point contact at x = 1/2 -> line contact) is only neutrally stable.

Nondimensional: EI = 1, L = 1 (A at (0, 0), clamp B at (1, 0)), walls y = +-h, forces in EI/L^2
(compression positive), curvatures in 1/L (positive = bending toward +y), energies in EI/L. The
state depends only on the excess length e = dlA (B does not slip, l = 1 + dlA inside the channel).
Every contact here is on the upper wall y = +h; its normal force N >= 0 pushes the rod toward -y,
and since the rod lies below the wall there, its curvature at the contact is kappa_c <= 0.

(a) Half-span branch (``half_span_curve``): the symmetric point contact at x = 1/2 continued past
    the point-to-line transition e_tr (where kappa_A = kappa_c = 0) with kappa_A = kappa_c < 0:
    each half of the rod buckles like a clamped-clamped beam of length 1/2 on top of the
    transition shape, so P stays near 16 pi^2 and falls slowly. Linear theory (k = 4 pi):
    y = y_tr + c (1 - cos 4 pi x) with c < 0, e - e_tr = 4 pi^2 c^2, kappa_A = 16 pi^2 c
    = -2 k sqrt(e - e_tr). (c > 0 would give kappa_c > 0: the rod would cross the wall.)
    It ends where the rod reaches the other wall (y = -h at x = 1/4 and 3/4).
(b) Asymmetric one-contact branch (``asymmetric_curve``): one contact at x_c != 1/2; side = +1 is
    x_c > 1/2, side = -1 its mirror image x -> 1 - x (same F_A, P_A, N, U; frictionless, the rigid
    clamp is the mirror of the feed hole). Parametrized by u = |x_c - 1/2| it leaves the
    point-to-line transition state (u -> 0, e -> e_tr), runs back in e to a fold (limit point,
    de/du = 0) at e_fold < e_tr, then forward with x_c moving away from 1/2 and F_A falling, until
    the first end event (contact_loss: N = 0; other_wall: min y = -h; point_to_line: kappa_c = 0).
    It ends with N = 0 and min y = -h at once ('contact_loss+other_wall'): there the rod is the
    antisymmetric free elastica (second clamped-clamped mode), whose crest touches y = +h as its
    trough touches y = -h. part="outer" (default) is the branch beyond the fold, which a
    quasi-static run follows; part="inner" is the piece between the fold and u = DU0 (next to
    the transition state): the saddle between the outer branch and the symmetric point contact.

``followed_path_FA`` is F_A along a path that is on the symmetric path where it is symmetric and on
branch (b) where it is off centre: the reference for a free quasi-static run, which takes both.

``energy_comparison`` lists the stored energy of every branch at equal feed and which is lowest,
with the feed where the outer asymmetric branch and the symmetric point contact have equal energy
(a Maxwell point, located by brentq). Each state is checked (``state_problems``): shooting residual,
no wall penetration (max |y| <= h), N >= 0, kappa_c <= 0. Outside a branch's range the curve is
nan with pattern NOT_COMPUTED; a state inside it that fails the checks raises BranchStateError.
Independent of the simulator (imports rodsim.theory only).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from . import patterns as pt
from .curve import NOT_COMPUTED, TheoryCurve, empty_rows, transition
from .elastica import _fill, elastica_curve
from .shooting import newton, span

PI = np.pi
LABEL = "rolling_sliding_point"  # the frictionless point-contact label of elastica_curve
RES_MAX = 1e-9  # largest accepted shooting residual (L, rad, EI/L^2)
TOL_PEN = 1e-9  # accepted penetration max|y| - h, relative to h
TOL_N = 1e-9  # accepted N < 0 (EI/L^2)
TOL_KAPPA = 1e-9  # accepted kappa_c > 0 (1/L)
DU0 = 1e-3  # first |x_c - 1/2| of branch (b): off the singular symmetric point
DU = 2.5e-3  # skeleton step in |x_c - 1/2| (branch (b))
DE_A = 0.5  # skeleton step in e along branch (a), units of h^2
E_MAX_A = 60.0  # branch (a) is followed up to this e (h^2) at most
N_SAMPLE = 256  # samples per span for the signed extremes of y
XTOL = 1e-14  # brentq / fold tolerance on the parameters (L)
TIE_U = 1e-9  # end events closer than this in |x_c - 1/2| are reported as one


class BranchStateError(RuntimeError):
    """A branch state fails its checks where the branch is supposed to exist."""


# ----------------------------------------------------------------------------- checks
def state_problems(s: pt.State, h: float) -> list[str]:
    """What is wrong with the state s of a point contact on the upper wall (empty if admissible):
    residual >= RES_MAX, penetration max|y| - h > TOL_PEN h, N < 0, kappa_c > 0 (curvature at the
    contact toward the wall: the rod would cross it next to the contact)."""
    bad = []
    if not s.res < RES_MAX:
        bad.append(f"residual {s.res:.2e}")
    if not s.ymax - h <= TOL_PEN * h:
        bad.append(f"penetration {s.ymax - h:.2e}")
    if not s.cN[0] >= -TOL_N:
        bad.append(f"N = {s.cN[0]:.3e} < 0")
    if not s.info["curv_contact"] <= TOL_KAPPA:
        bad.append(f"kappa_c = {s.info['curv_contact']:.3e} > 0")
    return bad


def _y_min(pieces) -> float:
    """Smallest y over a piecewise solution, list of (u0, P, Q, length): sampled, the smallest
    sample refined by a bounded 1-D search (smooth in the parameters: an event function)."""
    best = np.inf
    for u0, P, Q, length in pieces:
        _, sol = span(u0, P, Q, length, dense=True)
        s = np.linspace(0.0, length, N_SAMPLE)
        y = sol.sol(s)[1]
        i = int(np.argmin(y))
        r = minimize_scalar(lambda t: sol.sol(t)[1], bounds=(s[max(i - 1, 0)], s[min(i + 1, s.size - 1)]),
                            method="bounded", options={"xatol": 1e-12 * length})
        best = min(best, y[i], float(r.fun))
    return best


def transition_state(h: float) -> tuple[float, pt.State]:
    """The point-to-line transition of the symmetric path: (e_tr, state), kappa_A = 0 there."""
    return pt.point_to_line(h, [16 * PI**2, -32 * PI**2 * h, 1 + 3 * h**2])


# ----------------------------------------------------------------------------- (a) half-span
class HalfSpanBranch:
    """Branch (a) at one h: symmetric point contact with kappa_A < 0 for e >= e_tr.

    A skeleton of states every DE_A h^2 from e_tr warm-starts every solve; its guess scales
    kappa_A by sqrt((e - e_tr)/(e_i - e_tr)) (the linear law kappa_A ~ -8 pi sqrt(e - e_tr)).
    The branch ends at e_end where min y = -h (event 'other_wall', brentq), or at E_MAX_A h^2."""

    def __init__(self, h: float):
        self.h = h
        self.e_tr, self.s_tr = transition_state(h)
        self._skeleton = [(self.e_tr, self.s_tr.z)]
        self.e_end, self.end_event = self._march()

    def _solve(self, e, e_i, z_i):
        de, de_i = e - self.e_tr, e_i - self.e_tr
        kap = -8 * PI * np.sqrt(de) if de_i <= 0 else z_i[0] * np.sqrt(de / de_i)
        return pt.sym_point(1 + e, self.h, [kap, z_i[1], z_i[2]], LABEL)

    def state(self, e: float) -> pt.State:
        """The state at e > e_tr (warm start from the nearest skeleton state below e)."""
        if not e > self.e_tr:
            raise ValueError(f"the half-span branch starts at e_tr = {self.e_tr:.9g}, got e = {e:.9g}")
        e_i, z_i = max((p for p in self._skeleton if p[0] < e), key=lambda p: p[0])
        return self._solve(e, e_i, z_i)

    def other_wall_gap(self, e: float) -> float:
        """min y + h at e (> 0 while the rod keeps off the wall y = -h): the end-event function."""
        s = self.state(e)
        return _y_min([([0, 0, 0, s.kappaA, 0], s.PA, s.z[2], (1 + e) / 2)]) + self.h

    def _march(self):
        h = self.h
        e_prev = self.e_tr
        for e in self.e_tr + DE_A * h**2 * np.arange(1, int(E_MAX_A / DE_A) + 1):
            s = self.state(e)
            if self.other_wall_gap(e) < 0:
                return brentq(self.other_wall_gap, e_prev, e, xtol=XTOL * h**2), "other_wall"
            bad = state_problems(s, h)
            if bad:
                raise BranchStateError(f"half-span branch at e = {e:.6g}: {', '.join(bad)}")
            self._skeleton.append((e, s.z))
            e_prev = e
        return e_prev, "not_found"

    def transitions(self) -> list[dict]:
        start = transition(self.e_tr, self.s_tr.FA, NOT_COMPUTED, LABEL, "point_to_line")
        end = self.state(self.e_end) if self.e_end > self.e_tr else self.s_tr
        return [start, transition(self.e_end, end.FA, LABEL, NOT_COMPUTED, self.end_event)]


def half_span_curve(h: float, dlA) -> TheoryCurve:
    """Branch (a) along the fed lengths dlA (any order): states for e_tr < dlA <= e_end, nan and
    NOT_COMPUTED elsewhere (below e_tr the symmetric path is elastica_curve's point contact).
    Transitions: 'point_to_line' (start, e_tr) and the end ('other_wall' at min y = -h)."""
    br = HalfSpanBranch(h)
    d = np.atleast_1d(np.asarray(dlA, float))
    rows = empty_rows(d.size)
    for i, e in enumerate(d):
        if br.e_tr < e <= br.e_end:
            _fill_checked(rows, i, br.state(e), h)
    return TheoryCurve(dlA=d, transitions=br.transitions(), **rows)


def _fill_checked(rows, i, s, h):
    """Fill row i with the state s, or raise BranchStateError if s fails its checks."""
    bad = state_problems(s, h)
    if bad:
        raise BranchStateError(f"row {i}: " + ", ".join(bad))
    _fill(rows, i, s, h)


# ----------------------------------------------------------------------------- (b) asymmetric
def _xc_residual(z, h, xc):
    """Point contact at the abscissa xc, frictionless, rigid clamp; z = (kappa_A, P1, Q1, s_c, N,
    f, l): the conditions of patterns.gen_point_res (f = 0 closes) plus x(s_c) = xc."""
    r, c, _ = pt.gen_point_res(z[:6], z[6], h, 1.0, 1.0, ("free",))
    return np.append(r, c[0] - xc)


def mirror_unknowns(z):
    """The unknowns (kappa_A, P1, Q1, s_c, N, f, l) of the mirror image x -> 1 - x of a frictionless
    rigid-clamp point contact: kappa_A' = kappa_B, Q1' = -(Q1 + N) (the shear of the span from the
    contact to B, reflected), s_c' = l - s_c; P, N, l unchanged."""
    kap, P1, Q1, sc, N, f, l = z
    c = span([0, 0, 0, kap, 0], P1, Q1, sc)
    kap_B = span(c, P1 - f, Q1 + N, l - sc)[3]
    return np.array([kap_B, P1, -(Q1 + N), l - sc, N, f, l])


def _central_jacobian(fun, z, rel=1e-6):
    """Jacobian of fun at z by central differences, steps rel * max(|z_j|, 1)."""
    z = np.asarray(z, float)
    cols = []
    for j in range(z.size):
        dz = np.zeros_like(z)
        dz[j] = rel * max(abs(z[j]), 1.0)
        cols.append((np.asarray(fun(z + dz)) - np.asarray(fun(z - dz))) / (2 * dz[j]))
    return np.column_stack(cols)


@dataclass
class _Node:
    u: float
    z: np.ndarray
    state: pt.State


class AsymmetricBranch:
    """Branch (b) at one h and side (+1: x_c > 1/2, -1: x_c < 1/2), parametrized by
    u = |x_c - 1/2|: skeleton every DU from DU0 (seeded at the transition state), the end (first
    root of an end-event indicator, brentq) and the fold (root of de/du, brentq).
    Attributes: e_tr (point-to-line transition), u_fold, e_fold, u_end, e_end, end_event."""

    def __init__(self, h: float, side: int = 1):
        if side not in (1, -1):
            raise ValueError(f"side must be +1 or -1, got {side}")
        self.h, self.side = h, side
        self.e_tr, s_tr = transition_state(h)
        self._skeleton: list[_Node] = []
        z_tr = np.r_[s_tr.z[0], s_tr.z[1], s_tr.z[2], (1 + self.e_tr) / 2, s_tr.cN[0], 0.0, 1 + self.e_tr]
        self.u_end, self.end_event = self._march(self._seed(z_tr))
        self.u_fold, self.e_fold = self._fold()
        self.e_end = self.feed(self.u_end)
        self._e_range = {"outer": (self.e_fold, self.e_end), "inner": (self.feed(DU0), self.e_fold)}

    # states
    def solve(self, u: float, z0=None) -> _Node:
        """The state at |x_c - 1/2| = u (warm start z0, default the nearest skeleton state)."""
        if z0 is None:
            z0 = min(self._skeleton, key=lambda n: abs(n.u - u)).z
        xc = 0.5 + self.side * u
        z, res, _ = newton(lambda zz: _xc_residual(zz, self.h, xc), z0)
        s = pt.gen_point_state(z[:6], z[6], self.h, 1.0, 1.0, ("free",), res, LABEL)
        return _Node(u, z, s)

    def feed(self, u: float) -> float:
        """e = dlA of the branch at |x_c - 1/2| = u."""
        return float(self.solve(u).z[6] - 1)

    def indicators(self, n: _Node) -> dict:
        """End-event functions, > 0 on the branch: 'contact_loss' N, 'other_wall' min y + h,
        'point_to_line' -kappa_c (kappa_c = kappa_A: H is conserved from A to the contact)."""
        z, h = n.z, self.h
        c = span([0, 0, 0, z[0], 0], z[1], z[2], z[3])
        pieces = [([0, 0, 0, z[0], 0], z[1], z[2], z[3]), (c, z[1] - z[5], z[2] + z[4], z[6] - z[3])]
        return {"contact_loss": z[4], "other_wall": _y_min(pieces) + h,
                "point_to_line": -n.state.info["curv_contact"]}

    def _seed(self, z_tr):
        """Guess for the first state (u = DU0) off the transition state z_tr (a bifurcation point:
        the Jacobian is singular there, so the guess moves the contact, s_c -> s_c + x_c - 1/2).
        Newton then lands on a one-contact state with kappa_c = -kappa_A, admissible (kappa_c < 0)
        on one side of x_c = 1/2 only: that is this branch or its mirror image, which is mapped
        back (mirror_unknowns)."""
        for sgn in (1, -1):
            du = sgn * self.side * DU0
            guess = z_tr + np.eye(7)[3] * du
            z, res, _ = newton(lambda zz, xc=0.5 + du: _xc_residual(zz, self.h, xc), guess)
            s = pt.gen_point_state(z[:6], z[6], self.h, 1.0, 1.0, ("free",), res, LABEL)
            if not state_problems(s, self.h):
                return z if sgn == 1 else mirror_unknowns(z)
        raise BranchStateError(f"asymmetric branch: no admissible state at |x_c - 1/2| = {DU0}")

    def _march(self, z):
        u, n_prev = DU0, None
        while u < 0.5:
            n = self.solve(u, z if n_prev is None else n_prev.z)
            ind = self.indicators(n)
            if n.state.res >= RES_MAX or min(ind.values()) <= 0:
                if n_prev is None:
                    raise BranchStateError(f"asymmetric branch: no admissible state at u = {u}")
                return self._end(n_prev, n, ind)
            bad = state_problems(n.state, self.h)
            if bad:
                raise BranchStateError(f"asymmetric branch at u = {u:.4f}: {bad} before any end event")
            self._skeleton.append(n)
            n_prev, u = n, u + DU
        raise BranchStateError("asymmetric branch: no end event before x_c reached an end of the rod")

    def _end(self, n0, n1, ind1):
        """(u, event) of the first indicator root between the skeleton states n0 and n1; events
        whose roots coincide (within TIE_U) are joined by '+': N = 0 and min y = -h meet where the
        branch ends on the antisymmetric free elastica, which touches both walls."""
        crossed = [k for k, g in ind1.items() if g <= 0]
        if not crossed or n1.state.res >= RES_MAX:
            raise BranchStateError(f"asymmetric branch: continuation failed at u = {n1.u:.4f}")
        roots = sorted((brentq(lambda uu, k=k: self.indicators(self.solve(uu, n0.z))[k], n0.u, n1.u,
                               xtol=XTOL), k) for k in crossed)
        u = roots[0][0]
        return u, "+".join(sorted(k for uk, k in roots if uk - u < TIE_U))

    def slope(self, n: _Node) -> float:
        """de/du at the branch state n, by implicit differentiation of _xc_residual(z, x_c) = 0:
        dz/dx_c = J^{-1} e_7 (x_c enters the last condition only), de/du = side (J^{-1} e_7)[6],
        J by central differences (so the slope does not inherit Newton's tolerance on z). It is
        proportional to the determinant of the Jacobian at fixed feed, and vanishes at the fold."""
        xc = 0.5 + self.side * n.u
        J = _central_jacobian(lambda zz: _xc_residual(zz, self.h, xc), n.z)
        return float(self.side * np.linalg.solve(J, np.eye(7)[6])[6])

    def _fold(self):
        """The limit point: the root of de/du (brentq) next to the skeleton's smallest e."""
        i = int(np.argmin([n.z[6] for n in self._skeleton]))
        if i in (0, len(self._skeleton) - 1):
            raise BranchStateError("asymmetric branch: no fold inside the skeleton")
        u = brentq(lambda uu: self.slope(self.solve(uu)), self._skeleton[i - 1].u,
                   self._skeleton[i + 1].u, xtol=XTOL)
        return u, self.feed(u)

    def _part(self, part):
        """(u_lo, u_hi) of the outer or inner part."""
        if part not in ("outer", "inner"):
            raise ValueError(f"part must be 'outer' or 'inner', got {part!r}")
        return (self.u_fold, self.u_end) if part == "outer" else (DU0, self.u_fold)

    def state_at_feed(self, e: float, part: str = "outer") -> pt.State | None:
        """The state at dlA = e on the outer (u_fold <= u <= u_end) or inner (DU0 <= u <= u_fold)
        part; None where that part does not reach e. Newton at fixed feed (patterns.gen_point)
        from the skeleton interpolated at e, accepted if it lands on the part; otherwise (next to
        the fold, where both parts are close) brentq on e(u) = e."""
        lo, hi = self._part(part)
        e_lo, e_hi = self._e_range[part]
        if not min(e_lo, e_hi) <= e <= max(e_lo, e_hi):
            return None
        nodes = sorted((n for n in self._skeleton if lo <= n.u <= hi), key=lambda n: n.z[6])
        if len(nodes) >= 2:
            es, zs = np.array([n.z[6] - 1 for n in nodes]), np.array([n.z for n in nodes])
            guess = [np.interp(e, es, zs[:, j]) for j in range(6)]
            s = pt.gen_point(1 + e, self.h, 1.0, 1.0, ("free",), guess, LABEL)
            if s.res < RES_MAX and lo <= self.side * (s.cx[0] - 0.5) <= hi:
                return s
        if e in (e_lo, e_hi):
            return self.solve(lo if e == e_lo else hi).state
        return self.solve(brentq(lambda uu: self.feed(uu) - e, lo, hi, xtol=XTOL)).state

    def transitions(self) -> list[dict]:
        fold, end = self.solve(self.u_fold).state, self.solve(self.u_end).state
        tf = transition(self.e_fold, fold.FA, NOT_COMPUTED, LABEL, "fold")
        te = transition(self.e_end, end.FA, LABEL, NOT_COMPUTED, self.end_event)
        tf["x_c"], te["x_c"] = fold.cx[0], end.cx[0]
        return [tf, te]


def asymmetric_curve(h: float, dlA, side: int = 1, part: str = "outer",
                     branch: AsymmetricBranch | None = None) -> TheoryCurve:
    """Branch (b) along the fed lengths dlA (any order): contact_x[:, 0] = x_c (> 1/2 for side = +1),
    contact_N[:, 0] = N, energy = U; nan and NOT_COMPUTED where the part does not exist (outer:
    e_fold <= dlA <= e_end; inner: e_fold <= dlA <= e(DU0) < e_tr). Transitions: 'fold' (where
    the branch is born, with x_c) and its end event (with x_c). Pass ``branch`` to reuse one."""
    br = AsymmetricBranch(h, side) if branch is None else branch
    d = np.atleast_1d(np.asarray(dlA, float))
    rows = empty_rows(d.size)
    for i, e in enumerate(d):
        s = br.state_at_feed(e, part)
        if s is not None:
            _fill_checked(rows, i, s, h)
    return TheoryCurve(dlA=d, transitions=br.transitions(), **rows)


# ----------------------------------------------------------------------------- energies
@dataclass(frozen=True)
class EnergyComparison:
    """Stored energy (EI/L) of each branch at the feeds dlA (nan where a branch does not exist):
    'symmetric' (elastica_curve: free, point contact, line contact), 'half_span' (a),
    'asymmetric' (b, outer), 'saddle' (b, inner). lowest[i] names the lowest of these at dlA[i]
    (other states, e.g. two contacts, are not computed); maxwell is the feed in (e_fold, e_tr)
    where U_asymmetric = U_symmetric (point contact), nan if there is none: below it the symmetric
    point contact has the lower energy, above it the asymmetric branch."""

    dlA: np.ndarray
    energy: dict
    lowest: np.ndarray
    maxwell: float


def energy_comparison(h: float, dlA) -> EnergyComparison:
    """Energies of the symmetric path and of branches (a) and (b) at the feeds dlA (rigid clamp,
    frictionless, B never slips); see EnergyComparison."""
    d = np.atleast_1d(np.asarray(dlA, float))
    br = AsymmetricBranch(h)
    U = {"symmetric": elastica_curve(h, d).energy, "half_span": half_span_curve(h, d).energy,
         "asymmetric": asymmetric_curve(h, d, branch=br).energy,
         "saddle": asymmetric_curve(h, d, part="inner", branch=br).energy}
    names = list(U)
    table = np.vstack([U[k] for k in names])
    lowest = np.array([names[int(np.nanargmin(col))] if np.isfinite(col).any() else NOT_COMPUTED
                       for col in table.T], dtype=object)
    return EnergyComparison(d, U, lowest, _maxwell(h, br))


def _maxwell(h, br):
    """Feed in (e_fold, e_tr) where the outer asymmetric branch and the symmetric point contact
    store the same energy (brentq), nan if the difference does not change sign there."""
    def gap(e):
        return br.state_at_feed(e).U - elastica_curve(h, [e]).energy[0]
    lo, hi = br.e_fold, min(br.e_tr, br.e_end)
    if gap(lo) * gap(hi) > 0:
        return np.nan
    return brentq(gap, lo, hi, xtol=XTOL * h**2)


def followed_path_FA(h: float, dlA, off_centre, side: int = 1) -> np.ndarray:
    """F_A (EI/L^2) along a quasi-static path: the symmetric path of elastica_curve (free buckling,
    point contact at x = 1/2) at the feeds dlA where ``off_centre`` is False, branch (b) on ``side``
    where it is True; nan where the branch taken does not exist (e.g. the symmetric path past its
    point-to-line transition, which elastica_curve continues as line contact, is not what a free
    run follows: such feeds give the line contact's F_A, compare them only knowingly)."""
    d = np.asarray(dlA, dtype=float)
    off = np.asarray(off_centre, dtype=bool)
    out = np.full(d.shape, np.nan)
    for mask, curve in ((~off, lambda u: elastica_curve(h, u).FA),
                        (off, lambda u: asymmetric_curve(h, u, side=side).FA)):
        if mask.any():
            u, inv = np.unique(d[mask], return_inverse=True)
            out[mask] = curve(u)[inv]
    return out
