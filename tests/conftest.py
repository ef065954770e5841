"""Fixtures shared by the tests (helpers that are not fixtures live in tests/helpers.py)."""
import pytest

import rodsim

from tests.helpers import scene


@pytest.fixture(scope="session")
def default_result():
    return rodsim.simulate(scene())
