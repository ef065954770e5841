"""Branch switching at a bifurcation: leave the branch along the critical mode.

At a located bifurcation point X* an eigenvalue of the constrained stiffness is zero; its mode v
(angles) with the reactions that keep it in equilibrium to first order (mu_v = -(J J^T)^-1 J H v)
and no change of length is the direction phi of the new branch (a symmetry-breaking pitchfork: the
old branch is symmetric and v antisymmetric, so phi is orthogonal to the old tangent). The first
point of each new half-branch is the correction of X* +- delta phi on the plane
``phi^T W (X - X*) = +-delta``, which the old branch crosses only at second order.
"""
from __future__ import annotations

import numpy as np

from .corrector import Scaling, correct
from .model import RodModel
from .trace import Point, make_point

SWITCH_STEP = 0.02   # delta, in the scaled arclength units of corrector.Scaling


def critical_direction(model: RodModel, sc: Scaling, p: Point, t_branch) -> tuple[np.ndarray, float]:
    """phi = (phi_z, phi_l) at the bifurcation point p: its eigenvalue nearest zero's mode, made
    W-orthogonal to the old branch's tangent ``t_branch`` and of unit W-norm. (p's own tangent is
    not that: at the bifurcation the bordered system has a two-dimensional kernel, and its solution
    there leans on the critical mode; the tangent of the point before it is the branch's.)"""
    m = int(np.argmin(np.abs(p.spec.values)))
    v = p.spec.modes[:, m]
    H = model.hessian(p.z, p.l)
    J = model.constraint_jacobian(p.z, p.l)
    mu_v = -np.linalg.solve(J @ J.T, J @ (H @ v))
    pz, pl = np.r_[v, mu_v], 0.0
    tz, tl = t_branch
    dot = float(np.sum(sc.w ** 2 * pz * tz) + sc.wl ** 2 * pl * tl)
    pz, pl = pz - dot * tz, pl - dot * tl
    s = sc.norm(pz, pl)
    return pz / s, pl / s


def switch(model: RodModel, sc: Scaling, p: Point, t_branch) -> list[Point]:
    """The first points of the branches leaving the bifurcation point p (+- phi; ``t_branch`` the old
    branch's tangent next to p), each with its tangent oriented away from p; the directions whose
    correction fails are left out."""
    pz, pl = critical_direction(model, sc, p, t_branch)
    row = sc.row(pz, pl)
    base = float(row @ np.r_[p.z, p.l])
    out = []
    for sign in (1.0, -1.0):
        d = sign * SWITCH_STEP
        c = correct(model, p.z + d * pz, p.l + d * pl, row, base + d)
        if c.converged:
            out.append(make_point(model, sc, c, (sign * pz, sign * pl)))
    return out
