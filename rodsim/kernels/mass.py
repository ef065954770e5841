"""Fictitious mass matrices (preconditioners) of the dynamic relaxation, and their inverses.

``banded`` (default): the mass is the rod's linearized stiffness without the axial load,
``M = K_bend + C^T K_contact C``, with ``C`` the map from angles to node heights linearized at the
current shape (``dy_j = sum_{i<j} ds cos(theta_i) dtheta_i``). In the variables ``z = (y_1..y_n, theta_B)`` it is pentadiagonal,
``A = C^-T K_bend C^-1 + K_contact``, so ``M^-1 v = C^-1 A^-1 C^-T v`` costs O(n). The stiffness gap
between bending and wall penalty, the enemy of explicit relaxation, is thereby removed; what is left
for the dynamics is the axial load and the nonlinearity, whose spread is the physical stability margin.

``diagonal``: classical dynamic-relaxation mass scaling (Underwood 1983): ``m_i`` = Gershgorin row sum
of the same matrix in angle space, which bounds its spectrum and makes a pseudo-time step of 1 stable.

Band storage of a symmetric matrix: ``b0[k] = A[k,k]``, ``b1[k] = A[k,k+1]``, ``b2[k] = A[k,k+2]``.
"""
from typing import NamedTuple

import numpy as np

from .fillet import contact_material, extremum_weight, fillet_offset
from .jit import kernel

NEAR_WALL = 0.01   # a contact point within this fraction of h from a wall puts its stiffness in the mass
MIN_COS = 0.2      # floor of cos(theta) in the linearized heights of the mass
STICK_RANK = 6     # stuck wall nodes whose tangential spring enters the mass (largest normal forces first)


class MassArrays(NamedTuple):
    """The fictitious mass at one shape, its factors and scratch (size n+1 unless noted)."""
    dh: np.ndarray         # (n) linearized height rise per unit rotation of each segment, L
    near: np.ndarray       # weight of each node's contact near a wall (:func:`linearization`)
    near_prev: np.ndarray  # ... at the last build (the diagonal mass is rebuilt when it changes)
    b0: np.ndarray         # banded mass A in the heights, band storage
    b1: np.ndarray
    b2: np.ndarray
    d: np.ndarray          # its LDL^T factors (:func:`factor_banded`)
    l1: np.ndarray
    l2: np.ndarray
    minv: np.ndarray       # diagonal mass: inverse entries
    U: np.ndarray          # (STICK_RANK, n+1) stick springs of the stuck contacts, a low-rank update
    W: np.ndarray          # (STICK_RANK, n+1) M^-1 U^T
    s: np.ndarray          # (STICK_RANK, STICK_RANK) the Woodbury capacitance inverse
    w: np.ndarray          # scratch of apply_inverse
    u: np.ndarray


@kernel
def mass_arrays(n):
    """A :class:`MassArrays` record for a rod of n segments (``near_prev`` -1: no mass built yet)."""
    m = n + 1
    return MassArrays(np.empty(n), np.zeros(m), np.full(m, -1.0), np.empty(m), np.empty(m), np.empty(m),
                      np.empty(m), np.empty(m), np.empty(m), np.empty(m), np.zeros((STICK_RANK, m)),
                      np.zeros((STICK_RANK, m)), np.zeros((STICK_RANK, STICK_RANK)), np.empty(m), np.empty(m))


@kernel
def linearization(q, cs, ycon, n, ds, h, dh, near):
    """Fill the shape the banded mass is linearized at: ``dh[i] = ds max(cos q_i, MIN_COS)`` (n) and
    ``near[j]`` (n+1), the weight of the contact at node j (forces.walls) where its contact point is
    within NEAR_WALL h of a wall, 0 elsewhere: a node nearly touching already gets the wall's stiffness,
    so it does not switch between a soft and a stiff metric as it chatters on and off the wall."""
    for i in range(n):
        dh[i] = ds * max(cs[i], MIN_COS)
    near[0] = 0.0
    for j in range(1, n + 1):
        near[j] = extremum_weight(q, j, n) if abs(ycon[j]) > h * (1.0 - NEAR_WALL) else 0.0


@kernel
def _add_term(b0, b1, b2, c, first, a, m):
    """Add c * a a^T for a sparse vector with entries a[0:m] at the consecutive indices first..first+m-1."""
    for r in range(m):
        for s in range(r, m):
            v = c * a[r] * a[s]
            d = s - r
            if d == 0:
                b0[first + r] += v
            elif d == 1:
                b1[first + r] += v
            else:
                b2[first + r] += v


