"""Scenario files (TOML) and ``--set section.key=value`` overrides.

One route leads from a scenario table to a Scene, :func:`scene_from_table`: the table as parsed from
the file, plus dotted-key overrides, both in the file's units (SI for the keys of
:data:`rodsim.scene.PHYSICAL_KEYS` when the table has ``[units]``), converted to nondimensional values,
validated, and resolved for ``solver.accuracy`` (rodsim.accuracy). ``rodsim run``
(:func:`load_scenario`), ``rodsim sweep`` (each point, and its resume key) and the Python API take it.
"""
from __future__ import annotations

import copy
import tomllib
from pathlib import Path

from .accuracy import resolve
from .errors import ScenarioError
from .scene import Scene, scene_from_dict, to_nondimensional


def parse_override(text: str) -> tuple[str, object]:
    """``"channel.h=0.02"`` -> ``("channel.h", 0.02)``; the value is read as a TOML value (so ``inf``,
    ``true``, ``"fire"`` work), or kept as a bare string if it is not one."""
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or "." not in key:
        raise ScenarioError(f"--set expects section.key=value, got {text!r}")
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    return key, value


def scene_from_table(table: dict, overrides: dict | None = None) -> Scene:
    """The Scene of a scenario table (``{section: {key: value}}``, as parsed from a TOML file) with
    ``overrides`` (``{"section.key": value}``), both in the table's units: with ``[units]`` (given in
    the table or in the overrides) the keys of PHYSICAL_KEYS are in SI, as in the file. Returns the
    nondimensional scene with its units, ``solver.accuracy`` resolved; ``table`` is not modified.
    Raises ScenarioError naming the parameter."""
    if not isinstance(table, dict):
        raise ScenarioError("a scenario must be a table of sections")
    data = copy.deepcopy(table)
    for key, value in (overrides or {}).items():
        section, dot, name = key.partition(".")
        if not dot or not name:
            raise ScenarioError(f"an override key must be section.key, got {key!r}")
        part = data.setdefault(section, {})
        if not isinstance(part, dict):
            raise ScenarioError(f"[{section}] must be a table of keys")
        part[name] = value
    return resolve(scene_from_dict(to_nondimensional(data)))


def load_scenario(path, overrides=()) -> Scene:
    """Read a scenario file and apply overrides (``["section.key=value", ...]``, in the file's units);
    returns the Scene of :func:`scene_from_table` (nondimensional, with its units, ``solver.accuracy``
    resolved)."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ScenarioError(f"cannot read scenario {path}: {exc.strerror}") from None
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"scenario {path} is not UTF-8 text (byte {exc.start})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"scenario {path} is not valid TOML: {exc}") from None
    return scene_from_table(data, dict(parse_override(text) for text in overrides))
