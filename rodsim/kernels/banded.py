"""Symmetric banded LDL^T with its inertia, and the bordered solve built on it.

A symmetric matrix B of size m and half-bandwidth w is stored by its lower band, ``A[i, d] = B[i, i - d]``
(d = 0..w; entries with i - d < 0 unused). :func:`factor` overwrites it with the unit lower factor L
(``A[i, d] = L[i, i - d]``, d >= 1) and D (``A[i, 0]``), with no pivoting: it exists where every
leading principal minor is nonzero (an SPD or a generic indefinite matrix), and then Sylvester's law
of inertia gives the eigenvalue signs of B from those of D. O(m w^2) to factor, O(m w) to solve.

:func:`bordered_solve` solves ``[[B, P^T], [R, T]] [x; y] = [b; 0]`` for a border of a few rows
(P, R: k x m, T: k x k) by the Schur complement ``S = T - R B^-1 P^T``: the end constraints of the rod
(R = P = J, T = 0) and low-rank (non-symmetric) terms of the stiffness (``B + U^T V``: P = U,
R = V, T = -I, y = V x). For a symmetric border (R = P) the inertia of the whole matrix is that of
B plus that of S (Haynsworth).
"""
import numpy as np

from .jit import kernel


@kernel
def factor(A, w):
    """LDL^T of the banded matrix A (m x (w+1), lower band), in place; returns the number of negative
    pivots (the number of negative eigenvalues of B), or -1 if a pivot is zero or not finite."""
    m = A.shape[0]
    ld = np.empty(w + 1)   # ld[d] = L[i, i - d] D[i - d] of the current row
    negative = 0
    for i in range(m):
        for d in range(min(w, i), 0, -1):        # column j = i - d, left to right
            j = i - d
            t = A[i, d]
            for e in range(d + 1, min(w, i) + 1):   # columns k = i - e < j, within both bands
                if e - d <= w:
                    t -= ld[e] * A[j, e - d]
            ld[d] = t
            A[i, d] = t / A[j, 0]
        di = A[i, 0]
        for d in range(1, min(w, i) + 1):
            di -= ld[d] * A[i, d]
        if not (np.isfinite(di) and di != 0.0):
            return -1
        A[i, 0] = di
        if di < 0.0:
            negative += 1
    return negative


@kernel
def solve(A, w, b, x):
    """x = B^-1 b from the factor of :func:`factor` (x may be b)."""
    m = A.shape[0]
    for i in range(m):
        t = b[i]
        for d in range(1, min(w, i) + 1):
            t -= A[i, d] * x[i - d]
        x[i] = t
    for i in range(m):
        x[i] /= A[i, 0]
    for i in range(m - 1, -1, -1):
        t = x[i]
        for d in range(1, min(w, m - 1 - i) + 1):
            t -= A[i + d, d] * x[i + d]
        x[i] = t


@kernel
def bordered_solve(A, w, P, R, T, b, x, S):
    """Solve ``[[B, P^T], [R, T]] [x; y] = [b; 0]`` with B factored by :func:`factor` and the border as
    rows (P, R: k x m, T: k x k); fills x (m) and S (k x k, the Schur complement ``T - R B^-1 P^T``),
    returns y (k), or None if S is singular."""
    m = A.shape[0]
    k = P.shape[0]
    solve(A, w, b, x)
    if k == 0:
        return np.empty(0)
    BP = np.empty((k, m))
    for c in range(k):
        solve(A, w, P[c], BP[c])
    rhs = np.empty(k)
    for a in range(k):
        t = 0.0
        for i in range(m):
            t += R[a, i] * x[i]
        rhs[a] = -t
        for c in range(k):
            t = 0.0
            for i in range(m):
                t += R[a, i] * BP[c, i]
            S[a, c] = T[a, c] - t
    try:
        y = np.linalg.solve(S, rhs)
    except Exception:  # noqa: BLE001 - numba raises a generic LinAlgError for a singular matrix
        return None
    for c in range(k):
        for i in range(m):
            x[i] -= BP[c, i] * y[c]
    return y


@kernel
def symmetric_negatives(S):
    """Number of negative eigenvalues of the small symmetric matrix S (k x k), -1 if one is zero."""
    k = S.shape[0]
    if k == 0:
        return 0
    ev = np.linalg.eigvalsh(0.5 * (S + S.T))
    scale = max(1.0, np.max(np.abs(ev)))
    count = 0
    for e in ev:
        if abs(e) <= 1e-14 * scale:
            return -1
        if e < 0.0:
            count += 1
    return count


@kernel
def band_product(A, w, x, out):
    """out = B x for the (unfactored) symmetric banded matrix A."""
    m = A.shape[0]
    for i in range(m):
        out[i] = A[i, 0] * x[i]
    for i in range(m):
        for d in range(1, min(w, i) + 1):
            out[i] += A[i, d] * x[i - d]
            out[i - d] += A[i, d] * x[i]
