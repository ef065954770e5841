"""Random physical scenes (rodsim.sampling, the ranges of issue 14 item 9) complete with every method:
a failing solve falls back to another method and a failing load step is sub-stepped, so the method a
user picks does not decide whether a scene can be computed.

Seeded (numpy default_rng), so the scenes are the same on every run. The default suite runs the first
SCENES_QUICK scenes with their load steps capped at STEPS_QUICK (bounded time); the slow marker runs
the first SCENES_SLOW scenes as drawn, which fits CI's time budget (scene 8, the costliest of them,
is the worst case of the first forty for three of the four methods). benchmarks/random_scenes.py
runs forty, every method, and reports the iterations per step (docs/validation.md).
"""
import numpy as np
import pytest

import rodsim
from rodsim.sampling import METHODS, draw_scenes

from tests.helpers import SCENARIOS

SEED = 0
SCENES_QUICK, STEPS_QUICK = 2, 30
SCENES_SLOW = 16


def _complete(changes, method):
    scene = rodsim.load_scenario(SCENARIOS / "default.toml").with_(**{**changes, "solver.method": method})
    r = rodsim.simulate(scene)      # a RelaxationError fails the test
    h = r.history
    assert np.all(h["converged"])
    assert r.solver_stats["max_penetration"] <= 0.02 * scene.channel.h
    return r


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("k", range(SCENES_QUICK))
def test_random_scene_completes_with_every_method(k, method):
    changes = draw_scenes(SCENES_QUICK, SEED)[k]
    _complete({**changes, "loading.steps": min(changes["loading.steps"], STEPS_QUICK)}, method)


@pytest.mark.slow
@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("k", range(SCENES_SLOW))
def test_random_scene_as_drawn_completes_with_every_method(k, method):
    _complete(draw_scenes(SCENES_SLOW, SEED)[k], method)
