"""Why no quasi-static run holds a line contact: the peel path from the line contact downhill.

Rigid clamp, frictionless or not, B stuck, nondimensional (EI = 1, L = 1, energies in EI/L).
In a line contact each free span runs from a clamped end (A, or B) to the flat on the wall, where
y = h, theta = 0 and kappa = 0. In the small-deformation theory that span is always at its own
clamped-clamped buckling load (k x1 = 2 pi for a span of length x1), so its buckling mode
c (1 - cos k x), which vanishes with its slope at both ends of the span, costs no energy at second
order. Peeling the flat back (the span grows to length X > x1 at the same feed) and letting the
span take up the extra feed in that mode (c <= 0: away from the wall) gives a family of admissible
shapes at fixed Delta_lA, the *peel path*: no wall is crossed, no material slips (the flat's
material stays where it lies, the junction moves by rolling), so wall friction does no work along
it and cannot stop it. Its energy falls monotonically from the line contact (X = x1) to the
symmetric point contact of the half-span branch (X = 1/2, rodsim.theory.branches): the line
contact is not a minimum of the energy at fixed feed (it is neutral at second order and unstable at
fourth order in the mode's amplitude, c^2 ~ X - x1), and a quasi-static run cannot stay on it.
The argument holds for every line contact next to the feed hole, so with A clamped a single-region
line contact (patterns rolling_line and sliding_line) is never a stable state.

Linear theory, symmetric (both spans of length X, each taking Delta_lA / 2), closed form:
    U(X) = 4 pi^2 Delta_lA / X^2 - 4 pi^2 h^2 / X^3,   x1 = 3 h^2 / (2 Delta_lA) <= X <= 1/2,
    dU/dX = (4 pi^2 / X^4) (3 h^2 - 2 Delta_lA X) < 0 for X > x1,  d2U/dX2 (x1) = -12 pi^2 h^2 / x1^5.
Elastica (exact): each span is the clamped elastica from A to (X, h) with theta = 0 there and arc
length X + Delta_lA / 2 (the flat has none of the excess length), solved by shooting; at X = x1 it
is the line contact of rodsim.theory.elastica, at X = 1/2 the half-span branch's state.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .elastica import ElasticaStateError
from .patterns import sym_line
from .shooting import max_abs_y, newton, span

PI = np.pi


def linear_peel_energy(h: float, dlA: float, X) -> np.ndarray:
    """Stored energy U(X) (EI/L) of the linear peel path at feed dlA, for span lengths X in
    [x1, 1/2] with x1 = 3 h^2 / (2 dlA) (line contact at X = x1, half-span state at X = 1/2);
    dlA must lie in the linear theory's line-contact range [3 h^2, 4.5 h^2]."""
    if not 3 * h**2 <= dlA <= 4.5 * h**2:
        raise ValueError(f"dlA = {dlA:g} is outside the linear line-contact range [3 h^2, 4.5 h^2] at h = {h:g}")
    X = np.asarray(X, dtype=float)
    x1 = 1.5 * h**2 / dlA
    if np.any(X < x1 * (1 - 1e-12)) or np.any(X > 0.5 * (1 + 1e-12)):
        raise ValueError(f"span lengths X must lie in [x1, 1/2] = [{x1:.6g}, 0.5]")
    return 4 * PI**2 * dlA / X**2 - 4 * PI**2 * h**2 / X**3


def linear_peel_shape(h: float, dlA: float, X: float, x):
    """(y, y', y'') of the linear peel-path shape at the abscissae x in [0, 1] (the left span, the
    flat at y = h, and the mirror image of the left span); for checks of linear_peel_energy."""
    x = np.asarray(x, dtype=float)
    k = 2 * PI / X
    c = -np.sqrt(max(0.0, (4 / (k**2 * X)) * (dlA / 2 - 0.75 * h**2 / X)))   # mode amplitude, c <= 0
    xs = np.where(x <= 0.5, x, 1 - x)                                      # mirror about x = 1/2
    sign = np.where(x <= 0.5, 1.0, -1.0)                                   # d/dx flips in the mirror
    in_span = xs < X
    kx = k * np.minimum(xs, X)
    y = np.where(in_span, h / (2 * PI) * (kx - np.sin(kx)) + c * (1 - np.cos(kx)), h)
    y1 = np.where(in_span, h * k / (2 * PI) * (1 - np.cos(kx)) + c * k * np.sin(kx), 0.0) * sign
    y2 = np.where(in_span, h * k**2 / (2 * PI) * np.sin(kx) + c * k**2 * np.cos(kx), 0.0)
    return y, y1, y2


