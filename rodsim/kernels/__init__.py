"""Numba kernels: pure functions on arrays, no Python objects beyond parameter tuples.

Layout of the degrees of freedom (DOF) shared by every kernel, for a rod of ``n`` segments:

* ``q[0:n]``  segment angles theta_i (rad, counter-clockwise from +x); segment i joins node i to node i+1;
* ``q[n]``    clamp rotation theta_B (rad); held at 0 when the clamp is rotationally rigid.

Nodes 0..n: node 0 sits in the feed hole A = (0, 0), node n in the clamp B. The segment length is
``ds = l / n`` with ``l`` the rod length between A and B (nondimensional: EI = 1, L = 1).

The friction history ``xref, tprev`` (size n+1, see forces.walls) is ``None, None`` inside the
kernels for frictionless walls: Numba prunes an ``is None`` branch when it compiles, so a
frictionless run does not compile the friction code (about a fifth of the cold compile time). The
Python entry points (relax.relax, newton.newton, forces.generalized_forces) pass it through
forces.friction_history.
"""
