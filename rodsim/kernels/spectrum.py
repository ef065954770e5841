"""The lowest eigenvalue of the constrained stiffness in O(n) (rodsim.stability's fast path).

The pencil is that of rodsim.stability, ``Z^T H Z v = lambda Z^T M Z v``, taken in the node heights
z, where H (kernels.stiffness) and the banded mass M (kernels.mass) are bands and the end constraints
a border (kernels.banded): ``(H - sigma M) x = b`` on the constraint tangent space is one bordered
banded solve.

Frictionless (H symmetric): Sylvester's law counts the eigenvalues below sigma,
``neg(H - sigma M on Z) = neg(B) + neg(S) - k`` (B the band's LDL^T, S the Schur complement of the
k constraint rows, Haynsworth), so the Morse index is the count at 0. The shift sigma is kept
certified below lambda_min (count 0), which makes inverse iteration converge to lambda_min and no
other eigenvalue; its Rayleigh quotient rho is an upper bound, and the result is returned once
the count at ``rho - EIG_TOL max(1, |rho|)`` is 0 (lambda_min is then within that of rho).

With wall friction (H non-symmetric, friction's rows a low-rank border) no count exists: inverse
iteration at sigma = 0 gives the real eigenvalue nearest 0 (the one a divergence instability takes
through 0), and it is accepted only if the determinant's sign shows no real eigenvalue below it
(an even number, counted as none); otherwise the caller falls back to the dense eigenproblem.
"""
import numpy as np

from . import banded
from .forces import _generalized_forces, work_arrays
from .geometry import constraint_rows
from .jit import kernel
from .mass import assemble_banded, linearization
from .stiffness import WA, WZ, heights_ok, height_band, structured_stiffness, to_angles, to_heights

EIG_TOL = 1e-10      # lambda_min is certified to this, relative to max(1, |lambda|)
SOLVES = 3           # inverse-iteration solves between certifications
MAX_ROUNDS = 40      # certifications (each one banded factorization) before giving up
FAST = 0             # statuses of lowest_eigenvalue: the value is the fast path's ...
NEEDS_DENSE = 1      # ... or the caller must solve the dense eigenproblem


@kernel
def _pencil(q, l, p, xref, tprev, mu_x, mu_y):
    """(ok, Hz, Uz, Vz, Mz, Jz): the stiffness band (and friction's rows), the mass band and the
    constraint rows in the heights; ok False where the heights are ill conditioned (kernels.stiffness)."""
    n = p.n
    ds = l / n
    work = work_arrays(n)
    x, y, sn, cs, fx, fy, normal, wall, ycon, tfric, slip = work
    _generalized_forces(q, l, p, xref, tprev, work, np.empty(n + 1))
    Mz = np.zeros((n + 1, 3))
    Jz = np.zeros((2 if p.rigid_y else 1, n + 1))
    if not heights_ok(n, cs):
        return False, Mz, Jz, Jz, Mz, Jz
    parts = structured_stiffness(q, l, p, normal != 0.0, work, xref)
    for i in range(n):
        parts[0][i, WA] -= ds * (mu_x * cs[i] + mu_y * sn[i])
    Hz, Uz, Vz = height_band(parts, n, ds, cs, p.rigid_rot)
    dh = np.empty(n)
    near = np.empty(n + 1)
    b0 = np.empty(n + 1)
    b1 = np.empty(n + 1)
    b2 = np.empty(n + 1)
    linearization(q, cs, ycon, n, ds, p.h, dh, near)
    assemble_banded(n, ds, dh, q, p.rigid_rot, p.beta, p.rigid_y, p.alpha, near, p.k_wall, b0, b1, b2)
    for i in range(n + 1):
        Mz[i, 0] = b0[i]
        Mz[i, 1] = b1[i - 1] if i >= 1 else 0.0
        Mz[i, 2] = b2[i - 2] if i >= 2 else 0.0
    if p.rigid_rot:
        Mz[n, 0] = 0.0   # theta_B is no unknown: its eigenvalue is infinite, never the lowest
    jac = np.zeros((2, n + 1))
    k = constraint_rows(n, ds, sn, cs, p.rigid_y, jac)
    for c in range(k):
        to_heights(n, ds, cs, jac[c], Jz[c])
        Jz[c, n] = 0.0
    return True, Hz, Uz, Vz, Mz, Jz


@kernel
def _shifted(Hz, Mz, sigma):
    """The band of H - sigma M, factored; returns (factor, negative pivots or -1)."""
    A = Hz.copy()
    for i in range(A.shape[0]):
        for d in range(3):
            A[i, d] -= sigma * Mz[i, d]
    return A, banded.factor(A, WZ)


@kernel
def _border(Uz, Vz, Jz):
    """The border rows (P, R, T) of kernels.banded for friction's rows and the constraints."""
    r = Uz.shape[0]
    k = Jz.shape[0]
    m = Jz.shape[1]
    P = np.empty((r + k, m))
    R = np.empty((r + k, m))
    T = np.zeros((r + k, r + k))
    for c in range(r):
        P[c] = Uz[c]
        R[c] = Vz[c]
        T[c, c] = -1.0
    for c in range(k):
        P[r + c] = Jz[c]
        R[r + c] = Jz[c]
    return P, R, T


@kernel
def _count(Hz, Mz, Jz, sigma):
    """Number of eigenvalues below sigma (symmetric pencil), -1 if sigma is one (a zero pivot)."""
    A, neg = _shifted(Hz, Mz, sigma)
    if neg < 0:
        return -1
    k = Jz.shape[0]
    m = Jz.shape[1]
    S = np.empty((k, k))
    if banded.bordered_solve(A, WZ, Jz, Jz, np.zeros((k, k)), np.zeros(m), np.empty(m), S) is None:
        return -1
    ns = banded.symmetric_negatives(S)
    return -1 if ns < 0 else neg + ns - k


