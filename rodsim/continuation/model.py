"""The discrete rod as the continuation sees it: the one adapter onto the simulator's kernels.

Everything the continuation asks of the model goes through :class:`RodModel`, so that the kernels
behind it (today's dense ``rodsim.stability.tangent_stiffness``; later a banded stiffness and its
LDL^T) change in this file only. It is the same discrete model as ``rodsim.simulate``: the forces of
``rodsim.kernels.forces.generalized_forces`` (bending with its dispersion correction, the fillet wall
penalty, the clamp springs), the same end constraints (x_B = L; y_B = 0 for a rigid clamp; theta_B = 0
for a rotationally rigid one) and the same end forces.

Unknowns: ``z = (q_0 .. q_{dof-1}, mu_0 .. mu_{k-1})``, the free angles (dof = n, or n + 1 with a
rotational clamp spring, q_n = theta_B) and the constraint reactions; the parameter is the rod length
l = L + Delta_lA inside the channel (B never slips here). The equilibrium is ``G(z, l) = 0`` with

    G = [ dLambda/dq ; x_B - L ; y_B ],   Lambda = E(q, l) + mu_x (x_B - L) + mu_y y_B,

so ``dG/dz = [[H, J^T], [J, 0]]`` with H the Hessian of the Lagrangian (the stiffness of
rodsim.stability) and J the constraint rows: symmetric for frictionless walls. F_A = dLambda/dl at
fixed q (EI/L^2, compression positive): the work conjugate of Delta_lA, as rodsim.solver reports it.

Frictionless walls only (the friction history would make G depend on the load path).
"""
from __future__ import annotations

import contextlib
import functools
import math
from dataclasses import dataclass

import numpy as np
from threadpoolctl import ThreadpoolController

from ..accuracy import resolve as resolve_accuracy
from ..contact import find_regions, pattern_label
from ..errors import ScenarioError
from ..kernels.forces import generalized_forces, work_arrays
from ..kernels.geometry import constraint_rows
from ..kernels.history import equilibrium_state
from ..kernels.params import RodParams
from ..scene import Scene
from ..solver import kernel_params
from ..stability import stability_margin, tangent_stiffness

DL_FD = 1e-7   # relative step of the central difference dG/dl (G is smooth in l at fixed q)


@functools.lru_cache(maxsize=1)
def _blas():
    return ThreadpoolController()


@contextlib.contextmanager
def one_blas_thread():
    """Run the dense algebra on one BLAS thread: at these sizes (about n x n for n segments) threads
    only contend, and on a loaded machine the default thread pool makes each solve far slower."""
    with _blas().limit(limits=1):
        yield


@dataclass(frozen=True)
class State:
    """What an equilibrium (z, l) is, in the simulator's terms: forces (EI/L^2), energy (EI/L),
    node positions and contact arrays (size n+1, see kernels.history.equilibrium_state), pattern."""
    FA: float
    PA: float
    FB: float
    energy: float
    x: np.ndarray
    y: np.ndarray
    xcon: np.ndarray
    normal: np.ndarray
    wall: np.ndarray
    regions: tuple
    pattern: str


