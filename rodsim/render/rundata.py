"""Read a saved run directory (``history.csv``, ``shapes.npz``, ``summary.json``).

Everything is nondimensional, as written by the simulator: lengths in L, forces in EI/L^2,
angles in rad (see ``docs/model.md``); a scenario with ``[units]`` also has SI history columns
(``dlA [m]``, ``FA [N]``, ...) and ``scene["physical"]``.
"""
from __future__ import annotations

import csv
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

#: history columns kept as strings; every other column is read as numbers
STRING_COLUMNS = ("pattern", "B_state", "method", "regions")
#: history columns read as integers
INT_COLUMNS = ("step", "iterations", "substeps", "n_regions")
#: arrays ``shapes.npz`` must hold, each with one row per load step
SHAPE_ARRAYS = ("x", "y", "contact_x", "normal_force", "wall", "slipping", "theta_B", "B_slipping")


@dataclass(frozen=True)
class RunData:
    """One saved run.

    Attributes
    ----------
    history : dict of column name -> array (n_steps,), columns of ``history.csv`` by name;
        e.g. ``dlA``, ``dlB`` [L], ``FA``, ``PA``, ``FB`` [EI/L^2], ``pattern``, ``B_state`` (str).
    shapes : dict of array name -> array, from ``shapes.npz``: ``x``, ``y`` [L] and
        ``normal_force`` [EI/L^2] (n_steps, N+1), ``contact_x`` [L] (n_steps, N+1: where node j's contact
        force acts, the rod's fillet extremum, see kernels.forces.walls); ``wall`` int8 (+1 upper, -1 lower, 0 none),
        ``slipping`` bool (n_steps, N+1); ``theta_B`` [rad], ``B_slipping`` bool (n_steps,).
    scene : dict, ``summary.json``'s scene with numbers as float ("inf" -> inf), ``segments`` int.
    transitions : list of dict with keys ``step``, ``dlA``, ``FA``, ``from``, ``to``.
    path : the run directory, or None for data built in memory.
    name : the scenario's name (``summary.json``'s ``name``), or None.
    """

    history: dict[str, np.ndarray]
    shapes: dict[str, np.ndarray]
    scene: dict[str, Any]
    transitions: list[dict[str, Any]] = field(default_factory=list)
    path: Path | None = None
    name: str | None = None

    @classmethod
    def from_summary(cls, history: dict, shapes: dict, summary: dict, path: Path | None = None) -> "RunData":
        """A run from its history columns, shapes and ``summary.json`` contents (as written, or as
        :meth:`rodsim.Result.summary` returns them), checking that they agree on the number of steps."""
        missing = [name for name in SHAPE_ARRAYS if name not in shapes]
        if missing:
            raise ValueError(f"{path or 'run'}: shapes.npz lacks arrays {missing}")
        n_steps = len(history["step"])
        for name in SHAPE_ARRAYS:
            if len(shapes[name]) != n_steps:
                raise ValueError(f"{path or 'run'}: shapes.npz[{name!r}] has {len(shapes[name])} steps, "
                                 f"history.csv has {n_steps}")
        return cls(history=history, shapes=shapes, scene=_scene(summary["scene"]),
                   transitions=list(summary.get("transitions", [])), path=path, name=summary.get("name"))

    @property
    def physical(self) -> bool:
        """True when the history has SI columns (the scenario had ``[units]``)."""
        return "dlA [m]" in self.history

    @property
    def n_steps(self) -> int:
        """Number of load steps (rows of the history)."""
        return len(self.history["step"])

    @property
    def h(self) -> float:
        """Channel half-width h [L]."""
        return self.scene["h"]

    @property
    def FBmax(self) -> float:
        """Friction capacity of the clamp F_Bmax [EI/L^2] (inf if it never slips)."""
        return self.scene.get("FBmax", float("inf"))

    def step_index(self, step: int) -> int:
        """Row index of the history row whose ``step`` column equals ``step``."""
        hits = np.flatnonzero(self.history["step"] == step)
        if hits.size == 0:
            raise KeyError(f"no history row with step == {step}")
        return int(hits[0])


def _column(name: str, values: list[str]) -> np.ndarray:
    if name in STRING_COLUMNS:
        return np.array(values, dtype=str)
    try:
        numbers = np.array([float(v) if v != "" else np.nan for v in values])
    except ValueError:
        return np.array(values, dtype=str)
    return numbers.astype(np.int64) if name in INT_COLUMNS else numbers


def read_history(path: str | Path) -> dict[str, np.ndarray]:
    """Read ``history.csv`` into a dict of column name -> array, columns found by header name."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise ValueError(f"{path}: no load steps")
    return {name: _column(name, [row[name] for row in rows]) for name in rows[0]}


def _scene(raw: dict[str, Any]) -> dict[str, Any]:
    scene = {}
    for key, value in raw.items():
        try:
            scene[key] = float(value)  # also turns "inf" into inf
        except (TypeError, ValueError):
            scene[key] = value
    if "segments" in scene:
        scene["segments"] = int(scene["segments"])
    return scene


def load_run(run_dir: str | Path) -> RunData:
    """Load the run saved in ``run_dir``; raise ValueError if its files disagree on n_steps."""
    run_dir = Path(run_dir)
    history = read_history(run_dir / "history.csv")
    with np.load(run_dir / "shapes.npz") as npz:
        shapes = {name: npz[name] for name in npz.files}
    summary = json.loads((run_dir / "summary.json").read_text())
    return RunData.from_summary(history, shapes, summary, path=run_dir)