@kernel
def assemble_banded(n, ds, dh, q, rigid_rot, beta, rigid_y, alpha, in_contact, k_wall, b0, b1, b2):
    """Assemble A (size n+1, z-variables) for the contact set: ``in_contact[j]`` the weight of the
    contact at node j (see forces.walls), 0 for none; ds the segment length.

    ``dh[i] = ds cos(theta_i)`` is the rise of node i+1 per unit rotation of segment i, the
    linearization of the heights at the current shape (``theta_i = (z_i - z_{i-1}) / dh_i``). A
    contact at the fillet extremum of node j < n, at height ``y_j + g(q_{j-1}, q_j)``, adds
    ``w k_wall c c^T`` with c its linearized gradient in the heights of nodes j-1, j, j+1.
    """
    for k in range(n + 1):
        b0[k] = 0.0
    for k in range(n):
        b1[k] = 0.0
    for k in range(n - 1):
        b2[k] = 0.0
    kb = 1.0 / ds
    a = np.zeros(3)
    # hinge 0 (feed hole): E = kb * theta_0^2 with theta_0 = z_0 / dh_0
    a0 = 1.0 / dh[0]
    b0[0] += 2.0 * kb * a0 * a0
    # interior hinges: theta_i - theta_{i-1}, with z_{-1} = 0: entries at z_{i-2} (if i >= 2), z_{i-1}, z_i
    for i in range(1, n):
        m = 0
        if i >= 2:
            a[m] = 1.0 / dh[i - 1]
            m += 1
        a[m] = -1.0 / dh[i] - 1.0 / dh[i - 1]
        m += 1
        a[m] = 1.0 / dh[i]
        m += 1
        _add_term(b0, b1, b2, kb, max(i - 2, 0), a, m)
    # hinge n (clamp): theta_B - theta_{n-1} = z_n - (z_{n-1} - z_{n-2}) / dh_{n-1}
    m = 0
    if n >= 2:
        a[m] = 1.0 / dh[n - 1]
        m += 1
    a[m] = -1.0 / dh[n - 1]
    m += 1
    if not rigid_rot:
        a[m] = 1.0
        m += 1
    _add_term(b0, b1, b2, 2.0 * kb, max(n - 2, 0), a, m)
    if rigid_rot:
        b0[n] = 1.0
    else:
        b0[n] += beta
    for j in range(1, n + 1):
        if not in_contact[j] > 0.0:
            continue
        if j == n:
            b0[n - 1] += in_contact[j] * k_wall
            continue
        g, ga, gb = fillet_offset(q[j - 1], q[j], ds)
        m = 0
        if j >= 2:
            a[m] = -ga / dh[j - 1]
            m += 1
        a[m] = 1.0 + ga / dh[j - 1] - gb / dh[j]
        m += 1
        a[m] = gb / dh[j]
        m += 1
        _add_term(b0, b1, b2, in_contact[j] * k_wall, max(j - 2, 0), a, m)
    if not rigid_y:
        b0[n - 1] += alpha


@kernel
def factor_banded(b0, b1, b2, d, l1, l2):
    """LDL^T factorization of the SPD pentadiagonal matrix (b0, b1, b2); unit L with subdiagonals l1, l2."""
    m = b0.shape[0]
    for i in range(m):
        l2[i] = b2[i - 2] / d[i - 2] if i >= 2 else 0.0
        if i >= 1:
            t = b1[i - 1]
            if i >= 2:
                t -= l2[i] * d[i - 2] * l1[i - 1]
            l1[i] = t / d[i - 1]
        else:
            l1[i] = 0.0
        di = b0[i]
        if i >= 1:
            di -= l1[i] * l1[i] * d[i - 1]
        if i >= 2:
            di -= l2[i] * l2[i] * d[i - 2]
        d[i] = di


@kernel
def solve_banded(d, l1, l2, r, u):
    """Solve (L D L^T) u = r."""
    m = d.shape[0]
    for i in range(m):
        t = r[i]
        if i >= 1:
            t -= l1[i] * u[i - 1]
        if i >= 2:
            t -= l2[i] * u[i - 2]
        u[i] = t
    for i in range(m):
        u[i] /= d[i]
    for i in range(m - 1, -1, -1):
        t = u[i]
        if i + 1 < m:
            t -= l1[i + 1] * u[i + 1]
        if i + 2 < m:
            t -= l2[i + 2] * u[i + 2]
        u[i] = t


@kernel
def apply_inverse(n, mass, mm, v, out):
    """out = M^-1 v (angle space, size n+1), M the mass ``mass`` (0 banded, 1 diagonal) held in ``mm``
    (a :class:`MassArrays`, factored)."""
    dh, w, u = mm.dh, mm.w, mm.u
    if mass == 1:
        for k in range(n + 1):
            out[k] = v[k] * mm.minv[k]
        return
    # w = C^-T v, with C the linearized map from angles to heights (rises dh)
    for k in range(n - 1):
        w[k] = v[k] / dh[k] - v[k + 1] / dh[k + 1]
    w[n - 1] = v[n - 1] / dh[n - 1]
    w[n] = v[n]
    solve_banded(mm.d, mm.l1, mm.l2, w, u)
    # out = C^-1 u : theta_i = (z_i - z_{i-1}) / dh_i
    out[0] = u[0] / dh[0]
    for k in range(1, n):
        out[k] = (u[k] - u[k - 1]) / dh[k]
    out[n] = u[n]


