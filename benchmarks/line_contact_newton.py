"""Newton on the symmetric line contact, started from the elastica's own shape: the evidence of
docs/branches.md that the discrete line contact does not converge.

    python benchmarks/line_contact_newton.py [--segments 100 200] [--feed 3.5]

For each segment count: the elastica's line contact at Delta_lA = feed h^2 (h = 0.05, rigid clamp,
frictionless) sampled at the segment midpoints as the starting shape, then rodsim's Newton kernel
(mirror symmetry, tol 1e-8, its own iteration cap) at that length. Prints Newton's status, iterations
and residual (EI/L^2), P_A against the elastica's, the contact points and forces against the
elastica's flat ends, and the stability indicator of the state reached. Nothing is written.
"""
from __future__ import annotations

import argparse

import numpy as np

import rodsim
from rodsim.kernels.history import equilibrium_state
from rodsim.kernels.newton import newton
from rodsim.solver import kernel_params
from rodsim.stability import stability_margin
from rodsim.theory.elastica import _Path
from rodsim.theory.shooting import ClosedFormSpan

H = 0.05
STATUS = {0: "converged", 1: "iteration limit", 2: "diverged", 3: "constraint failed", 4: "no descent"}


def elastica_angles(n, feed_h2):
    """The elastica's line contact at feed_h2 h^2: its state and its angles at n segment midpoints."""
    e = feed_h2 * H * H
    state = _Path(H, 1.0, 1.0).state(e)
    P, Q, s1 = state.z[:3]
    span = ClosedFormSpan([0, 0, 0, 0.0, 0], P, Q)
    l = 1.0 + e
    s = (np.arange(n) + 0.5) * l / n
    q = np.zeros(n + 1)
    lobe, mirror = s < s1, s > l - s1
    q[:n][lobe] = span.sol(s[lobe])[2]
    q[:n][mirror] = -span.sol(l - s[mirror])[2]
    return state, q, l


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--segments", type=int, nargs="+", default=[100, 200])
    parser.add_argument("--feed", type=float, default=3.5, help="Delta_lA in units of h^2")
    args = parser.parse_args(argv)
    for n in args.segments:
        state, q, l = elastica_angles(n, args.feed)
        scene = rodsim.Scene(channel=rodsim.Channel(H), rod=rodsim.Rod(n),
                             solver=rodsim.Solver(method="newton", symmetry="mirror", tol=1e-8))
        rod, rp = kernel_params(scene)
        xref, tprev = np.linspace(0.0, l, n + 1), np.zeros(n + 1)
        status, iters, res, mux, muy, _ = newton(q, l, rod, rp, xref, tprev)
        x, y, normal, wall, xcon, ycon, *_ = equilibrium_state(q, l, rod, xref, tprev)
        on = np.flatnonzero(normal > 0)
        print(f"N = {n}: {STATUS.get(status, status)} after {iters} iterations, residual {res:.2e}; "
              f"P_A {mux:.4f} against the elastica's {state.PA:.4f} ({mux / state.PA - 1:+.2%})")
        print(f"  contacts at x = {np.round(xcon[on], 4)} with N = {np.round(normal[on], 2)}; elastica: flat "
              f"ends {np.round(state.cx, 4)}, N = {state.cN[0]:.2f}")
        print(f"  stability indicator {stability_margin(q, l, rod, xref, tprev, mux, muy):+.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
