"""The exact tangent stiffness ``K = -dQ/dq`` of the discrete rod, in the structure the chain gives it.

Node j moves with the angles q_i, i < j: ``d(x_j, y_j)/dq_i = ds (-sin q_i, cos q_i)``, so the heights
are ``y = C q`` with C lower triangular (``C[j, i] = dh_i = ds cos q_i``, i < j). K is held as

    K = Ka + sum_j kc_j c_j c_j^T + U^T V

- ``Ka`` (n+1 x 5, angle-space band ``Ka[i, WA + d] = K_a[i, i + d]``, symmetric): bending and its
  dispersion correction, the axial load's geometric term ``ds (sin q_i F_y,i + cos q_i F_x,i)`` (the
  load carried by segment i), the fillets' curvature ``-f d^2 g`` and friction's moving contact point;
- ``kc_j c_j c_j^T``: the wall penalty of the contact at node j (``kc_j = cw k_wall``, cw the signed
  weight of forces.walls) and the transverse clamp spring (alpha, at node n), with c_j the gradient of
  the contact height ``y_j + g(q_{j-1}, q_j)``: ``c_j = C^T e_j + ga_j e_{j-1} + gb_j e_j``;
- ``U^T V`` (r rows each): friction at the r contacts with a stick spring, on the x of their
  material point, whose gradient is dense in angles; stuck ``w k_stick g g^T``, slipping
  ``-+mu cw k_wall side g c^T`` (non-symmetric: the friction force follows the normal force).

In the heights ``z = (y_1..y_n, theta_B)``, q = E z with E = C^-1 lower bidiagonal
(``q_i = (z_i - z_{i-1}) / dh_i``), ``E^T K E`` is the band of half-width WZ (:func:`height_band`)
plus ``(E^T U)^T (E^T V)``: an O(n) factorization (kernels.banded). :func:`dense_stiffness` expands
the same parts to the dense n+1 x n+1 matrix (the tests' reference).
"""
import numpy as np

from .fillet import contact_material, extremum_weight, fillet_curvature, fillet_offset, fillet_x_curvature
from .forces import hinge
from .jit import kernel
from .mass import MIN_COS

WA = 2   # half-bandwidth of Ka in angles (the dispersion correction couples q_{i-1} and q_{i+1})
WZ = 3   # half-bandwidth of the stiffness in heights (E widens WA by one)


@kernel
def contact_sides(q, j, n, wall, ycon):
    """(side, cw) of the contact at node j: the wall (+-1) and the signed weight of its penalty
    (+w for a contact, -w for a dip between two contacts; see forces.walls)."""
    side = wall[j] if wall[j] != 0 else (1 if ycon[j] > 0.0 else -1)
    top = side if j == n else (1 if q[j - 1] > q[j] else -1)
    w = extremum_weight(q, j, n)
    return side, (w if top == side else -w)


@kernel
def _add(Ka, i, k, v):
    """K_a[i, k] += v in the band storage."""
    Ka[i, WA + k - i] += v


@kernel
def _add_sym(Ka, i, k, v):
    """K_a[i, k] += v and K_a[k, i] += v (once on the diagonal)."""
    Ka[i, WA + k - i] += v
    if i != k:
        Ka[k, WA + i - k] += v


