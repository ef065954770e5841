"""Shooting primitives for the planar inextensible elastica (EI = 1).

State u = (x, y, theta, m, U) along the arclength s from A: x' = cos theta, y' = sin theta,
theta' = m (m = EI kappa, the moment of the material at s+ on the material at s-),
m' = -(Q cos theta + P sin theta), U' = m^2/2 (stored bending energy).
n = (-P, Q) is the force of the material at s+ on the material at s-: P is the horizontal
compression, Q the transverse (+y) shear. Both are constant between contacts. Across a contact on
the upper wall (normal force N >= 0 pushing toward -y, friction force -f along x on the rod):
Q+ = Q- + N, P+ = P- - f. H = m^2/2 + Q sin theta - P cos theta is conserved between contacts, and
at a contact (theta = 0) it jumps by +f; the thrust F = -H (= P - kappa^2/2 where theta = 0).
A span between contacts is a pendulum and is evaluated in closed form (ClosedFormSpan, Jacobi
elliptic functions; agrees with DOP853 at rtol 1e-14 to about 1e-13, tests/theory/test_friction_clamp.py).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.integrate import odeint, solve_ivp
from scipy.optimize import minimize_scalar, root
from scipy.special import ellipeinc, ellipj, ellipkinc

RTOL, ATOL = 1e-11, 1e-13  # integrator tolerances (DOP853; the fallback and the reference)
RTOL_LSODA, ATOL_LSODA, MXSTEP = 1e-12, 1e-14, 100000  # LSODA (fallback end states)
R_MIN = 1e-9  # |(P, Q)| below this: no pendulum scale, the span is integrated numerically
XTOL = 1e-13  # Newton (hybr) tolerance on the unknowns
STEP_FACTOR = 0.5  # hybr initial step bound (x its scaled norm): keeps trials near the guess
FD_STEP = 1.5e-8  # finite-difference step of the Jacobian, ~sqrt(machine eps), times max(|z_j|, 1)
N_SAMPLE = 64  # points per piece for the penetration check


def _rhs(s, u, P, Q):
    c, sn = np.cos(u[2]), np.sin(u[2])
    return [c, sn, u[3], -(Q * c + P * sn), 0.5 * u[3] ** 2]


def _rhs_lsoda(u, s, P, Q):
    c, sn = math.cos(u[2]), math.sin(u[2])
    return [c, sn, u[3], -(Q * c + P * sn), 0.5 * u[3] ** 2]


class ClosedFormSpan:
    """One free span in closed form (Jacobi elliptic functions): the elastica with constant end
    forces is a pendulum. With R = |(P, Q)|, phi = atan2(Q, P) and psi = theta + phi,
    P sin theta + Q cos theta = R sin psi, so m' = -R sin psi and psi'' = -R sin psi, with the
    first integral E = m^2/2 - R cos psi and the modulus k^2 = m^2/(4R) + sin^2(psi/2).
      k^2 < 1 (libration): sin(psi/2) = k sn(v), m = 2 k sqrt(R) cn(v), v = sqrt(R) s + c;
      k^2 >= 1 (rotation): psi/2 = +-am(w), m = +-2 k sqrt(R) dn(w), w = k sqrt(R) s + c,
      parameter 1/k^2.
    The quadratures follow from m' = -R sin psi and R cos psi = m^2/2 - E:
      int sin psi = -(m - m0)/R, int cos psi = (I2/2 - E s)/R, I2 = int m^2 (incomplete
      elliptic integrals of the second kind), U = U0 + I2/2.
    ``sol(s)`` evaluates the state at the arclengths s (array or scalar) from the span's start."""

    def __init__(self, u0, P, Q):
        self.u0 = [float(v) for v in u0]
        th0, m0 = self.u0[2], self.u0[3]
        self.R = R = math.hypot(P, Q)
        self.phi = phi = math.atan2(Q, P)
        psi0 = th0 + phi
        self.turns = round(psi0 / (2 * math.pi))
        psi0 -= 2 * math.pi * self.turns
        self.w = w = math.sqrt(R)
        self.E = 0.5 * m0 * m0 - R * math.cos(psi0)
        self.k2 = k2 = m0 * m0 / (4 * R) + math.sin(psi0 / 2) ** 2
        self.k = math.sqrt(k2)
        if k2 < 1:
            self.am0 = math.atan2(math.sin(psi0 / 2), m0 / (2 * w))
            self.par = k2
        else:
            self.sg = 1.0 if m0 >= 0 else -1.0
            self.am0 = self.sg * psi0 / 2
            self.par = 1 / k2
        self.c = float(ellipkinc(self.am0, self.par))
        self.E0 = float(ellipeinc(self.am0, self.par))

    def sol(self, s):
        s = np.asarray(s, float)
        x0, y0, _, m0, U0 = self.u0
        R, w, k, k2 = self.R, self.w, self.k, self.k2
        if k2 < 1:
            v = w * s + self.c
            sn, cn, dn, ph = ellipj(v, k2)
            m = 2 * k * w * cn
            psi = 2 * np.arcsin(np.clip(k * sn, -1.0, 1.0))
            I2 = 4 * w * (ellipeinc(ph, k2) - self.E0 - (1 - k2) * (v - self.c))
        else:
            v = k * w * s + self.c
            sn, cn, dn, ph = ellipj(v, self.par)
            m = self.sg * 2 * k * w * dn
            psi = self.sg * 2 * ph
            I2 = 4 * k * w * (ellipeinc(ph, self.par) - self.E0)
        Ss = -(m - m0) / R
        Sc = (0.5 * I2 - self.E * s) / R
        cp, sp = math.cos(self.phi), math.sin(self.phi)
        return np.array([x0 + cp * Sc + sp * Ss, y0 + cp * Ss - sp * Sc,
                         psi - self.phi + 2 * math.pi * self.turns, m, U0 + 0.5 * I2])


