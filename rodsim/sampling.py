"""Random physical scenes over the ranges below, as ``Scene.with_`` changes of
scenarios/default.toml (100 segments): h 0.01-0.15, wall friction mu1 0-0.5 (or none), clamp alpha
50..inf and beta 1..inf (log-uniform, or rigid), preload F1 20..inf, clamp mu 0.2-1, feed 1.5-12 h^2,
20-160 load steps, load only or a load-unload cycle, the stability indicator on or off, one of the
four methods. Drawn with numpy's default_rng(seed): the same seed gives the same scenes.
"""
from __future__ import annotations

import math

import numpy as np

METHODS = ("fire", "kinetic", "viscous", "newton")


def _log_uniform_or_inf(rng, low, high, p_inf=0.3):
    return math.inf if rng.random() < p_inf else float(math.exp(rng.uniform(math.log(low), math.log(high))))


def draw_scene(rng) -> dict:
    """One scene's overrides of scenarios/default.toml (dotted keys), drawn from the ranges above."""
    h = float(rng.uniform(0.01, 0.15))
    return {
        "channel.h": h,
        "walls.mu": float(rng.choice([0.0, rng.uniform(0.0, 0.5)])),
        "clamp.alpha": _log_uniform_or_inf(rng, 50.0, 1e5),
        "clamp.beta": _log_uniform_or_inf(rng, 1.0, 1e4),
        "clamp.preload": _log_uniform_or_inf(rng, 20.0, 2000.0),
        "clamp.mu": float(rng.uniform(0.2, 1.0)),
        "loading.feed": float(rng.uniform(1.5, 12.0)) * h * h,
        "loading.steps": int(rng.integers(20, 161)),
        "loading.unload": bool(rng.random() < 0.5),
        "solver.stability": bool(rng.random() < 0.5),
        "solver.method": str(rng.choice(METHODS)),
    }


def draw_scenes(n: int, seed: int) -> list[dict]:
    rng = np.random.default_rng(seed)
    return [draw_scene(rng) for _ in range(n)]
