"""Scaling: solve time against segment count and against load-step count, log-log slopes, peak memory.

    python benchmarks/scaling.py [--quick] [--repeat 2] [--no-rss]

Scene: the frictionless rigid-clamp load curve of benchmarks/speed_accuracy.py (h = 0.05, mirror
symmetry, feed 2.8 h^2), FIRE with the banded mass, tol 1e-7. (a) N = 50..800 at 28 load steps;
(b) N = 100 at 25..400 load steps over the same feed. For each point: the solve time after compilation
(best of ``--repeat``), iterations and force evaluations per load step, the time per force evaluation,
the error in F_A against the elastica (max over the load steps, and at the last step, 2.8 h^2: the max
depends on where the step grid falls after first contact, where F_A(Delta_lA) is steep), and peak memory two ways: the tracemalloc peak of one run in this
process (Python and NumPy allocations of the run itself) and the maximum resident set of a subprocess
(``resource.getrusage(RUSAGE_SELF).ru_maxrss`` after a warm-up run and after the run: the baseline of
the interpreter, NumPy, Numba and its cache, and the increase the run adds).

Slopes are least-squares fits of log(time) on log(N) (resp. log(steps)) with ``np.polyfit``; the time
slope splits into the slope of iterations per step and that of the cost per force evaluation.
Writes benchmarks/results/scaling.json and media/scaling.png; prints ratios measured in this one run.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

import rodsim
from rodsim.theory import elastica_curve

sys.path.insert(0, str(Path(__file__).resolve().parent))
from speed_accuracy import FEED_H2, H, STEPS, scene_for  # noqa: E402  (same scene as the chart)
from provenance import machine  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
TOL = 1e-7
SEGMENTS = [50, 100, 200, 400, 800]
STEP_COUNTS = [25, 50, 100, 200, 400]
N_STEPS_SWEEP = 100
QUICK_SEGMENTS = [50, 100, 200, 400]
QUICK_STEP_COUNTS = [25, 50, 100, 200]

RSS_PROBE = r"""
import resource, sys
sys.path.insert(0, {bench!r})
import rodsim
from speed_accuracy import scene_for
rodsim.simulate(scene_for("fire", "banded", 16, {tol!r}, steps=2))
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
rodsim.simulate(scene_for("fire", "banded", {n}, {tol!r}, steps={steps}))
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(base, peak)
"""


def rss_kib(n: int, steps: int) -> tuple[int, int]:
    """(baseline, peak) max resident set in KiB (Linux ru_maxrss units) of a fresh process running one case."""
    code = RSS_PROBE.format(bench=str(Path(__file__).resolve().parent), tol=TOL, n=n, steps=steps)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    base, peak = out.stdout.split()[-2:]
    return int(base), int(peak)


def run_case(n: int, steps: int, repeat: int, rss: bool) -> dict:
    scene = scene_for("fire", "banded", n, TOL, steps=steps)
    best = None
    times = []
    for _ in range(repeat):
        r = rodsim.simulate(scene)
        times.append(r.timings["solve_s"])
        if best is None or r.timings["solve_s"] < best.timings["solve_s"]:
            best = r
    tracemalloc.start()
    rodsim.simulate(scene)
    _, traced_peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    st = best.solver_stats
    th = elastica_curve(H, best.history["dlA"]).FA
    row = {"segments": n, "steps": steps, "solve_s": min(times), "solve_s_all": times,
           "per_step_ms": 1e3 * min(times) / st["load_steps"],
           "iterations_per_step": st["iterations_per_step"],
           "force_evaluations_per_step": st["force_evaluations"] / st["load_steps"],
           "us_per_force_evaluation": 1e6 * min(times) / st["force_evaluations"],
           "unconverged_steps": st["unconverged_steps"],
           "max_rel_error_FA": float(np.max(np.abs(best.history["FA"] / th - 1.0))),
           "rel_error_FA_end": float(abs(best.history["FA"][-1] / th[-1] - 1.0)),
           "tracemalloc_peak_MiB": traced_peak / 2**20}
    if rss:
        base, peak = rss_kib(n, steps)
        row["rss_baseline_MiB"], row["rss_peak_MiB"] = base / 1024, peak / 1024
        row["rss_increase_MiB"] = (peak - base) / 1024
    return row


def slope(x, y) -> float:
    return float(np.polyfit(np.log(x), np.log(y), 1)[0])


def fit(rows, xkey):
    x = [r[xkey] for r in rows]
    return {"time": slope(x, [r["solve_s"] for r in rows]),
            "iterations_per_step": slope(x, [r["iterations_per_step"] for r in rows]),
            "time_per_force_evaluation": slope(x, [r["us_per_force_evaluation"] for r in rows]),
            "tracemalloc_peak": slope(x, [r["tracemalloc_peak_MiB"] for r in rows]),
            "error_FA": slope(x, [r["max_rel_error_FA"] for r in rows]),
            "error_FA_end": slope(x, [r["rel_error_FA_end"] for r in rows])}


def plot(seg_rows, step_rows, slopes, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.ticker
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(14, 4.4))
    ax = axes[0]
    n = np.array([r["segments"] for r in seg_rows], float)
    t = np.array([r["solve_s"] for r in seg_rows])
    ax.loglog(n, t, "o-", color="C0", label=f"FIRE (banded), slope {slopes['segments']['time']:.2f}")
    for p, ls in ((1.0, ":"), (1.5, "--")):
        ax.loglog(n, t[0] * (n / n[0]) ** p, ls, color="0.5", lw=1, label=f"N^{p:g} from the first point")
    ax.set_xticks(n, [f"{int(v)}" for v in n])
    ax.xaxis.set_minor_locator(matplotlib.ticker.NullLocator())
    ax.set_xlabel("segments N")
    ax.set_ylabel("solve time [s]")
    ax.set_title(f"time against N ({STEPS} load steps, tol {TOL:g})")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)

    ax = axes[1]
    s = np.array([r["steps"] for r in step_rows], float)
    t = np.array([r["solve_s"] for r in step_rows])
    ax.loglog(s, t, "s-", color="C1", label=f"N = {N_STEPS_SWEEP}, slope {slopes['steps']['time']:.2f}")
    ax.loglog(s, t[0] * s / s[0], ":", color="0.5", lw=1, label="steps^1 from the first point")
    ax2 = ax.twinx()
    ax2.semilogx(s, [r["iterations_per_step"] for r in step_rows], "^--", color="C2", ms=4)
    ax2.set_ylabel("iterations per load step", color="C2")
    ax.set_xticks(s, [f"{int(v)}" for v in s])
    ax.xaxis.set_minor_locator(matplotlib.ticker.NullLocator())
    ax2.xaxis.set_minor_locator(matplotlib.ticker.NullLocator())
    ax.set_xlabel("load steps over the feed 2.8 h$^2$")
    ax.set_ylabel("solve time [s]")
    ax.set_title("time against load-step count")
    ax.legend(fontsize=8, loc="lower right")
    ax.grid(True, which="both", alpha=0.3)

    ax = axes[2]
    ax.loglog(n, [r["tracemalloc_peak_MiB"] for r in seg_rows], "o-", color="C3",
              label=f"tracemalloc peak of a run, slope {slopes['segments']['tracemalloc_peak']:.2f}")
    if "rss_peak_MiB" in seg_rows[0]:
        inc = max(r["rss_increase_MiB"] for r in seg_rows)
        ax.loglog(n, [r["rss_peak_MiB"] for r in seg_rows], "o--", color="C4",
                  label=f"process max RSS (the run adds at most {inc:.1f} MiB\nto the interpreter + NumPy + Numba peak)")
    ax.set_xticks(n, [f"{int(v)}" for v in n])
    ax.xaxis.set_minor_locator(matplotlib.ticker.NullLocator())
    ax.set_xlabel("segments N")
    ax.set_ylabel("MiB")
    ax.set_title(f"peak memory ({STEPS} load steps)")
    ax.legend(fontsize=7.5, loc="center right")
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="N <= 400 and steps <= 200 (< 1 min)")
    parser.add_argument("--repeat", type=int, default=3, help="runs per point; the best time is kept")
    parser.add_argument("--no-rss", action="store_true", help="skip the max-RSS subprocesses")
    parser.add_argument("--json", type=Path, default=None,
                        help="default benchmarks/results/scaling.json (_quick.json with --quick)")
    parser.add_argument("--figure", type=Path, default=None,
                        help="default media/scaling.png (with --quick: none unless given)")
    args = parser.parse_args(argv)
    if args.json is None:
        args.json = ROOT / "benchmarks" / "results" / ("scaling_quick.json" if args.quick else "scaling.json")
    if args.figure is None and not args.quick:
        args.figure = ROOT / "media" / "scaling.png"
    segments = QUICK_SEGMENTS if args.quick else SEGMENTS
    step_counts = QUICK_STEP_COUNTS if args.quick else STEP_COUNTS

    t_start = time.perf_counter()
    rodsim.simulate(scene_for("fire", "banded", 16, TOL, steps=2))       # load the kernels first
    seg_rows = [run_case(n, STEPS, args.repeat, not args.no_rss) for n in segments]
    step_rows = [run_case(N_STEPS_SWEEP, s, args.repeat, not args.no_rss) for s in step_counts]
    slopes = {"segments": fit(seg_rows, "segments"), "steps": fit(step_rows, "steps")}
    # local slopes between neighbours (is the growth steepening at large N?)
    local = [slope([a["segments"], b["segments"]], [a["solve_s"], b["solve_s"]]) for a, b in zip(seg_rows, seg_rows[1:])]

    cols = (f"{'solve ms':>9s} {'ms/step':>8s} {'iter/step':>9s} {'evals/step':>10s} {'us/eval':>8s} {'unconv':>6s} "
            f"{'err FA':>8s} {'at end':>8s} {'traced MiB':>10s}" + ("" if args.no_rss else f" {'RSS MiB':>8s} {'+RSS':>6s}"))

    def line(r, first):
        return (f"{1e3 * r['solve_s']:9.2f} {r['per_step_ms']:8.3f} {r['iterations_per_step']:9.1f} "
                f"{r['force_evaluations_per_step']:10.1f} {r['us_per_force_evaluation']:8.2f} {r['unconverged_steps']:6d} "
                f"{r['max_rel_error_FA']:8.1e} {r['rel_error_FA_end']:8.1e} {r['tracemalloc_peak_MiB']:10.2f}"
                + ("" if args.no_rss else f" {r['rss_peak_MiB']:8.1f} {r['rss_increase_MiB']:6.1f}")
                + f"   x{r['solve_s'] / first:.2f}")

    print(f"scaling: FIRE (banded), tol {TOL:g}, h = {H}, rigid clamp, frictionless, mirror, feed {FEED_H2} h^2, "
          f"best of {args.repeat}; x = time ratio to the first row, this run")
    print(f"\n(a) against segment count, {STEPS} load steps\n{'N':>5s} " + cols)
    for r in seg_rows:
        print(f"{r['segments']:5d} " + line(r, seg_rows[0]["solve_s"]))
    print(f"\n(b) against load-step count, N = {N_STEPS_SWEEP}\n{'steps':>5s} " + cols)
    for r in step_rows:
        print(f"{r['steps']:5d} " + line(r, step_rows[0]["solve_s"]))
    a, b = slopes["segments"], slopes["steps"]
    print(f"\nlog-log slopes (np.polyfit): time ~ N^{a['time']:.2f} (iterations per step ~ N^{a['iterations_per_step']:.2f}, "
          f"time per force evaluation ~ N^{a['time_per_force_evaluation']:.2f}; local slopes "
          + ", ".join(f"{x:.2f}" for x in local)
          + f"); error in F_A ~ N^{a['error_FA']:.2f} (max), N^{a['error_FA_end']:.2f} (at 2.8 h^2); traced peak memory ~ N^{a['tracemalloc_peak']:.2f}")
    print(f"                           time ~ steps^{b['time']:.2f} (iterations per step ~ steps^{b['iterations_per_step']:.2f}); "
          f"traced peak memory ~ steps^{b['tracemalloc_peak']:.2f}")
    # time at fixed accuracy: the error falls as N^e, so time against the accuracy target
    print("at a fixed accuracy target: time ~ error^" + " or error^".join(
        f"{a['time'] / a[k]:.2f} (N ~ error^{1 / a[k]:.2f}, {w})" for k, w in (("error_FA", "max error"), ("error_FA_end", "error at 2.8 h^2"))))
    print(f"target: time growing no faster than N^1.5; slope in this run {a['time']:.2f}")

    if args.figure is not None:
        plot(seg_rows, step_rows, slopes, args.figure)
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps({
        "scene": {"h": H, "feed_h2": FEED_H2, "clamp": "rigid", "walls_mu": 0.0, "symmetry": "mirror",
                  "method": "fire", "mass": "banded", "tol": TOL},
        "quick": args.quick, "repeat": args.repeat,
        "machine": machine(),
        "segments": seg_rows, "steps": step_rows, "slopes": slopes, "local_time_slopes_N": local,
        "benchmark_wall_s": time.perf_counter() - t_start}, indent=2))
    print(f"\nwrote {args.json}" + (f" and {args.figure}" if args.figure is not None else "")
          + f" ({time.perf_counter() - t_start:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
