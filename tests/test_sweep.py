"""rodsim sweep: the table, failed points, resuming after a real kill, and a Dask cluster."""
import csv
import os
import signal
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import pytest

from rodsim import ScenarioError, load_scenario, simulate
from rodsim.metrics import COLUMNS
from rodsim.sweep import SweepError, load_records, load_sweep, point_key, run_point, run_sweep

from tests.helpers import ROOT, SCENARIOS

SMALL = {"rod.segments": 101, "loading.feed": 0.0075, "loading.steps": 20}   # ~0.1 s a point


def _sweep_file(tmp_path, grid, points=(), name="s.toml"):
    lines = [f'base = "{(SCENARIOS / "protrusion.toml").as_posix()}"', ""]
    for p in points:
        lines += ["[[points]]"] + [f'"{k}" = {v!r}' for k, v in p.items()] + [""]
    lines.append("[grid]")
    lines += [f'"{k}" = {v!r}' for k, v in grid.items()]
    path = tmp_path / name
    path.write_text("\n".join(lines) + "\n")
    return path


def _rows(out):
    with open(Path(out) / "results.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def test_grid_table_and_failed_point(tmp_path):
    grid = {"rod.segments": [101], "loading.steps": [20], "loading.feed": [0.0075],
            "clamp.preload": [30.0, 50.0], "walls.mu": [0.0, 0.1]}
    path = _sweep_file(tmp_path, grid, points=[dict(SMALL, **{"solver.max_iter": 2})])
    sweep = load_sweep(path)
    assert sweep.keys == list(grid) + ["solver.max_iter"] and len(sweep.points) == 5
    info = run_sweep(path, tmp_path / "out", workers=1, progress=False)
    assert info == dict(info, points=5, computed=5, skipped=0, ok=4, failed=1)
    rows = _rows(tmp_path / "out")
    assert list(rows[0]) == sweep.keys + ["status", "error"] + COLUMNS + ["key", "elapsed_s"]
    assert len(rows) == 5 and len({r["key"] for r in rows}) == 5
    assert [(r["clamp.preload"], r["walls.mu"]) for r in rows[:4]] == [("30.0", "0.0"), ("30.0", "0.1"),
                                                                       ("50.0", "0.0"), ("50.0", "0.1")]
    ok, bad = rows[:4], rows[4]
    assert all(r["status"] == "ok" and r["error"] == "" for r in ok)
    assert all(float(r["slip_FA"]) == pytest.approx(2 * float(r["clamp.preload"]), rel=0.05) for r in ok)
    assert bad["status"] == "failed" and bad["solver.max_iter"] == "2"
    assert "RelaxationError" in bad["error"] and "did not converge after" in bad["error"]
    # a second run computes nothing and rewrites the same table
    again = run_sweep(path, tmp_path / "out", workers=1, progress=False)
    assert again["computed"] == 0 and again["skipped"] == 5
    assert _rows(tmp_path / "out") == rows


def test_invalid_point_is_recorded(tmp_path):
    path = _sweep_file(tmp_path, {"channel.h": [0.05, 0.5], "rod.segments": [101], "loading.steps": [4],
                                  "loading.feed": [0.005]})
    run_sweep(path, tmp_path / "out", workers=2, progress=False)
    rows = _rows(tmp_path / "out")
    assert [r["status"] for r in rows] == ["ok", "failed"]
    assert rows[1]["error"].startswith("ScenarioError: channel.h")


def test_resume_after_sigkill(tmp_path):
    grid = {"rod.segments": [101], "loading.steps": [20], "loading.feed": [0.0075],
            "clamp.preload": [30.0, 40.0, 50.0, 60.0], "walls.mu": [0.0, 0.1, 0.2]}
    path = _sweep_file(tmp_path, grid)
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "rodsim.cli", "sweep", str(path), "--out", str(out), "--workers", "1", "--quiet"]
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and len(list((out / "points").glob("*.json"))) < 3:
        time.sleep(0.01)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    first = load_records(out)
    assert 3 <= len(first) < 12, "the sweep was not killed half way"
    assert not (out / "results.csv").exists()
    run1 = {rec["run_id"] for rec in first.values()}
    assert len(run1) == 1
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert f"{len(first)} already done" in done.stderr and f"{12 - len(first)} computed now" in done.stderr
    records = load_records(out)
    assert len(records) == 12
    for key, rec in first.items():                 # finished points were kept, not recomputed
        assert records[key] == rec
    later = {k for k, rec in records.items() if rec["run_id"] not in run1}
    assert later == set(records) - set(first)
    assert len({rec["run_id"] for k, rec in records.items() if k in later}) == 1
    rows = _rows(out)
    assert len(rows) == 12 and sorted(r["key"] for r in rows) == sorted(records)
    assert {(r["clamp.preload"], r["walls.mu"]) for r in rows} == {
        (repr(p), repr(m)) for p in grid["clamp.preload"] for m in grid["walls.mu"]}
    assert not list((out / "points").glob(".*.tmp"))


