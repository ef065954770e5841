"""Node positions and the end constraints of the rod, from the segment angles."""
import numpy as np

from .jit import kernel


@kernel
def node_positions(q, n, ds, x, y, sn, cs):
    """Fill node coordinates ``x, y`` (n+1, L) and ``sn, cs`` = sin, cos of the n segment angles.

    Node 0 is the feed hole A at (0, 0); node j = sum_{i<j} ds (cos q_i, sin q_i).
    """
    x[0] = 0.0
    y[0] = 0.0
    for i in range(n):
        sn[i] = np.sin(q[i])
        cs[i] = np.cos(q[i])
        x[i + 1] = x[i] + ds * cs[i]
        y[i + 1] = y[i] + ds * sn[i]


@kernel
def end_point(q, n, ds):
    """Position (x_B, y_B) of node n, the clamp end."""
    xb = 0.0
    yb = 0.0
    for i in range(n):
        xb += ds * np.cos(q[i])
        yb += ds * np.sin(q[i])
    return xb, yb


@kernel
def constraint_rows(n, ds, sn, cs, rigid_y, jac):
    """Jacobian of the end constraints with respect to q: row 0 is d x_B/dq, row 1 is d y_B/dq.

    Returns the number of active constraints: 1 (x_B = L) or 2 (also y_B = 0 for a rigid clamp).
    The clamp rotation q[n] enters neither.
    """
    for i in range(n):
        jac[0, i] = -ds * sn[i]
        jac[1, i] = ds * cs[i]
    jac[0, n] = 0.0
    jac[1, n] = 0.0
    return 2 if rigid_y else 1
