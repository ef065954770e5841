"""The command line: a run directory written completely or not at all, errors named."""
import json
import subprocess
import sys

import numpy as np

from rodsim.cli import main

from tests.helpers import SCENARIOS

SMALL = ["--set", "loading.steps=20", "--set", "loading.feed=0.008", "--quiet"]


def test_run_writes_the_run_directory(tmp_path):
    out = tmp_path / "run"
    assert main(["run", str(SCENARIOS / "default.toml"), "--out", str(out), *SMALL]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["curves.png", "history.csv", "shapes.npz", "summary.json"]
    header = (out / "history.csv").read_text().splitlines()[0].split(",")
    for col in "step,dlA,dlB,FA,PA,FB,pattern,B_state,max_penetration,residual,iterations".split(","):
        assert col in header
    assert len((out / "history.csv").read_text().splitlines()) == 1 + 40
    shapes = np.load(out / "shapes.npz")
    assert shapes["x"].shape == shapes["y"].shape == (40, 101)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "complete"
    assert summary["scenario"]["loading"]["steps"] == 20 and summary["scenario"]["clamp"]["alpha"] == "inf"
    assert {"compile_s", "solve_s"} <= set(summary["timings"])
    assert all({"step", "dlA", "FA", "from", "to"} <= set(t) for t in summary["transitions"])
    assert not (tmp_path / "run.incomplete").exists()


def test_failed_run_writes_nothing(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["run", str(SCENARIOS / "default.toml"), "--out", str(out), *SMALL, "--set", "solver.max_iter=2"])
    assert code == 3
    assert "load step" in capsys.readouterr().err
    assert not out.exists() and not (tmp_path / "run.incomplete").exists()


def test_bad_scenario_key_is_named(tmp_path, capsys):
    code = main(["run", str(SCENARIOS / "default.toml"), "--out", str(tmp_path / "r"), "--set", "walls.grip=1"])
    assert code == 2
    assert "walls.grip" in capsys.readouterr().err


def test_console_script_runs():
    proc = subprocess.run([sys.executable, "-m", "rodsim.cli", "run", "--help"], capture_output=True, text=True)
    assert proc.returncode == 0 and "--set" in proc.stdout


def test_animate_a_saved_run(tmp_path):
    import imageio.v3 as iio

    out = tmp_path / "run"
    assert main(["run", str(SCENARIOS / "default.toml"), "--out", str(out), *SMALL, "--animate",
                 "--frames", "6", "--fps", "4"]) == 0
    assert iio.improps(out / "animation.gif").shape[0] == 6
    assert main(["animate", str(out), "--frames", "5", "--quiet"]) == 0
    assert iio.improps(out / "animation.gif").shape[0] == 5
    assert len(list(iio.imiter(out / "animation.mp4"))) == 5
