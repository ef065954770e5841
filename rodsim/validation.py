"""A run's results against the elastica (rodsim.theory): the bridge between the simulator's outputs
and the theory, which shares no code with it."""
from __future__ import annotations

import numpy as np

from .result import Result
from .theory import followed_path_FA

OFF_CENTRE = 0.1   # history "asymmetry" (in h) above which a step is on the off-centre branch


def followed_path_error(result: Result) -> float:
    """max |F_A / F_A,elastica - 1| over the run's load steps, along the branches it took: the
    symmetric path (free buckling, point contact) where the run is mirror-symmetric, the off-centre
    branch (rodsim.theory.branches) on the side of its contact where it is not. Rigid clamp,
    frictionless walls; the straight rod (F_A 0/0) is left out."""
    h = result.history
    off = h["asymmetry"] > OFF_CENTRE
    x0 = [float(r.split(":")[1]) for r, o in zip(h["regions"], off) if o and r]
    side = 1 if x0 and np.mean(x0) > 0.5 else -1
    ref = followed_path_FA(result.scene.channel.h, h["dlA"], off, side)
    with np.errstate(invalid="ignore"):    # the straight rod at dlA = 0: 0 / 0
        return float(np.nanmax(np.abs(h["FA"] / ref - 1.0)))
