"""A run's results against the elastica (rodsim.theory): the bridge between the simulator's outputs
and the theory, which shares no code with it."""
from __future__ import annotations

import numpy as np

from .result import Result
from .theory import elastica_curve, followed_path_FA

OFF_CENTRE = 0.1   # history "asymmetry" (in h) above which a step is on the off-centre branch


def followed_path_error(result: Result) -> float:
    """max |F_A / F_A,elastica - 1| over the run's load steps, along the branches it took: the
    symmetric path (free buckling, point contact) where the run is mirror-symmetric, the off-centre
    branch (rodsim.theory.branches) on the side of its contact where it is not. Rigid clamp,
    frictionless walls; the straight rod (F_A 0/0) is left out, and so are symmetric point-contact
    steps past the elastica's point-to-line transition: there the elastica's symmetric path is the
    line contact, while the discrete rod can hold its point contact a little further (the mesh pins
    a short flat, docs/branches.md), a state with no elastica counterpart."""
    h = result.history
    hw = result.scene.channel.h
    off = h["asymmetry"] > OFF_CENTRE
    x0 = [float(r.split(":")[1]) for r, o in zip(h["regions"], off) if o and r]
    side = 1 if x0 and np.mean(x0) > 0.5 else -1
    ref = followed_path_FA(hw, h["dlA"], off, side)
    ends = [t["dlA"] for t in elastica_curve(hw, np.array([hw * hw])).transitions if t["event"] == "point_to_line"]
    if ends:
        point = np.array([str(p).endswith("_point") for p in h["pattern"]])
        ref[~off & point & (np.asarray(h["dlA"]) > ends[0])] = np.nan
    with np.errstate(invalid="ignore"):    # the straight rod at dlA = 0: 0 / 0
        return float(np.nanmax(np.abs(h["FA"] / ref - 1.0)))
