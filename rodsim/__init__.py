"""rodsim: a planar discrete elastic rod fed through a channel with clearance into a friction clamp.

Quick use::

    import rodsim
    scene = rodsim.load_scenario("scenarios/default.toml")
    result = rodsim.simulate(scene)
    result.write("runs/default")

Layout: ``rodsim.kernels`` (Numba kernels on arrays), ``rodsim.scene`` / ``rodsim.scenario`` (the
scene), ``rodsim.solver`` (the load path), ``rodsim.contact`` (pattern labels), ``rodsim.result``
(outputs), ``rodsim.render`` (plots, animations), ``rodsim.theory`` (elastica and linear theory).
"""
from .errors import RelaxationError, ScenarioError
from .result import Result
from .scenario import load_scenario
from .scene import Channel, Clamp, Contact, Loading, Rod, Scene, Solver, Walls
from .solver import simulate

__all__ = ["Channel", "Clamp", "Contact", "Loading", "RelaxationError", "Result", "Rod", "Scene",
           "ScenarioError", "Solver", "Walls", "load_scenario", "simulate"]
__version__ = "0.1.0"
