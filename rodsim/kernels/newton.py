"""Newton's method at a fixed rod length l: the implicit static solve of the same discrete model.

It solves the equilibrium conditions the relaxations drive to zero, ``Q(q) - J^T mu = 0`` on the
constraint manifold (x_B = L, and y_B = 0 for a rigid clamp), with the exact tangent stiffness
``K = -dQ/dq`` (:func:`stiffness`: bending, the walls' penalty, the stick springs and the consistent
tangent of the return-mapped Coulomb friction, the clamp springs) and the KKT system

    [ K - ds diag(mu_x cos q + mu_y sin q)   J^T ] [dq ]   [ Q - J^T mu ]
    [ J                                      0   ] [dmu] = [ 0          ]

solved densely. The wall penalty inside each step is linearized with the contacts the step itself
makes or breaks (:func:`_contact_step`); after the step q is pulled back onto the constraints, and
the step is accepted if |Q - J^T mu| (least-squares reaction) drops, at full length or halved up to
_BACKTRACKS - 1 times; otherwise it is recomputed with Levenberg-Marquardt damping raised tenfold
until it does.

Unlike dynamic relaxation it converges to the nearest equilibrium whatever its stability (a saddle
as readily as a minimum): run with the stability indicator to know which it found. It fails (status
NO_DESCENT) where no damped step reduces the residual: contact switching it cannot resolve, stick/slip
switching, near-neutral states (line contact); rodsim.solver then retries from the last shape and
then with FIRE.

Cost per iteration: one stiffness assembly, O(n^2), and a dense solve, O(n^3).
"""
import numpy as np

from .fillet import contact_material, extremum_weight, fillet_curvature, fillet_offset, fillet_x_curvature
from .forces import _generalized_forces, friction_history, hinge, nodal_to_generalized, work_arrays
from .geometry import constraint_rows
from .jit import kernel
from .relax import _least_squares_residual, _mirror, _restore, _scale_to_length, _schur
from .status import CONSTRAINT_FAILED, CONVERGED, DIVERGED, MAX_ITER, NO_DESCENT

NEWTON_MAX_ITER = 30     # Newton iterations per solve (the scene's max_iter caps it further)
STEP_CAP = 10.0          # largest angle change of one Newton step, in units of RelaxParams.max_step
_ACTIVE_SET_ITERS = 20   # passes of the active-set loop of one Newton step
_TOUCH = 1e-3            # a node closer to a wall than this fraction of h starts the loop in contact
_DAMP_START = 1e-6       # first Levenberg-Marquardt damping tried when a full Newton step fails ...
_DAMP_MAX = 1.0          # ... raised tenfold up to this before NO_DESCENT
_FILLET_TRUST = 0.5      # see _fillet_trust
_BACKTRACKS = 3          # step halvings tried at each damping
_ARMIJO = 1e-4           # sufficient decrease of the residual for a step to be accepted


@kernel
def _contact_sides(q, j, n, wall, ycon):
    """(side, cw) of the contact at node j: the wall (+-1) and the signed weight of its penalty
    (+w for a contact, -w for a dip between two contacts; see forces.walls)."""
    side = wall[j] if wall[j] != 0 else (1 if ycon[j] > 0.0 else -1)
    top = side if j == n else (1 if q[j - 1] > q[j] else -1)
    w = extremum_weight(q, j, n)
    return side, (w if top == side else -w)