@kernel
def structured_stiffness(q, l, p, active, work, xref):
    """The parts ``(Ka, kc, ga, gb, U, V)`` of K (module docstring) for the wall contacts ``active``.

    ``work`` holds the state of a forces.generalized_forces call at the same q (``active`` = its nodes
    with a wall force gives the exact tangent); ``xref`` None: frictionless (forces.friction_history)."""
    x, y, sn, cs, fx, fy, normal, wall, ycon, tfric, slip = work
    n = p.n
    ds = l / n
    Ka = np.zeros((n + 1, 2 * WA + 1))
    kc = np.zeros(n + 1)
    ga = np.zeros(n + 1)
    gb = np.zeros(n + 1)
    rank = 0
    for j in range(1, n + 1):
        if active[j]:
            side, cw = contact_sides(q, j, n, wall, ycon)
            kc[j] += cw * p.k_wall
            if xref is not None and p.mu > 0.0 and cw > 0.0:
                rank += 1
    if not p.rigid_y:
        kc[n] += p.alpha
    U = np.zeros((rank, n + 1))
    V = np.zeros((rank, n + 1))
    cfx = 0.0
    cfy = 0.0
    for i in range(n - 1, -1, -1):
        cfx += fx[i + 1]
        cfy += fy[i + 1]
        Ka[i, WA] += ds * (sn[i] * cfy + cs[i] * cfx)
    c = 0
    for j in range(1, n + 1):
        if not active[j]:
            continue
        side, cw = contact_sides(q, j, n, wall, ycon)
        if j < n:    # the fillet's share of the contact: its gradient and curvature
            kk = cw * p.k_wall
            a = q[j - 1]
            b = q[j]
            _, ga[j], gb[j] = fillet_offset(a, b, ds)
            gaa, gab, gbb = fillet_curvature(a, b, ds)
            f = -side * kk * (side * ycon[j] - p.h)
            _add(Ka, j - 1, j - 1, -f * gaa)
            _add_sym(Ka, j - 1, j, -f * gab)
            _add(Ka, j, j, -f * gbb)
        if xref is not None and p.mu > 0.0 and cw > 0.0:
            _friction(q, j, ds, p, side, cw, x, xref, sn, cs, tfric, slip, Ka, U[c], V[c])
            c += 1
    _bending(q, n, ds, p, Ka)
    return Ka, kc, ga, gb, U, V


@kernel
def _bending(q, n, ds, p, Ka):
    """Add the bending stiffness to Ka: ``E_b = kb q_0^2 + sum kb/2 (q_{i+1} - q_i)^2 + kb (theta_B -
    q_{n-1})^2``, kb = 1/ds, and the dispersion correction's ``(dispersion/ds) g g^T`` with g the
    gradient of phi_{i+1} - phi_i (forces.bending)."""
    kb = 1.0 / ds
    _add(Ka, 0, 0, 2.0 * kb)
    for i in range(n - 1):
        _add(Ka, i, i, kb)
        _add(Ka, i + 1, i + 1, kb)
        _add_sym(Ka, i, i + 1, -kb)
    _add(Ka, n - 1, n - 1, 2.0 * kb)
    if not p.rigid_rot:
        _add(Ka, n, n, 2.0 * kb + p.beta)
        _add_sym(Ka, n - 1, n, -2.0 * kb)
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
                    if val[a] != 0.0 and val[b] != 0.0:
                        _add(Ka, idx[a], idx[b], cd * val[a] * val[b])


@kernel
def _friction(q, j, ds, p, side, cw, x, xref, sn, cs, tfric, slip, Ka, u, v):
    """The friction terms of the contact at node j: K += u v^T and local terms in Ka. Its force T
    acts on the material point ``u* = (1 - lam) u_j + lam u_m`` (forces.stick_trial) with gradient
    ``g = du*/dq``: stuck, ``T = w (C - k_stick u*)`` gives ``w k_stick g g^T``; slipping,
    ``T = +-mu N`` gives ``-+mu cw k_wall side g c^T`` (c the gradient of the contact height); and
    ``-T dg/dq``: the moving point's ``-T (D lam^T + lam D^T + du d^2 lam)``, D = d(x_m - x_j)/dq
    (the nodes' own curvature is the geometric term of the nodal forces)."""
    n = p.n
    m, lam, la, lb = contact_material(q, j, n, ds)
    t = tfric[j]
    du = (x[m] - xref[m]) - (x[j] - xref[j])
    for i in range(max(j, m)):
        u[i] = -ds * sn[i] * ((1.0 - lam if i < j else 0.0) + (lam if i < m else 0.0))
    if j < n:
        u[j - 1] += du * la
        u[j] += du * lb
    if slip[j]:
        for i in range(j):
            v[i] = ds * cs[i]
        if j < n:
            _, ga, gb = fillet_offset(q[j - 1], q[j], ds)
            v[j - 1] += ga
            v[j] += gb
        coef = -(1.0 if t > 0.0 else -1.0) * p.mu * cw * p.k_wall * side
        for i in range(n + 1):
            u[i] *= coef
    else:
        coef = extremum_weight(q, j, n) * p.k_stick
        for i in range(n + 1):
            v[i] = u[i]
            u[i] *= coef
    if j < n and m != j:
        # D = d(x_m - x_j)/dq: one angle, q_j (m = j + 1) or q_{j-1} (m = j - 1)
        d_idx = j if m == j + 1 else j - 1
        d_val = -ds * sn[j] if m == j + 1 else ds * sn[j - 1]
        _add(Ka, d_idx, j - 1, -t * d_val * la)
        _add(Ka, d_idx, j, -t * d_val * lb)
        _add(Ka, j - 1, d_idx, -t * d_val * la)
        _add(Ka, j, d_idx, -t * d_val * lb)
        xaa, xab, xbb = fillet_x_curvature(q[j - 1], q[j], ds)
        sign = 1.0 if m == j + 1 else -1.0
        _add(Ka, j - 1, j - 1, -t * du * sign * xaa / ds)
        _add_sym(Ka, j - 1, j, -t * du * sign * xab / ds)
        _add(Ka, j, j, -t * du * sign * xbb / ds)


