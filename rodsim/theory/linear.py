"""Small-deformation (linear) theory: EI y'''' + F y'' = 0 on each free span, F = k^2 (EI = 1, L = 1).

The rod is fed through a frictionless sleeve at A (x = 0: y = 0, y' = 0) and held at B (x = 1) by a
clamp with a transverse spring alpha (restoring force alpha*y_B) and a rotational spring beta
(restoring moment beta*y'_B). Walls at y = +-h; the rod buckles toward +h. Frictionless walls.

Transverse shear (force of the right part on the left part, +y): Q = -(y''' + k^2 y'); at B the
clamp gives Q = -alpha*y and the moment y'' = -beta*y'.

Delta_lA = int_0^1 y'^2/2 dx (inextensible, B stuck). At the order of this theory the thrust equals
the axial force: U(dlA) is stationary under int y'^2/2 = dlA with multiplier F, so dU/d(dlA) = F and
F_A = P_A = F. The Eshelby term kappa_A^2/2 of the exact theory is O(h^2) relative, of the same order
as the neglected geometric nonlinearity; kappa_A of the linear shape is reported so that a user can
form P - kappa_A^2/2 if wanted.

Rigid clamp closed forms (frictionless): free buckling F = 4 pi^2, y = delta/2 (1 - cos 2 pi x),
dlA = pi^2 delta^2 / 4; point contact at x = 1/2 for 4 pi^2 <= F <= 16 pi^2 (phi = k/4 in
[pi/2, pi]); line contact for 16 pi^2 <= F <= 36 pi^2 with free spans of length 2 pi/k,
dlA = 3 h^2 k / (4 pi); secondary (clamped-clamped) buckling of the flat segment at F = 36 pi^2.
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from .curve import TheoryCurve, clamp_weights, empty_rows, transition

PI = np.pi
_GL_X, _GL_W = np.polynomial.legendre.leggauss(48)  # quadrature nodes on [-1, 1] for span integrals
_K_MAX = 7.0  # the lowest root of the characteristic equation lies below 2 pi (rigid clamp)
_SCAN = 2000  # grid points used to bracket roots
_DK = 0.02  # k step of the elastic-clamp point-contact table
_TOL_N = 1e-9  # contact force tolerance, relative to h
_TOL_Y = 1e-9  # wall penetration tolerance, relative to h


# ----------------------------------------------------------------------------- buckling
def characteristic(k, alpha: float = np.inf, beta: float = np.inf):
    """det of the buckling problem / k^5, finite for alpha, beta in [0, inf].

    y = c3 (cos kx - 1) + c4 (sin kx - kx) satisfies A; the spring conditions at B give
    D = D00 + alpha D10 + beta D01 + alpha beta D11 with D00 = k^5 cos k, D10 = k^2 (sin k - k cos k),
    D01 = k^4 sin k, D11 = k (2 - 2 cos k - k sin k); this returns D / ((1+alpha)(1+beta) k^5).
    Limits: rigid 2(1 - cos k) = k sin k (k = 2 pi); beta = 0: tan k = k (20.19); alpha = 0: sin k = 0
    (pi^2); alpha = beta = 0: cos k = 0 (pi^2/4).
    """
    ta, tb = clamp_weights(alpha, beta)
    k = np.asarray(k, dtype=float)
    c, s = np.cos(k), np.sin(k)
    return ((1 - ta) * (1 - tb) * c + ta * (1 - tb) * (s - k * c) / k**3
            + (1 - ta) * tb * s / k + ta * tb * (2 - 2 * c - k * s) / k**4)


def buckling_k(alpha: float = np.inf, beta: float = np.inf) -> float:
    """Lowest root k of characteristic(k) = 0; the buckling load is k^2 (EI/L^2)."""
    ks = np.linspace(1e-3, _K_MAX, _SCAN)
    d = characteristic(ks, alpha, beta)
    i = np.flatnonzero(np.sign(d[1:]) != np.sign(d[:-1]))[0]
    return brentq(characteristic, ks[i], ks[i + 1], args=(alpha, beta), xtol=1e-15, rtol=1e-15)


def buckling_load(alpha: float = np.inf, beta: float = np.inf) -> float:
    """Linear buckling load F_cr (EI/L^2) of the rod with sleeve at A and the spring clamp at B."""
    return buckling_k(alpha, beta) ** 2


# ----------------------------------------------------------------------------- span algebra
def _basis(k, t):
    """Rows [phi, phi', phi'', phi'''] of the basis (1, t, cos kt, sin kt) at offset t; shape (4, 4)."""
    c, s = np.cos(k * t), np.sin(k * t)
    return np.array([[1, t, c, s], [0, 1, -k * s, k * c], [0, 0, -k**2 * c, -k**2 * s],
                     [0, 0, k**3 * s, -k**3 * c]])


def _b_rows(k, t, ta, tb):
    """The two spring-clamp conditions at offset t from the span start (rows acting on coefficients)."""
    d = _basis(k, t)
    return np.array([(1 - tb) * d[2] + tb * d[1], (1 - ta) * (d[3] + k**2 * d[1]) - ta * d[0]])


def _span_integrals(k, coef, length):
    """(int y'^2/2, int y''^2/2) over a span of the given length (Gauss-Legendre)."""
    t = 0.5 * length * (_GL_X + 1)
    c, s = np.cos(k * t), np.sin(k * t)
    d1 = coef[1] - k * s * coef[2] + k * c * coef[3]
    d2 = -k**2 * (c * coef[2] + s * coef[3])
    w = 0.25 * length * _GL_W
    return float(w @ d1**2), float(w @ d2**2)


def _left_span(k, x1, h):
    """Span [0, x1]: y(0)=y'(0)=0, y(x1)=h, y'(x1)=0 -> coefficients; 4x4 solve."""
    a0, a1 = _basis(k, 0.0), _basis(k, x1)
    return np.linalg.solve(np.array([a0[0], a0[1], a1[0], a1[1]]), [0, 0, h, 0])


def _point_system(k, xc, h, ta, tb):
    """Point contact at xc: left and right coefficients and the moment jump y2''(xc) - y1''(xc)."""
    c1 = _left_span(k, xc, h)
    b0 = _basis(k, 0.0)
    rows = np.vstack([b0[0], b0[1], _b_rows(k, 1.0 - xc, ta, tb)])
    c2 = np.linalg.solve(rows, [h, 0, 0, 0])
    return c1, c2, b0[2] @ c2 - _basis(k, xc)[2] @ c1


def _right_spans(k, tb):
    """Lengths T of a right span (y = h, y' = y'' = 0 at its start) meeting the moment condition."""
    return [2 * PI / k] + ([2 * (PI - np.arctan((1 - tb) * k / tb)) / k] if 0 < tb < 1 else [])


def _right_flat_end(k, h, ta, tb, branch):
    """Line contact: start x2 of the right free span [x2, 1] and its coefficients.

    y = h + d (sin kt - kt) has y = h, y' = y'' = 0 at t = 0. The moment condition at t = T = 1 - x2,
    (1-tb) y'' + tb y' = 0, reads sin(kT/2) [(1-tb) k cos(kT/2) + tb sin(kT/2)] = 0: kT = 2 pi or
    kT = 2 (pi - atan((1-tb) k / tb)). The shear
    condition then fixes d. branch indexes _right_spans (chosen by continuity at point -> line).
    """
    T = _right_spans(k, tb)[branch]
    e0, v = np.array([1.0, 0, 0, 0]), np.array([0.0, -k, 0, 1])
    row = _b_rows(k, T, ta, tb)[1]
    return 1.0 - T, h * e0 - h * (row @ e0) / (row @ v) * v


# ----------------------------------------------------------------------------- states
def _free_mode(k, ta, tb):
    """Buckling mode at the root k: coefficients of (1, x, cos kx, sin kx), max |y| = 1, toward +y."""
    T = np.array([[-1, 0], [0, -k], [1, 0], [0, 1]])  # (c3, c4) -> coefficients
    M = _b_rows(k, 1.0, ta, tb) @ T
    r = M[np.argmax(np.linalg.norm(M, axis=1))]
    coef = T @ np.array([r[1], -r[0]])
    x = np.linspace(0, 1, 4001)
    y = coef[0] + coef[1] * x + coef[2] * np.cos(k * x) + coef[3] * np.sin(k * x)
    i = np.argmax(np.abs(y))
    return coef / y[i], x[i]


def _rigid_point_phi(h, dlA):
    """phi = k/4 of the symmetric linear point contact with fed length dlA (rigid clamp)."""
    def g(phi):
        C = h / (2 * (np.sin(phi) - phi * np.cos(phi)))
        return C**2 * 4 * phi * (phi - 1.5 * np.sin(2 * phi) + 2 * phi * np.cos(phi) ** 2) - dlA
    if g(PI) >= 0 >= g(PI / 2):
        return brentq(g, PI / 2, PI, xtol=1e-15)
    return PI if g(PI) < 0 else PI / 2  # round-off at an end of the range


def _rigid_rows(h, dlA):
    """Closed-form rigid-clamp state: (F, kappaA, U, pattern, xc(2), N(2))."""
    if dlA <= 0:
        return 0.0, 0.0, 0.0, "none", (np.nan, np.nan), (np.nan, np.nan)
    if dlA <= PI**2 * h**2 / 4:
        delta = 2 * np.sqrt(dlA) / PI
        return 4 * PI**2, 2 * PI**2 * delta, 4 * PI**2 * dlA, "none", (np.nan,) * 2, (np.nan,) * 2
    if dlA <= 3 * h**2:
        phi = _rigid_point_phi(h, dlA)
        k = 4 * phi
        C = h / (2 * (np.sin(phi) - phi * np.cos(phi)))
        U = C**2 * k**4 / 2 * (0.5 - np.sin(2 * phi) / k)
        N = -2 * C * k**3 * np.cos(phi)
        return k**2, C * k**2 * np.sin(phi), U, "rolling_sliding_point", (0.5, np.nan), (N, np.nan)
    k = 4 * PI * dlA / (3 * h**2)
    if k > 6 * PI:
        return (np.nan,) * 3 + ("not_computed", (np.nan,) * 2, (np.nan,) * 2)
    a = 2 * PI / k
    N = k**3 * h / (2 * PI)
    return k**2, 0.0, h**2 * k**3 / (4 * PI), "sliding_line", (a, 1 - a), (N, N)


def rigid_transitions(h: float) -> list[dict]:
    """Linear-theory transitions, rigid clamp: first contact, point -> line, secondary buckling."""
    return [transition(PI**2 * h**2 / 4, 4 * PI**2, "none", "rolling_sliding_point", "first_contact"),
            transition(3 * h**2, 16 * PI**2, "rolling_sliding_point", "sliding_line", "point_to_line"),
            transition(4.5 * h**2, 36 * PI**2, "sliding_line", "not_computed", "secondary_buckling")]


# ----------------------------------------------------------------------------- elastic clamp
def _xc_root(k, h, ta, tb, guess, window=0.02):
    """Contact position with no moment jump, nearest to guess."""
    f = lambda x: _point_system(k, x, h, ta, tb)[2]
    xs = np.linspace(max(guess - window, 1e-3), min(guess + window, 1 - 1e-3), 41)
    r = np.array([f(x) for x in xs])
    i = np.flatnonzero(np.sign(r[1:]) != np.sign(r[:-1]))
    j = i[np.argmin(np.abs(xs[i] - guess))]
    return brentq(f, xs[j], xs[j + 1], xtol=1e-14)


def _elastic_point(k, h, ta, tb, xc):
    """(dlA, U, kappaA, N, curvature at contact, F) of the linear point contact at xc."""
    c1, c2, _ = _point_system(k, xc, h, ta, tb)
    e1, u1 = _span_integrals(k, c1, xc)
    e2, u2 = _span_integrals(k, c2, 1 - xc)
    bB = _basis(k, 1 - xc)
    u2 += _spring_energy(bB @ c2, ta, tb)
    shear = lambda d: -(d[3] + k**2 * d[1])
    N = shear(_basis(k, 0.0) @ c2) - shear(_basis(k, xc) @ c1)
    return e1 + e2, u1 + u2, _basis(k, 0.0)[2] @ c1, N, _basis(k, xc)[2] @ c1


def _elastic_line(k, h, ta, tb, branch):
    """(dlA, U, x1, x2, N1, N2) of the linear line contact."""
    x1 = 2 * PI / k
    x2, c2 = _right_flat_end(k, h, ta, tb, branch)
    c1 = _left_span(k, x1, h)
    e1, u1 = _span_integrals(k, c1, x1)
    e2, u2 = _span_integrals(k, c2, 1 - x2)
    u2 += _spring_energy(_basis(k, 1 - x2) @ c2, ta, tb)
    N1 = (_basis(k, x1)[3] + k**2 * _basis(k, x1)[1]) @ c1
    N2 = -(_basis(k, 0.0)[3] @ c2)
    return e1 + e2, u1 + u2, x1, x2, N1, N2


def _spring_energy(dB, ta, tb):
    """alpha y_B^2/2 + beta y'_B^2/2 (a rigid spring stores nothing: its displacement is 0)."""
    ea = 0.0 if ta == 1 else ta / (1 - ta) * dB[0] ** 2 / 2
    eb = 0.0 if tb == 1 else tb / (1 - tb) * dB[1] ** 2 / 2
    return ea + eb


def _max_abs_y(k, coef, length):
    t = np.linspace(0.0, length, 201)
    return np.max(np.abs(coef[0] + coef[1] * t + coef[2] * np.cos(k * t) + coef[3] * np.sin(k * t)))


def _first_failure(ok, k_good, k_bad, tol=1e-12):
    """Bisect the boolean predicate ok between k_good (True) and k_bad (False)."""
    while k_bad - k_good > tol:
        mid = 0.5 * (k_good + k_bad)
        k_good, k_bad = (mid, k_bad) if ok(mid) else (k_good, mid)
    return k_good


def _earliest_failure(checks, k_good, k_bad):
    """The check that fails first between k_good (all of checks(k) pass) and k_bad (some fail):
    (name, k), k bisected per failing check (several can fail within one step of the scan)."""
    failing = [key for key, good in checks(k_bad).items() if not good]
    k, key = min((_first_failure(lambda kk, key=key: checks(kk)[key], k_good, k_bad), key)
                 for key in failing)
    return key, k


def _elastic_table(h, ta, tb, n=400):
    """The elastic-clamp path in k: free (k_cr), point contact (k_cr..k_line), line contact
    (k_line..k_end). The line phase ends at secondary buckling of the flat segment (k b = 2 pi) or
    earlier where the state stops being admissible (|y| > h on the right span, N < 0, or dlA no
    longer increasing: the right span's own buckling load is approached); `end` names which.
    """
    k0 = buckling_k(*(np.inf if t == 1 else t / (1 - t) for t in (ta, tb)))
    mode, xm = _free_mode(k0, ta, tb)
    xm = brentq(lambda x: mode[1] - k0 * np.sin(k0 * x) * mode[2] + k0 * np.cos(k0 * x) * mode[3],
                max(xm - 0.01, 1e-6), min(xm + 0.01, 1.0))
    e_mode, u_mode = _span_integrals(k0, mode, 1.0)
    u_mode += _spring_energy(_basis(k0, 1.0) @ mode, ta, tb)
    pts, xc, k = [], xm, k0

    def point_checks(kk, xc_guess):
        xcc = _xc_root(kk, h, ta, tb, xc_guess)
        c1, c2, _ = _point_system(kk, xcc, h, ta, tb)
        d, _, _, N, curv = _elastic_point(kk, h, ta, tb, xcc)
        return xcc, {"point_to_line": curv <= 0, "contact_loss": N >= -_TOL_N * h,
                     "penetration": max(_max_abs_y(kk, c1, xcc), _max_abs_y(kk, c2, 1 - xcc))
                     <= h * (1 + _TOL_Y),
                     "dlA_maximum": _elastic_point(kk * (1 + 1e-7), h, ta, tb, xcc)[0] >= d}
    while True:  # point contact, continued in k until a check fails
        xc_new, ok = point_checks(k, xc)
        if not all(ok.values()):
            break
        xc = xc_new
        pts.append((k, xc) + _elastic_point(k, h, ta, tb, xc))
        k += _DK
    x_last = pts[-1][1]
    end, k_line = _earliest_failure(lambda kk: point_checks(kk, x_last)[1], pts[-1][0], k)
    x_line = _xc_root(k_line, h, ta, tb, x_last)
    out = dict(k0=k0, mode=mode, xm=xm, e_mode=e_mode, u_mode=u_mode, point=np.array(pts),
               k_line=k_line, x_line=x_line, point_end=end)
    if end != "point_to_line":
        return out
    branch = int(np.argmin([abs(t - (1 - x_line)) for t in _right_spans(k_line, tb)]))
    line = lambda kk: _elastic_line(kk, h, ta, tb, branch)

    def checks(kk):
        d, _, x1, x2, N1, N2 = line(kk)
        c2 = _right_flat_end(kk, h, ta, tb, branch)[1]
        return {"secondary_buckling": kk * (x2 - x1) <= 2 * PI,
                "penetration": _max_abs_y(kk, c2, 1 - x2) <= h * (1 + _TOL_Y),
                "contact_loss": min(N1, N2) >= -_TOL_N * h,
                "dlA_maximum": line(kk * (1 + 1e-7))[0] >= d}
    ks = np.linspace(k_line, 8 * PI, n)
    j = next(i for i, kk in enumerate(ks[1:], 1) if not all(checks(kk).values()))
    end, k_end = _earliest_failure(checks, ks[j - 1], ks[j])
    return out | dict(branch=branch, k_end=k_end, end=end)



def linear_curve(h: float, dlA, alpha: float = np.inf, beta: float = np.inf) -> TheoryCurve:
    """Small-deformation F(Delta_lA) for frictionless walls, B stuck (dlB = 0).

    Rigid clamp: closed forms. Elastic clamp: free branch at F_cr, off-centre point contact (its
    position fixed by moment continuity), line contact, up to secondary buckling of the flat
    segment (P b^2 = 4 pi^2) or the end of admissibility (see _elastic_table); beyond it
    pattern = not_computed. FA = PA = F (see module docstring). The last transition's event names
    how the computed range ends.
    """
    dlA = np.atleast_1d(np.asarray(dlA, dtype=float))
    rows = empty_rows(dlA.size)
    ta, tb = clamp_weights(alpha, beta)
    if ta == 1 and tb == 1:
        trans = rigid_transitions(h)
        for i, d in enumerate(dlA):
            F, kap, U, pat, xc, N = _rigid_rows(h, d)
            _fill(rows, i, F, kap, U, pat, xc, N)
    else:
        tab = _elastic_table(h, ta, tb)
        trans = _elastic_fill(rows, tab, h, ta, tb, dlA)
    return TheoryCurve(dlA=dlA, transitions=trans, **rows)


def _fill(rows, i, F, kap, U, pat, xc, N):
    rows["FA"][i] = rows["PA"][i] = rows["FB"][i] = rows["PB"][i] = F
    rows["kappaA"][i], rows["energy"][i], rows["pattern"][i] = kap, U, pat
    rows["contact_x"][i], rows["contact_N"][i] = xc, N
    rows["residual"][i] = rows["penetration"][i] = 0.0 if pat != "not_computed" else np.nan


def _elastic_fill(rows, tab, h, ta, tb, dlA):
    k0, pts = tab["k0"], tab["point"]
    d_c = h**2 * tab["e_mode"]
    d_line = _elastic_point(tab["k_line"], h, ta, tb, tab["x_line"])[0]
    has_line = tab["point_end"] == "point_to_line"
    br = tab.get("branch")
    d_end = _elastic_line(tab["k_end"], h, ta, tb, br)[0] if has_line else d_line
    for i, d in enumerate(dlA):
        if d <= 0:
            _fill(rows, i, 0.0, 0.0, 0.0, "none", (np.nan,) * 2, (np.nan,) * 2)
        elif d <= d_c:
            a = np.sqrt(d / tab["e_mode"])
            kap = a * (_basis(k0, 0.0)[2] @ tab["mode"])
            _fill(rows, i, k0**2, kap, a**2 * tab["u_mode"], "none", (np.nan,) * 2, (np.nan,) * 2)
        elif d <= d_line:
            j = min(np.searchsorted(pts[:, 2], d), len(pts) - 1)
            k_lo, k_hi = pts[max(j - 1, 0), 0], (pts[j, 0] if j < len(pts) - 1 else tab["k_line"])
            state = lambda kk: _elastic_point(kk, h, ta, tb, _xc_root(kk, h, ta, tb, pts[j, 1], 0.05))
            k = brentq(lambda kk: state(kk)[0] - d, k_lo, k_hi, xtol=1e-13)
            xc = _xc_root(k, h, ta, tb, pts[j, 1], 0.05)
            e, U, kap, N, _ = _elastic_point(k, h, ta, tb, xc)
            _fill(rows, i, k**2, kap, U, "rolling_sliding_point", (xc, np.nan), (N, np.nan))
        elif d <= d_end:
            k = brentq(lambda kk: _elastic_line(kk, h, ta, tb, br)[0] - d, tab["k_line"], tab["k_end"],
                       xtol=1e-13)
            e, U, x1, x2, N1, N2 = _elastic_line(k, h, ta, tb, br)
            _fill(rows, i, k**2, 0.0, U, "sliding_line", (x1, x2), (N1, N2))
    return [transition(d_c, k0**2, "none", "rolling_sliding_point", "first_contact"),
            transition(d_line, tab["k_line"] ** 2, "rolling_sliding_point",
                       "sliding_line" if has_line else "not_computed", tab["point_end"])] + (
        [transition(d_end, tab["k_end"] ** 2, "sliding_line", "not_computed", tab["end"])]
        if has_line else [])