@dataclass
class PeelPath:
    """The elastica's peel path at one feed: span lengths X (L), stored energy U (EI/L), the curvature
    at the junction with the flat kappa_j (1/L, <= 0: the span lies below the wall next to it),
    max |y| (L) and the shooting residual of every state."""

    dlA: float
    X: np.ndarray
    U: np.ndarray
    kappa_j: np.ndarray
    max_abs_y: np.ndarray
    residual: np.ndarray


def _span_res(z, X, s_end, h):
    """Span clamped at A = (0, 0) ending at (X, h) with theta = 0 after arc length s_end;
    z = (kappa_A, P, Q)."""
    c = span([0, 0, 0, z[0], 0], z[1], z[2], s_end)
    return np.array([c[0] - X, c[1] - h, c[2]]), c


def elastica_peel_path(h: float, dlA: float, X) -> PeelPath:
    """The elastica's peel path at feed dlA along the span lengths X (any order within [x1, 1/2],
    x1 the line contact's flat start), marched from the line contact (patterns.sym_line) through
    the sorted X. Near x1 the mode grows like sqrt(X - x1), so each guess scales the last state's
    kappa_A accordingly (the first from the linear law kappa_A = k^2 c). Every state is checked
    (residual, no wall crossed, kappa_j <= 0); one that fails raises ElasticaStateError."""
    X = np.atleast_1d(np.asarray(X, dtype=float))
    k = 4 * PI * dlA / (3 * h**2)                                  # linear line contact: the guess
    line = sym_line(1 + dlA, h, np.array([k**2, -h * k**3 / (2 * PI), 2 * PI / k + dlA / 2]))
    x1 = line.cx[0]
    if np.any(X < x1 - 1e-9) or np.any(X > 0.5 + 1e-12):
        raise ValueError(f"span lengths X must lie in [x1, 1/2] = [{x1:.9g}, 0.5]")
    U, kap, ymax, res = (np.empty(X.size) for _ in range(4))
    z_prev, X_prev = np.array([0.0, line.PA, line.z[1]]), x1
    for i in np.argsort(X):
        Xi, z = X[i], z_prev.copy()
        if Xi - x1 > 1e-12:
            if X_prev - x1 > 1e-12:
                z[0] *= np.sqrt((Xi - x1) / (X_prev - x1))
            else:                         # linear law: c^2 k^2 X / 4 = 3 h^2 / (4 x1) - 3 h^2 / (4 X)
                kk = 2 * PI / Xi
                z[0] = -kk**2 * np.sqrt((3 * h**2 / (kk**2 * Xi)) * (1 / x1 - 1 / Xi))
        z, r, _ = newton(lambda zz: _span_res(zz, Xi, Xi + dlA / 2, h)[0], z)
        c = _span_res(z, Xi, Xi + dlA / 2, h)[1]
        U[i], kap[i], res[i] = 2 * c[4], c[3], r
        ymax[i] = max_abs_y([([0, 0, 0, z[0], 0], z[1], z[2], Xi + dlA / 2)])
        if r > 1e-8 or ymax[i] > h * (1 + 1e-9) or kap[i] > 1e-7:
            raise ElasticaStateError(f"peel path at X = {Xi:.9g}: residual {r:.3g}, max|y|/h {ymax[i] / h:.12g}, "
                                     f"kappa_j {kap[i]:.3g}")
        z_prev, X_prev = z, Xi
    return PeelPath(dlA, X, U, kap, ymax, res)
