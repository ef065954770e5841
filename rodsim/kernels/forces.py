"""Energies and generalized forces of the discrete rod: bending, walls (penalty + friction), clamp.

Each piece is a kernel of its own; :func:`generalized_forces` composes them. Units: EI = 1, L = 1, so
forces are in EI/L^2, moments in EI/L, energies in EI/L. ``Q = -dE/dq`` (plus the non-conservative
friction), a moment for every DOF.

Bending (a discrete elastica): hinge moments
``M_0 = 2 (q_0 - 0)/ds`` at A (half-cell spring, the hole holds slope 0),
``M_i = (q_i - q_{i-1})/ds`` inside, ``M_n = 2 (theta_B - q_{n-1})/ds`` at B, so that
``E_b = sum M^2 / (2 k)`` with k = 2/ds at the ends and 1/ds inside; plus, unless the scene turns it
off (``rod.dispersion_correction = false``: RodParams.dispersion = 0, else DISPERSION), the dispersion
correction
``(dispersion / (2 ds)) sum_{i<n} (phi_{i+1} - phi_i)^2`` on the turning angles (:func:`hinge`): the
hinge springs alone carry a wave of wavenumber k with the stiffness (4/ds^2) sin^2(k ds/2) = k^2
(1 - (k ds)^2/12 + ...), the O(ds^2) error of every buckling load and of the free shape's shortening;
the correction with weight 1/12 adds (k ds)^2/12 k^2 and cancels it, which leaves O(ds^4) in the free
phases (tests/test_dispersion.py).

The nodal work arrays travel as one record, :class:`Work`.
"""
from typing import NamedTuple

import numpy as np

from .fillet import contact_material, extremum_weight, fillet_offset
from .geometry import node_positions
from .jit import kernel


DISPERSION = 1.0 / 12.0   # weight of the bending energy's dispersion correction (module docstring)


@kernel
def hinge(q, i, n, rigid_rot):
    """Turning angle phi_i (rad) of hinge i = 0..n and its gradient, two entries: ``(phi, ia, da, ib, db)``
    with ``dphi/dq_ia = da``, ``dphi/dq_ib = db``. At the ends the mirror image of the first (last)
    segment in the hole (the clamp) makes the full angle: ``phi_0 = 2 q_0``, ``phi_n = 2 (theta_B -
    q_{n-1})`` (theta_B = q_n, 0 for a rigid rotation, whose entry then has db = 0)."""
    if i == 0:
        return 2.0 * q[0], 0, 2.0, 0, 0.0
    if i == n:
        tb = 0.0 if rigid_rot else q[n]
        return 2.0 * (tb - q[n - 1]), n - 1, -2.0, n, (0.0 if rigid_rot else 2.0)
    return q[i] - q[i - 1], i, 1.0, i - 1, -1.0


@kernel
def bending(q, n, ds, rigid_rot, dispersion, Q):
    """Add the bending forces to Q; return the bending energy (EI/L); ``dispersion`` the weight of the
    dispersion correction (0: none)."""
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
    if dispersion == 0.0:
        return energy
    c = dispersion / ds
    phi_a, ia, da, ib, db = hinge(q, 0, n, rigid_rot)
    for i in range(n):
        phi_b, ja, ea, jb, eb = hinge(q, i + 1, n, rigid_rot)
        t = c * (phi_b - phi_a)
        energy += 0.5 * t * (phi_b - phi_a)
        Q[ja] -= t * ea
        Q[jb] -= t * eb
        Q[ia] += t * da
        Q[ib] += t * db
        phi_a, ia, da, ib, db = phi_b, ja, ea, jb, eb
    return energy


@kernel
def clamp_rotation(q, n, beta, rigid_rot, Q):
    """Rotational clamp spring: moment -beta theta_B on q[n]; returns its energy."""
    if rigid_rot:
        Q[n] = 0.0
        return 0.0
    Q[n] -= beta * q[n]
    return 0.5 * beta * q[n] * q[n]


STICK_WINDOW = 2   # nodes on either side of a contact whose carried friction it takes over