def span(u0, P, Q, length, dense=False):
    """One free span of the given arclength; returns the end state (and an object whose
    ``sol(s)`` gives the state along it): closed form (ClosedFormSpan), or for |(P, Q)| < R_MIN
    numerically (LSODA for the end state, DOP853 with dense output)."""
    if length <= 0:
        return (np.array(u0, float), None) if dense else np.array(u0, float)
    if math.hypot(P, Q) >= R_MIN:
        cf = ClosedFormSpan(u0, P, Q)
        end = cf.sol(length)
        if np.all(np.isfinite(end)):
            return (end, cf) if dense else end
    return span_ode(u0, P, Q, length, dense)


def span_ode(u0, P, Q, length, dense=False):
    """The span by numerical integration (the reference for the closed form, and its fallback)."""
    if not dense:
        return odeint(_rhs_lsoda, np.asarray(u0, float), [0.0, length], args=(P, Q), rtol=RTOL_LSODA,
                      atol=ATOL_LSODA, mxstep=MXSTEP)[-1]
    sol = solve_ivp(_rhs, (0.0, length), u0, method="DOP853", rtol=RTOL, atol=ATOL,
                    args=(P, Q), dense_output=True)
    return sol.y[:, -1], sol


def fd_jacobian(fun, z):
    """Forward-difference Jacobian of fun at z with steps FD_STEP * max(|z_j|, 1).

    The unknowns are O(1) or larger in EI = L = 1 units, so the step has an absolute floor:
    MINPACK's own step (relative, sqrt(eps) |z_j|) vanishes for an unknown that is round-off
    small in the guess (N ~ 1e-33 at first contact), whose Jacobian column then comes out zero
    and stalls hybr at the guess."""
    z = np.asarray(z, float)
    f0 = np.asarray(fun(z), float)
    J = np.empty((f0.size, z.size))
    for j in range(z.size):
        dz = FD_STEP * max(abs(z[j]), 1.0)
        zj = z.copy()
        zj[j] += dz
        J[:, j] = (np.asarray(fun(zj), float) - f0) / dz
    return J


def newton(fun, z0):
    """Solve fun(z) = 0 (MINPACK hybr, Jacobian by fd_jacobian, the evaluation budget of hybr
    without a Jacobian); returns (z, max-norm residual, success flag)."""
    z0 = np.asarray(z0, float)
    r = root(fun, z0, jac=lambda z: fd_jacobian(fun, z), method="hybr",
             options={"xtol": XTOL, "factor": STEP_FACTOR, "maxfev": 200 * (z0.size + 1)})
    res = float(np.max(np.abs(fun(r.x))))
    return r.x, res, bool(r.success) or res < 1e-10


def max_abs_y(pieces):
    """max |y| over a piecewise solution: list of (u0, P, Q, length); the ends exactly, and every
    interior local maximum of |y| on N_SAMPLE samples refined by a bounded 1-D search on the dense
    output (all of them, not only the largest: a second approach to a wall, say at the far wall,
    is then measured as precisely as the contact itself)."""
    ymax = 0.0
    for u0, P, Q, length in pieces:
        end, sol = span(u0, P, Q, length, dense=True)
        ymax = max(ymax, abs(u0[1]), abs(end[1]))
        if sol is None:
            continue
        s = np.linspace(0, length, N_SAMPLE)
        a = np.abs(sol.sol(s)[1])
        for i in 1 + np.flatnonzero((a[1:-1] > a[:-2]) & (a[1:-1] >= a[2:])):
            r = minimize_scalar(lambda t: -abs(sol.sol(t)[1]), bounds=(s[i - 1], s[i + 1]),
                                method="bounded", options={"xatol": 1e-12 * length})
            ymax = max(ymax, a[i], -r.fun)
    return ymax


def thrust(m, theta, P, Q):
    """F = -H = P cos theta - Q sin theta - m^2/2: the energetic (Eshelby) axial force."""
    return P * np.cos(theta) - Q * np.sin(theta) - 0.5 * m**2
