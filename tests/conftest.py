"""Shared helpers for the tests: small scenes built from the default scenario."""
from pathlib import Path

import pytest

import rodsim

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
FOUR_PI2 = 4.0 * 3.141592653589793 ** 2


def scene(**changes):
    """The default scenario with dotted-key changes, e.g. scene(**{"channel.h": 0.01}); the stability
    indicator (on in the default scenario, and costly) is off unless asked for."""
    base = rodsim.load_scenario(SCENARIOS / "default.toml")
    return base.with_(**{"solver.stability": False, **changes})


@pytest.fixture(scope="session")
def default_result():
    return rodsim.simulate(scene())
