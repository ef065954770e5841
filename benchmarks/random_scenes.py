"""Run N random physical scenes and report each one's outcome and iterations per load step.

    python benchmarks/random_scenes.py [--n 40] [--seed 0] [--method all|fire|kinetic|viscous|newton]
                                       [--out benchmarks/results/random_scenes.json]

Scenes are drawn by rodsim.sampling.draw_scenes (reproducible from the seed) from its ranges, on the
default scenario's rod (100 segments); tests/test_random_scenes.py runs the same scenes.
Each scene runs with the method drawn for it, or with the one given (``all``: every method).
The stdout table and the JSON list every run: outcome, seconds, iterations per step, the worst step's
iterations, sub-stepped and fallback steps.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

import rodsim
from rodsim.sampling import METHODS, draw_scenes
from provenance import machine

ROOT = Path(__file__).resolve().parent.parent


def run_scene(changes: dict) -> dict:
    """Simulate one scene; returns its record (outcome 'ok' or the error's class and message)."""
    scene = rodsim.load_scenario(ROOT / "scenarios" / "default.toml").with_(**changes)
    t0 = time.perf_counter()
    try:
        result = rodsim.simulate(scene)
    except rodsim.RelaxationError as exc:
        return {"outcome": "RelaxationError", "message": str(exc), "seconds": time.perf_counter() - t0}
    h, stats = result.history, result.solver_stats
    iters = h["iterations"]
    return {"outcome": "ok", "seconds": time.perf_counter() - t0,
            "iterations_per_step": float(stats["iterations_per_step"]),
            "worst_step_iterations": int(np.max(iters)),
            "substepped_steps": int(stats.get("substepped_steps", 0)),
            "fallback_steps": int(stats.get("fallback_steps", 0))}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=40)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--method", default=None, choices=("all",) + METHODS,
                    help="run every scene with this method (default: the one drawn for it)")
    ap.add_argument("--out", type=Path, default=None, help="write the records to this JSON file")
    args = ap.parse_args(argv)
    records = []
    for k, changes in enumerate(draw_scenes(args.n, args.seed)):
        methods = METHODS if args.method == "all" else [args.method or changes["solver.method"]]
        for method in methods:
            case = {**changes, "solver.method": method}
            rec = {"scene": k, "changes": case, **run_scene(case)}
            records.append(rec)
            desc = " ".join(f"{key}={v:.4g}" if isinstance(v, float) else f"{key}={v}"
                            for key, v in case.items())
            detail = (f"{rec['iterations_per_step']:8.0f} it/step  worst {rec['worst_step_iterations']:6d}  "
                      f"sub {rec['substepped_steps']:3d}  fallback {rec['fallback_steps']:3d}"
                      if rec["outcome"] == "ok" else rec["message"][:110])
            print(f"{k:3d} {rec['outcome']:15s} {rec['seconds']:7.1f} s  {detail}  | {desc}", flush=True)
    ok = [r for r in records if r["outcome"] == "ok"]
    print(f"\n{len(ok)} of {len(records)} completed", end="")
    if ok:
        worst = max(ok, key=lambda r: r["iterations_per_step"])
        print(f"; worst iterations per step {worst['iterations_per_step']:.0f} (scene {worst['scene']}, "
              f"{worst['changes']['solver.method']}); worst single step {max(r['worst_step_iterations'] for r in ok)}")
    print(f"load average {os.getloadavg()[0]:.2f}")
    if args.out:
        args.out.write_text(json.dumps({"n": args.n, "seed": args.seed, "method": args.method, "machine": machine(),
                                        "records": records}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