@kernel
def stick_trial(q, j, n, ds, weight, x, k_stick, xref, tprev):
    """Trial friction force of the stick spring of the contact at node j (weight w), EI/L^2, and the
    slip ``u`` it is computed from; returns ``(trial, u, m, lam, dlam_a, dlam_b)``.

    The friction force is carried by the contact, not by a material point: it starts from the
    friction ``tprev`` the previous load step left within STICK_WINDOW nodes (a contact rolls along
    the rod, its extremum moving from node to node) and changes by ``-k_stick u``, u the slip since
    then of the material at the contact point, interpolated between node j and its neighbour m
    (fillet.contact_material; ``u_i = x_i - xref_i``), so that it is continuous as the contact
    rolls past a node. Both are scaled by w: two nodes sharing a contact at weight 1/2 carry it once
    (spring stiffness ``w k_stick``)."""
    carried = 0.0
    for i in range(max(1, j - STICK_WINDOW), min(n, j + STICK_WINDOW) + 1):
        carried += tprev[i]
    m, lam, la, lb = contact_material(q, j, n, ds)
    u = (1.0 - lam) * (x[j] - xref[j]) + lam * (x[m] - xref[m])
    return weight * (carried - k_stick * u), u, m, lam, la, lb


@kernel
def _stick(q, j, ds, weight, nj, p, xref, tprev, work, Q):
    """Return mapping of the stick spring at node j on the Coulomb cone ``|T| <= mu nj``; T acts on
    the contact's material point: ``(1 - lam) T`` on node j, ``lam T`` on m, and ``T (u_m - u_j)``
    times dlam on the angles (the point moves along the rod with them)."""
    n = p.n
    x = work.x
    trial, u, m, lam, la, lb = stick_trial(q, j, n, ds, weight, x, p.k_stick, xref, tprev)
    cap = p.mu * nj
    if trial > cap:
        t = cap
        work.slip[j] = True
    elif trial < -cap:
        t = -cap
        work.slip[j] = True
    else:
        t = trial
    work.tfric[j] = t
    work.fx[j] += (1.0 - lam) * t
    work.fx[m] += lam * t
    if j < n:
        du = (x[m] - xref[m]) - (x[j] - xref[j])
        Q[j - 1] += t * du * la
        Q[j] += t * du * lb


@kernel
def walls(q, ds, p, xref, tprev, work, Q):
    """Penalty wall contact on the rod's smooth curve, with a return-mapped Coulomb stick spring.

    The curve is the chain of fillets (:mod:`~rodsim.kernels.fillet`); its penetration into a wall is
    measured at its extrema: node j, j = 1..n-1, has one where q_{j-1}, q_j change sign (weight 1/2
    for each node beside an exactly level segment, so the energy stays continuous as an extremum
    passes a segment midpoint); the clamp node n counts as one. An extremum toward a wall (a top for
    y = +h, a bottom for y = -h) beyond it adds ``w k_wall pen^2 / 2``; one away from the wall but still
    beyond it (a dip between two touching tops) subtracts as much. The energy is thus k_wall/4 times
    the total variation of pen^2 along the curve: continuous when a contact splits in two, with
    forces at a flat's ends and none inside (as the elastica's line contact). The contact point
    moves continuously along the rod as it rolls, instead of hopping from node to node.
    A force acts on its node (``fy``) and, through the fillet, on the two segment angles
    (``N dg/da, N dg/db``). ``normal`` (> 0 for a contact, < 0 for a dip's correction), ``wall``
    (+-1), ``ycon`` (the extremum's height; the node's height elsewhere).
    Tangential (x): the stick spring of :func:`stick_trial` on the material point under the contact
    (between node j and its neighbour), anchored where that material was at the end of the previous
    load step (``xref``), clipped to ``|T| <= mu N_j`` (return mapping; ``slip_j`` marks a clipped
    contact); ``tfric_j`` is the contact's friction force. The history thus advances with load steps
    only, never with pseudo-time; ``xref, tprev`` None: frictionless (see :func:`friction_history`).
    ``p`` RodParams, ``work`` the :class:`Work` record (x, y filled). Returns the penalty energy.
    """
    n = p.n
    h = p.h
    y = work.y
    ycon = work.ycon
    energy = 0.0
    ycon[0] = y[0]
    for j in range(1, n + 1):
        ycon[j] = y[j]
        weight = extremum_weight(q, j, n)
        if weight == 0.0:
            continue
        ga = 0.0
        gb = 0.0
        if j < n:
            top = 1 if q[j - 1] > q[j] else -1
            g, ga, gb = fillet_offset(q[j - 1], q[j], ds)
            ycon[j] = y[j] + g
        else:
            top = 1 if y[j] > 0.0 else -1
        side = 1 if ycon[j] > 0.0 else -1
        pen = side * ycon[j] - h
        if not pen > 0.0:
            continue
        sign = 1.0 if top == side else -1.0       # toward the wall it touches, or a dip
        nj = sign * weight * p.k_wall * pen
        f = -side * nj
        work.fy[j] += f
        Q[j - 1] += f * ga
        if j < n:
            Q[j] += f * gb
        work.normal[j] = nj
        work.wall[j] = side
        energy += 0.5 * sign * weight * p.k_wall * pen * pen
        if xref is not None and p.mu > 0.0 and nj > 0.0:
            _stick(q, j, ds, weight, nj, p, xref, tprev, work, Q)
    return energy


