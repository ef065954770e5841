"""Determinism (issue 7): the same scenario gives byte-identical history.csv on repeated runs, in one
process and in separate processes, with the Numba cache cold (fresh NUMBA_CACHE_DIR) or warm."""
import os
import subprocess
import sys

import pytest

import rodsim

from tests.helpers import ROOT, SCENARIOS

# wall friction and contact, so the friction history and the contact labels are exercised too
SETS = ["loading.feed=0.007", "loading.steps=30", "walls.mu=0.2", "rod.segments=101"]


def _scene():
    return rodsim.load_scenario(SCENARIOS / "default.toml", SETS)


def test_repeated_runs_in_one_process_are_identical():
    first = rodsim.simulate(_scene()).history_csv()
    assert rodsim.simulate(_scene()).history_csv() == first


def _cli_run(out, cache_dir=None):
    env = dict(os.environ)
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = str(cache_dir)
    args = [sys.executable, "-m", "rodsim.cli", "run", str(SCENARIOS / "default.toml"), "--out", str(out), "--quiet"]
    for s in SETS:
        args += ["--set", s]
    proc = subprocess.run(args, capture_output=True, text=True, env=env, cwd=ROOT, timeout=300)
    assert proc.returncode == 0, proc.stderr
    return (out / "history.csv").read_bytes()


@pytest.mark.slow
def test_subprocesses_and_cold_or_warm_cache_are_identical(tmp_path):
    cache = tmp_path / "numba-cache"
    cache.mkdir()
    cold = _cli_run(tmp_path / "cold", cache)                 # compiles everything into the empty cache
    assert any(cache.rglob("*.nbi")), "NUMBA_CACHE_DIR was not used"
    warm = _cli_run(tmp_path / "warm", cache)                 # loads from it
    default = _cli_run(tmp_path / "default")                  # the package's own cache
    in_process = rodsim.simulate(_scene()).history_csv().encode()
    assert cold == warm == default == in_process
