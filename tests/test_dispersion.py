"""The bending energy's dispersion correction (``rod.dispersion_correction``, kernels.forces): the
hinge springs alone make every wave of wavenumber k softer by (k ds)^2/12, the O(ds^2) error of the
discrete elastica; the correction cancels it. Measured against the elastica (rodsim.theory), which
shares no code with the simulator."""
import numpy as np
import pytest

import rodsim
from rodsim.theory import elastica_curve
from rodsim.validation import followed_path_error

from tests.helpers import SCENARIOS

H = 0.05


def _free_error(n, on):
    """max |F_A / F_A,elastica - 1| of the free clamped-clamped elastica, fed to 2 h^2 (no contact)."""
    scene = rodsim.Scene(channel=rodsim.Channel(H), rod=rodsim.Rod(n, dispersion_correction=on),
                         loading=rodsim.Loading(feed=2.0 * H * H, steps=10, unload=False),
                         solver=rodsim.Solver(tol=1e-10, symmetry="mirror"), contact=rodsim.Contact.for_segments(n))
    h = rodsim.simulate(scene).history
    assert np.all(h["pattern"] == "none")
    return np.max(np.abs(h["FA"] / elastica_curve(H, h["dlA"]).FA - 1.0))


def test_the_correction_makes_free_buckling_fourth_order():
    plain = [_free_error(n, False) for n in (25, 50)]
    corrected = [_free_error(n, True) for n in (25, 50)]
    assert 3.5 < plain[0] / plain[1] < 4.5                 # second order without it: 2^2 = 4 per halved ds
    assert corrected[0] / corrected[1] > 12.0              # fourth order with it: 2^4 = 16 per halved ds
    assert corrected[1] < 1e-2 * plain[1]


def test_default_cycle_meets_the_accuracy_target_with_the_correction():
    """scenarios/default.toml (N = 100, 200 load steps): the largest F_A error against the elastica
    along the branches the run takes (just after first contact) is within the 0.3% accuracy target
    with the correction (the default) and above it without."""
    base = rodsim.load_scenario(SCENARIOS / "default.toml").with_(**{"solver.stability": False})
    plain = followed_path_error(rodsim.simulate(base.with_(**{"rod.dispersion_correction": False})))
    corrected = followed_path_error(rodsim.simulate(base.with_(**{"rod.dispersion_correction": True})))
    assert corrected < 0.003 < plain


def test_the_correction_is_a_boolean():
    with pytest.raises(rodsim.ScenarioError, match="rod.dispersion_correction"):
        rodsim.Rod(100, dispersion_correction=1)
