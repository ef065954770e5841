"""Time the default scenario's whole load-unload cycle after compilation, and the compile time apart.

    python benchmarks/core_timing.py [--repeat 3] [--json benchmarks/results/core_timing.json]

Reports, from one run on this machine: the solve time of the default scenario (N = 100, 200 load
steps) for each relaxation method and mass (stability indicator off, then FIRE with it on, then FIRE
and Newton without the bending energy's dispersion correction, which is on by default), the best of
``--repeat`` runs, their ratios to the
default (FIRE, banded mass), the kernel compile time cold (empty Numba cache, in a subprocess)
and warm (cache filled), and each run's largest F_A error against the elastica along the branches it
took (rodsim.validation.followed_path_error: symmetric where the run is, the off-centre branch where
it is off centre). Machines are shared and noisy: compare the ratios, not absolute times.
"""
from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

import rodsim
from rodsim.validation import followed_path_error
from provenance import machine
from speed_accuracy import compile_seconds   # the same compile probe

ROOT = Path(__file__).resolve().parents[1]
VARIANTS = [("fire", "banded", False, True), ("kinetic", "banded", False, True), ("viscous", "banded", False, True),
            ("fire", "diagonal", False, True), ("newton", "banded", False, True), ("fire", "banded", True, True),
            ("fire", "banded", False, False), ("newton", "banded", False, False)]   # (method, mass, stability, dispersion)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--json", type=Path, default=ROOT / "benchmarks" / "results" / "core_timing.json")
    parser.add_argument("--variants", default="all", help="'default' to time only FIRE with the banded mass")
    args = parser.parse_args(argv)

    base = rodsim.load_scenario(ROOT / "scenarios" / "default.toml")
    rows = []
    for method, mass, stability, dispersion in (VARIANTS[:1] if args.variants == "default" else VARIANTS):
        scene = base.with_(**{"solver.method": method, "solver.mass": mass, "solver.stability": stability,
                              "rod.dispersion_correction": dispersion, "solver.allow_unconverged": True})
        best = None
        for _ in range(args.repeat):
            r = rodsim.simulate(scene)
            if best is None or r.timings["solve_s"] < best.timings["solve_s"]:
                best = r
        st = best.solver_stats
        rows.append({"method": method, "mass": mass, "stability": stability, "dispersion": dispersion,
                     "solve_s": best.timings["solve_s"],
                     "iterations_per_step": st["iterations_per_step"], "unconverged_steps": st["unconverged_steps"],
                     "retried_steps": st["retried_steps"], "FA_error": followed_path_error(best),
                     "load_steps": st["load_steps"], "max_strain": st["max_strain"]})
    ref = rows[0]["solve_s"]
    with tempfile.TemporaryDirectory() as cache:
        cold = compile_seconds(cache)
        warm = compile_seconds(cache)

    print(f"default scenario: N = {base.rod.segments}, {rows[0]['load_steps']} load steps, one core")
    print(f"{'method':9s} {'mass':9s} {'stability':9s} {'dispersion':10s} {'solve [s]':>10s} {'ratio':>7s} {'iter/step':>10s} "
          f"{'unconverged':>12s} {'retried':>8s} {'F_A error':>10s}")
    for row in rows:
        print(f"{row['method']:9s} {row['mass']:9s} {str(row['stability']):9s} {str(row['dispersion']):10s} "
              f"{row['solve_s']:10.3f} {row['solve_s'] / ref:7.2f} "
              f"{row['iterations_per_step']:10.0f} {row['unconverged_steps']:12d} {row['retried_steps']:8d} "
              f"{row['FA_error']:10.2e}")
    print(f"compile: cold {cold:.2f} s, warm (cached) {warm:.2f} s, cold/warm = {cold / warm:.1f}")
    print(f"targets: the cycle under 0.2 s after compilation, FIRE takes {ref:.3f} s; F_A within "
          f"0.3% of the elastica, FIRE's largest error {rows[0]['FA_error']:.2%}")
    plain = next((r for r in rows if not r["dispersion"] and r["method"] == "fire"), None)
    if plain is not None:
        print(f"  without rod.dispersion_correction: FIRE {plain['solve_s']:.3f} s, largest error {plain['FA_error']:.2%}")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"variants": rows, "compile_cold_s": cold, "compile_warm_s": warm,
                                             "machine": machine()}, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
