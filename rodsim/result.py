"""The result of a run, and the run directory it writes (completely or not at all).

Directory contract (read by rodsim.render and other tools):
``history.csv`` one row per load step (columns: :data:`HISTORY_COLUMNS`), ``shapes.npz`` (``x``, ``y``,
``contact_x``, ``normal_force``, ``wall``, ``slipping``: steps x nodes; ``theta_B``, ``B_slipping``: steps),
``summary.json`` (``name`` of the scenario, ``scenario`` as run, ``scene`` derived values, ``transitions``,
``metrics`` (rodsim.metrics), ``timings``, ``solver``, ``status``), ``curves.png`` when plotted, and the
marker ``.rodsim.json`` that makes it a run directory (rodsim.outdir).
"""
from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .metrics import compute as compute_metrics
from .outdir import staged_run_dir

HISTORY_COLUMNS = ["step", "dlA", "dlB", "FA", "PA", "FB", "PB", "pattern", "B_state", "max_penetration",
                   "residual", "iterations", "converged", "relaxations", "retries", "substeps",
                   "method", "fallback", "max_strain", "energy", "work_A",
                   "wall_work", "clamp_work", "asymmetry", "jump", "stability", "n_regions", "regions"]


def _jsonable(value):
    """inf -> "inf" (JSON has no infinity), numpy scalars -> Python."""
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (np.floating, float)):
        value = float(value)
        return value if math.isfinite(value) else ("inf" if value > 0 else "-inf")
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


@dataclass
class Result:
    """What :func:`rodsim.simulate` returns: the scene, the per-step history (column -> array), the
    shapes (name -> array), the pattern transitions, timings (``compile_s`` apart from ``solve_s``),
    solver statistics, and the scenario's ``name`` (its file's stem; the curves' title), if known."""
    scene: object
    history: dict
    shapes: dict
    transitions: list
    timings: dict
    solver_stats: dict
    name: str | None = None

    def summary(self) -> dict:
        c = self.scene.clamp
        u = self.scene.units
        scene = {"h": self.scene.channel.h, "alpha": c.alpha, "beta": c.beta, "F1": c.preload,
                 "mu_B": c.mu, "mu1": self.scene.walls.mu, "FBmax": c.FBmax,
                 "segments": self.scene.rod.segments, "line_length": self.scene.line_length, "EI": u.EI, "L": u.L}
        if u.physical:
            scene["physical"] = {"h [m]": self.scene.channel.h * u.L, "FBmax [N]": c.FBmax * u.force,
                                 "alpha [N/m]": c.alpha * u.EI / u.L ** 3, "beta [N m/rad]": c.beta * u.EI / u.L,
                                 "feed [m]": self.scene.loading.feed * u.L, "force unit EI/L^2 [N]": u.force}
        return _jsonable({"status": "complete", "name": self.name, "scenario": self.scene.to_dict(), "scene": scene,
                          "transitions": self.transitions, "metrics": compute_metrics(self.history, self.scene),
                          "timings": self.timings, "solver": self.solver_stats})

    def columns(self) -> dict:
        """The history's columns, and, for a scene in physical units, the same quantities in SI
        (named with their unit, e.g. ``FA [N]``)."""
        cols = {name: self.history[name] for name in HISTORY_COLUMNS}
        u = self.scene.units
        if u.physical:
            for name, unit, scale in (("dlA", "m", u.L), ("dlB", "m", u.L), ("FA", "N", u.force),
                                      ("PA", "N", u.force), ("FB", "N", u.force), ("PB", "N", u.force),
                                      ("energy", "J", u.EI / u.L), ("work_A", "J", u.EI / u.L)):
                cols[f"{name} [{unit}]"] = np.asarray(self.history[name], dtype=float) * scale
        return cols

    def history_csv(self) -> str:
        cols = self.columns()
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(list(cols))
        for k in range(len(self.history["step"])):
            row = []
            for col in cols:
                v = cols[col][k]
                if isinstance(v, (np.floating, float)):
                    row.append(repr(float(v)))
                elif isinstance(v, (np.bool_, bool)):
                    row.append("true" if v else "false")
                else:
                    row.append(str(v))
            writer.writerow(row)
        return buf.getvalue()

    def write(self, out_dir, plot: bool = True, *, inputs: Iterable = (), replace: bool = False) -> Path:
        """Write the run directory ``out_dir``, completely or not at all: the files go to a staging
        directory beside it, renamed to ``out_dir`` when complete. An existing ``out_dir`` is replaced
        only when it holds a previous run and nothing else, or with ``replace``; never when it holds one
        of ``inputs`` (the files the run read). Raises :class:`rodsim.outdir.OutputError` otherwise."""
        with staged_run_dir(out_dir, inputs, replace) as stage:
            (stage / "history.csv").write_text(self.history_csv())
            np.savez_compressed(stage / "shapes.npz", **self.shapes)
            summary = self.summary()
            (stage / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
            if plot:
                from .render import RunData, plot_curves
                plot_curves(RunData.from_summary(self.columns(), self.shapes, summary), stage / "curves.png")
        return Path(out_dir)