@kernel
def stiffness(q, l, p, active, x, xref, sn, cs, fx, fy, wall, ycon, tfric, slip, K):
    """Fill K (n+1 x n+1) with the tangent stiffness -dQ/dq, for the wall contacts ``active``.

    The work arrays must hold the state of a :func:`~rodsim.kernels.forces.generalized_forces` call
    at the same q (``active`` = its nodes with a wall force gives the exact tangent). Node j moves
    with the angles q_i, i < j: d(x_j, y_j)/dq_i = ds (-sin q_i, cos q_i). A contact at node j acts at
    the fillet extremum, height ``ycon_j = y_j + g(q_{j-1}, q_j)``: its penalty ``cw k_wall`` (cw the
    signed weight) couples the gradient ``c = dy_j/dq + (g_a, g_b)`` as ``cw k_wall c c^T``, and its
    force f adds ``-f d^2 g``. Friction acts on the contact's material point (forces.stick_trial):
    see :func:`_friction_stiffness` (none if ``xref`` is None, see forces.friction_history). The clamp
    node adds dfy/dy = -alpha. Friction makes K non-symmetric.
    """
    n = p.n
    ds = l / n
    kb = 1.0 / ds
    syy = np.zeros(n + 2)
    for j in range(n, 0, -1):
        dyy = 0.0
        if active[j]:
            side, cw = _contact_sides(q, j, n, wall, ycon)
            dyy -= cw * p.k_wall
        if j == n and not p.rigid_y:
            dyy -= p.alpha
        syy[j] = syy[j + 1] + dyy
    K[:, :] = 0.0
    cfx = 0.0
    cfy = 0.0
    for i in range(n - 1, -1, -1):
        cfx += fx[i + 1]
        cfy += fy[i + 1]
        K[i, i] += ds * (sn[i] * cfy + cs[i] * cfx)
        for k in range(n):
            mm = max(i, k) + 1
            K[i, k] -= ds * ds * cs[i] * cs[k] * syy[mm]
    g = np.empty(n + 1)
    c = np.empty(n + 1)
    for j in range(1, n + 1):
        if active[j]:
            side, cw = _contact_sides(q, j, n, wall, ycon)
            if j < n:    # the fillet's share of the contact
                _fillet_stiffness(q, j, ds, p, side, cw, cs, ycon, K)
            if xref is not None and p.mu > 0.0 and cw > 0.0:
                _friction_stiffness(q, j, ds, p, side, cw, x, xref, sn, cs, tfric, slip, g, c, K)
    # bending: E_b = kb q_0^2 + sum kb/2 (q_{i+1} - q_i)^2 + kb (theta_B - q_{n-1})^2
    K[0, 0] += 2.0 * kb
    for i in range(n - 1):
        K[i, i] += kb
        K[i + 1, i + 1] += kb
        K[i, i + 1] -= kb
        K[i + 1, i] -= kb
    K[n - 1, n - 1] += 2.0 * kb
    if not p.rigid_rot:
        K[n, n] += 2.0 * kb + p.beta
        K[n - 1, n] -= 2.0 * kb
        K[n, n - 1] -= 2.0 * kb
    # the dispersion correction (forces.bending): (dispersion/ds) g g^T, g the gradient of phi_{i+1} - phi_i
    if p.dispersion > 0.0:
        cd = p.dispersion * kb
        idx = np.empty(4, dtype=np.int64)
        val = np.empty(4)
        for i in range(n):
            _, idx[0], val[0], idx[1], val[1] = hinge(q, i, n, p.rigid_rot)
            _, idx[2], val[2], idx[3], val[3] = hinge(q, i + 1, n, p.rigid_rot)
            val[0] = -val[0]
            val[1] = -val[1]
            for a in range(4):
                for b in range(4):
                    K[idx[a], idx[b]] += cd * val[a] * val[b]


@kernel
def _fillet_stiffness(q, j, ds, p, side, cw, cs, ycon, K):
    """Add the terms of the contact at node j < n that its fillet offset g(q_{j-1}, q_j) brings:
    ``kk (dy g^T + g dy^T + g g^T) - f d^2 g`` (kk = cw k_wall, dy = dy_j/dq; side, cw of
    :func:`_contact_sides`)."""
    kk = cw * p.k_wall
    a = q[j - 1]
    b = q[j]
    _, ga, gb = fillet_offset(a, b, ds)
    gaa, gab, gbb = fillet_curvature(a, b, ds)
    f = -side * kk * (side * ycon[j] - p.h)
    for i in range(j):
        t = kk * ds * cs[i]
        K[i, j - 1] += t * ga
        K[j - 1, i] += t * ga
        K[i, j] += t * gb
        K[j, i] += t * gb
    K[j - 1, j - 1] += kk * ga * ga - f * gaa
    K[j - 1, j] += kk * ga * gb - f * gab
    K[j, j - 1] += kk * ga * gb - f * gab
    K[j, j] += kk * gb * gb - f * gbb


