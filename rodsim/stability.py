"""Stability indicator of an equilibrium: the lowest eigenvalue of the constrained stiffness.

``lambda_min`` of ``Z^T H Z v = lambda Z^T M Z v``, with H the Hessian of the Lagrangian
``E + mu_x (x_B - L) + mu_y y_B`` (the exact tangent stiffness of kernels.stiffness, with the
wall contacts that carry a force: the derivative of the generalized forces, tests/test_newton.py), Z a
basis of the constraint tangent space and M the banded fictitious mass (the stiffness without axial
load).
Frictionless, H is symmetric (symmetrized against round-off) and lambda_min its lowest eigenvalue.
With wall friction a slipping contact makes H non-symmetric (its friction force mu N follows N);
lambda_min is then the real part of the eigenvalue with the lowest real part: a static (divergence)
instability is where it crosses zero. Symmetrizing instead would be wrong there: the symmetric part
of the friction coupling has negative eigenvalues of its own, so it would call unstable the sliding
states of scenarios/rolling_sliding_point, which the relaxation returns to when kicked (false jumps).
Dimensionless: about 1 for a state held firmly by bending and walls, 0 at a bifurcation or limit point, negative when the state is unstable. It is
computed on the full space even for a mirror-restricted run, so it tells whether the symmetric branch
is stable against asymmetric perturbations. Cost: O(n), a few banded factorizations in the node
heights (kernels.spectrum; its fall-back, the dense n x n eigenproblem, is the tests' reference).
"""
from __future__ import annotations

import functools

import numpy as np
from threadpoolctl import ThreadpoolController

from .kernels.forces import friction_history, generalized_forces, work_arrays
from .kernels.mass import assemble_banded, linearization
from .kernels.stiffness import stiffness
from .kernels.params import RodParams
from .kernels.spectrum import FAST, lowest_eigenvalue


@functools.lru_cache(maxsize=1)
def _blas():
    """The process's thread pools, found once (finding them costs more than the eigenproblem)."""
    return ThreadpoolController()


def stability_margin(q, l, p: RodParams, xref, tprev, mu_x: float, mu_y: float, mode: bool = False):
    """lambda_min of the constrained, mass-normalized stiffness at the equilibrium (q, l); with
    ``mode``, also its eigenvector (angles, size n+1, largest entry +1).

    O(n) by kernels.spectrum (frictionless: certified to EIG_TOL by Sylvester's inertia; with
    friction: the real eigenvalue nearest 0, checked by the determinant's sign); where it cannot
    certify its answer, the dense eigenproblem of :func:`dense_margin`."""
    status, lam, vec = lowest_eigenvalue(q, l, p, *friction_history(p, xref, tprev), mu_x, mu_y)
    if status != FAST:
        return dense_margin(q, l, p, xref, tprev, mu_x, mu_y, mode)
    return (lam, vec) if mode else lam


def dense_margin(q, l, p: RodParams, xref, tprev, mu_x: float, mu_y: float, mode: bool = False):
    """:func:`stability_margin` by the dense generalized eigenproblem, O(n^3): the fast path's
    fall-back and its reference. Its algebra runs on one BLAS thread: at these sizes threads only
    contend."""
    with _blas().limit(limits=1):
        return _margin(q, l, p, xref, tprev, mu_x, mu_y, mode)


def tangent_stiffness(q, l, p, xref, tprev):
    """``(-dQ/dq, ycon)`` at q: the tangent stiffness (n+1 x n+1) with the wall contacts that carry a
    force, and the contact heights of the work arrays."""
    n = p.n
    work = work_arrays(n)
    generalized_forces(q, l, p, xref, tprev, work, np.empty(n + 1))
    x, _, sn, cs, fx, fy, normal, wall, ycon, tfric, slip = work
    return stiffness(q, l, p, xref, tprev, work), ycon


def _margin(q, l, p, xref, tprev, mu_x, mu_y, mode):
    import scipy.linalg  # only runs that ask for the indicator pay for importing it
    n = p.n
    ds = l / n
    dof = n if p.rigid_rot else n + 1
    K, ycon = tangent_stiffness(q, l, p, xref, tprev)
    H = K[:dof, :dof]
    H[np.arange(n), np.arange(n)] -= ds * (mu_x * np.cos(q[:n]) + mu_y * np.sin(q[:n]))
    # mass: C^T A C with A pentadiagonal in the node heights (kernels.mass)
    b0, b1, b2 = np.empty(n + 1), np.empty(n + 1), np.empty(n + 1)
    near, dh = np.empty(n + 1), np.empty(n)
    linearization(q, np.cos(q[:n]), ycon, n, ds, p.h, dh, near)
    assemble_banded(n, ds, dh, q, p.rigid_rot, p.beta, p.rigid_y, p.alpha, near, p.k_wall, b0, b1, b2)
    A = np.diag(b0) + np.diag(b1[:n], 1) + np.diag(b1[:n], -1) + np.diag(b2[:n - 1], 2) + np.diag(b2[:n - 1], -2)
    C = np.zeros((n + 1, n + 1))
    C[:n, :n] = np.tril(np.ones((n, n))) * dh[None, :]
    C[n, n] = 1.0
    M = (C.T @ A @ C)[:dof, :dof]
    rows = [np.r_[-ds * np.sin(q[:n]), np.zeros(dof - n)]]
    if p.rigid_y:
        rows.append(np.r_[ds * np.cos(q[:n]), np.zeros(dof - n)])
    Z = scipy.linalg.null_space(np.array(rows))
    Hz, Mz = Z.T @ H @ Z, Z.T @ M @ Z
    if p.mu > 0.0:
        ev, vecs = scipy.linalg.eig(Hz, Mz)
        k = int(np.argmin(ev.real))
        lam, vec = float(ev[k].real), vecs[:, k].real
    else:
        low, vecs = scipy.linalg.eigh(0.5 * (Hz + Hz.T), Mz, subset_by_index=[0, 0])
        lam, vec = float(low[0]), vecs[:, 0]
    if not mode:
        return lam
    v = np.zeros(n + 1)
    v[:dof] = Z @ vec
    return lam, v / v[np.argmax(np.abs(v))]
