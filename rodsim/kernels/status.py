"""Status codes of the equilibrium solvers, their messages, and the record a solver kernel returns.

The relaxations (kernels.relax), Newton (kernels.newton) and the attempts around them
(rodsim.equilibrium) share this one table.
"""
from typing import NamedTuple

CONVERGED = 0          # residual below the tolerance
MAX_ITER = 1           # iteration limit reached
DIVERGED = 2           # non-finite state, or an angle beyond RelaxParams.blowup
CONSTRAINT_FAILED = 3  # the end constraints could not be restored
NO_DESCENT = 4         # Newton found no damped step that lowers the residual
FAR_SOLUTION = 5       # Newton converged further from its guess than a jump (rodsim.equilibrium)

MESSAGES = {
    CONVERGED: "converged",
    MAX_ITER: "did not converge",
    DIVERGED: "diverged",
    CONSTRAINT_FAILED: "lost the end constraints",
    NO_DESCENT: "found no step that lowers the residual (Newton)",
    FAR_SOLUTION: "converged to an equilibrium far from its guess",
}


class Outcome(NamedTuple):
    """What a solver kernel returns (relax.relax, newton.newton), in this order."""
    status: int          # one of the codes above
    iterations: int
    residual: float      # max-norm of the equilibrium residual per unit segment length, EI/L^2
    reaction_x: float    # horizontal force of the rod on the clamp (x_B = L multiplier), EI/L^2
    reaction_y: float    # vertical force of the rod on the clamp (y_B = 0 multiplier; 0 if B is elastic)
    evaluations: int     # force evaluations (Newton: a stiffness assembly counts one)