@kernel
def quadratic_form(n, mass, mm, v):
    """v^T M v (twice the kinetic energy of the pseudo-velocity v), M as in :func:`apply_inverse`."""
    dh, b0, b1, b2 = mm.dh, mm.b0, mm.b1, mm.b2
    if mass == 1:
        s = 0.0
        for k in range(n + 1):
            s += v[k] * v[k] / mm.minv[k]
        return s
    # z = C v, then z^T A z with A in band storage
    m = n + 1
    z = np.empty(m)
    acc = 0.0
    for k in range(n):
        acc += dh[k] * v[k]
        z[k] = acc
    z[n] = v[n]
    s = 0.0
    for k in range(m):
        s += b0[k] * z[k] * z[k]
        if k + 1 < m:
            s += 2.0 * b1[k] * z[k] * z[k + 1]
        if k + 2 < m:
            s += 2.0 * b2[k] * z[k] * z[k + 2]
    return s


@kernel
def diagonal_mass(n, ds, rigid_rot, beta, rigid_y, alpha, in_contact, k_wall, minv_diag):
    """Inverse Gershgorin masses in angle space (the ``diagonal`` option)."""
    kb = 1.0 / ds
    # bending: |row| sums of the tridiagonal hinge stiffness
    for i in range(n):
        left = 2.0 * kb if i == 0 else kb
        right = 2.0 * kb if i == n - 1 else kb
        coupling_left = 0.0 if i == 0 else kb
        coupling_right = 0.0 if i == n - 1 else kb
        minv_diag[i] = left + right + coupling_left + coupling_right
    if not rigid_rot:
        minv_diag[n - 1] += 2.0 * kb
    # contact and transverse clamp: ds^2 * sum_{j > i} k_j * j (row sums of C^T K C)
    acc = 0.0
    for i in range(n - 1, -1, -1):
        j = i + 1
        kj = k_wall if in_contact[j] > 0.0 else 0.0
        if j == n and not rigid_y:
            kj += alpha
        acc += kj * j
        minv_diag[i] += ds * ds * acc
    minv_diag[n] = 1.0 if rigid_rot else 4.0 * kb + beta
    for k in range(n + 1):
        minv_diag[k] = 1.0 / minv_diag[k]


@kernel
def stick_springs(q, ds, p, work, mass, mm):
    """Add the stick springs of stuck wall nodes to the mass ``mass`` held in ``mm`` (a factored
    :class:`MassArrays`), as a low-rank update (Woodbury). ``p`` RodParams (n, mu, k_stick), ``work``
    the forces' Work record at q (sn, normal, slip).

    A stuck contact at node j resists with ``w k_stick`` along the x of its material point, between
    node j and its neighbour m (forces.stick_trial), whose gradient is
    ``U_c = (1 - lam) dx_j/dq + lam dx_m/dq`` (``dx_j/dq_i = -ds sin q_i`` for i < j): dense in angle
    space, hence kept apart from the band. Fills ``mm.U``, ``mm.W = M^-1 U^T`` and
    ``mm.s = (diag(1 / (w k_stick)) + U W^T)^-1``; returns the rank used.
    """
    n, sn, normal, slip, U, W = p.n, work.sn, work.normal, work.slip, mm.U, mm.W
    if p.mu <= 0.0:
        return 0
    rank = 0
    taken = np.zeros(n + 1, dtype=np.bool_)
    spring = np.zeros(STICK_RANK)
    for c in range(STICK_RANK):
        best = np.int64(-1)   # int64 from the start: a literal -1 would compile the calls below twice
        for j in range(1, n + 1):
            if normal[j] > 0.0 and not slip[j] and not taken[j] and (best < 0 or normal[j] > normal[best]):
                best = j
        if best < 0:
            break
        taken[best] = True
        m, lam, _, _ = contact_material(q, best, n, ds)
        for i in range(n + 1):
            share = (1.0 - lam if i < best else 0.0) + (lam if i < m else 0.0)
            U[c, i] = -ds * sn[i] * share if share != 0.0 else 0.0   # sn has n entries: i = n has no share
        spring[c] = extremum_weight(q, best, n) * p.k_stick
        apply_inverse(n, mass, mm, U[c], W[c])
        rank += 1
    if rank == 0:
        return 0
    S = np.empty((rank, rank))
    for a_ in range(rank):
        for b_ in range(rank):
            t = 0.0
            for i in range(n + 1):
                t += U[a_, i] * W[b_, i]
            S[a_, b_] = t + (1.0 / spring[a_] if a_ == b_ else 0.0)
    inv = np.linalg.inv(S)
    for a_ in range(rank):
        for b_ in range(rank):
            mm.s[a_, b_] = inv[a_, b_]
    return rank


@kernel
def stick_correction(rank, W, s_inv, v, out):
    """out -= W^T s_inv W v: turns M^-1 v into (M + k U^T U)^-1 v."""
    if rank == 0:
        return
    t = np.zeros(rank)
    for c in range(rank):
        for i in range(v.shape[0]):
            t[c] += W[c, i] * v[i]
    for c in range(rank):
        coef = 0.0
        for e in range(rank):
            coef += s_inv[c, e] * t[e]
        for i in range(v.shape[0]):
            out[i] -= W[c, i] * coef
