"""The command line: a run directory written completely or not at all, errors named."""
import json
import subprocess
import sys

import numpy as np
import pytest

from rodsim.cli import main

from tests.helpers import SCENARIOS

SMALL = ["--set", "loading.steps=20", "--set", "loading.feed=0.008", "--quiet"]


def test_run_writes_the_run_directory(tmp_path):
    out = tmp_path / "run"
    assert main(["run", str(SCENARIOS / "default.toml"), "--out", str(out), *SMALL]) == 0
    assert sorted(p.name for p in out.iterdir()) == [".rodsim.json", "curves.png", "history.csv", "shapes.npz",
                                                     "summary.json"]
    header = (out / "history.csv").read_text().splitlines()[0].split(",")
    for col in "step,dlA,dlB,FA,PA,FB,pattern,B_state,max_penetration,residual,iterations".split(","):
        assert col in header
    assert len((out / "history.csv").read_text().splitlines()) == 1 + 40
    shapes = np.load(out / "shapes.npz")
    assert shapes["x"].shape == shapes["y"].shape == (40, 101)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "complete" and summary["name"] == "default"
    assert summary["scenario"]["loading"]["steps"] == 20 and summary["scenario"]["clamp"]["alpha"] == "inf"
    assert {"compile_s", "solve_s"} <= set(summary["timings"])
    assert all({"step", "dlA", "FA", "from", "to"} <= set(t) for t in summary["transitions"])
    assert [p.name for p in tmp_path.iterdir()] == ["run"]          # no staging directory left


def test_failed_run_writes_nothing(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["run", str(SCENARIOS / "default.toml"), "--out", str(out), *SMALL, "--set", "solver.max_iter=2"])
    assert code == 3
    assert "load step" in capsys.readouterr().err
    assert not out.exists() and not list(tmp_path.iterdir())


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


