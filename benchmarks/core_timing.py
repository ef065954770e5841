"""Time the default scenario's whole load-unload cycle after compilation, and the compile time apart.

    python benchmarks/core_timing.py [--repeat 3] [--json benchmarks/results/core_timing.json]

Reports, from one run on this machine: the solve time of the default scenario (N = 100, 200 load
steps) for each relaxation method and mass (stability indicator off, then FIRE with it on, then FIRE
and Newton with the bending energy's dispersion correction), the best of ``--repeat`` runs, their ratios to the
default (FIRE, banded mass), the kernel compile time cold (empty Numba cache, in a subprocess)
and warm (cache filled), and each run's largest F_A error against the elastica along the branches it
took (rodsim.theory.followed_path_FA: symmetric where the run is, the off-centre branch where it is
off centre). Machines are shared and noisy: compare the ratios, not absolute times.
"""
from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

import numpy as np

import rodsim
from rodsim.theory import followed_path_FA
from speed_accuracy import compile_seconds   # the same compile probe

OFF_CENTRE = 0.1   # history "asymmetry" (in h) above which a step is on the off-centre branch


def elastica_error(result) -> float:
    """max |F_A / F_A,elastica - 1| over the run's load steps, along the branches it took."""
    h = result.history
    off = h["asymmetry"] > OFF_CENTRE
    x0 = [float(r.split(":")[1]) for r, o in zip(h["regions"], off) if o and r]
    side = 1 if x0 and np.mean(x0) > 0.5 else -1
    ref = followed_path_FA(result.scene.channel.h, h["dlA"], off, side)
    with np.errstate(invalid="ignore"):    # the straight rod at dlA = 0: 0 / 0
        return float(np.nanmax(np.abs(h["FA"] / ref - 1.0)))

ROOT = Path(__file__).resolve().parents[1]
VARIANTS = [("fire", "banded", False, False), ("kinetic", "banded", False, False), ("viscous", "banded", False, False),
            ("fire", "diagonal", False, False), ("newton", "banded", False, False), ("fire", "banded", True, False),
            ("fire", "banded", False, True), ("newton", "banded", False, True)]   # (method, mass, stability, dispersion)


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
                     "retried_steps": st["retried_steps"], "FA_error": elastica_error(best),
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
    print(f"targets (issue 5): the cycle under 0.2 s after compilation, FIRE takes {ref:.3f} s; F_A within "
          f"0.3% of the elastica, FIRE's largest error {rows[0]['FA_error']:.2%}")
    corrected = next((r for r in rows if r["dispersion"] and r["method"] == "fire"), None)
    if corrected is not None:
        print(f"  with rod.dispersion_correction: FIRE {corrected['solve_s']:.3f} s, largest error {corrected['FA_error']:.2%}")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"variants": rows, "compile_cold_s": cold, "compile_warm_s": warm}, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
