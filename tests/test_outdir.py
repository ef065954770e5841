"""Output directories (issue 14, item 3): a command never deletes or overwrites what it did not write.

``rodsim run --out`` replaces only a previous run directory (``--replace`` for any other, never one
holding the scenario); ``rodsim sweep --out`` resumes only a sweep directory; ``rodsim animate`` writes
only into a run directory and overwrites only its own files. Every refusal exits 2 with a message that
names the option and says how to proceed, and the files that were there are still there, byte for byte.
"""
import shutil

import pytest

from rodsim.cli import main
from rodsim.outdir import MARKER, read_marker, write_marker

from tests.helpers import SCENARIOS

SMALL = ["--set", "loading.steps=20", "--set", "loading.feed=0.008", "--quiet"]
NOTES = b"my notes \x00\xff\n"          # not text rodsim could write back by chance


def _run(scenario, out, *extra):
    return main(["run", str(scenario), "--out", str(out), *SMALL, *extra])


def _refused(capsys, *words):
    err = capsys.readouterr().err
    assert err.startswith("rodsim: error: ") and len(err.strip().splitlines()) == 1, err
    for word in words:
        assert word in err, err
    return err


@pytest.fixture
def scenario(tmp_path):
    path = tmp_path / "good.toml"
    shutil.copy(SCENARIOS / "default.toml", path)
    return path


def test_a_foreign_directory_is_refused_and_kept(tmp_path, scenario, capsys):
    precious = tmp_path / "precious"
    precious.mkdir()
    (precious / "notes.txt").write_bytes(NOTES)
    assert _run(scenario, precious) == 2
    _refused(capsys, f"--out {precious}", "not a rodsim run directory", "notes.txt", "--replace")
    assert sorted(p.name for p in precious.iterdir()) == ["notes.txt"]
    assert (precious / "notes.txt").read_bytes() == NOTES


def test_the_folder_holding_the_scenario_is_never_replaced(tmp_path, capsys):
    scratch = tmp_path / "scratch"
    scratch.mkdir()
    scenario = scratch / "good.toml"
    shutil.copy(SCENARIOS / "default.toml", scenario)
    original = scenario.read_bytes()
    for extra in ([], ["--replace"]):
        assert _run(scenario, scratch, *extra) == 2
        _refused(capsys, f"--out {scratch}", "holds the input")
        assert sorted(p.name for p in scratch.iterdir()) == ["good.toml"]
        assert scenario.read_bytes() == original


def test_a_previous_run_is_replaced_but_not_a_file_added_to_it(tmp_path, scenario, capsys):
    out = tmp_path / "run"
    assert _run(scenario, out) == 0
    assert read_marker(out)["kind"] == "run"
    assert set(read_marker(out)["files"]) == {"curves.png", "history.csv", "shapes.npz", "summary.json"}
    assert _run(scenario, out, "--set", "loading.steps=10") == 0             # replaced: a previous run
    assert len((out / "history.csv").read_text().splitlines()) == 1 + 20
    (out / "notes.txt").write_bytes(NOTES)
    capsys.readouterr()
    assert _run(scenario, out) == 2
    _refused(capsys, "holds files rodsim did not write", "notes.txt", "--replace")
    assert (out / "notes.txt").read_bytes() == NOTES
    assert len((out / "history.csv").read_text().splitlines()) == 1 + 20    # the previous run, untouched
    assert _run(scenario, out, "--replace") == 0                            # asked for explicitly
    assert not (out / "notes.txt").exists() and len((out / "history.csv").read_text().splitlines()) == 1 + 40
    assert sorted(p.name for p in tmp_path.iterdir()) == ["good.toml", "run"]  # no staging left behind


def test_an_empty_directory_is_written(tmp_path, scenario):
    out = tmp_path / "empty"
    out.mkdir()
    assert _run(scenario, out) == 0 and (out / MARKER).exists()


