"""Shared helpers for the tests: repository paths and small scenes built from the default scenario.

Imported as ``from tests.helpers import ...`` (the repository root is on pytest's ``pythonpath``, see
pyproject.toml); tests/conftest.py holds only fixtures.
"""
from pathlib import Path

import pytest

import rodsim

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
FOUR_PI2 = 4.0 * 3.141592653589793 ** 2   # clamped-clamped Euler buckling load [EI/L^2]


def scene(**changes):
    """The default scenario with dotted-key changes, e.g. scene(**{"channel.h": 0.01}); the stability
    indicator (on in the default scenario, and costly) is off unless asked for."""
    base = rodsim.load_scenario(SCENARIOS / "default.toml")
    return base.with_(**{"solver.stability": False, **changes})


def with_slow(values, *slow):
    """The values of a one-name pytest parametrization, those in ``slow`` marked ``slow`` (run under
    ``-m slow`` only, while the other values keep the same check in the default run)."""
    return [pytest.param(v, marks=pytest.mark.slow) if v in slow else v for v in values]