@kernel
def _friction_stiffness(q, j, ds, p, side, cw, x, xref, sn, cs, tfric, slip, g, c, K):
    """Add the friction terms of the contact at node j. Its force T acts on the material point
    ``u* = (1 - lam) u_j + lam u_m`` (forces.stick_trial) with gradient ``g = du*/dq``; so
    ``K -= dT/dq g^T``-type terms: stuck, ``T = w (C - k_stick u*)`` gives ``w k_stick g g^T``;
    slipping, ``T = +-mu N`` gives ``-+mu cw k_wall side g c^T`` (c the gradient of the contact height);
    and ``-T dg/dq``: the moving point's ``-T (D lam^T + lam D^T + du d^2 lam)``, D = d(x_m - x_j)/dq
    (the nodes' own curvature is the geometric term of the nodal forces)."""
    n = p.n
    m, lam, la, lb = contact_material(q, j, n, ds)
    t = tfric[j]
    du = (x[m] - xref[m]) - (x[j] - xref[j])
    for i in range(n + 1):
        g[i] = 0.0
    for i in range(max(j, m)):
        g[i] = -ds * sn[i] * ((1.0 - lam if i < j else 0.0) + (lam if i < m else 0.0))
    if j < n:
        g[j - 1] += du * la
        g[j] += du * lb
    if slip[j]:
        for i in range(n + 1):
            c[i] = 0.0
        for i in range(j):
            c[i] = ds * cs[i]
        if j < n:
            _, ga, gb = fillet_offset(q[j - 1], q[j], ds)
            c[j - 1] += ga
            c[j] += gb
        coef = (1.0 if t > 0.0 else -1.0) * p.mu * cw * p.k_wall * side
        for i in range(n + 1):
            if g[i] != 0.0:
                for k in range(n + 1):
                    K[i, k] -= coef * g[i] * c[k]
    else:
        coef = extremum_weight(q, j, n) * p.k_stick
        for i in range(n + 1):
            if g[i] != 0.0:
                for k in range(n + 1):
                    K[i, k] += coef * g[i] * g[k]
    if j < n and m != j:
        # D = d(x_m - x_j)/dq: one angle, q_j (m = j + 1) or q_{j-1} (m = j - 1)
        d_idx = j if m == j + 1 else j - 1
        d_val = -ds * sn[j] if m == j + 1 else ds * sn[j - 1]
        K[d_idx, j - 1] -= t * d_val * la
        K[d_idx, j] -= t * d_val * lb
        K[j - 1, d_idx] -= t * d_val * la
        K[j, d_idx] -= t * d_val * lb
        xaa, xab, xbb = fillet_x_curvature(q[j - 1], q[j], ds)
        sign = 1.0 if m == j + 1 else -1.0
        K[j - 1, j - 1] -= t * du * sign * xaa / ds
        K[j - 1, j] -= t * du * sign * xab / ds
        K[j, j - 1] -= t * du * sign * xab / ds
        K[j, j] -= t * du * sign * xbb / ds


