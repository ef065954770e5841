"""solver.accuracy (rodsim.accuracy): a resolved scene meets the requested F_A error against the exact
elastica (rodsim.theory, independent of the simulator), and bad requests are named.

The load curves run frictionless with a rigid (or an elastic) clamp through free buckling, first contact
and point contact (to 2.5 h^2), with a load step just after the elastica's first contact, where the F_A
error of the discrete rod peaks (benchmarks/accuracy_model.py).
"""
import json
import math

import numpy as np
import pytest

import rodsim
from rodsim import accuracy
from rodsim.cli import main
from rodsim.theory import elastica_curve

from tests.helpers import SCENARIOS

FEED_H2 = 2.5


def _first_contact(h, alpha=math.inf, beta=math.inf):
    th = elastica_curve(h, [1e-3 * h * h], alpha=alpha, beta=beta)
    return next(t["dlA"] for t in th.transitions if t["event"] == "first_contact")


def _loading(h, spacing_h2=0.05, alpha=math.inf, beta=math.inf):
    """Equal load steps to about FEED_H2 h^2, one of them at 1.001 x the elastica's first contact."""
    d = 1.001 * _first_contact(h, alpha, beta)
    step = d / max(1, round(d / (spacing_h2 * h * h)))
    steps = math.ceil(FEED_H2 * h * h / step)
    return rodsim.Loading(feed=steps * step, steps=steps, unload=False)


def _requested(h, e, symmetry="mirror"):
    return rodsim.Scene(channel=rodsim.Channel(h), loading=_loading(h),
                        solver=rodsim.Solver(accuracy=e, symmetry=symmetry))


@pytest.mark.parametrize("h, e, symmetry", [(0.05, 1e-2, "mirror"), (0.05, 3e-3, "mirror"),
                                            (0.1, 1e-2, "mirror"), (0.1, 3e-3, "mirror"),
                                            (0.1, 1e-2, "none")])
def test_resolved_scene_meets_the_requested_accuracy(h, e, symmetry):
    requested = _requested(h, e, symmetry)
    scene = accuracy.resolve(requested)
    r = rodsim.simulate(scene)
    th = elastica_curve(h, r.history["dlA"])
    err = np.abs(r.history["FA"] / th.FA - 1.0)
    print(f"h={h}, accuracy {e:g} ({symmetry}): N = {scene.rod.segments}, tol {scene.solver.tol:g}, "
          f"max F_A error {err.max():.2e} at {r.history['dlA'][np.argmax(err)] / h**2:.3f} h^2, "
          f"model {accuracy.predicted_error(scene):.2e}")
    assert "rolling_point" in set(r.history["pattern"])         # the curve went through point contact
    assert err.max() <= e
    assert err.max() > e / 4      # the cheapest choice: the model does not over-resolve the scene
    assert r.summary()["scenario"]["rod"]["segments"] == scene.rod.segments == r.summary()["scene"]["segments"]
    assert r.summary()["scenario"]["solver"]["accuracy"] == e


@pytest.mark.parametrize("alpha, beta, model_clamp", [(1000.0, 10.0, False), (math.inf, 5.0, True)])
def test_elastic_clamp_meets_the_requested_accuracy(alpha, beta, model_clamp):
    """scenarios/elastic_clamp.toml's clamp (alpha = 1000, beta = 10), and (inf, 5), the worst fitted clamp
    that sets the elastic model: for it the model must not over-resolve either. The off-centre contact
    moves continuously along the rod, so F_A is smooth; as for the rigid clamp, a load step just after the
    elastica's first contact catches the peak of the error."""
    h, e = 0.05, 1e-2
    requested = rodsim.Scene(channel=rodsim.Channel(h), clamp=rodsim.Clamp(alpha=alpha, beta=beta),
                             loading=_loading(h, alpha=alpha, beta=beta), solver=rodsim.Solver(accuracy=e))
    scene = accuracy.resolve(requested)
    r = rodsim.simulate(scene)
    th = elastica_curve(h, r.history["dlA"], alpha=alpha, beta=beta)
    err = np.abs(r.history["FA"] / th.FA - 1.0)
    print(f"elastic clamp ({alpha:g}, {beta:g}), accuracy {e:g}: N = {scene.rod.segments}, max F_A error "
          f"{err.max():.2e} at {r.history['dlA'][np.argmax(err)] / h**2:.3f} h^2, model {accuracy.predicted_error(scene):.2e}")
    assert accuracy.regime(scene) == "elastic"
    assert np.all(th.residual < 1e-9)                       # the elastica is a reference at every step
    assert "rolling_point" in set(r.history["pattern"])
    assert err.max() <= e
    if model_clamp:
        assert err.max() > e / 4


