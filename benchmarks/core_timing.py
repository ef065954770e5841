"""Time the default scenario's whole load-unload cycle after compilation, and the compile time apart.

    python benchmarks/core_timing.py [--repeat 3] [--json benchmarks/results/core_timing.json]

Reports, from one run on this machine: the solve time of the default scenario (N = 100, 200 load
steps) for each relaxation method and mass (stability indicator off, then FIRE with it on), the best of ``--repeat`` runs, their ratios to the
default (FIRE, banded mass), and the kernel compile time cold (empty Numba cache, in a subprocess)
and warm (cache filled). Machines are shared and noisy: compare the ratios, not absolute times.
"""
from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

import rodsim
from speed_accuracy import compile_seconds   # the same compile probe

ROOT = Path(__file__).resolve().parents[1]
VARIANTS = [("fire", "banded", False), ("kinetic", "banded", False), ("viscous", "banded", False),
            ("fire", "diagonal", False), ("newton", "banded", False), ("fire", "banded", True)]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--json", type=Path, default=ROOT / "benchmarks" / "results" / "core_timing.json")
    parser.add_argument("--variants", default="all", help="'default' to time only FIRE with the banded mass")
    args = parser.parse_args(argv)

    base = rodsim.load_scenario(ROOT / "scenarios" / "default.toml")
    rows = []
    for method, mass, stability in (VARIANTS[:1] if args.variants == "default" else VARIANTS):
        scene = base.with_(**{"solver.method": method, "solver.mass": mass, "solver.stability": stability,
                              "solver.allow_unconverged": True})
        best = None
        for _ in range(args.repeat):
            r = rodsim.simulate(scene)
            if best is None or r.timings["solve_s"] < best.timings["solve_s"]:
                best = r
        st = best.solver_stats
        rows.append({"method": method, "mass": mass, "stability": stability, "solve_s": best.timings["solve_s"],
                     "iterations_per_step": st["iterations_per_step"], "unconverged_steps": st["unconverged_steps"],
                     "retried_steps": st["retried_steps"],
                     "load_steps": st["load_steps"], "max_strain": st["max_strain"]})
    ref = rows[0]["solve_s"]
    with tempfile.TemporaryDirectory() as cache:
        cold = compile_seconds(cache)
        warm = compile_seconds(cache)

    print(f"default scenario: N = {base.rod.segments}, {rows[0]['load_steps']} load steps, one core")
    print(f"{'method':9s} {'mass':9s} {'stability':9s} {'solve [s]':>10s} {'ratio':>7s} {'iter/step':>10s} {'unconverged':>12s} "
          f"{'retried':>8s}")
    for row in rows:
        print(f"{row['method']:9s} {row['mass']:9s} {str(row['stability']):9s} {row['solve_s']:10.3f} {row['solve_s'] / ref:7.2f} "
              f"{row['iterations_per_step']:10.0f} {row['unconverged_steps']:12d} {row['retried_steps']:8d}")
    print(f"compile: cold {cold:.2f} s, warm (cached) {warm:.2f} s, cold/warm = {cold / warm:.1f}")
    print(f"target 2 s for the cycle after compilation: FIRE takes {ref / 2.0:.2f} of it")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"variants": rows, "compile_cold_s": cold, "compile_warm_s": warm}, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
