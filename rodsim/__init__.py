"""rodsim: a planar discrete elastic rod fed through a channel with clearance into a friction clamp.

Quick use::

    import rodsim
    scene = rodsim.load_scenario("scenarios/default.toml")
    result = rodsim.simulate(scene)
    result.write("runs/default")

Layout: ``rodsim.kernels`` (Numba kernels on arrays), ``rodsim.scene`` / ``rodsim.scenario`` (the
scene), ``rodsim.solver`` (the load path), ``rodsim.contact`` (pattern labels), ``rodsim.result``
(outputs), ``rodsim.outdir`` (which directories a command may write), ``rodsim.render`` (plots, animations), ``rodsim.theory`` (elastica and linear theory).
"""
from importlib.metadata import PackageNotFoundError, version

from .errors import RelaxationError, ScenarioError
from .result import Result
from .scenario import load_scenario
from .scene import Channel, Clamp, Contact, Loading, Rod, Scene, Solver, Walls
from .solver import simulate

__all__ = ["Channel", "Clamp", "Contact", "Loading", "RelaxationError", "Result", "Rod", "Scene",
           "ScenarioError", "Solver", "Walls", "load_scenario", "simulate"]
try:
    __version__ = version("rodsim")        # pyproject.toml's version: the one source of truth
except PackageNotFoundError:               # imported from a source tree that was never installed
    __version__ = "unknown"
