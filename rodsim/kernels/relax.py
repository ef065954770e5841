"""Dynamic relaxation at a fixed rod length l: FIRE, kinetic damping, viscous damping.

The rod is exactly inextensible (angle coordinates); the end conditions x_B = L (and y_B = 0 for a
transversally rigid clamp) are holonomic constraints kept exactly: forces and pseudo-velocities are
projected on the constraint tangent space in the metric of the mass M, and positions are pulled back
onto the constraint manifold after every step (a few simplified Newton iterations, as in RATTLE).

One driver (:func:`_relax`) evaluates the forces, the mass and the constraint metric at every
iteration; the methods differ only in how they update the pseudo-velocity from the projected
acceleration: :func:`_fire_step`, :func:`_kinetic_step`, :func:`_viscous_step`. Status codes:
kernels.status (CONVERGED, MAX_ITER, DIVERGED, CONSTRAINT_FAILED).
"""
from typing import NamedTuple

import numpy as np
from numba import njit

from .forces import _generalized_forces, friction_history, work_arrays
from .geometry import constraint_rows, end_point
from .jit import kernel
from .mass import (STICK_RANK, apply_inverse, assemble_banded, diagonal_mass, factor_banded, linearization,
                   quadratic_form, stick_correction, stick_springs)
from .status import CONSTRAINT_FAILED, CONVERGED, DIVERGED, MAX_ITER, Outcome

FIRE, KINETIC, VISCOUS = 0, 1, 2   # RelaxParams.method (params.METHODS)

# the driver's parts: inlined into _relax when it compiles (as separate kernels they would each add
# to the cold compile time)
part = njit(inline="always")
_CONSTRAINT_TOL = 1e-13   # |x_B - L|, |y_B| after projection, in L
_NEWTON_ITERS = 30        # projection iterations before CONSTRAINT_FAILED
_FIRE_DT_FLOOR = 1e-3     # FIRE never shrinks its step below this fraction of dt_max
_FIRE_DT_START = 0.1      # FIRE's first step, as a fraction of dt_max
_DT_REJECT_FLOOR = 1e-9   # a step halved below this fraction of dt after rejected moves: CONSTRAINT_FAILED
_OMEGA2_MIN = 1e-8        # bounds of the adaptive viscous damping's squared frequency (mass units)


@kernel
def _schur(k, jac, mj, m, s_inv):
    """s_inv = (J M^-1 J^T)^-1 for k = 1 or 2 constraint rows; returns False if singular."""
    s00 = 0.0
    s01 = 0.0
    s11 = 0.0
    for i in range(m):
        s00 += jac[0, i] * mj[0, i]
        if k == 2:
            s01 += jac[0, i] * mj[1, i]
            s11 += jac[1, i] * mj[1, i]
    if k == 1:
        if not s00 > 0.0:
            return False
        s_inv[0, 0] = 1.0 / s00
        s_inv[0, 1] = 0.0
        s_inv[1, 0] = 0.0
        s_inv[1, 1] = 0.0
        return True
    det = s00 * s11 - s01 * s01
    if not det > 0.0:
        return False
    s_inv[0, 0] = s11 / det
    s_inv[1, 1] = s00 / det
    s_inv[0, 1] = -s01 / det
    s_inv[1, 0] = -s01 / det
    return True


@kernel
def _project_out(k, jac, mj, s_inv, m, vec):
    """vec -= M^-1 J^T (J M^-1 J^T)^-1 J vec: the M-orthogonal projection on the tangent space."""
    j0 = 0.0
    j1 = 0.0
    for i in range(m):
        j0 += jac[0, i] * vec[i]
        if k == 2:
            j1 += jac[1, i] * vec[i]
    nu0 = s_inv[0, 0] * j0 + s_inv[0, 1] * j1
    nu1 = s_inv[1, 0] * j0 + s_inv[1, 1] * j1
    for i in range(m):
        vec[i] -= mj[0, i] * nu0 + mj[1, i] * nu1


