"""Dynamic relaxation at a fixed rod length l: FIRE, kinetic damping, viscous damping.

The rod is exactly inextensible (angle coordinates); the end conditions x_B = L (and y_B = 0 for a
transversally rigid clamp) are holonomic constraints kept exactly: forces and pseudo-velocities are
projected on the constraint tangent space in the metric of the mass M, and positions are pulled back
onto the constraint manifold after every step (a few simplified Newton iterations, as in RATTLE).

Status codes returned: 0 converged, 1 iteration limit, 2 diverged (non-finite state or |theta| beyond
``blowup``), 3 constraint projection failed.
"""
import numpy as np

from .forces import _generalized_forces, friction_history, work_arrays
from .geometry import constraint_rows, end_point
from .jit import kernel
from .mass import (STICK_RANK, apply_inverse, assemble_banded, diagonal_mass, factor_banded, linearization,
                   quadratic_form, stick_correction, stick_springs)

CONVERGED, MAX_ITER, DIVERGED, CONSTRAINT_FAILED = 0, 1, 2, 3
_CONSTRAINT_TOL = 1e-13   # |x_B - L|, |y_B| after projection, in L
_NEWTON_ITERS = 30        # projection iterations before CONSTRAINT_FAILED
_FIRE_DT_FLOOR = 1e-3      # FIRE never shrinks its step below this fraction of dt_max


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
    end reactions (mu_0 horizontal, mu_1 vertical), which are exact at equilibrium.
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


def relax(q, l, p, r, xref, tprev):
    """Relax the angles q (size n+1, modified in place) to equilibrium at fixed length l.

    ``p`` RodParams, ``r`` RelaxParams; ``xref, tprev`` (size n+1) are the friction history of the
    load step (see forces.walls). Returns
    ``(status, iterations, residual, mu_x, mu_y, force_evaluations)`` where mu_x (mu_y) is the
    horizontal (vertical) force the rod exerts on the clamp, compression positive. The Python entry
    of the kernel :func:`_relax`.
    """
    return _relax(q, l, p, r, *friction_history(p, xref, tprev))


