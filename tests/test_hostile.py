"""Hostile scenario files (issue 7): random and malformed input gives ScenarioError naming the problem,
never another exception, never a hang; the CLI exits 2 with one line and writes nothing; physically
extreme (but well-typed) values fail in simulate as RelaxationError/ScenarioError, or give an honest curve.

Missing sections and keys are not errors: they take the documented defaults (docs/scenarios.md, keys).
"""
import contextlib
import math
import signal
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import rodsim
from rodsim.scene import SECTIONS

from tests.helpers import ROOT

SETTINGS = dict(deadline=None, derandomize=True, database=None, suppress_health_check=[HealthCheck.too_slow])
SECONDS = 5          # time bound per example
KNOWN = {name: sorted(f for f in cls.__dataclass_fields__) for name, cls in SECTIONS.items()}


class Hang(Exception):
    pass


@contextlib.contextmanager
def time_bound(seconds=SECONDS):
    def _alarm(signum, frame):
        raise Hang(f"no answer within {seconds} s")
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def load_bytes(tmp_path, data: bytes):
    """Scene or ScenarioError (returned); anything else propagates and fails the test."""
    path = tmp_path / "hostile.toml"
    path.write_bytes(data)
    with time_bound():
        try:
            return rodsim.load_scenario(path)
        except rodsim.ScenarioError as exc:
            msg = str(exc)
            assert msg.strip(), "empty message"
            return exc


# --- TOML values of every kind, and a writer for them -------------------------------------------------
def toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return '"' + v.encode("unicode_escape").decode("ascii").replace('"', '\\"') + '"'
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f'"{k}" = {toml_value(x)}' for k, x in v.items()) + "}"
    return str(v)   # dates


scalars = st.one_of(
    st.booleans(),
    st.integers(),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([1e308, -1e308, 1e-308, 5e-324, 0.0, -0.0, 1e300, 1e-300]),
    st.text(max_size=8),
    st.dates(),
)
values = st.recursive(scalars, lambda inner: st.one_of(st.lists(inner, max_size=3),
                                                      st.dictionaries(st.text(max_size=4), inner, max_size=2)),
                      max_leaves=4)
section_names = st.one_of(st.sampled_from(sorted(KNOWN)), st.text("abcdefghijklmnopqrstuvwxyz_", min_size=1, max_size=8))


@st.composite
def documents(draw):
    doc = {}
    for section in draw(st.lists(section_names, max_size=4, unique=True)):
        keys = KNOWN.get(section, []) + ["grip", "H", "segment"]
        names = draw(st.lists(st.one_of(st.sampled_from(keys), st.text("abcdxyz", min_size=1, max_size=5)),
                              max_size=4, unique=True))
        doc[section] = {k: draw(values) for k in names}
    return doc


def write_document(doc):
    lines = []
    for section, table in doc.items():
        lines.append(f'["{section}"]')
        lines += [f'"{k}" = {toml_value(v)}' for k, v in table.items()]
    return "\n".join(lines) + "\n"


def _names(doc):
    words = {"TOML", "UTF-8"} | set(KNOWN)
    for section, table in doc.items():
        words.add(section)
        words |= {f"{section}.{k}" for k in table} | {str(k) for k in table}
    words |= {f"{s}.{k}" for s, ks in KNOWN.items() for k in ks}
    return words


@settings(max_examples=150, **SETTINGS)
@given(documents())
def test_random_documents_give_a_scene_or_a_named_error(tmp_path_factory, doc):
    out = load_bytes(tmp_path_factory.mktemp("doc"), write_document(doc).encode())
    if isinstance(out, rodsim.ScenarioError):
        assert any(w in str(out) for w in _names(doc)), str(out)
    else:
        assert isinstance(out, rodsim.Scene)


@settings(max_examples=150, **SETTINGS)
@given(st.text(max_size=200))
def test_random_text(tmp_path_factory, text):
    out = load_bytes(tmp_path_factory.mktemp("txt"), text.encode("utf-8", "surrogatepass"))
    assert isinstance(out, (rodsim.Scene, rodsim.ScenarioError))


@settings(max_examples=150, **SETTINGS)
@given(st.binary(max_size=200))
def test_random_bytes(tmp_path_factory, data):
    out = load_bytes(tmp_path_factory.mktemp("bin"), data)
    assert isinstance(out, (rodsim.Scene, rodsim.ScenarioError))


@settings(max_examples=60, **SETTINGS)
@given(st.text(alphabet='[]="\'.=#\n abc1e+-_{}', max_size=120))
def test_toml_punctuation_soup(tmp_path_factory, text):
    out = load_bytes(tmp_path_factory.mktemp("soup"), text.encode())
    assert isinstance(out, (rodsim.Scene, rodsim.ScenarioError))


