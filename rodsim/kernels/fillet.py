"""Geometry of the rod's smooth curve, where the walls act (see forces.walls).

The discrete rod (straight segments, angles q_i) stands for the C1 curve made of the circular arcs
("fillets") tangent to consecutive segments at their midpoints: around node j the arc turns from the
angle a = q_{j-1} to b = q_j with curvature (b - a)/ds, so its bending energy is the hinge's. Where the
tangent changes sign across node j the arc has an extremum, a top (a >= 0 >= b) or a bottom
(a <= 0 <= b), offset from the node by (X, g); a contact there moves continuously along the rod as the
angles change. Lengths in L, angles in rad.
"""
import numpy as np

from .jit import kernel


@kernel
def fillet_offset(a, b, ds):
    """Height g of the extremum of the fillet at a node (angles ``a`` before, ``b`` after it) above
    the node, ``g = ds sin(a/2) sin(b/2) / sin((a - b)/2)``, and its derivatives: ``(g, dg/da, dg/db)``.
    g is homogeneous of degree one in the angles (its curvature grows as 1/|a - b|)."""
    c = 0.5 * (a - b)
    sc = np.sin(c)
    if sc == 0.0:
        return 0.0, 0.0, 0.0
    sa = np.sin(0.5 * a)
    sb = np.sin(0.5 * b)
    s2 = sc * sc
    return ds * sa * sb / sc, -0.5 * ds * sb * sb / s2, 0.5 * ds * sa * sa / s2


@kernel
def fillet_curvature(a, b, ds):
    """Second derivatives ``(g_aa, g_ab, g_bb)`` of the fillet offset g(a, b) of :func:`fillet_offset`."""
    c = 0.5 * (a - b)
    sc = np.sin(c)
    if sc == 0.0:
        return 0.0, 0.0, 0.0
    cc = np.cos(c)
    sa = np.sin(0.5 * a)
    sb = np.sin(0.5 * b)
    s3 = sc * sc * sc
    gaa = 0.5 * ds * sb * sb * cc / s3
    gbb = 0.5 * ds * sa * sa * cc / s3
    gab = -0.5 * ds * sb * (np.cos(0.5 * b) * sc + sb * cc) / s3
    return gaa, gab, gbb


@kernel
def fillet_x(a, b, ds):
    """x of the fillet extremum at a node relative to the node (L), ``X = ds/2 sin((a + b)/2) /
    sin((a - b)/2)``, and its derivatives: returns ``(X, dX/da, dX/db)``; see :func:`fillet_offset`."""
    sc = np.sin(0.5 * (a - b))
    if sc == 0.0:
        return 0.0, 0.0, 0.0
    s2 = sc * sc
    return 0.5 * ds * np.sin(0.5 * (a + b)) / sc, -0.25 * ds * np.sin(b) / s2, 0.25 * ds * np.sin(a) / s2


@kernel
def fillet_x_curvature(a, b, ds):
    """Second derivatives ``(X_aa, X_ab, X_bb)`` of the fillet extremum's x offset of :func:`fillet_x`."""
    c = 0.5 * (a - b)
    sc = np.sin(c)
    if sc == 0.0:
        return 0.0, 0.0, 0.0
    cc = np.cos(c)
    s2 = sc * sc
    s3 = s2 * sc
    return (0.25 * ds * np.sin(b) * cc / s3, -0.25 * ds * (np.cos(b) / s2 + np.sin(b) * cc / s3),
            0.25 * ds * np.sin(a) * cc / s3)


@kernel
def extremum_weight(q, j, n):
    """Weight of node j as an extremum of the fillet curve: 1 where the segment angles q_{j-1}, q_j
    change sign, 1/2 where exactly one of them is zero, 0 elsewhere; the clamp node n counts 1."""
    if j == n:
        return 1.0
    a = q[j - 1]
    b = q[j]
    if a * b > 0.0 or (a == 0.0 and b == 0.0):
        return 0.0
    return 0.5 if (a == 0.0 or b == 0.0) else 1.0


@kernel
def contact_material(q, j, n, ds):
    """Where the material at the contact of node j lies between nodes: ``(m, lam, dlam_a, dlam_b)``.

    The contact point (the fillet extremum) is ``lam = |X| / ds`` (<= 1/2) of the way from node j to
    its neighbour m on the side of X; dlam_a, dlam_b the derivatives with respect to q_{j-1}, q_j.
    At the clamp node n, m = n and lam = 0."""
    if j == n:
        return n, 0.0, 0.0, 0.0
    X, Xa, Xb = fillet_x(q[j - 1], q[j], ds)
    sign = 1.0 if X >= 0.0 else -1.0
    m = j + 1 if X >= 0.0 else j - 1
    return m, sign * X / ds, sign * Xa / ds, sign * Xb / ds


@kernel
def contact_x(q, x, n, ds, xcon):
    """Fill xcon (n+1, L) with the x of each node's contact point: the fillet extremum where there
    is one (see :func:`walls`), the node itself elsewhere."""
    for j in range(n + 1):
        xcon[j] = x[j]
        if 0 < j < n and extremum_weight(q, j, n) > 0.0:
            xcon[j] += fillet_x(q[j - 1], q[j], ds)[0]
