"""Continuation of the discrete rod's equilibria, stable or not (frictionless walls, B not slipping).

``model`` the adapter onto the simulator's kernels; ``corrector`` pseudo-arclength predictor and
corrector; ``stability`` the Morse index; ``events`` folds, bifurcations, contact changes; ``trace``
one branch; ``switch`` branch switching at a bifurcation; ``branches`` every branch from the
straight rod (:func:`trace_branches`) and its result record; ``writer`` the output directory;
``plot`` the bifurcation diagram.
"""
from .branches import Branches, BranchInfo, trace_branches
from .writer import write_branches

__all__ = ["BranchInfo", "Branches", "trace_branches", "write_branches"]
