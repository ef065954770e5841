"""Bad input gets a clear error naming the parameter, before any computation."""
import math
import warnings

import pytest

import rodsim
from rodsim.scenario import parse_override

from tests.helpers import SCENARIOS, scene


@pytest.mark.parametrize("key, value, words", [
    ("channel.h", -0.05, "channel.h"),
    ("channel.h", 0.0, "channel.h"),
    ("channel.h", math.nan, "channel.h must not be NaN"),
    ("channel.h", math.inf, "channel.h"),
    ("rod.segments", 8, "rod.segments"),
    ("rod.segments", 100.5, "rod.segments must be an integer"),
    ("clamp.alpha", -1.0, "clamp.alpha"),
    ("clamp.beta", math.nan, "clamp.beta"),
    ("clamp.mu", -0.1, "clamp.mu"),
    ("clamp.preload", -2.0, "clamp.preload"),
    ("walls.mu", -0.2, "walls.mu"),
    ("walls.mu", math.inf, "walls.mu"),
    ("walls.stiffness", 0.0, "walls.stiffness"),
    ("loading.feed", 0.0, "loading.feed"),
    ("loading.feed", 0.6, "pushes more material"),
    ("loading.steps", 0, "loading.steps"),
    ("loading.unload", "yes", "loading.unload"),
    ("solver.method", "newtonish", "solver.method"),
    ("solver.tol", -1e-6, "solver.tol"),
    ("solver.symmetry", "left", "solver.symmetry"),
    ("contact.line_length", 1e-4, r"contact.line_length=0.0001 is shorter than any mesh resolves: it needs rod.segments"),
    ("channel.h", "wide", "channel.h must be a number"),
])
def test_bad_value_names_the_parameter(key, value, words):
    with pytest.raises(rodsim.ScenarioError, match=words.replace("(", r"\(").replace(")", r"\)")):
        scene(**{key: value})


def test_mirror_needs_a_symmetric_scene():
    with pytest.raises(rodsim.ScenarioError, match="solver.symmetry"):
        scene(**{"solver.symmetry": "mirror", "walls.mu": 0.2})


@pytest.mark.parametrize("text, words", [
    ("[channel]\nh = 0.05\nwidth = 3\n", "unknown key channel.width"),
    ("[chanel]\nh = 0.05\n", r"unknown section \[chanel\]"),
    ("[channel]\nh = \n", "not valid TOML"),
    ("[channel]\nh = nan\n", "channel.h must not be NaN"),
    ("channel = 3\n", r"\[channel\] must be a table"),
])
def test_bad_files(tmp_path, text, words):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(rodsim.ScenarioError, match=words):
        rodsim.load_scenario(path)


def test_non_utf8_file(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_bytes(b"[channel]\nh = 0.05 # \xff\xfe\n")
    with pytest.raises(rodsim.ScenarioError, match="not UTF-8"):
        rodsim.load_scenario(path)


def test_missing_file(tmp_path):
    with pytest.raises(rodsim.ScenarioError, match="cannot read scenario"):
        rodsim.load_scenario(tmp_path / "nope.toml")


def test_overrides_and_copies():
    s = rodsim.load_scenario(SCENARIOS / "default.toml", ["channel.h=0.02", "clamp.alpha=inf", 'solver.method="kinetic"'])
    assert s.channel.h == 0.02 and math.isinf(s.clamp.alpha) and s.solver.method == "kinetic"
    assert parse_override("solver.method=viscous") == ("solver.method", "viscous")
    t = s.with_(h=0.03, **{"walls.mu": 0.1})
    assert (t.channel.h, t.walls.mu, s.channel.h) == (0.03, 0.1, 0.02)
    with pytest.raises(rodsim.ScenarioError, match="--set expects"):
        parse_override("h0.02")
    with pytest.raises(rodsim.ScenarioError, match="ambiguous"):
        s.with_(mu=0.1)


def test_friction_capacity():
    assert scene(**{"clamp.preload": 50.0, "clamp.mu": 1.0}).clamp.FBmax == 100.0
    assert scene(**{"clamp.preload": math.inf, "clamp.mu": 0.0}).clamp.FBmax == 0.0
    assert math.isinf(scene().clamp.FBmax)


@pytest.mark.parametrize("segments", [16, 40, 50, 99, 100, 101, 400])
def test_a_coarse_mesh_derives_the_line_length(segments):
    """A rough run is computed: with contact.line_length not set, the classifier's line length is
    LINE_LENGTH where the mesh resolves it and MIN_LINE_SEGMENTS segments where it does not, silently."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        s = scene(**{"rod.segments": segments})
    assert s.contact.line_length == 0.0
    assert s.line_length == max(rodsim.scene.LINE_LENGTH, rodsim.scene.MIN_LINE_SEGMENTS / segments)
    assert s.with_(**{"rod.segments": 400}).line_length == rodsim.scene.LINE_LENGTH   # a request, not a freeze


def test_a_line_length_the_mesh_cannot_resolve_is_raised_with_a_warning():
    with pytest.warns(rodsim.scene.CoarseMeshWarning,
                      match=r"contact.line_length=0.015 is shorter than 1.5 segments of rod.segments=40.*"
                            r"classifying with line length 0.0375 \(rod.segments >= 100 resolves 0.015\)"):
        s = scene(**{"rod.segments": 40, "contact.line_length": 0.015})
    assert s.line_length == 1.5 / 40 and s.contact.line_length == 0.015
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert scene(**{"rod.segments": 40, "contact.line_length": 0.05}).line_length == 0.05
        assert scene(**{"rod.segments": 100, "contact.line_length": 0.015}).line_length == 0.015
