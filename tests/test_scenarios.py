"""Each pattern scenario in scenarios/ really shows the pattern it is named for.

One parametrized test over the scenario files: the run must converge at every step and its label
sequence (history ``pattern``) must contain the named pattern, plus a check of the physics the
scenario's comment claims. The scenarios are already small (100 segments, <= 60 steps each way, about a
second each), and their patterns sit on branches that a coarser load step could change, so they are run
as written.
"""
from pathlib import Path

import numpy as np
import pytest

import rodsim

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
NOT_PATTERN_SCENARIOS = {"default"}


def _rolling_point(r):
    assert "rolling_point" in r.history["pattern"]


def _rolling_sliding_point(r):
    labels = list(r.history["pattern"])
    assert "rolling_sliding_point" in labels
    contact = [lab for lab in labels if lab != "none"]
    assert all(lab == "rolling_sliding_point" for lab in contact)


def _protrusion(r):
    H, FBmax = r.history, r.scene.clamp.FBmax
    slipping = H["B_state"] == "slipping"
    loading = np.arange(len(slipping)) < r.scene.loading.steps
    pushed = slipping & loading
    assert pushed.sum() >= 5, "B must slip while loading"
    # while B slips out, F_A = F_B = F_Bmax (frictionless walls) and the shape is frozen: dlB moves with dlA
    assert np.all(np.abs(H["FA"][pushed] - FBmax) <= 0.01 * FBmax)
    k = np.flatnonzero(pushed)
    k = k[np.isin(k - 1, k)]
    assert np.allclose(np.diff(H["dlB"])[k - 1], np.diff(H["dlA"])[k - 1], rtol=1e-3, atol=1e-9)
    assert H["dlB"].max() > 0.0
    # pulled back in while unloading: tension at the capacity
    pulled = slipping & ~loading
    assert pulled.any() and np.all(np.abs(H["FA"][pulled] + FBmax) <= 0.01 * FBmax)


def _closed_loop_area(H):
    """Area of the F_A - Delta_lA cycle: the rows run from the first step to the return to Delta_lA = 0,
    and the path is closed back to the first row."""
    FA, dlA = H["FA"], H["dlA"]
    return float(np.trapezoid(np.r_[FA, FA[0]], np.r_[dlA, dlA[0]]))


def _hysteresis(r):
    H = r.history
    assert r.scene.loading.unload and r.scene.walls.mu > 0
    assert "rolling_sliding_point" in H["pattern"]
    area = _closed_loop_area(H)
    assert area > 0.0
    # the loop is the friction work (up to the step discretization), not a snap between branches
    assert area == pytest.approx(H["wall_work"][-1], rel=0.25)


def _elastic_clamp(r):
    H, S, h = r.history, r.shapes, r.scene.channel.h
    assert np.isfinite(r.scene.clamp.alpha) and np.isfinite(r.scene.clamp.beta)
    assert "rolling_point" in H["pattern"]
    assert np.abs(S["y"][:, -1]).max() > 0.1 * h       # B moves sideways
    assert np.abs(S["theta_B"]).max() > 0.05           # and rotates
    first = int(np.flatnonzero(H["pattern"] != "none")[0])
    y = S["y"][first]
    assert np.abs(y - y[::-1]).max() > 0.1 * h          # no mirror symmetry at first contact
    x0 = float(H["regions"][first].split(":")[1])
    assert abs(x0 - 0.5) > 2.0 / r.scene.rod.segments   # first contact off mid-span


def _secondary_buckling(r):
    H = r.history
    both = [k for k, lab in enumerate(H["pattern"])
            if lab == "multiple" and "upper:" in H["regions"][k] and "lower:" in H["regions"][k]]
    assert both, "the rod must touch both walls"
    k = both[0]
    assert H["FA"][both].max() > 1.5 * H["FA"][k]      # F_A rises steeply once both walls hold the rod


def _coronary_guidewire(r):
    """The wire buckles, slides on the vessel wall and protrudes out of the lesion at F_Bmax = 2 N."""
    H, u = r.history, r.scene.units
    assert u.physical and "rolling_sliding_point" in H["pattern"]
    slipping = (H["B_state"] == "slipping") & (np.arange(len(H["step"])) < r.scene.loading.steps)
    assert slipping.sum() >= 5
    assert np.allclose(H["FB"][slipping] * u.force, 2.0, rtol=1e-3)


CHECKS = {"rolling_point": _rolling_point, "rolling_sliding_point": _rolling_sliding_point,
          "protrusion": _protrusion, "hysteresis": _hysteresis, "elastic_clamp": _elastic_clamp,
          "secondary_buckling": _secondary_buckling, "coronary_guidewire": _coronary_guidewire}

FILES = sorted(p for p in SCENARIOS.glob("*.toml") if p.stem not in NOT_PATTERN_SCENARIOS)


@pytest.mark.parametrize("path", FILES, ids=[p.stem for p in FILES])
def test_scenario_shows_its_pattern(path):
    assert path.stem in CHECKS, f"no pattern check for scenario {path.name}"
    assert path.read_text().lstrip().startswith("#"), "a scenario starts with a comment saying what it shows"
    scene = rodsim.load_scenario(path)
    result = rodsim.simulate(scene, progress=False)
    assert np.all(result.history["converged"]), "every step converges"
    CHECKS[path.stem](result)