@kernel
def dense_stiffness(parts, n, ds, cs, K):
    """Fill K (n+1 x n+1) with the dense matrix of the parts of :func:`structured_stiffness`."""
    Ka, kc, ga, gb, U, V = parts
    K[:, :] = 0.0
    for i in range(n + 1):
        for d in range(-WA, WA + 1):
            if 0 <= i + d <= n:
                K[i, i + d] += Ka[i, WA + d]
    S = np.zeros(n + 2)   # S[j] = sum of kc over the nodes >= j
    for j in range(n, 0, -1):
        S[j] = S[j + 1] + kc[j]
    for i in range(n):
        for k in range(n):
            K[i, k] += ds * ds * cs[i] * cs[k] * S[max(i, k) + 1]
    for j in range(1, n):
        if ga[j] == 0.0 and gb[j] == 0.0:
            continue
        for i in range(j):
            t = kc[j] * ds * cs[i]
            K[i, j - 1] += t * ga[j]
            K[j - 1, i] += t * ga[j]
            K[i, j] += t * gb[j]
            K[j, i] += t * gb[j]
        K[j - 1, j - 1] += kc[j] * ga[j] * ga[j]
        K[j - 1, j] += kc[j] * ga[j] * gb[j]
        K[j, j - 1] += kc[j] * ga[j] * gb[j]
        K[j, j] += kc[j] * gb[j] * gb[j]
    for c in range(U.shape[0]):
        for i in range(n + 1):
            if U[c, i] != 0.0:
                for k in range(n + 1):
                    K[i, k] += U[c, i] * V[c, k]


@kernel
def dense_diagonal(parts, n, ds, cs, out):
    """Fill out (n+1) with the diagonal of the dense K, in O(n)."""
    Ka, kc, ga, gb, U, V = parts
    s = 0.0
    for i in range(n, -1, -1):
        out[i] = Ka[i, WA]
        if i < n:
            s += kc[i + 1]
            out[i] += ds * ds * cs[i] * cs[i] * s
    for j in range(1, n):
        out[j - 1] += kc[j] * (2.0 * ds * cs[j - 1] * ga[j] + ga[j] * ga[j])
        out[j] += kc[j] * gb[j] * gb[j]
    for c in range(U.shape[0]):
        for i in range(n + 1):
            out[i] += U[c, i] * V[c, i]


@kernel
def heights_ok(n, cs):
    """True if every segment rises with cos q_i >= MIN_COS: E = C^-1 is then well conditioned (and the
    banded mass of kernels.mass is linearized with the same rises)."""
    for i in range(n):
        if cs[i] < MIN_COS:
            return False
    return True