def test_dask_local_cluster(tmp_path):
    distributed = pytest.importorskip("distributed")
    path = _sweep_file(tmp_path, {"rod.segments": [101], "loading.steps": [20], "loading.feed": [0.0075],
                                  "clamp.preload": [30.0, 50.0, 60.0]})
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        info = run_sweep(path, tmp_path / "out", scheduler=cluster.scheduler_address, progress=False)
    assert info["computed"] == 3 and info["ok"] == 3
    rows = _rows(tmp_path / "out")
    assert [r["clamp.preload"] for r in rows] == ["30.0", "50.0", "60.0"]
    assert all(r["status"] == "ok" for r in rows)


def test_scheduler_without_distributed(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "distributed", None)      # import distributed -> ImportError
    path = _sweep_file(tmp_path, {"rod.segments": [101]})
    from rodsim.cli import main
    assert main(["sweep", str(path), "--out", str(tmp_path / "o"), "--scheduler", "tcp://127.0.0.1:9",
                 "--quiet"]) == 2
    assert "needs the 'distributed' package" in capsys.readouterr().err


def test_a_point_is_keyed_by_the_scene_it_runs(monkeypatch):
    """The resume key hashes the resolved scene, defaults included: a value given equal to its default
    is the same point, and a changed default makes every point new (a resumed sweep reran the old
    model's points after rod.dispersion_correction became the default)."""
    from rodsim.scene import Rod
    base = {"rod": {"segments": 101}}
    default = point_key(base, {})
    assert point_key(base, {"rod.dispersion_correction": True}) == default
    assert point_key(base, {"rod.dispersion_correction": False}) != default
    monkeypatch.setattr(Rod.__init__, "__defaults__", (100, False))
    assert point_key(base, {}) == point_key(base, {"rod.dispersion_correction": False}) != default
    assert point_key(base, {"channel.h": -1.0}) != point_key(base, {"channel.h": -2.0})   # unresolvable


GUIDEWIRE = SCENARIOS / "coronary_guidewire.toml"       # [units]: channel.h, feed, ... in SI
QUICK = {"loading.steps": 6, "loading.feed": 4e-5, "solver.stability": False}   # feed in m: past first contact


def _sets(point):
    """The --set arguments of a point (TOML values)."""
    return [f"{k}={str(v).lower() if isinstance(v, bool) else repr(v)}" for k, v in point.items()]


@pytest.mark.parametrize("point", [dict(QUICK, **{"channel.h": 0.0006}),        # m, as in the file
                                   dict(QUICK, **{"solver.accuracy": 0.05, "loading.steps": 20})])
def test_a_point_runs_the_scene_rodsim_run_runs(point):
    """A sweep point on a base with [units] is `rodsim run BASE --set ...`: its values in the base's
    units (SI), the base's SI values converted, solver.accuracy resolved on the converted scene; the
    resume key is that scene's."""
    from rodsim.sweep import scene_key
    base = tomllib.loads(GUIDEWIRE.read_text())
    scene = load_scenario(GUIDEWIRE, _sets(point))
    assert scene.channel.h == pytest.approx(point.get("channel.h", 0.000822) / 0.04)
    assert point_key(base, point) == scene_key(scene)
    record = run_point(base, point)
    assert record["status"] == "ok", record["error"]
    assert record["curve"]["FA"] == simulate(scene).history["FA"].tolist()


def test_keys_in_si_behave_as_in_set():
    base = tomllib.loads(GUIDEWIRE.read_text())
    assert point_key(base, dict(QUICK, **{"channel.h": 0.000822})) == point_key(base, QUICK)   # the base's value
    # 0.02055 is the base's h in L: in metres it is half the length, as with --set
    record = run_point(base, {"channel.h": 0.02055})
    assert record["status"] == "failed" and "channel.h must be <= 0.2" in record["error"]
    with pytest.raises(ScenarioError, match=r"channel.h must be <= 0.2"):
        load_scenario(GUIDEWIRE, ["channel.h=0.02055"])
    # solver.accuracy replaces rod.segments: the same scene, the same point
    accurate = dict(QUICK, **{"solver.accuracy": 0.05})
    assert point_key(base, dict(accurate, **{"rod.segments": 333})) == point_key(base, accurate)


@pytest.mark.parametrize("workers", [0, -1, 1.5, True])
def test_run_sweep_refuses_bad_workers(tmp_path, workers):
    path = _sweep_file(tmp_path, {"rod.segments": [101]})
    with pytest.raises(SweepError, match="workers must be an integer >= 1"):
        run_sweep(path, tmp_path / "out", workers=workers, progress=False)
    assert not (tmp_path / "out").exists()