BAD = [
    ("[channel]\nh = \"0.05\"", ["channel.h", "number"]),
    ("[channel]\nh = nan", ["channel.h", "NaN"]),
    ("[channel]\nh = inf", ["channel.h", "finite"]),
    ("[channel]\nh = -1e-308", ["channel.h"]),
    ("[channel]\nh = 1e308", ["channel.h"]),
    ("[channel]\nh = 1e-308", ["loading.feed"]),
    ("[channel]\nh = 1979-05-27", ["channel.h", "number"]),
    ("[channel]\nh = [0.05]", ["channel.h", "number"]),
    ("[channel]\nh = true", ["channel.h", "number"]),
    ("[rod]\nsegments = 100.5", ["rod.segments", "integer"]),
    ("[rod]\nsegments = inf", ["rod.segments"]),
    ("[rod]\nsegments = -1e308", ["rod.segments"]),
    ("[clamp]\nalpha = -inf", ["clamp.alpha"]),
    ("[clamp]\nmu = nan", ["clamp.mu", "NaN"]),
    ("[walls]\nmu = inf", ["walls.mu", "finite"]),
    ("[walls]\nstiffness = 0", ["walls.stiffness"]),
    ("[walls]\ngrip = 1", ["walls.grip"]),
    ("[loading]\nunload = 1", ["loading.unload"]),
    ("[loading]\nsteps = 0", ["loading.steps"]),
    ("[loading]\ncycles = 0.5", ["loading.cycles"]),
    ("[loading]\nfeed = 1e308", ["loading.feed"]),
    ("[loading]\nfeed = 5e-324\n[channel]\nh = 1e-200", ["loading.feed"]),
    ("[solver]\nmethod = \"newmark\"", ["solver.method"]),
    ("[solver]\nmethod = 3", ["solver.method"]),
    ("[solver]\ntol = 0", ["solver.tol"]),
    ("[solver]\nmax_iter = 1e-308", ["solver.max_iter"]),
    ("[solver]\nallow_unconverged = \"yes\"", ["solver.allow_unconverged"]),
    ("[solver]\nsymmetry = \"mirror\"\n[walls]\nmu = 0.1", ["solver.symmetry"]),
    ("[contact]\nline_length = 1e-308", ["contact.line_length"]),
    ("[nonsense]\nx = 1", ["[nonsense]"]),
    ("h = 0.05", ["[h]"]),
    ("channel = 3", ["[channel]"]),
    ("[[channel]]\nh = 0.05", ["[channel]"]),
    ("[channel.sub]\nx = 1", ["channel.sub"]),
    ("[channel]\nh = 0.05\nh = 0.06", ["TOML"]),
    ("[channel\nh = 0.05", ["TOML"]),
    ("[channel]\nh = 0.05e", ["TOML"]),
    ("[channel]\nh =", ["TOML"]),
]


@pytest.mark.parametrize("text,words", BAD, ids=[t.replace("\n", " ")[:40] for t, _ in BAD])
def test_bad_file_names_the_problem(tmp_path, text, words):
    out = load_bytes(tmp_path, text.encode())
    assert isinstance(out, rodsim.ScenarioError), f"accepted: {text!r}"
    assert all(w in str(out) for w in words), str(out)


def test_non_utf8_and_empty(tmp_path):
    out = load_bytes(tmp_path, b"[channel]\nh = 0.05 # \xff\xfe caf\xe9\n")
    assert isinstance(out, rodsim.ScenarioError) and "UTF-8" in str(out)
    assert load_bytes(tmp_path, b"") == rodsim.Scene()               # missing sections: defaults
    assert load_bytes(tmp_path, b"[channel]\n") == rodsim.Scene()    # missing keys: defaults


@pytest.mark.parametrize("key", ["walls.stiffness", "walls.mu", "solver.dt", "clamp.alpha", "channel.h"])
def test_huge_integers_are_scenario_errors(tmp_path, key):
    """An integer too large for a float is a ScenarioError naming the key, not an OverflowError."""
    section, name = key.split(".")
    out = load_bytes(tmp_path, f"[{section}]\n{name} = {'1' * 400}\n".encode())
    assert isinstance(out, rodsim.ScenarioError) and key in str(out)


def test_tiny_line_length_is_a_scenario_error(tmp_path):
    """A subnormal contact.line_length is a ScenarioError naming the key, not an OverflowError from
    the segment count 1.5 / line_length in the message."""
    out = load_bytes(tmp_path, b"[contact]\nline_length = 5e-324\n")
    assert isinstance(out, rodsim.ScenarioError) and "contact.line_length" in str(out)