@kernel
def _mass_norm(Mz, x, tmp):
    """x^T M x."""
    banded.band_product(Mz, 2, x, tmp)
    return np.dot(x, tmp)


@kernel
def _iterate(A, P, R, T, Mz, x, solves):
    """``solves`` steps of inverse iteration x <- (H - sigma M)^-1 M x on the constraint space, each
    normalized in M; returns (ok, 1/(x_old^T M x_new) after the last step: about lambda - sigma)."""
    m = x.shape[0]
    b = np.empty(m)
    new = np.empty(m)
    S = np.empty((P.shape[0], P.shape[0]))
    ratio = 0.0
    for _ in range(solves):
        banded.band_product(Mz, 2, x, b)
        if banded.bordered_solve(A, WZ, P, R, T, b, new, S) is None:
            return False, ratio
        dot = np.dot(b, new)
        norm = np.sqrt(abs(_mass_norm(Mz, new, b)))
        if not (norm > 0.0 and np.isfinite(norm)):
            return False, ratio
        ratio = dot / (norm * norm)
        for i in range(m):
            x[i] = new[i] / norm
    return True, ratio


@kernel
def _rayleigh(Hz, Mz, x):
    """x^T H x / x^T M x (symmetric H)."""
    tmp = np.empty(x.shape[0])
    banded.band_product(Hz, WZ, x, tmp)
    return np.dot(x, tmp) / _mass_norm(Mz, x, tmp)


@kernel
def _symmetric_lowest(Hz, Uz, Vz, Mz, Jz, x):
    """(status, lambda_min) by certified-shift inverse iteration (module docstring); x the start
    vector, left as the mode."""
    sigma = 0.0
    step = 0.1
    while _count(Hz, Mz, Jz, sigma) != 0:    # an unstable state (or sigma an eigenvalue): go below
        sigma -= step
        step *= 2.0
        if step > 1e6:
            return NEEDS_DENSE, 0.0
    P, R, T = _border(Uz, Vz, Jz)
    A, _ = _shifted(Hz, Mz, sigma)
    for _ in range(MAX_ROUNDS):
        ok, _ = _iterate(A, P, R, T, Mz, x, SOLVES)
        if not ok:
            return NEEDS_DENSE, 0.0
        rho = _rayleigh(Hz, Mz, x)
        below = rho - EIG_TOL * max(1.0, abs(rho))
        if _count(Hz, Mz, Jz, below) == 0:
            return FAST, rho
        trial = sigma + 0.5 * (below - sigma)   # a shift nearer lambda_min, where still certified
        if _count(Hz, Mz, Jz, trial) == 0:
            sigma = trial
            A, _ = _shifted(Hz, Mz, sigma)
    return NEEDS_DENSE, 0.0


@kernel
def _friction_lowest(Hz, Uz, Vz, Mz, Jz, x):
    """(status, lambda) of the real eigenvalue nearest 0 by inverse iteration (module docstring)."""
    P, R, T = _border(Uz, Vz, Jz)
    A, neg = _shifted(Hz, Mz, 0.0)
    if neg < 0:
        return NEEDS_DENSE, 0.0
    lam = np.inf
    for _ in range(MAX_ROUNDS):
        ok, ratio = _iterate(A, P, R, T, Mz, x, SOLVES)
        if not ok:
            return NEEDS_DENSE, 0.0
        if abs(ratio - lam) <= EIG_TOL * max(1.0, abs(ratio)):
            lam = ratio
            break
        lam = ratio
    else:
        return NEEDS_DENSE, 0.0
    below = lam - 1e3 * EIG_TOL * max(1.0, abs(lam))
    B, neg = _shifted(Hz, Mz, below)
    S = np.empty((P.shape[0], P.shape[0]))
    m = x.shape[0]
    if neg < 0 or banded.bordered_solve(B, WZ, P, R, T, np.zeros(m), np.empty(m), S) is None:
        return NEEDS_DENSE, 0.0
    # sign det(Z^T (H - below M) Z) = (-1)^(r + k) sign det(B) sign det(S): + for no real eigenvalue below
    sign = (-1.0) ** (P.shape[0] + neg) * np.sign(np.linalg.det(S))
    return (FAST if sign > 0.0 else NEEDS_DENSE), lam


@kernel
def lowest_eigenvalue(q, l, p, xref, tprev, mu_x, mu_y):
    """(status, lambda_min, mode): the pencil's lowest eigenvalue (real part, with friction: module
    docstring) and its mode in angles (n+1, largest entry +1); status NEEDS_DENSE where the fast path
    cannot certify its answer. ``xref`` None: frictionless (forces.friction_history)."""
    n = p.n
    ds = l / n
    mode = np.zeros(n + 1)
    ok, Hz, Uz, Vz, Mz, Jz = _pencil(q, l, p, xref, tprev, mu_x, mu_y)
    if not ok:
        return NEEDS_DENSE, 0.0, mode
    x = np.ones(n + 1)      # a start vector with a share of every smooth mode
    x[n] = 0.0
    if Uz.shape[0] == 0:
        status, lam = _symmetric_lowest(Hz, Uz, Vz, Mz, Jz, x)
    else:
        status, lam = _friction_lowest(Hz, Uz, Vz, Mz, Jz, x)
    cs = np.cos(q[:n])
    to_angles(n, ds, cs, x, mode)
    if p.rigid_rot:
        mode[n] = 0.0
    big = 0
    for i in range(n + 1):
        if abs(mode[i]) > abs(mode[big]):
            big = i
    if mode[big] != 0.0:
        mode /= mode[big]
    return status, lam, mode