@kernel
def _restore(q, n, ds, L, k, mj, s_inv):
    """Pull q back onto x_B = L (and y_B = 0): simplified Newton along M^-1 J^T; True on success."""
    for _ in range(_NEWTON_ITERS):
        xb, yb = end_point(q, n, ds)
        c0 = xb - L
        c1 = yb if k == 2 else 0.0
        if abs(c0) < _CONSTRAINT_TOL and abs(c1) < _CONSTRAINT_TOL:
            return True
        nu0 = s_inv[0, 0] * c0 + s_inv[0, 1] * c1
        nu1 = s_inv[1, 0] * c0 + s_inv[1, 1] * c1
        for i in range(n + 1):
            q[i] -= mj[0, i] * nu0 + mj[1, i] * nu1
    return False


@kernel
def _mirror(vec, n):
    """Project on mirror-symmetric shapes about x = L/2: vec_i = -vec_{n-1-i} (and theta_B = 0)."""
    for i in range(n // 2):
        t = 0.5 * (vec[i] - vec[n - 1 - i])
        vec[i] = t
        vec[n - 1 - i] = -t
    if n % 2 == 1:
        vec[n // 2] = 0.0
    vec[n] = 0.0


@kernel
def _scale_to_length(q, n, ds, L):
    """Scale the angles so that x_B = L (scalar Newton): the initial guess of a load step is the
    previous shape at another length, and shape amplitude grows like sqrt(l - L)."""
    s = 1.0
    for _ in range(50):
        g = -L
        dg = 0.0
        for i in range(n):
            g += ds * np.cos(s * q[i])
            dg -= ds * q[i] * np.sin(s * q[i])
        if abs(g) < _CONSTRAINT_TOL or dg >= 0.0:
            break
        s = min(max(s - g / dg, 0.5 * s), 2.0 * s)
    for i in range(n):
        q[i] *= s
    if q.shape[0] > n:
        q[n] *= s


@kernel
def _least_squares_residual(k, jac, Q, m, n, ds):
    """Residual force after the best constraint reaction: r = Q - J^T mu, mu = (J J^T)^-1 J Q.

    Returns (max_i |r_i| / ds, mu_0, mu_1): a force per unit segment length, EI/L^2, and the
    end reactions (mu_0 horizontal, mu_1 vertical: the Lagrange multipliers of x_B = L, y_B = 0),
    which are exact at equilibrium.
    """
    g00 = 0.0
    g01 = 0.0
    g11 = 0.0
    b0 = 0.0
    b1 = 0.0
    for i in range(m):
        g00 += jac[0, i] * jac[0, i]
        b0 += jac[0, i] * Q[i]
        if k == 2:
            g01 += jac[0, i] * jac[1, i]
            g11 += jac[1, i] * jac[1, i]
            b1 += jac[1, i] * Q[i]
    if k == 1:
        mu0 = b0 / g00
        mu1 = 0.0
    else:
        det = g00 * g11 - g01 * g01
        mu0 = (g11 * b0 - g01 * b1) / det
        mu1 = (g00 * b1 - g01 * b0) / det
    res = 0.0
    for i in range(m):
        r = Q[i] - jac[0, i] * mu0 - jac[1, i] * mu1
        if abs(r) > res:
            res = abs(r)
    return res / ds, mu0, mu1


@kernel
def _stick_energy(rank, U, k_stick, v):
    """v^T (k U^T U) v: the stick springs' share of v^T M v."""
    s = 0.0
    for c in range(rank):
        t = 0.0
        for i in range(v.shape[0]):
            t += U[c, i] * v[i]
        s += k_stick * t * t
    return s


class _Mass(NamedTuple):
    """The fictitious mass of one iteration (kernels.mass), its factors and scratch, size n+1 unless noted."""
    dh: np.ndarray         # (n) linearized height rise per unit rotation of each segment
    near: np.ndarray       # weight of each node's contact near a wall (mass.linearization)
    near_prev: np.ndarray  # ... at the last iteration (the diagonal mass is rebuilt when it changes)
    b0: np.ndarray         # banded mass A, band storage
    b1: np.ndarray
    b2: np.ndarray
    d: np.ndarray          # its factors
    l1: np.ndarray
    l2: np.ndarray
    minv: np.ndarray       # diagonal mass: inverse entries
    U: np.ndarray          # (STICK_RANK, n+1) stick springs of the stuck contacts, low-rank update
    W: np.ndarray
    s: np.ndarray          # (STICK_RANK, STICK_RANK)
    w: np.ndarray          # scratch of apply_inverse
    u: np.ndarray


class _Metric(NamedTuple):
    """The end constraints in the metric of the mass."""
    jac: np.ndarray        # (2, n+1) constraint rows d(x_B, y_B)/dq
    mj: np.ndarray         # (2, n+1) M^-1 J^T, the rows of the velocity projection
    s_inv: np.ndarray      # (2, 2) (J M^-1 J^T)^-1
    mjr: np.ndarray        # ... of the position correction (mirror: x_B only, symmetrized)
    s_inv_r: np.ndarray


@part
def _mass_arrays(n):
    m = n + 1
    return _Mass(np.empty(n), np.zeros(m), np.full(m, -1.0), np.empty(m), np.empty(m), np.empty(m), np.empty(m),
                 np.empty(m), np.empty(m), np.empty(m), np.zeros((STICK_RANK, m)), np.zeros((STICK_RANK, m)),
                 np.zeros((STICK_RANK, STICK_RANK)), np.empty(m), np.empty(m))


@part
def _metric_arrays(m):
    return _Metric(np.zeros((2, m)), np.zeros((2, m)), np.zeros((2, 2)), np.zeros((2, m)), np.zeros((2, 2)))


@part
def _update_mass(q, ds, p, r, xref, work, mm):
    """Build the mass at q (banded: refactored every iteration, it follows the shape, O(n); diagonal:
    rebuilt when the contacts near a wall change) and the stick springs of the stuck contacts; returns
    their rank (0 without friction)."""
    n = p.n
    linearization(q, work.cs, work.ycon, n, ds, p.h, mm.dh, mm.near)
    changed = False
    for j in range(n + 1):
        if mm.near[j] != mm.near_prev[j]:
            changed = True
            mm.near_prev[j] = mm.near[j]
    if r.mass == 0:
        assemble_banded(n, ds, mm.dh, q, p.rigid_rot, p.beta, p.rigid_y, p.alpha, mm.near, p.k_wall,
                        mm.b0, mm.b1, mm.b2)
        factor_banded(mm.b0, mm.b1, mm.b2, mm.d, mm.l1, mm.l2)
    elif changed:
        diagonal_mass(n, ds, p.rigid_rot, p.beta, p.rigid_y, p.alpha, mm.near, p.k_wall, mm.minv)
    if xref is None:
        return 0
    return stick_springs(n, ds, q, work.sn, work.normal, work.slip, p.mu, p.k_stick, r.mass, mm.dh, mm.d, mm.l1,
                         mm.l2, mm.minv, mm.U, mm.W, mm.s, mm.w, mm.u)


@part
def _apply_inverse(n, r, mm, rank, vec, out):
    """out = M^-1 vec, the stick springs included."""
    apply_inverse(n, mm.dh, r.mass, mm.d, mm.l1, mm.l2, mm.minv, vec, out, mm.w, mm.u)
    stick_correction(rank, mm.W, mm.s, vec, out)


@part
def _update_metric(ds, p, r, work, mm, rank, cm, row, a):
    """Fill the constraint metric ``cm`` at the current shape; returns (k, kr, ok): the number of
    constraint rows, of rows of the position correction, and False if a Schur complement is singular.
    The position correction runs along M^-1 J^T, or (mirror) along its symmetric part for x_B only,
    y_B = 0 holding by symmetry."""
    n = p.n
    m = n + 1
    k = constraint_rows(n, ds, work.sn, work.cs, p.rigid_y, cm.jac)
    for c in range(k):
        for i in range(m):
            row[i] = cm.jac[c, i]
        _apply_inverse(n, r, mm, rank, row, a)
        for i in range(m):
            cm.mj[c, i] = a[i]
    if not _schur(k, cm.jac, cm.mj, m, cm.s_inv):
        return k, k, False
    kr = 1 if r.mirror else k
    for c in range(2):
        for i in range(m):
            cm.mjr[c, i] = cm.mj[c, i] if (c < kr) else 0.0
    if r.mirror:
        for i in range(m):
            row[i] = cm.mjr[0, i]
        _mirror(row, n)
        for i in range(m):
            cm.mjr[0, i] = row[i]
    return k, kr, _schur(kr, cm.jac, cm.mjr, m, cm.s_inv_r)


@part
def _kinetic_energy(n, r, mm, rank, k_stick, v):
    """Twice the kinetic energy v^T M v in this iteration's mass, stick springs included."""
    return quadratic_form(n, mm.dh, r.mass, mm.b0, mm.b1, mm.b2, mm.minv, v) + _stick_energy(rank, mm.U, k_stick, v)


@part
def _fire_step(q, v, a, Q, dt, alpha_mix, n_pos, r):
    """FIRE (Bitzek et al., PRL 97, 170201, 2006): mix v toward the force direction while the power
    Q.v is positive, growing dt after fire_nmin such steps; else step half back over the overshoot and
    stop (FIRE 2.0, Guenole et al., Comput. Mater. Sci. 175, 109584, 2020). Then v += dt a.
    Returns the new (dt, alpha_mix, n_pos)."""
    m = q.shape[0]
    power = 0.0
    for i in range(m):
        power += Q[i] * v[i]
    if power > 0.0:
        vn = 0.0
        an = 0.0
        for i in range(m):
            vn += v[i] * v[i]
            an += a[i] * a[i]
        scale = np.sqrt(vn / an) if an > 0.0 else 0.0
        for i in range(m):
            v[i] = (1.0 - alpha_mix) * v[i] + alpha_mix * scale * a[i]
        if n_pos > r.fire_nmin:
            dt = min(dt * r.fire_finc, r.dt)
            alpha_mix *= r.fire_falpha
        n_pos += 1
    else:
        for i in range(m):
            q[i] -= 0.5 * dt * v[i]
            v[i] = 0.0
        dt = max(dt * r.fire_fdec, _FIRE_DT_FLOOR * r.dt)
        alpha_mix = r.fire_alpha0
        n_pos = 0
    for i in range(m):
        v[i] += dt * a[i]
    return dt, alpha_mix, n_pos


@part
def _kinetic_step(v, a, dt, n, r, mm, rank, k_stick):
    """Kinetic damping: v += dt a, and restart from rest at a peak of the kinetic energy. Both
    energies are measured in this iteration's mass (it follows the shape and holds the stick springs
    of the stuck contacts), so that a change of the mass is not mistaken for a peak."""
    ke_prev = _kinetic_energy(n, r, mm, rank, k_stick, v)
    for i in range(v.shape[0]):
        v[i] += dt * a[i]
    ke = _kinetic_energy(n, r, mm, rank, k_stick, v)
    if ke < ke_prev:
        for i in range(v.shape[0]):
            v[i] = 0.0


@part
def _viscous_step(v, a, Q, Q_prev, dt, n, r, mm, rank, k_stick):
    """Viscous damping, semi-implicit: v = ((1 - c dt/2) v + dt a) / (1 + c dt/2), with c = r.damping,
    or (damping 0) c = 2 omega from the Rayleigh quotient of the last step, omega^2 = -v.dQ / (v^T M v
    dt) (Underwood 1983)."""
    c = r.damping
    if c <= 0.0:
        num = 0.0
        for i in range(v.shape[0]):
            num -= v[i] * (Q[i] - Q_prev[i])
        den = _kinetic_energy(n, r, mm, rank, k_stick, v) * dt
        omega2 = num / den if den > 0.0 else 1.0
        omega2 = min(max(omega2, _OMEGA2_MIN), 1.0)
        c = 2.0 * np.sqrt(omega2)
    f1 = 1.0 - 0.5 * c * dt
    f2 = 1.0 / (1.0 + 0.5 * c * dt)
    for i in range(v.shape[0]):
        v[i] = (f1 * v[i] + dt * a[i]) * f2
        Q_prev[i] = Q[i]


@part
def _move(q, v, q_old, dt, ds, p, r, kr, cm):
    """q += dt v, with the largest angle change capped at r.max_step (a guard against contact
    overshoot), then back onto the constraints; a move that cannot be restored is undone, at rest.
    Returns False then."""
    n = p.n
    m = n + 1
    big = 0.0
    for i in range(m):
        big = max(big, abs(dt * v[i]))
    shrink = r.max_step / big if big > r.max_step else 1.0
    for i in range(m):
        q_old[i] = q[i]
        q[i] += shrink * dt * v[i]
    if r.mirror:
        _mirror(q, n)
    if _restore(q, n, ds, p.L, kr, cm.mjr, cm.s_inv_r):
        return True
    for i in range(m):
        q[i] = q_old[i]
        v[i] = 0.0
    return False


def relax(q, l, p, r, xref, tprev) -> Outcome:
    """Relax the angles q (size n+1, modified in place) to equilibrium at fixed length l.

    ``p`` RodParams, ``r`` RelaxParams (its method FIRE, KINETIC or VISCOUS); ``xref, tprev`` (size
    n+1) are the friction history of the load step (see forces.walls). Returns an
    :class:`~rodsim.kernels.status.Outcome`; its reactions are the forces the rod exerts on the clamp,
    compression positive. The Python entry of the kernel :func:`_relax`.
    """
    return Outcome(*_relax(q, l, p, r, *friction_history(p, xref, tprev)))


@kernel
def _relax(q, l, p, r, xref, tprev):
    """:func:`relax`, with the friction history as forces.friction_history gives it; returns the
    Outcome's fields as a tuple."""
    n = p.n
    m = n + 1
    ds = l / n
    work = work_arrays(n)
    mm = _mass_arrays(n)
    cm = _metric_arrays(m)
    Q = np.empty(m)
    Q_prev = np.zeros(m)
    a = np.empty(m)
    v = np.zeros(m)
    row = np.empty(m)
    q_old = np.empty(m)
    dt = r.dt * _FIRE_DT_START if r.method == FIRE else r.dt
    alpha_mix = r.fire_alpha0
    n_pos = 0
    residual = np.inf
    rx = 0.0
    ry = 0.0
    n_eval = 0

    if r.mirror:
        _mirror(q, n)
    _scale_to_length(q, n, ds, p.L)
    for it in range(r.max_iter + 1):
        _generalized_forces(q, l, p, xref, tprev, work, Q)
        n_eval += 1
        for i in range(m):
            if not np.isfinite(Q[i]) or abs(q[i]) > r.blowup:
                return DIVERGED, it, residual, rx, ry, n_eval
        rank = _update_mass(q, ds, p, r, xref, work, mm)
        k, kr, ok = _update_metric(ds, p, r, work, mm, rank, cm, row, a)
        if not ok:
            return CONSTRAINT_FAILED, it, residual, rx, ry, n_eval
        if it == 0:
            # the initial guess (previous load step at another length) may be off the manifold
            if not _restore(q, n, ds, p.L, kr, cm.mjr, cm.s_inv_r):
                return CONSTRAINT_FAILED, it, residual, rx, ry, n_eval
            mm.near_prev[:] = -1.0
            continue
        residual, rx, ry = _least_squares_residual(k, cm.jac, Q, m, n, ds)
        if residual < r.tol:
            return CONVERGED, it, residual, rx, ry, n_eval
        if it == r.max_iter:
            break
        # the projected acceleration a = P M^-1 Q (mirror: Q's even part, the vertical end reaction,
        # which does no work here, dropped), and v projected likewise
        if r.mirror:
            _mirror(Q, n)
        _apply_inverse(n, r, mm, rank, Q, a)
        _project_out(k, cm.jac, cm.mj, cm.s_inv, m, a)
        _project_out(k, cm.jac, cm.mj, cm.s_inv, m, v)
        if r.mirror:
            _mirror(a, n)
            _mirror(v, n)
        if r.method == FIRE:
            dt, alpha_mix, n_pos = _fire_step(q, v, a, Q, dt, alpha_mix, n_pos, r)
        elif r.method == KINETIC:
            _kinetic_step(v, a, dt, n, r, mm, rank, p.k_stick)
        else:
            _viscous_step(v, a, Q, Q_prev, dt, n, r, mm, rank, p.k_stick)
        if not _move(q, v, q_old, dt, ds, p, r, kr, cm):
            dt *= 0.5    # a rejected move: retried from rest with half the step
            if dt < _DT_REJECT_FLOOR * r.dt:
                return CONSTRAINT_FAILED, it, residual, rx, ry, n_eval
    return MAX_ITER, r.max_iter, residual, rx, ry, n_eval
