"""Scenario files (TOML) and ``--set section.key=value`` overrides."""
from __future__ import annotations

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


def load_scenario(path, overrides=()) -> Scene:
    """Read a scenario file and apply overrides (``["section.key=value", ...]``, in the file's units);
    returns the Scene (nondimensional, with its units), with ``solver.accuracy`` resolved (rodsim.accuracy)."""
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
    for text in overrides:
        key, value = parse_override(text)
        section, _, name = key.partition(".")
        table = data.setdefault(section, {})
        if not isinstance(table, dict):
            raise ScenarioError(f"[{section}] must be a table of keys")
        table[name] = value
    return resolve(scene_from_dict(to_nondimensional(data)))
