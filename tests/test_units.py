"""Physical units: a scenario in SI runs the same nondimensional problem, and reports both."""
import numpy as np
import pytest

import rodsim

from tests.helpers import SCENARIOS


@pytest.mark.slow
def test_guidewire_scenario_is_its_nondimensional_twin():
    phys = rodsim.load_scenario(SCENARIOS / "coronary_guidewire.toml",
                                ["loading.steps=15", "solver.stability=false"])
    EI, L = 4.73e-5, 0.04
    assert phys.units.EI == EI and phys.units.L == L
    assert phys.channel.h == pytest.approx(0.000822 / L)
    assert phys.clamp.alpha == pytest.approx(500.0 * L ** 3 / EI)
    assert phys.clamp.beta == pytest.approx(0.024 * L / EI)
    assert phys.clamp.preload == pytest.approx(5.0 * L ** 2 / EI)
    assert phys.loading.feed == pytest.approx(0.00025 / L)
    twin = phys.with_(**{"units.EI": 1.0, "units.L": 1.0})
    a, b = rodsim.simulate(phys), rodsim.simulate(twin)
    assert np.array_equal(a.history["FA"], b.history["FA"])
    cols = a.columns()
    assert np.allclose(cols["FA [N]"], a.history["FA"] * EI / L ** 2)
    assert np.allclose(cols["dlB [m]"], a.history["dlB"] * L)
    assert "FA [N]" not in b.columns()
    # the wire protrudes out of the lesion once F_A reaches F_Bmax = 2 mu_B F1 = 2 N
    assert np.max(cols["FA [N]"]) == pytest.approx(2.0, rel=0.01)


def test_units_must_be_positive(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("[units]\nEI = -1.0\nL = 0.04\n")
    with pytest.raises(rodsim.ScenarioError, match="units.EI"):
        rodsim.load_scenario(path)