@pytest.mark.parametrize("where", ["file", "cwd", "parent-of-cwd"])
def test_paths_that_are_never_written(tmp_path, scenario, capsys, monkeypatch, where):
    if where == "file":
        out = tmp_path / "a-file"
        out.write_bytes(NOTES)
    else:
        work = tmp_path / "work"
        work.mkdir()
        monkeypatch.chdir(work)
        out = "." if where == "cwd" else ".."
    assert _run(scenario, out, "--replace") == 2
    err = _refused(capsys, f"--out {out}")
    assert "empty name" not in err
    if where == "file":
        assert out.read_bytes() == NOTES


def test_an_unwritable_path_is_named_as_given(tmp_path, scenario, capsys):
    assert _run(scenario, "/proc/x") == 2
    err = _refused(capsys, "--out /proc/x: cannot create the directory")
    assert ".incomplete" not in err


def test_a_sweep_refuses_a_foreign_directory_and_resumes_its_own(tmp_path, capsys):
    sweep = tmp_path / "s.toml"
    sweep.write_text(f'base = "{(SCENARIOS / "protrusion.toml").as_posix()}"\n[grid]\n'
                     '"rod.segments" = [101]\n"loading.steps" = [10]\n"loading.feed" = [0.0075]\n')
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "results.csv").write_bytes(NOTES)
    args = ["--workers", "1", "--quiet"]
    assert main(["sweep", str(sweep), "--out", str(foreign), *args]) == 2
    _refused(capsys, f"--out {foreign}", "not a rodsim sweep directory")
    assert sorted(p.name for p in foreign.iterdir()) == ["results.csv"]
    assert (foreign / "results.csv").read_bytes() == NOTES
    out = tmp_path / "sweep"
    assert main(["sweep", str(sweep), "--out", str(out), *args]) == 0
    assert read_marker(out)["kind"] == "sweep"
    capsys.readouterr()
    assert main(["sweep", str(sweep), "--out", str(out), *args]) == 0
    assert "1 already done" in capsys.readouterr().err


def test_animate_writes_only_into_a_run_directory_and_only_its_own_files(tmp_path, scenario, capsys):
    out = tmp_path / "run"
    assert _run(scenario, out) == 0
    copy = tmp_path / "copy"                     # the same files, but not marked: not a run rodsim wrote
    shutil.copytree(out, copy)
    (copy / MARKER).unlink()
    capsys.readouterr()
    assert main(["animate", str(copy), "--frames", "3", "--quiet"]) == 2
    _refused(capsys, f"RUN_DIR {copy}", "not a run directory written by rodsim")
    assert not (copy / "animation.gif").exists()
    (out / "animation.gif").write_bytes(NOTES)   # the user's own file under rodsim's name
    assert main(["animate", str(out), "--frames", "3", "--quiet"]) == 2
    _refused(capsys, f"RUN_DIR {out}", "animation.gif", "did not write")
    assert (out / "animation.gif").read_bytes() == NOTES
    assert not (out / "animation.mp4").exists()
    (out / "animation.gif").unlink()
    assert main(["animate", str(out), "--frames", "3", "--quiet"]) == 0
    assert {"animation.gif", "animation.mp4"} <= set(read_marker(out)["files"])
    assert main(["animate", str(out), "--frames", "2", "--quiet"]) == 0      # its own files: replaced


def test_replace_takes_a_sweep_directory_only_when_asked(tmp_path, scenario, capsys):
    out = tmp_path / "was-a-sweep"
    (out / "points").mkdir(parents=True)
    (out / "points" / "0123.json").write_text("{}\n")
    write_marker(out, "sweep", ["points", "results.csv"])
    assert _run(scenario, out) == 2
    _refused(capsys, "not a rodsim run directory", "points")
    assert (out / "points" / "0123.json").exists()
    assert _run(scenario, out, "--replace") == 0
    assert read_marker(out)["kind"] == "run" and not (out / "points").exists()
