"""Energies and generalized forces of the discrete rod: bending, walls (penalty + friction), clamp.

Each piece is a kernel of its own; :func:`generalized_forces` composes them. Units: EI = 1, L = 1, so
forces are in EI/L^2, moments in EI/L, energies in EI/L. ``Q = -dE/dq`` (plus the non-conservative
friction), a moment for every DOF.

Bending (a discrete elastica, second-order accurate): hinge moments
``M_0 = 2 (q_0 - 0)/ds`` at A (half-cell spring, the hole holds slope 0),
``M_i = (q_i - q_{i-1})/ds`` inside, ``M_n = 2 (theta_B - q_{n-1})/ds`` at B, so that
``E_b = sum M^2 / (2 k)`` with k = 2/ds at the ends and 1/ds inside.
"""
import numpy as np
from numba import njit

from .geometry import node_positions


@njit(cache=True)
def bending(q, n, ds, rigid_rot, Q):
    """Add the bending forces to Q; return the bending energy (EI/L)."""
    kb = 1.0 / ds
    tb = 0.0 if rigid_rot else q[n]
    m_prev = 2.0 * kb * q[0]
    energy = m_prev * m_prev / (4.0 * kb)
    for i in range(n):
        if i < n - 1:
            m_next = kb * (q[i + 1] - q[i])
            energy += m_next * m_next / (2.0 * kb)
        else:
            m_next = 2.0 * kb * (tb - q[i])
            energy += m_next * m_next / (4.0 * kb)
        Q[i] += m_next - m_prev
        m_prev = m_next
    if not rigid_rot:
        Q[n] -= m_prev
    return energy


@njit(cache=True)
def clamp_rotation(q, n, beta, rigid_rot, Q):
    """Rotational clamp spring: moment -beta theta_B on q[n]; returns its energy."""
    if rigid_rot:
        Q[n] = 0.0
        return 0.0
    Q[n] -= beta * q[n]
    return 0.5 * beta * q[n] * q[n]


@njit(cache=True)
def walls(x, y, n, h, k_wall, k_stick, mu, xref, tprev, fx, fy, normal, wall, tfric, slip):
    """Penalty wall contact with a return-mapped Coulomb stick spring, at nodes 1..n.

    Normal: ``N_j = k_wall (|y_j| - h)`` when positive, pushing the node back into the channel.
    Tangential (x): trial force ``tprev_j - k_stick (x_j - xref_j)`` where ``xref_j`` is where the
    material point now at node j was at the end of the previous load step; it is clipped to
    ``|T| <= mu N_j`` (return mapping; ``slip_j`` marks a clipped node). The history thus advances
    with load steps only, never with pseudo-time. Returns the penalty energy.
    """
    energy = 0.0
    for j in range(1, n + 1):
        pen = abs(y[j]) - h
        if pen > 0.0:
            nj = k_wall * pen
            side = 1 if y[j] > 0.0 else -1
            fy[j] -= side * nj
            normal[j] = nj
            wall[j] = side
            energy += 0.5 * k_wall * pen * pen
            if mu > 0.0:
                trial = tprev[j] - k_stick * (x[j] - xref[j])
                cap = mu * nj
                if trial > cap:
                    t = cap
                    slip[j] = True
                elif trial < -cap:
                    t = -cap
                    slip[j] = True
                else:
                    t = trial
                tfric[j] = t
                fx[j] += t
    return energy


@njit(cache=True)
def clamp_spring(y, n, alpha, rigid_y, fy):
    """Transverse clamp spring: force -alpha y_B on node n; returns its energy."""
    if rigid_y:
        return 0.0
    fy[n] -= alpha * y[n]
    return 0.5 * alpha * y[n] * y[n]


@njit(cache=True)
def nodal_to_generalized(n, ds, sn, cs, fx, fy, Q):
    """Add the moments of nodal forces to Q: node j moves with every angle q_i, i < j."""
    cfx = 0.0
    cfy = 0.0
    for i in range(n - 1, -1, -1):
        cfx += fx[i + 1]
        cfy += fy[i + 1]
        Q[i] += ds * (cs[i] * cfy - sn[i] * cfx)


@njit(cache=True)
def work_arrays(n):
    """The nodal work arrays generalized_forces fills: ``(x, y, sn, cs, fx, fy, normal, wall, tfric, slip)``."""
    return (np.empty(n + 1), np.empty(n + 1), np.empty(n), np.empty(n), np.empty(n + 1), np.empty(n + 1),
            np.empty(n + 1), np.empty(n + 1, dtype=np.int8), np.empty(n + 1), np.empty(n + 1, dtype=np.bool_))


@njit(cache=True)
def generalized_forces(q, l, p, xref, tprev, x, y, sn, cs, fx, fy, normal, wall, tfric, slip, Q):
    """All forces at configuration q and length l; fills the work arrays, returns the elastic energy.

    ``p`` is a RodParams. The returned energy is bending + clamp springs + wall penalty (friction is
    not a potential and is left out).
    """
    n = p.n
    ds = l / n
    for j in range(n + 1):
        fx[j] = 0.0
        fy[j] = 0.0
        normal[j] = 0.0
        wall[j] = 0
        tfric[j] = 0.0
        slip[j] = False
        Q[j] = 0.0
    node_positions(q, n, ds, x, y, sn, cs)
    energy = walls(x, y, n, p.h, p.k_wall, p.k_stick, p.mu, xref, tprev, fx, fy, normal, wall, tfric, slip)
    energy += clamp_spring(y, n, p.alpha, p.rigid_y, fy)
    nodal_to_generalized(n, ds, sn, cs, fx, fy, Q)
    energy += bending(q, n, ds, p.rigid_rot, Q)
    energy += clamp_rotation(q, n, p.beta, p.rigid_rot, Q)
    return energy