def test_branches_writes_its_directory_and_refuses_what_is_not_its_own(tmp_path, capsys):
    """rodsim branches: branches.csv (one row per continuation point, the columns of the continuation),
    branches.npz, summary.json and bifurcation.png in a marked directory of kind branches; a directory
    that is not its own (a user's, a run's) is refused and left byte for byte, and a scene the
    continuation does not handle (wall friction) is a scenario error naming the key."""
    args = ["branches", str(SCENARIOS / "default.toml"), "--set", "loading.feed=0.006"]
    out = tmp_path / "br"
    assert main([*args, "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == [".rodsim.json", "bifurcation.png", "branches.csv",
                                                     "branches.npz", "summary.json"]
    assert json.loads((out / ".rodsim.json").read_text())["kind"] == "branches"
    rows = (out / "branches.csv").read_text().splitlines()
    assert rows[0].startswith("branch,dlA,FA,PA,FB,dlB,pattern,morse_index,stability,stable") and len(rows) > 10
    assert main([*args, "--out", str(out)]) == 0                    # its own: replaced
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_bytes(b"keep\n")
    capsys.readouterr()
    assert main([*args, "--out", str(mine)]) == 2
    assert "not a rodsim branches directory" in capsys.readouterr().err
    assert (mine / "notes.txt").read_bytes() == b"keep\n" and sorted(p.name for p in mine.iterdir()) == ["notes.txt"]
    assert main(["run", str(SCENARIOS / "default.toml"), "--out", str(out), *SMALL]) == 2    # nor the reverse
    assert main([*args, "--out", str(tmp_path / "f"), "--set", "walls.mu=0.2"]) == 2
    assert "walls.mu" in capsys.readouterr().err and not (tmp_path / "f").exists()


def test_version_comes_from_the_package_metadata(capsys):
    from importlib.metadata import version
    with pytest.raises(SystemExit) as exit_:
        main(["--version"])
    assert exit_.value.code == 0
    assert capsys.readouterr().out.strip() == f"rodsim {version('rodsim')}"


def test_animate_help_describes_every_option(capsys):
    with pytest.raises(SystemExit):
        main(["animate", "--help"])
    text = capsys.readouterr().out
    for option in ("RUN_DIR", "--frames", "--fps", "--quiet"):
        line = next(ln for ln in text.splitlines() if ln.strip().startswith(option))
        words = 2 if option in ("RUN_DIR", "--quiet") else 3          # the option, its metavar, a description
        assert len(line.split()) >= words, line


# --- hostile values of every flag: exit 2, one message naming the parameter, never a traceback -----
FRAMES = ["0", "-1", "abc", "1.5", "10001", "9" * 30]
FPS = ["0", "-1", "nan", "inf", "-inf", "abc", "1e400", "101", "1e-300", "0.001"]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("cli") / "run"
    assert main(["run", str(SCENARIOS / "default.toml"), "--out", str(out), *SMALL]) == 0
    return out


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("sweep") / "s.toml"
    path.write_text(f'base = "{(SCENARIOS / "protrusion.toml").as_posix()}"\n[grid]\n"rod.segments" = [101]\n'
                    '"loading.steps" = [10]\n"loading.feed" = [0.0075]\n')
    return path


def _hostile(args, capsys, name):
    try:
        code = main(args)
    except SystemExit as exc:             # argparse: usage line + "argument --fps: ..."
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2, err
    assert "Traceback" not in err and name in err, err
    return err


@pytest.mark.parametrize("value", FRAMES)
def test_run_frames(tmp_path, capsys, value):
    out = tmp_path / "r"
    _hostile(["run", str(SCENARIOS / "default.toml"), "--out", str(out), "--animate", "--frames", value], capsys,
             "--frames")
    assert not out.exists()


@pytest.mark.parametrize("value", FPS)
def test_run_fps(tmp_path, capsys, value):
    out = tmp_path / "r"
    _hostile(["run", str(SCENARIOS / "default.toml"), "--out", str(out), "--animate", "--fps", value], capsys, "--fps")
    assert not out.exists()


@pytest.mark.parametrize("value", ["", ".", "/", "/proc/x", "/proc/x/y", "a\x01b/../../.."])
def test_run_out(tmp_path, capsys, monkeypatch, value):
    monkeypatch.chdir(tmp_path)
    err = _hostile(["run", str(SCENARIOS / "default.toml"), "--out", value, *SMALL], capsys, "--out")
    assert ".incomplete" not in err and "PosixPath" not in err
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("value", ["garbage", "a.b", "=1", "channel.h", "channel.h=", "channel.h=[1,",
                                   "channel.h=1e999", "channel.h=-1", "loading.steps=0"])
def test_run_set(tmp_path, capsys, value):
    out = tmp_path / "r"
    err = _hostile(["run", str(SCENARIOS / "default.toml"), "--out", str(out), "--set", value, "--quiet"], capsys, "")
    assert err.startswith("rodsim: scenario error: ") and len(err.strip().splitlines()) == 1, err
    assert not out.exists()


@pytest.mark.parametrize("value", ["", "missing.toml", "/proc"])
def test_run_scenario(tmp_path, capsys, value):
    out = tmp_path / "r"
    _hostile(["run", value, "--out", str(out), "--quiet"], capsys, "scenario")
    assert not out.exists()


@pytest.mark.parametrize("value", FPS)
def test_animate_fps(run_dir, capsys, value):
    _hostile(["animate", str(run_dir), "--fps", value, "--quiet"], capsys, "--fps")
    assert not (run_dir / "animation.gif").exists()


@pytest.mark.parametrize("value", FRAMES)
def test_animate_frames(run_dir, capsys, value):
    _hostile(["animate", str(run_dir), "--frames", value, "--quiet"], capsys, "--frames")


@pytest.mark.parametrize("value", ["", "missing", "/proc", "/dev/null", "scenarios"])
def test_animate_run_dir(capsys, value):
    _hostile(["animate", value, "--quiet"], capsys, "RUN_DIR")


@pytest.mark.parametrize("value", ["0", "-1", "abc", "1.5", ""])
def test_sweep_workers(sweep_file, tmp_path, capsys, value):
    _hostile(["sweep", str(sweep_file), "--out", str(tmp_path / "o"), "--workers", value], capsys, "--workers")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("value", ["", ".", "/proc/x", "a-file"])
def test_sweep_out(sweep_file, tmp_path, capsys, monkeypatch, value):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "a-file").write_text("mine\n")
    _hostile(["sweep", str(sweep_file), "--out", value, "--workers", "1", "--quiet"], capsys, "--out")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a-file"]
    assert (tmp_path / "a-file").read_text() == "mine\n"


@pytest.mark.parametrize("value", ["", "missing.toml", "/proc", "/dev/null"])
def test_sweep_file(tmp_path, capsys, value):
    _hostile(["sweep", value, "--out", str(tmp_path / "o"), "--quiet"], capsys, "sweep file")


def _sweep_with(tmp_path, max_iters):
    path = tmp_path / "s.toml"
    path.write_text(f'base = "{(SCENARIOS / "protrusion.toml").as_posix()}"\n[grid]\n"rod.segments" = [101]\n'
                    f'"loading.steps" = [10]\n"loading.feed" = [0.0075]\n"solver.max_iter" = {max_iters}\n')
    return ["sweep", str(path), "--out", str(tmp_path / "o"), "--workers", "1", "--quiet"]


def test_a_sweep_whose_every_point_fails_exits_5(tmp_path, capsys):
    assert main(_sweep_with(tmp_path, [2, 3])) == 5
    assert "every point of the sweep failed" in capsys.readouterr().err


def test_a_sweep_with_some_failed_points_exits_4(tmp_path, capsys):
    assert main(_sweep_with(tmp_path, [2, 20000])) == 4
    assert "1 of 2 points failed" in capsys.readouterr().err
