"""Parameter sweeps: ``rodsim sweep SWEEP.toml --out DIR [--workers N] [--scheduler ADDRESS]``.

The sweep file (TOML; these names are a contract other tools read)::

    base = "default.toml"                  # scenario file, relative to the sweep file
    [grid]                                 # dotted scenario keys -> lists; the sweep is their product
    "channel.h" = [0.03, 0.05]
    "walls.mu" = [0.0, 0.2]
    [[points]]                             # optional explicit points (tables of dotted keys)
    "channel.h" = 0.08
    "loading.feed" = 0.0192

A point runs the scene ``rodsim run BASE --set key=value ...`` runs (rodsim.scenario.scene_from_table):
its values are in the base scenario's units (SI for the keys of rodsim.scene.PHYSICAL_KEYS when the
base has ``[units]``), and ``solver.accuracy`` is resolved per point.

Output directory::

    DIR/points/<key>.json   one file per finished point (ok or failed), written atomically as it
                            completes; <key> is a stable hash of the scene the point resolves to
                            (point_key)
    DIR/results.csv         one row per point, rebuilt atomically from DIR/points at the end: the swept
                            keys (named as in the file), ``status`` (ok, failed), ``error``, the metric
                            columns of :data:`rodsim.metrics.COLUMNS`, ``key``, ``elapsed_s``

Resuming: a restarted sweep skips every point whose file exists and computes only the rest; points
are deduplicated by key, so no row is lost or repeated. A point that raises (ScenarioError,
RelaxationError, ...) is recorded as failed with its error and does not stop the sweep.

Execution: locally a process pool (``workers``, default the machine's cores; 1 runs in-process); with
``scheduler`` (an address, or a ``distributed.Client``) on a Dask distributed cluster. Workers get the
base scenario as a parsed table, not a path, so they need rodsim installed but not the files.
"""
from __future__ import annotations

import csv
import hashlib
import io
import itertools
import json
import math
import os
import sys
import time
import tomllib
import uuid
from dataclasses import dataclass, field
from pathlib import Path

from .outdir import prepare_sweep_dir
from .result import _jsonable

STATUS_COLUMNS = ["status", "error"]
TAIL_COLUMNS = ["key", "elapsed_s"]


class SweepError(ValueError):
    """Invalid sweep file or execution setup; the message says what."""


@dataclass
class Sweep:
    """A parsed sweep: the base scenario (parsed TOML), the swept keys (file order) and the points."""
    path: Path
    base_path: Path
    base: dict
    keys: list
    points: list = field(default_factory=list)

    def key_of(self, point: dict) -> str:
        return point_key(self.base, point)


def _canonical(value):
    if isinstance(value, float):
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, dict):
        return {k: _canonical(v) for k, v in sorted(value.items())}
    if isinstance(value, list):
        return [_canonical(v) for v in value]
    return value


def point_key(base: dict, point: dict) -> str:
    """A stable hash (16 hex digits) of the scene a point runs, the one run_point builds
    (rodsim.scenario.scene_from_table: the point's values in the base's units, solver.accuracy
    resolved), with every setting, defaults included (so a resumed sweep does not reuse points
    computed under a default that has since changed, and a value given explicitly equal to its
    default, or one that solver.accuracy replaces, is the same point); a point that does not
    resolve (ScenarioError) is keyed by the table and its values."""
    from .errors import ScenarioError
    from .scenario import scene_from_table
    try:
        return scene_key(scene_from_table(base, point))
    except ScenarioError:
        return _hash({"base": base, "point": dict(point)})


def scene_key(scene) -> str:
    """A stable hash (16 hex digits) of every setting of a Scene: the resume key of a point that runs it."""
    return _hash({"scene": scene.to_dict()})