@dataclass(frozen=True)
class RodModel:
    """The scene's discrete rod (see module docstring). Build with :meth:`from_scene`."""
    rod: RodParams
    FBmax: float
    line_length: float
    gap_tol: float

    @classmethod
    def from_scene(cls, scene: Scene) -> "RodModel":
        """The model of ``scene`` (its solver.accuracy resolved as rodsim.simulate resolves it)."""
        scene = resolve_accuracy(scene)
        if scene.walls.mu != 0.0:
            raise ScenarioError(f"walls.mu = {scene.walls.mu:g}: continuation handles frictionless walls only")
        rod, _ = kernel_params(scene)
        return cls(rod, scene.clamp.FBmax, scene.line_length, scene.contact.gap_tol)

    @property
    def n(self) -> int:
        return self.rod.n

    @property
    def dof(self) -> int:
        """Free angles: n, and theta_B with a rotational clamp spring."""
        return self.rod.n if self.rod.rigid_rot else self.rod.n + 1

    @property
    def k(self) -> int:
        """End constraints: x_B = L, and y_B = 0 for a rigid clamp."""
        return 2 if self.rod.rigid_y else 1

    def angles(self, z) -> np.ndarray:
        """The kernels' q (size n+1) from z."""
        q = np.zeros(self.n + 1)
        q[:self.dof] = z[:self.dof]
        return q

    def unknowns(self, q, mu) -> np.ndarray:
        """z from the kernels' q and the reactions mu (mu_x, mu_y)."""
        return np.r_[q[:self.dof], mu[:self.k]]

    def _forces(self, q, l):
        n = self.n
        work = work_arrays(n)
        Q = np.empty(n + 1)
        energy = generalized_forces(q, l, self.rod, None, None, work, Q)
        jac = np.zeros((2, n + 1))
        constraint_rows(n, l / n, work[2], work[3], self.rod.rigid_y, jac)
        return Q, jac, work, energy

    def residual(self, z, l) -> np.ndarray:
        """G(z, l) (size dof + k): dLambda/dq (EI/L), then x_B - L and y_B (L)."""
        q = self.angles(z)
        Q, jac, work, _ = self._forces(q, l)
        x, y = work[0], work[1]
        mu = z[self.dof:]
        g = -Q[:self.dof] + jac[:self.k, :self.dof].T @ mu
        ends = np.array([x[self.n] - self.rod.L, y[self.n]])[:self.k]
        return np.r_[g, ends]

    def residual_l(self, z, l) -> np.ndarray:
        """dG/dl at fixed z, by a central difference of relative step DL_FD."""
        d = DL_FD * l
        return (self.residual(z, l + d) - self.residual(z, l - d)) / (2.0 * d)

    def hessian(self, z, l) -> np.ndarray:
        """H (dof x dof): the Hessian of the Lagrangian in the free angles, with the wall contacts that
        carry a force (their penalty is piecewise quadratic: this is the one-sided tangent)."""
        q = self.angles(z)
        K, _ = tangent_stiffness(q, l, self.rod, None, None)
        n, ds = self.n, l / self.n
        mu = np.zeros(2)
        mu[:self.k] = z[self.dof:]
        H = K[:self.dof, :self.dof].copy()
        H[np.arange(n), np.arange(n)] -= ds * (mu[0] * np.cos(q[:n]) + mu[1] * np.sin(q[:n]))
        return H

    def constraint_jacobian(self, z, l) -> np.ndarray:
        """J (k x dof): d(x_B, y_B)/dq."""
        q = self.angles(z)
        return self._forces(q, l)[1][:self.k, :self.dof]

    def jacobian(self, z, l) -> np.ndarray:
        """dG/dz = [[H, J^T], [J, 0]] (dense, size dof + k). The banded LDL^T of the same matrix
        (rodsim.kernels.banded) is where an O(n) solve and inertia count plug in."""
        H = self.hessian(z, l)
        J = self.constraint_jacobian(z, l)
        return np.block([[H, J.T], [J, np.zeros((self.k, self.k))]])

    def force_scale(self, l) -> float:
        """Scale of the residual's force rows: |G_i| / ds is a force per unit length (EI/L^2), the
        simulator's convergence measure."""
        return l / self.n

    def state(self, z, l) -> State:
        """The equilibrium's forces, shape and contact pattern (see :class:`State`)."""
        q = self.angles(z)
        rod, n = self.rod, self.n
        x, y, normal, wall, xcon, ycon, _, _, _, fy, e_bend, e_total = equilibrium_state(q, l, rod, None, None)
        mu = np.zeros(2)
        mu[:self.k] = z[self.dof:]
        FA = (-e_bend - np.dot(fy, ycon) + mu[0] * x[n] + mu[1] * y[n]) / l
        regions = find_regions(xcon, y, normal, wall, np.zeros(n + 1, dtype=bool), rod.h, 0.0,
                               self.line_length, self.gap_tol)
        return State(FA, float(mu[0]), FA, e_total, x, y, xcon, normal, wall, tuple(regions),
                     pattern_label(regions))

    def indicator(self, z, l) -> float:
        """The simulator's stability indicator at (z, l): rodsim.stability.stability_margin, the
        lowest eigenvalue of the mass-normalized constrained stiffness (same sign count as H's)."""
        mu = np.zeros(2)
        mu[:self.k] = z[self.dof:]
        return stability_margin(self.angles(z), l, self.rod, None, None, mu[0], mu[1])

    def first_mode(self, l) -> np.ndarray:
        """z of the first clamped-clamped buckling mode, theta = a sin(2 pi s), with a from the
        shortening l - L = a^2 / 4 (l - L > 0), reactions zero (the corrector finds them)."""
        s = (np.arange(self.n) + 0.5) / self.n
        q = np.zeros(self.n + 1)
        q[:self.n] = 2.0 * math.sqrt(max(l - self.rod.L, 0.0)) * np.sin(2.0 * np.pi * s)
        return self.unknowns(q, np.zeros(2))