@kernel
def _relax(q, l, p, r, xref, tprev):
    """:func:`relax`, with the friction history as forces.friction_history gives it."""
    n = p.n
    m = n + 1
    ds = l / n
    x, y, sn, cs, fx, fy, normal, wall, ycon, tfric, slip = work_arrays(n)
    near_prev = np.full(n + 1, -1.0)
    near_wall = np.zeros(n + 1)
    Q = np.empty(m)
    Q_prev = np.zeros(m)
    a = np.empty(m)
    v = np.zeros(m)
    jac = np.zeros((2, m))
    mj = np.zeros((2, m))
    mjr = np.zeros((2, m))
    s_inv_r = np.zeros((2, 2))
    s_inv = np.zeros((2, 2))
    w = np.empty(m)
    u = np.empty(m)
    b0 = np.empty(m)
    b1 = np.empty(m)
    b2 = np.empty(m)
    d = np.empty(m)
    l1 = np.empty(m)
    l2 = np.empty(m)
    minv = np.empty(m)
    row = np.empty(m)
    U_st = np.zeros((STICK_RANK, m))
    W_st = np.zeros((STICK_RANK, m))
    s_st = np.zeros((STICK_RANK, STICK_RANK))
    dh = np.empty(n)
    q_old = np.empty(m)
    rejected = 0

    dt = r.dt * 0.1 if r.method == 0 else r.dt
    alpha_mix = r.fire_alpha0
    n_pos = 0
    residual = np.inf
    mu0 = 0.0
    mu1 = 0.0
    n_eval = 0

    if r.mirror:
        _mirror(q, n)
    _scale_to_length(q, n, ds, p.L)
    for it in range(r.max_iter + 1):
        _generalized_forces(q, l, p, xref, tprev, x, y, sn, cs, fx, fy, normal, wall, ycon, tfric, slip, Q)
        n_eval += 1
        finite = True
        for i in range(m):
            if not np.isfinite(Q[i]) or abs(q[i]) > r.blowup:
                finite = False
        if not finite:
            return DIVERGED, it, residual, mu0, mu1, n_eval
        linearization(q, cs, ycon, n, ds, p.h, dh, near_wall)
        changed = False
        for j in range(n + 1):
            if near_wall[j] != near_prev[j]:
                changed = True
                near_prev[j] = near_wall[j]
        if r.mass == 0:  # the linearization follows the shape: refactor every iteration (O(n))
            assemble_banded(n, ds, dh, q, p.rigid_rot, p.beta, p.rigid_y, p.alpha, near_wall, p.k_wall, b0, b1, b2)
            factor_banded(b0, b1, b2, d, l1, l2)
        elif changed:
                diagonal_mass(n, ds, p.rigid_rot, p.beta, p.rigid_y, p.alpha, near_wall, p.k_wall, minv)
        rank = 0   # stuck contacts whose stick springs enter the mass: none without friction
        if xref is not None:
            rank = stick_springs(n, ds, q, sn, normal, slip, p.mu, p.k_stick, r.mass, dh, d, l1, l2, minv,
                                 U_st, W_st, s_st, w, u)
        k = constraint_rows(n, ds, sn, cs, p.rigid_y, jac)
        for c in range(k):
            for i in range(m):
                row[i] = jac[c, i]
            apply_inverse(n, dh, r.mass, d, l1, l2, minv, row, a, w, u)
            stick_correction(rank, W_st, s_st, row, a)
            for i in range(m):
                mj[c, i] = a[i]
        if not _schur(k, jac, mj, m, s_inv):
            return CONSTRAINT_FAILED, it, residual, mu0, mu1, n_eval
        # the position correction: along M^-1 J^T, or (mirror) along its symmetric part for x_B only,
        # y_B = 0 holding by symmetry
        kr = 1 if r.mirror else k
        for c in range(2):
            for i in range(m):
                mjr[c, i] = mj[c, i] if (c < kr) else 0.0
        if r.mirror:
            for i in range(m):
                row[i] = mjr[0, i]
            _mirror(row, n)
            for i in range(m):
                mjr[0, i] = row[i]
        if not _schur(kr, jac, mjr, m, s_inv_r):
            return CONSTRAINT_FAILED, it, residual, mu0, mu1, n_eval
        if it == 0:
            # the initial guess (previous load step at another length) may be off the manifold
            if not _restore(q, n, ds, p.L, kr, mjr, s_inv_r):
                return CONSTRAINT_FAILED, it, residual, mu0, mu1, n_eval
            near_prev[:] = -1.0
            continue
        residual, mu0, mu1 = _least_squares_residual(k, jac, Q, m, n, ds)
        if residual < r.tol:
            return CONVERGED, it, residual, mu0, mu1, n_eval
        if it == r.max_iter:
            break
        if r.mirror:  # drop the even part of Q: the vertical end reaction, which does no work here
            _mirror(Q, n)
        apply_inverse(n, dh, r.mass, d, l1, l2, minv, Q, a, w, u)
        stick_correction(rank, W_st, s_st, Q, a)
        _project_out(k, jac, mj, s_inv, m, a)
        _project_out(k, jac, mj, s_inv, m, v)
        if r.mirror:
            _mirror(a, n)
            _mirror(v, n)

        if r.method == 0:  # FIRE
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
                # FIRE 2.0 (Guenole et al., Comput. Mater. Sci. 175, 109584, 2020): step half back
                # over the overshoot before stopping
                for i in range(m):
                    q[i] -= 0.5 * dt * v[i]
                    v[i] = 0.0
                dt = max(dt * r.fire_fdec, _FIRE_DT_FLOOR * r.dt)
                alpha_mix = r.fire_alpha0
                n_pos = 0
            for i in range(m):
                v[i] += dt * a[i]
        elif r.method == 1:  # kinetic damping: restart from rest at every kinetic-energy peak
            # both kinetic energies in this iteration's mass, which follows the shape and takes the
            # stick springs of the stuck contacts: compared with the last iteration's energy in its
            # own mass, kinetic damping did not converge on a friction cycle (speed_accuracy.py)
            ke_prev = quadratic_form(n, dh, r.mass, b0, b1, b2, minv, v) + _stick_energy(rank, U_st, p.k_stick, v)
            for i in range(m):
                v[i] += dt * a[i]
            ke = quadratic_form(n, dh, r.mass, b0, b1, b2, minv, v) + _stick_energy(rank, U_st, p.k_stick, v)
            if ke < ke_prev:
                for i in range(m):
                    v[i] = 0.0
        else:  # viscous damping, c fixed or adaptive from the Rayleigh quotient of the last step
            c = r.damping
            if c <= 0.0:
                num = 0.0
                for i in range(m):
                    num -= v[i] * (Q[i] - Q_prev[i])
                den = (quadratic_form(n, dh, r.mass, b0, b1, b2, minv, v) + _stick_energy(rank, U_st, p.k_stick, v)) * dt
                omega2 = num / den if den > 0.0 else 1.0
                omega2 = min(max(omega2, 1e-8), 1.0)
                c = 2.0 * np.sqrt(omega2)
            f1 = 1.0 - 0.5 * c * dt
            f2 = 1.0 / (1.0 + 0.5 * c * dt)
            for i in range(m):
                v[i] = (f1 * v[i] + dt * a[i]) * f2
                Q_prev[i] = Q[i]
        # move, with the largest angle change capped (a guard against contact overshoot)
        big = 0.0
        for i in range(m):
            big = max(big, abs(dt * v[i]))
        shrink = r.max_step / big if big > r.max_step else 1.0
        for i in range(m):
            q_old[i] = q[i]
            q[i] += shrink * dt * v[i]
        if r.mirror:
            _mirror(q, n)
        if not _restore(q, n, ds, p.L, kr, mjr, s_inv_r):
            # reject the step: back to the last point, at rest, with half the step
            for i in range(m):
                q[i] = q_old[i]
                v[i] = 0.0
            dt *= 0.5
            rejected += 1
            if dt < 1e-9 * r.dt:
                return CONSTRAINT_FAILED, it, residual, mu0, mu1, n_eval
    return MAX_ITER, r.max_iter, residual, mu0, mu1, n_eval