@kernel
def clamp_spring(y, n, alpha, rigid_y, fy):
    """Transverse clamp spring: force -alpha y_B on node n; returns its energy."""
    if rigid_y:
        return 0.0
    fy[n] -= alpha * y[n]
    return 0.5 * alpha * y[n] * y[n]


@kernel
def nodal_to_generalized(n, ds, sn, cs, fx, fy, Q):
    """Add the moments of nodal forces to Q: node j moves with every angle q_i, i < j."""
    cfx = 0.0
    cfy = 0.0
    for i in range(n - 1, -1, -1):
        cfx += fx[i + 1]
        cfy += fy[i + 1]
        Q[i] += ds * (cs[i] * cfy - sn[i] * cfx)


class Work(NamedTuple):
    """The nodal work arrays :func:`generalized_forces` fills (size n+1 unless noted)."""
    x: np.ndarray        # node positions, L
    y: np.ndarray
    sn: np.ndarray       # sin, cos of the n segment angles
    cs: np.ndarray
    fx: np.ndarray       # nodal forces on the rod, EI/L^2: friction (x) ...
    fy: np.ndarray       # ... walls at the contact points and the transverse clamp spring (y)
    normal: np.ndarray   # wall normal force of each node's contact (< 0: a dip's correction), EI/L^2
    wall: np.ndarray     # int8: the wall a node's contact presses, +1, -1, 0 for none
    ycon: np.ndarray     # height of each node's contact point (the node's own height elsewhere), L
    tfric: np.ndarray    # friction force of each contact, EI/L^2
    slip: np.ndarray     # bool: the contact's friction is at the Coulomb limit


@kernel
def work_arrays(n):
    """A :class:`Work` record for a rod of n segments (uninitialized)."""
    return Work(np.empty(n + 1), np.empty(n + 1), np.empty(n), np.empty(n), np.empty(n + 1), np.empty(n + 1),
                np.empty(n + 1), np.empty(n + 1, dtype=np.int8), np.empty(n + 1), np.empty(n + 1),
                np.empty(n + 1, dtype=np.bool_))


def friction_history(p, xref, tprev):
    """The friction history ``(xref, tprev)`` as the kernels take it: ``(None, None)`` for frictionless
    walls (``p.mu = 0``), so that they are compiled without the friction code (see rodsim.kernels)."""
    return (xref, tprev) if p.mu > 0.0 else (None, None)


def generalized_forces(q, l, p, xref, tprev, work, Q):
    """All forces at configuration q and length l; fills ``work`` (a :class:`Work`) and Q (n+1),
    returns the elastic energy.

    ``p`` is a RodParams, ``xref, tprev`` (size n+1) the friction history (see :func:`walls`). The
    returned energy is bending + clamp springs + wall penalty (friction is not a potential and is
    left out). The Python entry of the kernel :func:`_generalized_forces`.
    """
    return _generalized_forces(q, l, p, *friction_history(p, xref, tprev), work, Q)


@kernel
def _generalized_forces(q, l, p, xref, tprev, work, Q):
    """:func:`generalized_forces`, with the friction history as :func:`friction_history` gives it."""
    n = p.n
    ds = l / n
    for j in range(n + 1):
        work.fx[j] = 0.0
        work.fy[j] = 0.0
        work.normal[j] = 0.0
        work.wall[j] = 0
        work.tfric[j] = 0.0
        work.slip[j] = False
        Q[j] = 0.0
    node_positions(q, n, ds, work.x, work.y, work.sn, work.cs)
    energy = walls(q, ds, p, xref, tprev, work, Q)
    energy += clamp_spring(work.y, n, p.alpha, p.rigid_y, work.fy)
    nodal_to_generalized(n, ds, work.sn, work.cs, work.fx, work.fy, Q)
    energy += bending(q, n, ds, p.rigid_rot, p.dispersion, Q)
    energy += clamp_rotation(q, n, p.beta, p.rigid_rot, Q)
    return energy