@kernel
def to_heights(n, ds, cs, v, out):
    """out = E^T v: a force on the angles (n+1) as a force on the heights z."""
    for k in range(n):
        out[k] = v[k] / (ds * cs[k])
        if k + 1 < n:
            out[k] -= v[k + 1] / (ds * cs[k + 1])
    out[n] = v[n]


@kernel
def to_angles(n, ds, cs, z, out):
    """out = E z: a change of the heights z as a change of the angles."""
    out[0] = z[0] / (ds * cs[0])
    for i in range(1, n):
        out[i] = (z[i] - z[i - 1]) / (ds * cs[i])
    out[n] = z[n]


@kernel
def height_band(parts, n, ds, cs, rigid_rot):
    """The lower band (n+1 x WZ+1, kernels.banded) of ``E^T (K - U^T V) E`` and the rows ``E^T U``,
    ``E^T V``; with ``rigid_rot`` theta_B is no unknown (its row and column the identity's)."""
    Ka, kc, ga, gb, U, V = parts
    Kz = np.zeros((n + 1, WZ + 1))
    rows = np.empty(2, dtype=np.int64)    # E's entries in row i: E[i, rows[a]] = vals[a]
    vals = np.empty(2)
    cols = np.empty(2, dtype=np.int64)
    cvals = np.empty(2)
    for i in range(n + 1):
        ni = _e_row(n, ds, cs, i, rows, vals)
        for d in range(-WA, WA + 1):
            k = i + d
            if k < 0 or k > n or Ka[i, WA + d] == 0.0:
                continue
            nk = _e_row(n, ds, cs, k, cols, cvals)
            for a in range(ni):
                for b in range(nk):
                    if rows[a] >= cols[b]:
                        Kz[rows[a], rows[a] - cols[b]] += vals[a] * Ka[i, WA + d] * cvals[b]
    a3 = np.empty(3)      # E^T c_j at z = j-2, j-1, j
    for j in range(1, n + 1):
        if kc[j] == 0.0:
            continue
        a3[0] = -ga[j] / (ds * cs[j - 1]) if j >= 2 else 0.0
        a3[1] = 1.0 + (ga[j] / (ds * cs[j - 1]) if j >= 1 else 0.0) - (gb[j] / (ds * cs[j]) if j < n else 0.0)
        a3[2] = gb[j] / (ds * cs[j]) if j < n else 0.0
        for r in range(3):
            for s in range(r + 1):
                zr = j - 2 + r
                zs = j - 2 + s
                if zs >= 0 and zr <= n:
                    Kz[zr, zr - zs] += kc[j] * a3[r] * a3[s]
    Uz = np.empty_like(U)
    Vz = np.empty_like(V)
    for c in range(U.shape[0]):
        to_heights(n, ds, cs, U[c], Uz[c])
        to_heights(n, ds, cs, V[c], Vz[c])
    if rigid_rot:
        Kz[n, :] = 0.0
        Kz[n, 0] = 1.0
        Uz[:, n] = 0.0
        Vz[:, n] = 0.0
    return Kz, Uz, Vz


@kernel
def _e_row(n, ds, cs, i, idx, val):
    """The nonzero entries of row i of E (q_i = sum_k E[i, k] z_k): returns their number."""
    if i == n:
        idx[0] = n
        val[0] = 1.0
        return 1
    idx[0] = i
    val[0] = 1.0 / (ds * cs[i])
    if i == 0:
        return 1
    idx[1] = i - 1
    val[1] = -1.0 / (ds * cs[i])
    return 2


def stiffness(q, l, p, xref, tprev, work, active=None):
    """The dense tangent stiffness -dQ/dq (n+1 x n+1) at q, whose forces filled the work arrays
    (forces.generalized_forces); ``active`` (default: the nodes with a wall force) the contacts it
    linearizes. The Python entry for tests and the dense references."""
    from .forces import friction_history
    n = p.n
    active = work[6] != 0.0 if active is None else active
    parts = structured_stiffness(q, l, p, active, work, friction_history(p, xref, tprev)[0])
    K = np.empty((n + 1, n + 1))
    dense_stiffness(parts, n, l / n, work[3], K)
    return K
