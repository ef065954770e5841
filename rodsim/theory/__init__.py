"""Independent theory for rodsim: the exact planar elastica and the small-deformation theory.

Nondimensional: EI = 1, L = 1 (distance from the feed hole A to the clamp B); forces in EI/L^2,
compression positive; walls y = +-h, the rod buckles toward +h first.

    elastica_curve(h, dlA, alpha=inf, beta=inf, mu1=0.0, FBmax=inf, unload=False) -> TheoryCurve
    linear_curve(h, dlA, alpha=inf, beta=inf) -> TheoryCurve
    buckling_load(alpha=inf, beta=inf) -> float      (linear, elastic clamp)
    elastica_peel_path(h, dlA, X), linear_peel_energy(h, dlA, X)   (the line contact's downhill path)

A state that fails its checks (residual, penetration, contact force, friction cone) raises
ElasticaStateError (FrictionStateError with wall friction); it is never returned.
"""
from .branches import asymmetric_curve, energy_comparison, followed_path_FA, half_span_curve
from .curve import NOT_COMPUTED, PATTERNS, TheoryCurve
from .elastica import ElasticaStateError, FrictionStateError, elastica_curve
from .linear import buckling_load, characteristic, linear_curve
from .peeling import elastica_peel_path, linear_peel_energy

__all__ = ["NOT_COMPUTED", "PATTERNS", "ElasticaStateError", "FrictionStateError", "TheoryCurve",
           "buckling_load", "characteristic", "elastica_curve", "linear_curve",
           # the rigid clamp beyond the symmetric path, and why line contact is unstable
           "asymmetric_curve", "energy_comparison", "followed_path_FA", "half_span_curve",
           "elastica_peel_path", "linear_peel_energy"]