# --- the command line ------------------------------------------------------------------------------
CLI_BAD = [b"[channel\nh = 0.05", b"[walls]\ngrip = 1", b"[channel]\nh = nan", b"\xff\xfe\x00garbage",
           b"[loading]\nsteps = 2.5"]


def _cli(args, timeout=60):
    return subprocess.run([sys.executable, "-m", "rodsim.cli", *args], capture_output=True, text=True,
                          timeout=timeout, cwd=ROOT)


def _assert_scenario_error_exit(proc, out):
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("rodsim: scenario error: "), proc.stderr
    assert "Traceback" not in proc.stderr
    assert not out.exists() and not out.with_name(out.name + ".incomplete").exists()


@pytest.mark.parametrize("data", CLI_BAD, ids=["toml", "unknown-key", "nan", "non-utf8", "non-integer"])
def test_cli_bad_scenario_exits_2_with_one_line(tmp_path, data):
    bad = tmp_path / "BAD.toml"
    bad.write_bytes(data)
    out = tmp_path / "run"
    _assert_scenario_error_exit(_cli(["run", str(bad), "--out", str(out)]), out)


def test_cli_bad_override_exits_2(tmp_path):
    out = tmp_path / "run"
    proc = _cli(["run", "scenarios/default.toml", "--out", str(out), "--set", "channel.h=nan", "--quiet"])
    _assert_scenario_error_exit(proc, out)


def test_cli_huge_integer_exits_2(tmp_path):
    """An integer too large for a float: exit 2 with one line, no traceback."""
    bad = tmp_path / "BAD.toml"
    bad.write_text(f"[walls]\nstiffness = {'1' * 400}\n")
    out = tmp_path / "run"
    _assert_scenario_error_exit(_cli(["run", str(bad), "--out", str(out)]), out)


# --- well-typed but physically extreme: simulate fails cleanly or gives an honest curve -------------
CONTACT = {"loading.feed": 0.0075, "loading.steps": 100}    # 3 h^2 at h = 0.05: wall contact
EXTREME = [
    pytest.param({"walls.stiffness": 1e300, **CONTACT}, id="wall-stiffness-1e300"),
    pytest.param({"walls.stick_stiffness": 1e300, "walls.mu": 0.2, **CONTACT}, id="stick-stiffness-1e300"),
    pytest.param({"walls.mu": 1e300, **CONTACT}, id="wall-mu-1e300"),
    pytest.param({"clamp.alpha": 1e300}, id="alpha-1e300"),
    pytest.param({"clamp.beta": 1e300}, id="beta-1e300"),
    pytest.param({"clamp.alpha": 1e-300}, id="alpha-1e-300"),
    pytest.param({"clamp.preload": 1e300, "clamp.mu": 1e300}, id="FBmax-overflows-to-inf"),
    pytest.param({"solver.dt": 1e300}, id="dt-1e300"),
    pytest.param({"solver.dt": 1e-300, "solver.max_iter": 2000}, id="dt-1e-300"),   # fails every solve: bounded
    pytest.param({"loading.feed": 1e-300}, id="feed-1e-300"),
    # rejected by the scene's bounds, which exist because without them these give a converged curve
    # through the wall (1e-300), the unrelaxed guess accepted as converged (tol 1e300), or numpy
    # ValueError / OverflowError (sizes)
    pytest.param({"walls.stiffness": 1e-300, **CONTACT}, id="wall-stiffness-1e-300"),
    pytest.param({"solver.tol": 1e300, **CONTACT}, id="tol-1e300"),
    pytest.param({"rod.segments": 10 ** 30}, id="segments-1e30"),
    pytest.param({"loading.steps": 10 ** 308}, id="steps-1e308"),
    pytest.param({"loading.cycles": 10 ** 21}, id="cycles-1e21"),
    pytest.param({"solver.max_iter": 10 ** 20}, id="max-iter-1e20"),
]


@pytest.mark.parametrize("changes", EXTREME)
def test_extreme_values_fail_cleanly_or_give_an_honest_curve(changes):
    base = {"loading.feed": 0.005, "loading.steps": 10}
    with time_bound(60):
        try:
            scene = rodsim.Scene().with_(**{**base, **changes})   # a bound may reject it here
            result = rodsim.simulate(scene)
        except (rodsim.RelaxationError, rodsim.ScenarioError) as exc:
            assert "load step" in str(exc) or "." in str(exc)
            return
    h = result.history
    assert np.all(h["converged"])
    for col in ("FA", "PA", "FB", "PB", "dlB", "energy", "work_A"):
        assert np.all(np.isfinite(h[col])), col
    assert np.max(h["max_penetration"]) <= 1e-3 * scene.channel.h
    assert np.max(h["max_strain"]) < 1e-5
