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
from .constraints import least_squares_residual, mirror, project_out, restore, scale_to_length, schur
from .geometry import constraint_rows
from .jit import kernel
from .mass import (apply_inverse, assemble_banded, diagonal_mass, factor_banded, linearization, mass_arrays,
                   quadratic_form, stick_correction, stick_springs)
from .status import CONSTRAINT_FAILED, CONVERGED, DIVERGED, MAX_ITER, Outcome

FIRE, KINETIC, VISCOUS = 0, 1, 2   # RelaxParams.method (params.METHODS)

# the driver's parts: inlined into _relax when it compiles (as separate kernels they would each add
# to the cold compile time)
part = njit(inline="always")
_FIRE_DT_FLOOR = 1e-3     # FIRE never shrinks its step below this fraction of dt_max
_FIRE_DT_START = 0.1      # FIRE's first step, as a fraction of dt_max
_DT_REJECT_FLOOR = 1e-9   # a step halved below this fraction of dt after rejected moves: CONSTRAINT_FAILED
_OMEGA2_MIN = 1e-8        # bounds of the adaptive viscous damping's squared frequency (mass units)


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


class _Metric(NamedTuple):
    """The end constraints in the metric of the mass."""
    jac: np.ndarray        # (2, n+1) constraint rows d(x_B, y_B)/dq
    mj: np.ndarray         # (2, n+1) M^-1 J^T, the rows of the velocity projection
    s_inv: np.ndarray      # (2, 2) (J M^-1 J^T)^-1
    mjr: np.ndarray        # ... of the position correction (mirror: x_B only, symmetrized)
    s_inv_r: np.ndarray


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
    return stick_springs(q, ds, p, work, r.mass, mm)


@part
def _apply_inverse(n, r, mm, rank, vec, out):
    """out = M^-1 vec, the stick springs included."""
    apply_inverse(n, r.mass, mm, vec, out)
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
    if not schur(k, cm.jac, cm.mj, m, cm.s_inv):
        return k, k, False
    kr = 1 if r.mirror else k
    for c in range(2):
        for i in range(m):
            cm.mjr[c, i] = cm.mj[c, i] if (c < kr) else 0.0
    if r.mirror:
        for i in range(m):
            row[i] = cm.mjr[0, i]
        mirror(row, n)
        for i in range(m):
            cm.mjr[0, i] = row[i]
    return k, kr, schur(kr, cm.jac, cm.mjr, m, cm.s_inv_r)


@part
def _kinetic_energy(n, r, mm, rank, k_stick, v):
    """Twice the kinetic energy v^T M v in this iteration's mass, stick springs included."""
    return quadratic_form(n, r.mass, mm, v) + _stick_energy(rank, mm.U, k_stick, v)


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
        mirror(q, n)
    if restore(q, n, ds, p.L, kr, cm.mjr, cm.s_inv_r):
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
    mm = mass_arrays(n)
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
        mirror(q, n)
    scale_to_length(q, n, ds, p.L)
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
            if not restore(q, n, ds, p.L, kr, cm.mjr, cm.s_inv_r):
                return CONSTRAINT_FAILED, it, residual, rx, ry, n_eval
            mm.near_prev[:] = -1.0
            continue
        residual, rx, ry = least_squares_residual(k, cm.jac, Q, m, n, ds)
        if residual < r.tol:
            return CONVERGED, it, residual, rx, ry, n_eval
        if it == r.max_iter:
            break
        # the projected acceleration a = P M^-1 Q (mirror: Q's even part, the vertical end reaction,
        # which does no work here, dropped), and v projected likewise
        if r.mirror:
            mirror(Q, n)
        _apply_inverse(n, r, mm, rank, Q, a)
        project_out(k, cm.jac, cm.mj, cm.s_inv, m, a)
        project_out(k, cm.jac, cm.mj, cm.s_inv, m, v)
        if r.mirror:
            mirror(a, n)
            mirror(v, n)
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
