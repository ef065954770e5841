"""The rod's end constraints x_B = L (and y_B = 0 for a transversally rigid clamp), shared by the
relaxations and Newton: the Schur complement of their Jacobian in a metric, the pull back onto them,
the best reaction for given forces, and the mirror projection. Lengths in L, forces in EI/L^2.
"""
import numpy as np

from .geometry import end_point
from .jit import kernel

CONSTRAINT_TOL = 1e-13   # |x_B - L|, |y_B| after projection, in L
RESTORE_ITERS = 30       # projection iterations before giving up


@kernel
def schur(k, jac, mj, m, s_inv):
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
def project_out(k, jac, mj, s_inv, m, vec):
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
def restore(q, n, ds, L, k, mj, s_inv):
    """Pull q back onto x_B = L (and y_B = 0): simplified Newton along M^-1 J^T; True on success."""
    for _ in range(RESTORE_ITERS):
        xb, yb = end_point(q, n, ds)
        c0 = xb - L
        c1 = yb if k == 2 else 0.0
        if abs(c0) < CONSTRAINT_TOL and abs(c1) < CONSTRAINT_TOL:
            return True
        nu0 = s_inv[0, 0] * c0 + s_inv[0, 1] * c1
        nu1 = s_inv[1, 0] * c0 + s_inv[1, 1] * c1
        for i in range(n + 1):
            q[i] -= mj[0, i] * nu0 + mj[1, i] * nu1
    return False


@kernel
def mirror(vec, n):
    """Project on mirror-symmetric shapes about x = L/2: vec_i = -vec_{n-1-i} (and theta_B = 0)."""
    for i in range(n // 2):
        t = 0.5 * (vec[i] - vec[n - 1 - i])
        vec[i] = t
        vec[n - 1 - i] = -t
    if n % 2 == 1:
        vec[n // 2] = 0.0
    vec[n] = 0.0


@kernel
def scale_to_length(q, n, ds, L):
    """Scale the angles so that x_B = L (scalar Newton): the initial guess of a load step is the
    previous shape at another length, and shape amplitude grows like sqrt(l - L)."""
    s = 1.0
    for _ in range(50):
        g = -L
        dg = 0.0
        for i in range(n):
            g += ds * np.cos(s * q[i])
            dg -= ds * q[i] * np.sin(s * q[i])
        if abs(g) < CONSTRAINT_TOL or dg >= 0.0:
            break
        s = min(max(s - g / dg, 0.5 * s), 2.0 * s)
    for i in range(n):
        q[i] *= s
    if q.shape[0] > n:
        q[n] *= s


@kernel
def least_squares_residual(k, jac, Q, m, n, ds):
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
