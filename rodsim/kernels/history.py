"""Friction history carried from one load step to the next (material points, not nodes).

Nodes are spread uniformly over the current length, so the material at a node changes from one
load step to the next: material enters at A, so the point now at arc length s was at s - dlA_step
at the end of the previous step. Its position there is the stick anchor of the wall friction.
"""
from typing import NamedTuple

import numpy as np

from .fillet import contact_x
from .forces import bending, generalized_forces, work_arrays
from .jit import kernel


@kernel
def material_reference(x_old, t_old, theta_b_old, n, l_old, l_new, feed_step, xref, tprev, cref):
    """For each node j of the new step: where its material was (``xref``, L), the friction force it
    carried (``tprev``, EI/L^2, interpolated) and the slope dx/ds there (``cref``).

    Upstream of A the rod is straight on the axis (x = s); beyond B it is straight along theta_B.
    """
    ds_old = l_old / n
    ds_new = l_new / n
    for j in range(n + 1):
        s = j * ds_new - feed_step
        if s <= 0.0:
            xref[j] = s
            tprev[j] = 0.0
            cref[j] = 1.0
        elif s >= l_old:
            c = np.cos(theta_b_old)
            xref[j] = x_old[n] + (s - l_old) * c
            tprev[j] = 0.0
            cref[j] = c
        else:
            f = s / ds_old
            i = min(int(f), n - 1)
            w = f - i
            xref[j] = x_old[i] + w * (x_old[i + 1] - x_old[i])
            cref[j] = (x_old[i + 1] - x_old[i]) / ds_old
            tprev[j] = (1.0 - w) * t_old[i] + w * t_old[i + 1]


class NodalState(NamedTuple):
    """The nodal state at a configuration (:func:`equilibrium_state`); arrays of size n+1."""
    x: np.ndarray        # node positions, L
    y: np.ndarray
    normal: np.ndarray   # wall normal force of each node's contact, EI/L^2 (forces.walls)
    wall: np.ndarray     # the wall each contact presses (+-1, 0)
    xcon: np.ndarray     # position of each node's contact point, L
    ycon: np.ndarray
    tfric: np.ndarray    # friction force of each contact, EI/L^2
    slip: np.ndarray     # contact at the Coulomb limit
    fx: np.ndarray       # friction forces as they act on the nodes (forces.stick_trial)
    fy: np.ndarray       # conservative vertical nodal forces (walls at the contact points, clamp spring)
    e_bend: float        # bending energy, EI/L
    e_total: float       # bending + clamp springs + wall penalty, EI/L


def equilibrium_state(q, l, p, xref, tprev) -> NodalState:
    """Nodal state at configuration q: positions, contact and friction arrays, and energies.

    Plain Python: it runs once per solve, and as a kernel it would compile the whole force
    computation once more.
    """
    n = p.n
    w = work_arrays(n)
    e_total = generalized_forces(q, l, p, xref, tprev, w, np.empty(n + 1))
    e_bend = bending(q, n, l / n, p.rigid_rot, p.dispersion, np.zeros(n + 1))
    xcon = np.empty(n + 1)
    contact_x(q, w.x, n, l / n, xcon)
    return NodalState(w.x, w.y, w.normal, w.wall, xcon, w.ycon, w.tfric, w.slip, w.fx, w.fy, e_bend, e_total)
