"""Time per load step of the default cycle against N, with the stability indicator on, against the
limit of a linear-time method.

    python benchmarks/linear_time.py [--segments 100 400 1000] [--methods fire newton] [--repeat 3]

Scene: scenarios/default.toml (200 load steps, indicator on as shipped) at rod.segments = N. For each
N, in this one process: the limit figure, 3 x (force evaluation + banded solve) per load step, each
timed as the median of a loop inside Numba (the force kernel, and the LDL^T factorization and
bordered solve of the stiffness band in the node heights with its two constraint rows); then, per
method, the solve time per load step with the indicator on and off (medians of ``--repeat`` runs),
iterations per step, failed runs, and the ratios: method / limit and indicator on / off. The log-log
slope of time per step against N is fitted over the N given. Writes
benchmarks/results/linear_time.json; prints the machine's load (``os.getloadavg``).
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time
from pathlib import Path

import numpy as np
from numba import njit

import rodsim
from rodsim.errors import RelaxationError
from rodsim.kernels import banded
from rodsim.kernels.forces import _generalized_forces, work_arrays
from rodsim.kernels.geometry import constraint_rows
from rodsim.kernels.stiffness import WZ, height_band, structured_stiffness, to_heights
from rodsim.solver import kernel_params

ROOT = Path(__file__).resolve().parents[1]
LOOPS = 200   # repetitions inside Numba per timing of the limit figure


@njit
def _time_forces(q, l, p, work, Q, loops):
    x, y, sn, cs, fx, fy, normal, wall, ycon, tfric, slip = work
    for _ in range(loops):
        _generalized_forces(q, l, p, None, None, x, y, sn, cs, fx, fy, normal, wall, ycon, tfric, slip, Q)


@njit
def _time_solve(Kz, P, rz, loops):
    m = Kz.shape[0]
    k = P.shape[0]
    dz = np.empty(m)
    S = np.empty((k, k))
    for _ in range(loops):
        A = Kz.copy()
        banded.factor(A, WZ)
        banded.bordered_solve(A, WZ, P, P, np.zeros((k, k)), rz, dz, S)


def _median_us(fn, *args) -> float:
    fn(*args, 1)   # compile
    samples = []
    for _ in range(7):
        t0 = time.perf_counter()
        fn(*args, LOOPS)
        samples.append((time.perf_counter() - t0) / LOOPS * 1e6)
    return statistics.median(samples)


def limit_us(scene) -> dict:
    """3 x (force evaluation + banded solve) at the scene's N, on a buckled shape touching a wall."""
    rod, _ = kernel_params(scene)
    n = rod.n
    s = (np.arange(n) + 0.5) / n
    q = np.zeros(n + 1)
    q[:n] = 0.3 * np.sin(2 * np.pi * s)
    l = float(np.sum(np.cos(q[:n])) ** -1 * n)   # the length at which x_B = 1 for these angles
    work = work_arrays(n)
    Q = np.empty(n + 1)
    forces = _median_us(_time_forces, q, l, rod, work, Q)
    parts = structured_stiffness(q, l, rod, work[6] != 0.0, work, None)
    Kz, _, _ = height_band(parts, n, l / n, work[3], rod.rigid_rot)
    jac = np.zeros((2, n + 1))
    k = constraint_rows(n, l / n, work[2], work[3], rod.rigid_y, jac)
    P = np.zeros((k, n + 1))
    for c in range(k):
        to_heights(n, l / n, work[3], jac[c], P[c])
    solve = _median_us(_time_solve, Kz, P, np.ones(n + 1))
    return {"force_us": forces, "banded_solve_us": solve, "limit_us_per_step": 3.0 * (forces + solve)}


def run_point(scene, repeat: int) -> dict:
    """Median solve time per load step (ms) of ``repeat`` runs, iterations per step, failure."""
    times, result = [], None
    for _ in range(repeat):
        try:
            result = rodsim.simulate(scene)
        except RelaxationError as exc:
            return {"failed": str(exc)}
        times.append(result.timings["solve_s"] / result.solver_stats["load_steps"] * 1e3)
    return {"failed": None, "ms_per_step": statistics.median(times),
            "iterations_per_step": result.solver_stats["iterations_per_step"],
            "retried_steps": result.solver_stats["retried_steps"], "jumps": len(result.solver_stats["jumps"]),
            "compile_s": result.timings["compile_s"]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--segments", type=int, nargs="+", default=[100, 200, 400, 800, 1600, 3200])
    ap.add_argument("--methods", nargs="+", default=["fire", "newton"])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "linear_time.json")
    args = ap.parse_args(argv)
    base = rodsim.load_scenario(ROOT / "scenarios" / "default.toml")
    load = os.getloadavg()
    print(f"load average at start: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    points = []
    for n in args.segments:
        scene = base.with_(**{"rod.segments": n})
        point = {"N": n, **limit_us(scene)}
        for method in args.methods:
            on = run_point(scene.with_(**{"solver.method": method}), args.repeat)
            off = run_point(scene.with_(**{"solver.method": method, "solver.stability": False}), args.repeat)
            point[method] = {"indicator_on": on, "indicator_off": off}
            if on["failed"] is None and off["failed"] is None:
                point[method]["x_limit"] = on["ms_per_step"] * 1e3 / point["limit_us_per_step"]
                point[method]["indicator_overhead"] = on["ms_per_step"] / off["ms_per_step"] - 1.0
            print(f"N={n:5d} {method:7s} on {on.get('ms_per_step', float('nan')):8.3f} ms/step "
                  f"off {off.get('ms_per_step', float('nan')):8.3f} "
                  f"it/step {on.get('iterations_per_step', float('nan')):7.1f} "
                  f"x limit {point[method].get('x_limit', float('nan')):7.1f} "
                  f"indicator +{100 * point[method].get('indicator_overhead', float('nan')):5.1f}% "
                  f"{'FAILED: ' + on['failed'] if on['failed'] else ''}{'FAILED off: ' + off['failed'] if off['failed'] else ''}")
        print(f"N={n:5d} limit {point['limit_us_per_step']:.1f} us/step (force {point['force_us']:.2f} us, "
              f"banded solve {point['banded_solve_us']:.2f} us)")
        points.append(point)
    slopes = {}
    for method in args.methods:
        ok = [(p["N"], p[method]["indicator_on"]["ms_per_step"]) for p in points if p[method]["indicator_on"]["failed"] is None]
        if len(ok) >= 2:
            slopes[method] = float(np.polyfit(np.log([o[0] for o in ok]), np.log([o[1] for o in ok]), 1)[0])
    print("slopes of time per step against N (indicator on):", {k: round(v, 3) for k, v in slopes.items()})
    record = {"scene": "scenarios/default.toml", "repeat": args.repeat, "load_average_start": load,
              "load_average_end": os.getloadavg(), "machine": platform.platform(), "cpus": os.cpu_count(),
              "points": points, "slopes": slopes}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.out.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(record, indent=1))
    tmp.replace(args.out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
