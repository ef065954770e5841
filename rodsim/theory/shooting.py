"""Shooting primitives for the planar inextensible elastica (EI = 1).

State u = (x, y, theta, m, U) along the arclength s from A: x' = cos theta, y' = sin theta,
theta' = m (m = EI kappa, the moment of the material at s+ on the material at s-),
m' = -(Q cos theta + P sin theta), U' = m^2/2 (stored bending energy).
n = (-P, Q) is the force of the material at s+ on the material at s-: P is the horizontal
compression, Q the transverse (+y) shear. Both are constant between contacts. Across a contact on
the upper wall (normal force N >= 0 pushing toward -y, friction force -f along x on the rod):
Q+ = Q- + N, P+ = P- - f. H = m^2/2 + Q sin theta - P cos theta is conserved between contacts, and
at a contact (theta = 0) it jumps by +f; the thrust F = -H (= P - kappa^2/2 where theta = 0).
"""
from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar, root

RTOL, ATOL = 1e-11, 1e-13  # integrator tolerances
XTOL = 1e-13  # Newton (hybr) tolerance on the unknowns
STEP_FACTOR = 0.5  # hybr initial step bound (x its scaled norm): keeps trials near the guess
N_SAMPLE = 64  # points per piece for the penetration check


def _rhs(s, u, P, Q):
    c, sn = np.cos(u[2]), np.sin(u[2])
    return [c, sn, u[3], -(Q * c + P * sn), 0.5 * u[3] ** 2]


def span(u0, P, Q, length, dense=False):
    """Integrate one free span of the given arclength; returns the end state (and the solution)."""
    if length <= 0:
        return (np.array(u0, float), None) if dense else np.array(u0, float)
    sol = solve_ivp(_rhs, (0.0, length), u0, method="DOP853", rtol=RTOL, atol=ATOL,
                    args=(P, Q), dense_output=dense)
    end = sol.y[:, -1]
    return (end, sol) if dense else end


def newton(fun, z0):
    """Solve fun(z) = 0 (MINPACK hybr); returns (z, max-norm residual, success flag)."""
    r = root(fun, np.asarray(z0, float), method="hybr", options={"xtol": XTOL, "factor": STEP_FACTOR})
    res = float(np.max(np.abs(fun(r.x))))
    return r.x, res, bool(r.success) or res < 1e-10


def max_abs_y(pieces):
    """max |y| over a piecewise solution: list of (u0, P, Q, length); sampled, then the largest
    sample refined by a bounded 1-D search on the dense output."""
    ymax = 0.0
    for u0, P, Q, length in pieces:
        end, sol = span(u0, P, Q, length, dense=True)
        ymax = max(ymax, abs(u0[1]), abs(end[1]))
        if sol is None:
            continue
        s = np.linspace(0, length, N_SAMPLE)
        i = int(np.argmax(np.abs(sol.sol(s)[1])))
        lo, hi = s[max(i - 1, 0)], s[min(i + 1, N_SAMPLE - 1)]
        r = minimize_scalar(lambda t: -abs(sol.sol(t)[1]), bounds=(lo, hi), method="bounded",
                            options={"xatol": 1e-12 * length})
        ymax = max(ymax, -r.fun)
    return ymax


def thrust(m, theta, P, Q):
    """F = -H = P cos theta - Q sin theta - m^2/2: the energetic (Eshelby) axial force."""
    return P * np.cos(theta) - Q * np.sin(theta) - 0.5 * m**2