@kernel
def _kkt_step(n, ds, p, mirror, k, jac, K, Q, mu0, mu1, sn, cs, damping, dq):
    """Solve the KKT system for the Newton step dq (size n+1); returns False if it is singular.

    ``damping`` > 0 adds Levenberg-Marquardt damping, ``damping * (|A_ii| + 1/ds)``, to the diagonal."""
    nfree = n if p.rigid_rot else n + 1
    for i in range(n):
        K[i, i] -= ds * (mu0 * cs[i] + mu1 * sn[i])
    if damping > 0.0:
        for i in range(nfree):
            K[i, i] += damping * (abs(K[i, i]) + 1.0 / ds)
    r = np.empty(n + 1)
    for i in range(n + 1):
        r[i] = Q[i] - jac[0, i] * mu0 - jac[1, i] * mu1
    if mirror:
        # dq_i = z_i, dq_{n-1-i} = -z_i (theta_B = 0); y_B = 0 holds by symmetry, only x_B is kept
        nz = n // 2
        kc = 1
        size = nz + kc
        A = np.zeros((size, size))
        b = np.zeros(size)
        for a in range(nz):
            ia = n - 1 - a
            b[a] = r[a] - r[ia]
            for c in range(nz):
                ic = n - 1 - c
                A[a, c] = K[a, c] - K[a, ic] - K[ia, c] + K[ia, ic]
            A[a, nz] = jac[0, a] - jac[0, ia]
            A[nz, a] = A[a, nz]
    else:
        kc = k
        size = nfree + kc
        A = np.zeros((size, size))
        b = np.zeros(size)
        for a in range(nfree):
            b[a] = r[a]
            for c in range(nfree):
                A[a, c] = K[a, c]
            for c in range(kc):
                A[a, nfree + c] = jac[c, a]
                A[nfree + c, a] = jac[c, a]
    try:
        sol = np.linalg.solve(A, b)
    except Exception:  # noqa: BLE001 - numba raises a generic LinAlgError for a singular matrix
        return False
    dq[:] = 0.0
    if mirror:
        for a in range(n // 2):
            dq[a] = sol[a]
            dq[n - 1 - a] = -sol[a]
    else:
        for a in range(nfree):
            dq[a] = sol[a]
    for i in range(n + 1):
        if not np.isfinite(dq[i]):
            return False
    return True


@kernel
def _contact_step(q, l, p, mirror, k, jac, K, Q, mu0, mu1, work, xref, damping, dq):
    """The Newton step for the piecewise-linear model of the walls (an active-set loop).

    The penalty is linearized with the set of contacts the step itself makes or breaks: a fillet
    extremum that does not touch now but whose predicted height passes the wall gets the force
    ``cw k_wall (|ycon| - h + dycon)`` already in this step, one that touches now but is predicted to
    leave gets none. Without it, a step from a shape touching at one node pushes its neighbours deep
    into the wall and the damped steps crawl. If the loop cycles between two sets (a contact whose
    step with it held leaves the wall and whose step without it passes the wall: the kink of the
    penalty lies inside the step), the step is taken with the union held, which the line search then
    shortens. Returns False if a KKT system is singular.
    """
    x, y, sn, cs, fx, fy, normal, wall, ycon, tfric, slip = work
    n = p.n
    ds = l / n
    active = np.empty(n + 1, dtype=np.bool_)
    for j in range(n + 1):   # start from the extrema touching (to within a hair) a wall now
        active[j] = j > 0 and extremum_weight(q, j, n) > 0.0 and abs(ycon[j]) - p.h > -_TOUCH * p.h
    q_mod = np.empty(n + 1)
    dfx = np.zeros(n + 1)
    dfy = np.zeros(n + 1)
    start = active.copy()      # the set this pass starts from ...
    before = active.copy()     # ... and the one the pass before started from
    held = False
    for _ in range(_ACTIVE_SET_ITERS):
        stiffness(q, l, p, active, x, xref, sn, cs, fx, fy, wall, ycon, tfric, slip, K)
        for j in range(n + 1):
            q_mod[j] = Q[j]
            dfx[j] = 0.0
            dfy[j] = 0.0
        for j in range(1, n + 1):
            if active[j] == (normal[j] != 0.0):
                continue
            side, cw = _contact_sides(q, j, n, wall, ycon)
            if active[j]:    # the force of a contact the step makes, from its present (negative) gap
                f = -side * cw * p.k_wall * (side * ycon[j] - p.h)
            else:            # the forces of a contact the step breaks, taken away
                f = side * normal[j]
                if xref is not None and tfric[j] != 0.0:
                    m, lam, la, lb = contact_material(q, j, n, ds)
                    dfx[j] -= (1.0 - lam) * tfric[j]
                    dfx[m] -= lam * tfric[j]
                    if j < n:
                        du = (x[m] - xref[m]) - (x[j] - xref[j])
                        q_mod[j - 1] -= tfric[j] * du * la
                        q_mod[j] -= tfric[j] * du * lb
            dfy[j] = f
            if j < n:
                _, ga, gb = fillet_offset(q[j - 1], q[j], ds)
                q_mod[j - 1] += f * ga
                q_mod[j] += f * gb
        nodal_to_generalized(n, ds, sn, cs, dfx, dfy, q_mod)
        if not _kkt_step(n, ds, p, mirror, k, jac, K, q_mod, mu0, mu1, sn, cs, damping, dq):
            return False
        changed = False
        dy = 0.0
        for j in range(1, n + 1):
            dy += ds * cs[j - 1] * dq[j - 1]
            if extremum_weight(q, j, n) == 0.0:
                continue
            dcon = dy
            if j < n:
                _, ga, gb = fillet_offset(q[j - 1], q[j], ds)
                dcon += ga * dq[j - 1] + gb * dq[j]
            side = 1.0 if ycon[j] > 0.0 else -1.0
            hit = abs(ycon[j]) - p.h + side * dcon > 0.0
            if hit != active[j]:
                active[j] = hit
                changed = True
        if not changed or held:
            break
        if np.array_equal(active, before):   # a two-cycle: hold the contacts of both sets
            active |= start
            held = True
        before[:] = start
        start[:] = active
    return True


@kernel
def _fillet_trust(q, n, normal, dq, floor):
    """Largest step fraction that changes the two angles at each wall contact by at most
    ``_FILLET_TRUST`` times their difference (at least ``floor``, rad): the fillet's extremum height
    g(a, b) is homogeneous of degree one in the angles (curvature of order 1/|a - b|), so its quadratic
    model holds only there; the floor lets a contact flatten and split."""
    t = 1.0
    for j in range(1, n):
        if normal[j] != 0.0:
            d = max(abs(dq[j - 1]), abs(dq[j]))
            if d > 0.0:
                t = min(t, _FILLET_TRUST * max(abs(q[j - 1] - q[j]), floor) / d)
    return t


@kernel
def _on_manifold(q, n, ds, p, mirror, jac, mj, s_inv, sn, cs):
    """Pull q back onto the end constraints along J^T (minimum norm); True on success."""
    for i in range(n):
        sn[i] = np.sin(q[i])
        cs[i] = np.cos(q[i])
    k = constraint_rows(n, ds, sn, cs, p.rigid_y, jac)
    kr = 1 if mirror else k
    for c in range(2):
        for i in range(n + 1):
            mj[c, i] = jac[c, i] if c < kr else 0.0
    if mirror:
        row = mj[0].copy()
        _mirror(row, n)
        mj[0, :] = row
    if not _schur(kr, jac, mj, n + 1, s_inv):
        return False
    return _restore(q, n, ds, p.L, kr, mj, s_inv)


@kernel
def _residual(q, l, p, xref, tprev, work, Q, jac):
    """Generalized forces at q and the equilibrium residual after the best reaction.

    Returns ``(2-norm of Q - J^T mu, max-norm / ds, mu_x, mu_y, k)``."""
    n = p.n
    ds = l / n
    _generalized_forces(q, l, p, xref, tprev, work, Q)
    k = constraint_rows(n, ds, work.sn, work.cs, p.rigid_y, jac)
    res, mu0, mu1 = _least_squares_residual(k, jac, Q, n + 1, n, ds)
    norm = 0.0
    for i in range(n + 1):
        t = Q[i] - jac[0, i] * mu0 - jac[1, i] * mu1
        norm += t * t
    return np.sqrt(norm), res, mu0, mu1, k


def newton(q, l, p, r, xref, tprev):
    """Solve for equilibrium at fixed length l from the guess q (size n+1, modified in place).

    Same arguments and returns as :func:`rodsim.kernels.relax.relax`:
    ``(status, iterations, residual, mu_x, mu_y, force_evaluations)``; the residual is the same
    max-norm (EI/L^2) and the solve stops when it is below ``r.tol``. A stiffness assembly counts as
    one force evaluation here (it costs about as much as n of them). The Python entry of the kernel
    :func:`_newton`.
    """
    return _newton(q, l, p, r, *friction_history(p, xref, tprev))


@kernel
def _newton(q, l, p, r, xref, tprev):
    """:func:`newton`, with the friction history as forces.friction_history gives it."""
    n = p.n
    ds = l / n
    work = work_arrays(n)
    sn = work[2]
    cs = work[3]
    Q = np.empty(n + 1)
    K = np.empty((n + 1, n + 1))
    jac = np.zeros((2, n + 1))
    mj = np.zeros((2, n + 1))
    s_inv = np.zeros((2, 2))
    dq = np.empty(n + 1)
    q0 = np.empty(n + 1)
    cap = STEP_CAP * r.max_step
    n_eval = 0
    residual = np.inf
    mu0 = 0.0
    mu1 = 0.0
    damp = 0.0

    if r.mirror:
        _mirror(q, n)
    _scale_to_length(q, n, ds, p.L)
    if not _on_manifold(q, n, ds, p, r.mirror, jac, mj, s_inv, sn, cs):
        return CONSTRAINT_FAILED, 0, residual, mu0, mu1, n_eval
    norm, residual, mu0, mu1, k = _residual(q, l, p, xref, tprev, work, Q, jac)
    n_eval += 1
    max_iter = min(r.max_iter, NEWTON_MAX_ITER)
    for it in range(max_iter + 1):
        for i in range(n + 1):
            if not np.isfinite(Q[i]) or abs(q[i]) > r.blowup:
                return DIVERGED, it, residual, mu0, mu1, n_eval
        if residual < r.tol:
            return CONVERGED, it, residual, mu0, mu1, n_eval
        if it == max_iter:
            break
        # a full step (then halved) is tried with Levenberg-Marquardt damping raised tenfold until the
        # residual drops (near-neutral modes, such as those of line contact, otherwise get huge steps whose
        # second-order error the stiff walls amplify); then damping relaxes again
        for i in range(n + 1):
            q0[i] = q[i]
        accepted = False
        damping = damp
        while not accepted and damping <= _DAMP_MAX:
            if not _contact_step(q, l, p, r.mirror, k, jac, K, Q, mu0, mu1, work, xref, damping, dq):
                break
            n_eval += 1
            big = 0.0
            for i in range(n + 1):
                big = max(big, abs(dq[i]))
            t = min(1.0, cap / big) if big > 0.0 else 1.0
            t = min(t, _fillet_trust(q0, n, work[6], dq, r.max_step))
            for _ in range(_BACKTRACKS):
                for i in range(n + 1):
                    q[i] = q0[i] + t * dq[i]
                if _on_manifold(q, n, ds, p, r.mirror, jac, mj, s_inv, sn, cs):
                    new_norm, new_res, new_mu0, new_mu1, k_new = _residual(q, l, p, xref, tprev, work, Q, jac)
                    n_eval += 1
                    if new_norm <= (1.0 - _ARMIJO * t) * norm:
                        norm, residual, mu0, mu1, k = new_norm, new_res, new_mu0, new_mu1, k_new
                        accepted = True
                        break
                t *= 0.5
            if accepted:
                break
            # back to q0 (restores Q, jac and the work arrays there) and damp more
            for i in range(n + 1):
                q[i] = q0[i]
            _residual(q, l, p, xref, tprev, work, Q, jac)
            damping = _DAMP_START if damping == 0.0 else damping * 10.0
        if not accepted:
            return NO_DESCENT, it, residual, mu0, mu1, n_eval
        damp = 0.0 if damping <= _DAMP_START else damping * 0.1
    return MAX_ITER, max_iter, residual, mu0, mu1, n_eval
