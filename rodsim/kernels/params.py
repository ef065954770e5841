"""Scalar parameter records passed to the kernels (Numba reads named tuples natively)."""
from collections import namedtuple

RodParams = namedtuple(
    "RodParams",
    [
        "n",          # number of segments
        "h",          # half clearance of the channel (walls at y = +h and y = -h), L
        "k_wall",     # penalty stiffness of the walls per node, EI/L^3
        "k_stick",    # stiffness of the tangential stick spring per node, EI/L^3
        "mu",         # Coulomb coefficient of the walls (static = kinetic)
        "alpha",      # transverse clamp stiffness, EI/L^3 (ignored if rigid_y)
        "beta",       # rotational clamp stiffness, EI/L (ignored if rigid_rot)
        "rigid_y",    # clamp transversally rigid: y_B = 0 is a constraint
        "rigid_rot",  # clamp rotationally rigid: theta_B = 0
        "L",          # x of the clamp (1 in nondimensional units)
        "dispersion",  # weight of the bending energy's dispersion correction (forces.bending): 0 off
    ],
    defaults=(0.0,),
)

# Solution methods (three dynamic relaxations and Newton) and mass (preconditioner) choices, as
# integers for the kernels.
METHODS = {"fire": 0, "kinetic": 1, "viscous": 2, "newton": 3}
MASSES = {"banded": 0, "diagonal": 1}

RelaxParams = namedtuple(
    "RelaxParams",
    [
        "method",     # METHODS value
        "mass",       # MASSES value
        "dt",         # pseudo-time step (maximum step for FIRE)
        "tol",        # residual tolerance, EI/L^2 (generalized force per unit segment length)
        "max_iter",   # iteration limit per relaxation
        "damping",    # viscous damping coefficient (0 = adaptive, Underwood 1983)
        # FIRE (Bitzek et al., PRL 97, 170201, 2006), their recommended values by default
        "fire_nmin", "fire_finc", "fire_fdec", "fire_alpha0", "fire_falpha",
        "mirror",     # restrict to mirror-symmetric states about x = L/2 (theta_i = -theta_{n-1-i})
        "max_step",   # largest change of any angle in one iteration (rad); larger steps are scaled down
        "blowup",     # divergence guard: |theta| beyond this (rad) or non-finite state stops the relaxation
    ],
)