def _hash(what: dict) -> str:
    text = json.dumps(_canonical(what), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def load_sweep(path) -> Sweep:
    """Read a sweep file (see the module docstring); raises :class:`SweepError`."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise SweepError(f"cannot read sweep file {path}: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        raise SweepError(f"sweep file {path} is not valid TOML: {exc}") from None
    unknown = set(data) - {"base", "grid", "points"}
    if unknown:
        raise SweepError(f"sweep file {path}: unknown entries {', '.join(sorted(unknown))} (known: base, grid, points)")
    if not isinstance(data.get("base"), str):
        raise SweepError(f"sweep file {path}: 'base' (path of a scenario file) is required")
    base_path = (path.parent / data["base"]).resolve()
    try:
        base = tomllib.loads(base_path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise SweepError(f"sweep file {path}: cannot read base scenario {base_path}: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        raise SweepError(f"base scenario {base_path} is not valid TOML: {exc}") from None
    grid = data.get("grid", {})
    if not isinstance(grid, dict):
        raise SweepError("[grid] must be a table of dotted keys -> lists")
    for k, v in grid.items():
        if "." not in k:
            raise SweepError(f"[grid] key {k!r} must be a dotted scenario key, section.key")
        if not isinstance(v, list) or not v:
            raise SweepError(f"[grid] {k} must be a non-empty list of values")
    explicit = data.get("points", [])
    if not isinstance(explicit, list) or not all(isinstance(p, dict) for p in explicit):
        raise SweepError("points must be an array of tables ([[points]])")
    keys = list(grid)
    for p in explicit:
        for k in p:
            if "." not in k:
                raise SweepError(f"[[points]] key {k!r} must be a dotted scenario key, section.key")
            if k not in keys:
                keys.append(k)
    points = [dict(zip(grid, combo)) for combo in itertools.product(*grid.values())] if grid else []
    points += [dict(p) for p in explicit]
    if not points:
        raise SweepError(f"sweep file {path} has no points: give [grid] and/or [[points]]")
    seen, unique = set(), []
    for p in points:                       # the same point twice is computed and listed once
        key = point_key(base, p)
        if key not in seen:
            seen.add(key)
            unique.append(p)
    return Sweep(path=path, base_path=base_path, base=base, keys=keys, points=unique)


def run_point(base: dict, point: dict) -> dict:
    """Simulate one point (base scenario table + dotted-key values in its units, the scene of
    rodsim.scenario.scene_from_table, as ``rodsim run BASE --set ...``); never raises for a failed run.

    Returns ``{status, error, metrics, curve, elapsed_s}``; ``curve`` holds the Delta_lA, Delta_lB,
    F_A columns and B_state of the history (for plots without rerunning)."""
    from .errors import RelaxationError, ScenarioError
    from .metrics import compute
    from .scenario import scene_from_table
    from .solver import simulate

    t0 = time.perf_counter()
    try:
        result = simulate(scene_from_table(base, point))
        metrics = compute(result)
        h = result.history
        curve = {"dlA": h["dlA"].tolist(), "dlB": h["dlB"].tolist(), "FA": h["FA"].tolist(),
                 "B_state": [str(s) for s in h["B_state"]], "pattern": [str(s) for s in h["pattern"]]}
        status, error = "ok", ""
    except (ScenarioError, RelaxationError) as exc:
        metrics, curve, status, error = {}, None, "failed", f"{type(exc).__name__}: {exc}"
    except Exception as exc:              # a bug in one point must not lose the other points
        metrics, curve, status, error = {}, None, "failed", f"{type(exc).__name__}: {exc}"
    return _jsonable({"status": status, "error": error, "metrics": metrics, "curve": curve,
                      "elapsed_s": time.perf_counter() - t0, "pid": os.getpid()})


def _write_atomic(path: Path, text: str):
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.tmp")
    with open(tmp, "w", encoding="utf-8") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def _save(points_dir: Path, key: str, point: dict, record: dict, run_id: str):
    record = dict(record, key=key, point=_jsonable(point), run_id=run_id, finished_at=time.time())
    _write_atomic(points_dir / f"{key}.json", json.dumps(record) + "\n")


def load_records(out_dir) -> dict:
    """All point files of a sweep directory: key -> record (unreadable or partial files are skipped)."""
    records = {}
    for f in sorted(Path(out_dir, "points").glob("*.json")):
        try:
            rec = json.loads(f.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        records[f.stem] = rec
    return records


def _cell(v):
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ("inf" if v > 0 else ("-inf" if v < 0 else "nan"))
    return str(v)


def write_table(sweep: Sweep, out_dir) -> Path:
    """Rebuild ``results.csv`` from the point files, in the sweep's order, atomically; points not yet
    computed are left out. Returns the path."""
    from .metrics import COLUMNS, flatten

    out_dir = Path(out_dir)
    records = load_records(out_dir)
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(sweep.keys + STATUS_COLUMNS + COLUMNS + TAIL_COLUMNS)
    for point in sweep.points:
        key = sweep.key_of(point)
        rec = records.get(key)
        if rec is None:
            continue
        metrics = flatten(rec.get("metrics") or {})
        row = [_cell(point.get(k)) for k in sweep.keys] + [rec["status"], rec.get("error", "")]
        row += [_cell(metrics[c]) for c in COLUMNS] + [key, _cell(rec.get("elapsed_s"))]
        writer.writerow(row)
    path = out_dir / "results.csv"
    _write_atomic(path, buf.getvalue())
    return path


def _client(scheduler):
    try:
        import distributed
    except ImportError:
        raise SweepError("--scheduler needs the 'distributed' package: pip install 'rodsim[cluster]'") from None
    if isinstance(scheduler, distributed.Client):
        return scheduler, False
    try:
        return distributed.Client(scheduler, timeout="20s"), True
    except (OSError, TimeoutError) as exc:
        raise SweepError(f"cannot connect to the Dask scheduler at {scheduler}: {exc}") from None


def run_sweep(sweep_file, out_dir, workers=None, scheduler=None, progress=True) -> dict:
    """Run (or resume) a sweep; returns ``{points, computed, skipped, ok, failed, table, run_id}``.

    ``workers``: local processes (default ``os.cpu_count()``; 1 computes in this process; < 1 raises
    SweepError). ``scheduler``: a Dask scheduler address (or a ``distributed.Client``) instead of local
    processes.
    """
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise SweepError(f"workers must be an integer >= 1 (or None: all cores), got {workers!r}")
    sweep = load_sweep(sweep_file) if not isinstance(sweep_file, Sweep) else sweep_file
    out_dir = Path(out_dir)
    points_dir = prepare_sweep_dir(out_dir) / "points"     # a new, empty or previous sweep directory
    points_dir.mkdir(exist_ok=True)
    for stale in points_dir.glob(".*.tmp"):      # left by a killed sweep mid-write
        stale.unlink(missing_ok=True)
    run_id = uuid.uuid4().hex[:12]
    done = load_records(out_dir)
    todo = [(sweep.key_of(p), p) for p in sweep.points if sweep.key_of(p) not in done]
    skipped = len(sweep.points) - len(todo)

    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(sweep.points), initial=skipped, desc="sweep points", unit="pt", file=sys.stderr)

    def finished(key, point, record):
        _save(points_dir, key, point, record, run_id)
        if bar is not None:
            bar.update(1)

    try:
        if todo and scheduler is not None:
            client, own = _client(scheduler)
            try:
                import distributed
                futures = {client.submit(run_point, sweep.base, p, key=f"rodsim-point-{k}-{run_id}", pure=False): (k, p)
                           for k, p in todo}
                for fut in distributed.as_completed(futures):
                    k, p = futures[fut]
                    try:
                        record = fut.result()
                    except Exception as exc:       # the worker died or the task could not run
                        record = {"status": "failed", "error": f"{type(exc).__name__}: {exc}", "metrics": {},
                                  "curve": None, "elapsed_s": None}
                    finished(k, p, record)
            finally:
                if own:
                    client.close()
        elif todo:
            workers = workers or os.cpu_count() or 1
            if workers == 1:
                for k, p in todo:
                    finished(k, p, run_point(sweep.base, p))
            else:
                from concurrent.futures import ProcessPoolExecutor, as_completed
                with ProcessPoolExecutor(max_workers=min(workers, len(todo))) as pool:
                    futures = {pool.submit(run_point, sweep.base, p): (k, p) for k, p in todo}
                    try:
                        for fut in as_completed(futures):
                            k, p = futures[fut]
                            try:
                                record = fut.result()
                            except Exception as exc:   # a worker process died (BrokenProcessPool)
                                record = {"status": "failed", "error": f"{type(exc).__name__}: {exc}",
                                          "metrics": {}, "curve": None, "elapsed_s": None}
                            finished(k, p, record)
                    except BaseException:
                        for fut in futures:
                            fut.cancel()
                        raise
    finally:
        if bar is not None:
            bar.close()
    table = write_table(sweep, out_dir)
    records = load_records(out_dir)
    statuses = [records[sweep.key_of(p)]["status"] for p in sweep.points if sweep.key_of(p) in records]
    return {"points": len(sweep.points), "computed": len(todo), "skipped": skipped,
            "ok": statuses.count("ok"), "failed": statuses.count("failed"), "table": str(table),
            "run_id": run_id}
