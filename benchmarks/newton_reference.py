"""Newton against FIRE on every scenario: where the implicit static solve wins and where it fails.

    python benchmarks/newton_reference.py [--repeat 2] [--json benchmarks/results/newton_reference.json]

For each scenario in scenarios/ (stability indicator off, so both methods do the same work per step)
it runs FIRE (banded mass) and Newton and reports, from this one run: the solve-time ratio
Newton/FIRE (best of ``--repeat``), iterations per load step of each, the load steps where Newton
failed and was retried (from the last shape, then with FIRE: ``retries`` column), and the largest
difference in F_A between the two curves. A difference well above the tolerance means the two
methods left a bifurcation on different branches (Newton converges to unstable equilibria too);
the ``patterns equal`` column says whether their contact-pattern sequences agree.
Machines are shared and noisy: compare the ratios, not absolute times.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

import rodsim
from provenance import machine

ROOT = Path(__file__).resolve().parents[1]


def best_of(scene, repeat):
    runs = [rodsim.simulate(scene) for _ in range(repeat)]
    return min(runs, key=lambda r: r.timings["solve_s"])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=2)
    parser.add_argument("--json", type=Path, default=ROOT / "benchmarks" / "results" / "newton_reference.json")
    args = parser.parse_args(argv)

    rows = []
    for path in sorted((ROOT / "scenarios").glob("*.toml")):
        base = rodsim.load_scenario(path).with_(**{"solver.stability": False})
        fire = best_of(base.with_(**{"solver.method": "fire"}), args.repeat)
        newt = best_of(base.with_(**{"solver.method": "newton"}), args.repeat)
        fa, fn = fire.history["FA"], newt.history["FA"]
        rows.append({
            "scenario": path.stem, "segments": base.rod.segments, "load_steps": len(fa),
            "fire_s": fire.timings["solve_s"], "newton_s": newt.timings["solve_s"],
            "ratio": newt.timings["solve_s"] / fire.timings["solve_s"],
            "fire_iterations_per_step": fire.solver_stats["iterations_per_step"],
            "newton_iterations_per_step": newt.solver_stats["iterations_per_step"],
            "newton_retried_steps": newt.solver_stats["retried_steps"],
            "max_dFA_rel": float(np.max(np.abs(fn - fa)) / np.max(np.abs(fa))),
            "patterns_equal": bool(np.array_equal(fire.history["pattern"], newt.history["pattern"])),
        })

    print(f"{'scenario':22s} {'N':>4s} {'steps':>5s} {'Newton/FIRE':>11s} {'it/step F':>9s} {'it/step N':>9s} "
          f"{'N retried':>9s} {'max dFA':>9s} {'patterns':>8s}")
    for r in rows:
        print(f"{r['scenario']:22s} {r['segments']:4d} {r['load_steps']:5d} {r['ratio']:11.2f} "
              f"{r['fire_iterations_per_step']:9.0f} {r['newton_iterations_per_step']:9.1f} "
              f"{r['newton_retried_steps']:9d} {r['max_dFA_rel']:9.1e} {'equal' if r['patterns_equal'] else 'differ':>8s}")
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps({"rows": rows, "machine": machine()}, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
