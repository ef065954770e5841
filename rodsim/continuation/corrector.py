"""Pseudo-arclength predictor-corrector on G(z, l) = 0 (continuation.model).

A point of a branch is X = (z, l). Arclength is measured in scaled variables, angles by h and the
length l by h^2 (every Delta_lA of the channel scales with h^2, every angle with h), reactions not at
all: ``|dX|^2 = sum (dq_i / h)^2 + (dl / h^2)^2``. The tangent t solves the bordered system

    [ dG/dz   dG/dl ] t = [0]
    [     t_prev^T W ]     [1]

(W the scaling; t_prev orients it), and the corrector is Newton on ``G(z, l) = 0`` plus the
arclength condition ``t^T W (X - X_prev) = sigma``, the same bordered matrix with the corrector's
Jacobian. The dense solve of that (dof + k + 1) system is where the banded LDL^T of dG/dz and a
bordering step (two banded solves) plug in.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .model import RodModel

CORRECTOR_MAX_ITER = 12   # Newton iterations of one correction
RES_TOL = 1e-9            # converged when max |dLambda/dq_i| / ds < RES_TOL (EI/L^2) ...
CONSTRAINT_TOL = 1e-13    # ... and |x_B - L|, |y_B| < CONSTRAINT_TOL (L)


@dataclass(frozen=True)
class Scaling:
    """Weights of the arclength norm: ``w`` on z (1/h on the angles, 0 on the reactions), ``wl`` on l."""
    w: np.ndarray
    wl: float

    @classmethod
    def for_model(cls, model: RodModel) -> "Scaling":
        h = model.rod.h
        return cls(np.r_[np.full(model.dof, 1.0 / h), np.zeros(model.k)], 1.0 / h ** 2)

    def row(self, tz, tl) -> np.ndarray:
        """The bordering row t^T W^2 for the tangent (tz, tl)."""
        return np.r_[self.w ** 2 * tz, self.wl ** 2 * tl]

    def norm(self, dz, dl) -> float:
        return float(np.sqrt(np.sum((self.w * dz) ** 2) + (self.wl * dl) ** 2))


@dataclass(frozen=True)
class Correction:
    """A corrector's outcome: the point (z, l), whether it converged, its iterations and its residual
    (max force per unit length, EI/L^2)."""
    z: np.ndarray
    l: float
    converged: bool
    iterations: int
    residual: float


def _bordered_solve(A, col, row, rhs_top, rhs_last):
    """Solve [[A, col], [row]] [x; y] = [rhs_top; rhs_last] (dense; banded bordering later)."""
    m = A.shape[0]
    B = np.empty((m + 1, m + 1))
    B[:m, :m] = A
    B[:m, m] = col
    B[m, :] = row
    sol = np.linalg.solve(B, np.r_[rhs_top, rhs_last])
    return sol[:m], float(sol[m])


def tangent(model: RodModel, sc: Scaling, z, l, prev) -> tuple[np.ndarray, float]:
    """Unit tangent (tz, tl) of the branch at the equilibrium (z, l), oriented along ``prev`` (a
    previous tangent (tz, tl), or the direction to continue in)."""
    A = model.jacobian(z, l)
    tz, tl = _bordered_solve(A, model.residual_l(z, l), sc.row(*prev), np.zeros(A.shape[0]), 1.0)
    s = sc.norm(tz, tl)
    return tz / s, tl / s


def converged(model: RodModel, G, l) -> tuple[bool, float]:
    """(converged?, force residual): see RES_TOL and CONSTRAINT_TOL."""
    dof = model.dof
    res = float(np.max(np.abs(G[:dof]))) / model.force_scale(l)
    return res < RES_TOL and float(np.max(np.abs(G[dof:]))) < CONSTRAINT_TOL, res


def correct(model: RodModel, z, l, row, target, log: list | None = None) -> Correction:
    """Newton from (z, l) on G = 0 and the linear condition ``row . (z, l) = target`` (an arclength
    condition, or a fixed l with row = e_l); ``log``, if given, gets each iterate as
    ``(force residual EI/L^2, z, l)``, for diagnosis."""
    z = z.copy()
    res = np.inf
    for it in range(CORRECTOR_MAX_ITER + 1):
        G = model.residual(z, l)
        ok, res = converged(model, G, l)
        if log is not None:
            log.append((res, z.copy(), l))
        last = float(row @ np.r_[z, l]) - target
        if ok and abs(last) <= 1e-12 * max(1.0, abs(target)):
            return Correction(z, l, True, it, res)
        if it == CORRECTOR_MAX_ITER or not np.all(np.isfinite(G)):
            break
        try:
            dz, dl = _bordered_solve(model.jacobian(z, l), model.residual_l(z, l), row, -G, -last)
        except np.linalg.LinAlgError:
            break
        z += dz
        l += dl
    return Correction(z, l, False, CORRECTOR_MAX_ITER, res)


def correct_along(model: RodModel, sc: Scaling, z0, l0, t, sigma) -> Correction:
    """The point at arclength ``sigma`` from (z0, l0) along the tangent t = (tz, tl): predictor
    X0 + sigma t, corrected on the plane ``t^T W (X - X0) = sigma``."""
    tz, tl = t
    row = sc.row(tz, tl)
    target = float(row @ np.r_[z0, l0]) + sigma
    return correct(model, z0 + sigma * tz, l0 + sigma * tl, row, target)


def at_length(model: RodModel, z, l, log: list | None = None) -> Correction:
    """The equilibrium at fixed length l from the guess z (natural-parameter Newton; ``log`` as in
    :func:`correct`)."""
    row = np.zeros(model.dof + model.k + 1)
    row[-1] = 1.0
    return correct(model, z, l, row, l, log)