def test_finer_request_takes_more_segments_and_resolving_is_idempotent():
    h = 0.05
    counts = []
    for e in (3e-2, 1e-2, 3e-3, 1e-3, 8e-4):           # (the wall penalty's floor: about 7e-4)
        scene = accuracy.resolve(_requested(h, e))
        assert accuracy.resolve(scene) == scene
        assert scene.rod.segments % 2 == 1 and scene.rod.segments >= rodsim.scene.MIN_SEGMENTS
        assert 1.5 / scene.rod.segments <= scene.line_length + 1e-15
        assert accuracy.predicted_error(scene) <= e
        counts.append(scene.rod.segments)
    assert counts == sorted(counts) and len(set(counts)) == len(counts)


def test_accuracy_off_leaves_the_scene_alone():
    scene = rodsim.Scene(rod=rodsim.Rod(120), solver=rodsim.Solver(tol=3e-8))
    assert scene.solver.accuracy == 0.0
    assert accuracy.resolve(scene) is scene


def test_coarse_request_widens_the_line_length():
    scene = accuracy.resolve(_requested(0.05, 5e-2))
    assert scene.rod.segments < 1.5 / rodsim.scene.LINE_LENGTH     # fewer than the default 0.015 needs
    assert scene.line_length == pytest.approx(1.5 / scene.rod.segments) == accuracy.plan(scene)["line_length"]
    assert scene.contact.line_length == 0.0                        # derived from the mesh, not rewritten


def test_elastic_clamp_takes_its_own_model():
    rigid = _requested(0.05, 3e-3, symmetry="none")
    elastic = rigid.with_(**{"clamp.alpha": 500.0, "clamp.beta": 20.0})
    assert accuracy.regime(rigid) == "rigid_contact" and accuracy.regime(elastic) == "elastic"
    assert accuracy.resolve(elastic).rod.segments > accuracy.resolve(rigid).rod.segments
    free = rigid.with_(**{"loading.feed": 0.5 * _first_contact(0.05)})
    assert accuracy.regime(free) == "rigid_free"
    assert accuracy.resolve(free).rod.segments < accuracy.resolve(rigid).rod.segments


@pytest.mark.parametrize("value, words", [
    (-0.01, "solver.accuracy must be >= 0"),
    (1.0, "solver.accuracy is a relative error in F_A and must be < 1"),
    (2.5, "solver.accuracy is a relative error in F_A and must be < 1"),
    (math.nan, "solver.accuracy must not be NaN"),
    (math.inf, "solver.accuracy must be finite"),
    ("0.3%", "solver.accuracy must be a number"),
    (True, "solver.accuracy must be a number"),
])
def test_bad_accuracy_names_the_parameter(value, words):
    with pytest.raises(rodsim.ScenarioError, match=words):
        rodsim.Solver(accuracy=value)


def test_accuracy_below_the_wall_penalty_is_refused():
    scene = _requested(0.05, 1e-4)
    with pytest.raises(rodsim.ScenarioError, match=r"solver.accuracy=0.0001 is out of reach at walls.stiffness=1e\+07"):
        accuracy.resolve(scene)


def test_accuracy_beyond_max_segments_is_refused():
    stiff = _requested(0.05, 1e-3).with_(**{"walls.stiffness": 1e12})
    scene = stiff.with_(**{"solver.accuracy": 0.5 * accuracy.smallest_accuracy(stiff)})
    with pytest.raises(rodsim.ScenarioError, match=f"more than the maximum {rodsim.scene.MAX_SEGMENTS}"):
        accuracy.resolve(scene)


def test_scenario_file_resolves_and_the_summary_shows_the_segments(tmp_path):
    overrides = ["solver.accuracy=0.01", "solver.stability=false", "loading.feed=0.004", "loading.steps=4"]
    scene = rodsim.load_scenario(SCENARIOS / "default.toml", overrides)
    plan = accuracy.plan(scene)
    assert (scene.rod.segments, scene.solver.tol) == (plan["segments"], plan["tol"])
    assert scene.rod.segments != 100                      # the file's own value was replaced
    out = tmp_path / "run"
    args = ["run", str(SCENARIOS / "default.toml"), "--out", str(out), "--quiet"]
    assert main(args + [a for o in overrides for a in ("--set", o)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["scene"]["segments"] == summary["scenario"]["rod"]["segments"] == plan["segments"]
    assert summary["scenario"]["solver"]["accuracy"] == 0.01
    out2 = tmp_path / "run2"                                   # out of reach: a scenario error, nothing written
    assert main(["run", str(SCENARIOS / "default.toml"), "--out", str(out2), "--quiet",
                 "--set", "solver.accuracy=1e-4"]) == 2
    assert not out2.exists()


def test_simulate_resolves_the_scene():
    requested = rodsim.Scene(loading=rodsim.Loading(feed=0.004, steps=4, unload=False),
                             solver=rodsim.Solver(accuracy=0.03))
    r = rodsim.simulate(requested)
    assert r.scene == accuracy.resolve(requested) != requested
    assert r.summary()["scene"]["segments"] == accuracy.resolve(requested).rod.segments
