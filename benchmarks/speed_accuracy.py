"""Speed against accuracy: error in F_A against the exact elastica versus solve time, per relaxation method.

    python benchmarks/speed_accuracy.py [--quick] [--repeat 2] [--no-cold-compile]

Scenes: the frictionless rigid-clamp load curve of tests/test_validation.py (h = 0.05, mirror symmetry,
feed 2.8 h^2 in 28 load steps: free buckling and symmetric point contact, where the elastica is exact),
and a friction cycle (the same rod and channel with wall friction mu1 = 0.2, B stuck: 28 load steps up
to 2.8 h^2 and 28 back, against the elastica with friction, which tracks stick and slip of the contact
incrementally; tests/test_validation_friction.py).
For each method and mass (FIRE, kinetic damping, adaptive viscous damping with the banded mass, FIRE with
the classical diagonal mass, Newton (its mass only matters for the FIRE it falls back on; steps retried
so are counted in ``retried_steps``)), each segment count and each tolerance it records the max relative error
in F_A against ``rodsim.theory.elastica_curve`` over the load steps, the solve time after compilation
(``result.timings["solve_s"]``, best of ``--repeat``), the in-process compile time of the first run of
each variant (``compile_s``: Numba cache load), the cold and cached compile time in subprocesses, the
iterations and force evaluations per load step and the unconverged steps (``solver.allow_unconverged
= true``, so failures show as counts; a diverged relaxation is recorded as failed).

Writes benchmarks/results/speed_accuracy.json (``rows``, ``pareto``: the frictionless curve;
``friction_rows``, ``friction_pareto``: the cycle) and media/speed_accuracy.png (error against time,
log-log, one panel per scene, one line per method and tolerance along the segment count, the Pareto
fronts marked), prints the tables, time ratios to FIRE (banded) from this one run, and a
recommendation derived from the data.
Machines are shared and noisy: compare the ratios, not absolute times. No timing asserts anywhere.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import rodsim
from rodsim.render.atomic import atomic_path
from rodsim.theory import elastica_curve
from provenance import machine

ROOT = Path(__file__).resolve().parents[1]
H = 0.05
FEED_H2 = 2.8
STEPS = 28
VARIANTS = [("fire", "banded"), ("kinetic", "banded"), ("viscous", "banded"), ("fire", "diagonal"),
            ("newton", "banded")]
SEGMENTS = [25, 50, 100, 200, 400]
TOLS = [1e-5, 1e-6, 1e-7]
QUICK_SEGMENTS = [25, 50, 100, 200]
QUICK_TOLS = [1e-5, 1e-7]
# the classical diagonal mass is the slow one (iterations grow with N); the brief allows fewer counts
DIAGONAL_MAX_SEGMENTS = 400
TARGETS = [3e-2, 1e-2, 3e-3, 1.5e-3, 6e-4]
MU1 = 0.2          # wall friction of the friction cycle
COMPILE_PROBE = ("import rodsim; r = rodsim.simulate(rodsim.Scene(loading=rodsim.Loading(feed=0.005, steps=2))); "
                 "print(r.timings['compile_s'])")


def scene_for(method: str, mass: str, n: int, tol: float, steps: int = STEPS) -> rodsim.Scene:
    return rodsim.Scene(channel=rodsim.Channel(H), rod=rodsim.Rod(n),
                        loading=rodsim.Loading(feed=FEED_H2 * H * H, steps=steps, unload=False),
                        solver=rodsim.Solver(method=method, mass=mass, tol=tol, symmetry="mirror",
                                             allow_unconverged=True),
                        contact=rodsim.Contact.for_segments(n))


def friction_scene_for(method: str, mass: str, n: int, tol: float) -> rodsim.Scene:
    """The friction cycle: the rod and channel of :func:`scene_for` with wall friction MU1, loaded to
    FEED_H2 h^2 in STEPS and unloaded in as many (no mirror restriction, as in the friction tests)."""
    return rodsim.Scene(channel=rodsim.Channel(H), rod=rodsim.Rod(n), walls=rodsim.Walls(mu=MU1),
                        loading=rodsim.Loading(feed=FEED_H2 * H * H, steps=STEPS, unload=True),
                        solver=rodsim.Solver(method=method, mass=mass, tol=tol, allow_unconverged=True),
                        contact=rodsim.Contact.for_segments(n))


def compile_seconds(cache_dir: str) -> float:
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    out = subprocess.run([sys.executable, "-c", COMPILE_PROBE], env=env, capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def measure(method, mass, n, tol, repeat, theory_FA, make_scene=scene_for):
    """One configuration: best-of-``repeat`` solve time and the accuracy of that run (over the load
    steps with Delta_lA > 0: the straight rod at 0 has F_A = 0 in both)."""
    best, times, first_compile = None, [], None
    for _ in range(repeat):
        try:
            r = rodsim.simulate(make_scene(method, mass, n, tol))
        except rodsim.RelaxationError as exc:          # diverged (or other non-max-iter failure)
            return {"method": method, "mass": mass, "segments": n, "tol": tol, "failed": True,
                    "error": str(exc), "failed_step": exc.step}
        if first_compile is None:
            first_compile = r.timings["compile_s"]
        times.append(r.timings["solve_s"])
        if best is None or r.timings["solve_s"] < best.timings["solve_s"]:
            best = r
    st = best.solver_stats
    fed = best.history["dlA"] > 0.0
    err = np.where(fed, np.abs(best.history["FA"] / np.where(fed, theory_FA, 1.0) - 1.0), 0.0)
    contact = best.history["pattern"] != "none"
    return {"method": method, "mass": mass, "segments": n, "tol": tol, "failed": False,
            "max_rel_error_FA": float(err.max()),
            "max_rel_error_FA_free": float(err[~contact].max()) if (~contact).any() else None,
            "max_rel_error_FA_contact": float(err[contact].max()) if contact.any() else None,
            "worst_step": int(np.argmax(err)) + 1,
            "solve_s": min(times), "solve_s_all": times, "compile_s_first_run": first_compile,
            "iterations_per_step": st["iterations_per_step"],
            "force_evaluations_per_step": st["force_evaluations"] / st["load_steps"],
            "relaxations": st["relaxations"], "load_steps": st["load_steps"],
            "unconverged_steps": st["unconverged_steps"], "retried_steps": st["retried_steps"],
            "max_residual": st["max_residual"],
            "max_penetration_h": st["max_penetration"] / H}


def sweep(segments, tols, repeat, theory_FA, make_scene):
    """:func:`measure` for every variant, segment count and tolerance of one scene."""
    rows = []
    for method, mass in VARIANTS:
        for n in segments:
            if mass == "diagonal" and n > DIAGONAL_MAX_SEGMENTS:
                continue
            for tol in tols:
                row = measure(method, mass, n, tol, repeat, theory_FA, make_scene)
                rows.append(row)
                if row["failed"]:
                    print(f"  {make_scene.__name__} {label(method, mass):18s} N={n:4d} tol={tol:.0e}: FAILED "
                          f"({row['error'][:90]})", flush=True)
    return rows


TIE = 0.02   # errors within 2% are the same accuracy (all methods reach the same F_A at equal N)


def pareto(rows):
    """Indices of converged rows not dominated in (solve time, error): sorted by time, each one more
    accurate (by more than TIE, relative) than every faster one."""
    ok = [i for i, r in enumerate(rows) if not r["failed"] and r["unconverged_steps"] == 0]
    ok.sort(key=lambda i: rows[i]["solve_s"])
    front, best = [], np.inf
    for i in ok:
        if rows[i]["max_rel_error_FA"] < best * (1 - TIE):
            front.append(i)
            best = rows[i]["max_rel_error_FA"]
    return front


def label(method, mass):
    return f"{method} ({mass})"


COLORS = {("fire", "banded"): "C0", ("kinetic", "banded"): "C1", ("viscous", "banded"): "C2",
          ("fire", "diagonal"): "C3", ("newton", "banded"): "C4"}
MARKERS = ["o", "s", "^", "D", "v"]
STYLES = ["-", "--", ":", "-."]


def _front_panel(ax, rows, front, tols, title):
    """Error against time for one scene: a line per method and tolerance along N, the front starred."""
    for (method, mass), color in COLORS.items():
        for k, tol in enumerate(tols):
            pts = sorted((r for r in rows if (r["method"], r["mass"]) == (method, mass) and r["tol"] == tol
                          and not r["failed"]), key=lambda r: r["segments"])
            if not pts:
                continue
            ax.plot([r["solve_s"] for r in pts], [r["max_rel_error_FA"] for r in pts], STYLES[k % len(STYLES)],
                    color=color, marker=MARKERS[k % len(MARKERS)], ms=5, mfc="none" if k else color, lw=1.1, alpha=0.85)
            bad = [r for r in pts if r["unconverged_steps"]]
            if bad:
                ax.plot([r["solve_s"] for r in bad], [r["max_rel_error_FA"] for r in bad], "x", color="k", ms=9)
    fr = sorted(front, key=lambda i: rows[i]["solve_s"])
    ax.step([rows[i]["solve_s"] for i in fr], [rows[i]["max_rel_error_FA"] for i in fr], where="post",
            color="k", lw=2.2, alpha=0.35, zorder=0)
    ax.plot([rows[i]["solve_s"] for i in fr], [rows[i]["max_rel_error_FA"] for i in fr], "*", color="k", ms=13,
            mfc="gold", zorder=5)
    for i in fr:
        ax.annotate(f"N={rows[i]['segments']}", (rows[i]["solve_s"], rows[i]["max_rel_error_FA"]),
                    textcoords="offset points", xytext=(6, 4), fontsize=8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("solve time after compilation [s] (best of runs)")
    ax.set_ylabel(r"max $|F_A/F_{A,\mathrm{elastica}} - 1|$")
    ax.set_title(title, fontsize=10)
    ax.grid(True, which="both", alpha=0.3)


def plot(rows, front, friction_rows, friction_front, tols, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.ticker
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    fig, (ax, axf, ax2) = plt.subplots(1, 3, figsize=(17, 5.4), gridspec_kw={"width_ratios": [1.3, 1.3, 1]})
    _front_panel(ax, rows, front, tols, f"frictionless, rigid clamp, h = {H}, mirror: 0 -> {FEED_H2} h$^2$, {STEPS} steps")
    _front_panel(axf, friction_rows, friction_front, tols,
                 f"friction cycle, mu1 = {MU1}: 0 -> {FEED_H2} h$^2$ -> 0, {2 * STEPS} steps")
    for (method, mass), color in COLORS.items():
        for scene_rows, ls, name in ((rows, "-", ""), (friction_rows, "--", " (friction)")):
            pts = sorted((r for r in scene_rows if (r["method"], r["mass"]) == (method, mass) and r["tol"] == min(tols)
                          and not r["failed"]), key=lambda r: r["segments"])
            if pts:
                ax2.plot([r["segments"] for r in pts], [r["iterations_per_step"] for r in pts], ls, marker="o",
                         color=color, label=label(method, mass) + name, mfc="none" if name else color)
    method_handles = [Line2D([], [], color=c, lw=2, label=label(*v)) for v, c in COLORS.items()]
    tol_handles = [Line2D([], [], color="0.3", ls=STYLES[k % len(STYLES)], marker=MARKERS[k % len(MARKERS)],
                          mfc="none" if k else "0.3", label=f"tol {tol:g}") for k, tol in enumerate(tols)]
    star = Line2D([], [], ls="none", marker="*", ms=13, mfc="gold", color="k", label="Pareto front")
    extra = [Line2D([], [], ls="none", marker="x", color="k", ms=9, label="unconverged steps")] \
        if any(r.get("unconverged_steps") for r in rows + friction_rows if not r["failed"]) else []
    ax.legend(handles=method_handles + tol_handles + [star] + extra, fontsize=8, loc="upper right")
    ax2.set_xscale("log")
    ax2.set_yscale("log")
    ns = sorted({r["segments"] for r in rows})
    ax2.set_xticks(ns, [str(n) for n in ns])
    ax2.xaxis.set_minor_locator(matplotlib.ticker.NullLocator())
    ax2.set_xlabel("segments N")
    ax2.set_ylabel("iterations per load step")
    ax2.set_title(f"iterations per load step, tol {min(tols):g}", fontsize=10)
    ax2.grid(True, which="both", alpha=0.3)
    ax2.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)


def geomean(x):
    x = np.asarray(x, float)
    return float(np.exp(np.mean(np.log(x)))) if x.size else float("nan")


def recommendation(rows, front, tols, variants):
    """A paragraph built from the measured numbers (nothing hard-coded about which method wins)."""
    ok = [r for r in rows if not r["failed"] and r["unconverged_steps"] == 0]
    key = lambda r: (r["method"], r["mass"])
    by = {(key(r), r["segments"], r["tol"]): r for r in ok}
    ref = ("fire", "banded")
    ratios = {}
    for v in variants:
        rs = [by[(v, n, t)]["solve_s"] / by[(ref, n, t)]["solve_s"] for (vv, n, t) in by if vv == v and (ref, n, t) in by]
        ratios[v] = geomean(rs)
    # does the tolerance change the error? compare each loosest-tol error with the tightest at the same (variant, N)
    tol_effect = []
    for (v, n, t), r in by.items():
        if t == max(tols) and (v, n, min(tols)) in by:
            tol_effect.append(abs(r["max_rel_error_FA"] / by[(v, n, min(tols))]["max_rel_error_FA"] - 1.0))
    tol_gain = []
    for (v, n, t), r in by.items():
        if t == max(tols) and (v, n, min(tols)) in by:
            tol_gain.append(by[(v, n, min(tols))]["solve_s"] / r["solve_s"])
    counts = {}
    for i in front:
        counts[key(rows[i])] = counts.get(key(rows[i]), 0) + 1
    picks, winners = [], {}
    for target in TARGETS:
        meet = [r for r in ok if r["max_rel_error_FA"] <= target]
        if meet:
            r = min(meet, key=lambda r: r["solve_s"])
            winners[key(r)] = winners.get(key(r), 0) + 1
            picks.append(f"{target:.1e}: {label(*key(r))}, N = {r['segments']}, tol {r['tol']:g} "
                         f"({1e3 * r['solve_s']:.1f} ms)")
        else:
            picks.append(f"{target:.1e}: not reached with N <= {max(r['segments'] for r in ok)}")
    unconv = [r for r in rows if r["failed"] or r["unconverged_steps"]]
    # default: the method that wins most error targets (ties: the lower geometric-mean time)
    default = min(variants, key=lambda v: (-winners.get(v, 0), ratios.get(v, np.inf)))
    nmin, nmax = min(r["segments"] for r in ok), max(r["segments"] for r in ok)
    def at(n):
        return {v: by[(v, n, min(tols))]["solve_s"] / by[(default, n, min(tols))]["solve_s"]
                for v in variants if (v, n, min(tols)) in by and (default, n, min(tols)) in by}
    small, big = at(nmin), at(nmax)
    fmt = lambda d: ", ".join(f"{label(*v)} {x:.2f}x" for v, x in sorted(d.items(), key=lambda kv: kv[1]))
    fallback = min((v for v in variants if v != default and v[1] == "banded"), key=lambda v: big.get(v, np.inf))
    faster_small = [v for v, x in small.items() if x < 0.9]
    ref_rows = sorted((r for (v, n, t), r in by.items() if v == default and t == min(tols)), key=lambda r: r["segments"])
    order_N = -np.polyfit(np.log([r["segments"] for r in ref_rows]), np.log([r["max_rel_error_FA"] for r in ref_rows]), 1)[0]
    in_contact = all((r["max_rel_error_FA_contact"] or 0.0) >= (r["max_rel_error_FA_free"] or 0.0) for r in ok)
    where = "; the worst step is in point contact in every run" if in_contact else ""
    text = (
        f"On this scene the error in F_A is set by the segment count alone: tightening tol from {max(tols):g} to "
        f"{min(tols):g} changes the error by at most {100 * max(tol_effect):.2g}% (relative) and costs "
        f"{geomean(tol_gain):.2f}x the time (geometric mean), and at equal N every method reaches the same F_A, "
        f"so choose N for the accuracy (error about {by[(default, 100, min(tols))]['max_rel_error_FA']:.1e} at N = 100, "
        f"falling as N^-{order_N:.2f}{where}) and the loosest tolerance tested ({max(tols):g}). "
        f"Fastest configuration per error target: " + "; ".join(picks) + ". "
        f"Time relative to {label(*default)} at tol {min(tols):g}: at N = {nmax} {fmt(big)}; at N = {nmin} {fmt(small)}. "
        f"Pareto points by method (errors within {100 * TIE:.0f}% counted as equal): "
        + ", ".join(f"{label(*k)} {c}" for k, c in sorted(counts.items(), key=lambda kv: -kv[1])) + ". "
        + (f"{len(unconv)} configurations had unconverged or failed steps. " if unconv else
           "Every configuration converged at every load step. ")
        + f"Use {label(*default)} for anything finer than N = {nmin}"
        + (f" ({', '.join(label(*v) for v in faster_small)} {'is' if len(faster_small) == 1 else 'are'} faster only at "
           f"N = {nmin}, where the error is {by[(default, nmin, min(tols))]['max_rel_error_FA']:.0e} and a run takes milliseconds either way)"
           if faster_small else "")
        + f"; {label(*fallback)} is the banded fallback closest in cost at N = {nmax}, for scenes where "
        f"{label(*default)} fails (docs/performance.md, the stability map); the diagonal mass only as the "
        f"classical reference: its "
        f"iterations per step grow with N ({by[(('fire', 'diagonal'), nmin, min(tols))]['iterations_per_step']:.0f} at "
        f"N = {nmin} to {by[(('fire', 'diagonal'), nmax, min(tols))]['iterations_per_step']:.0f} at N = {nmax}, against "
        f"{by[(('fire', 'banded'), nmin, min(tols))]['iterations_per_step']:.0f} to "
        f"{by[(('fire', 'banded'), nmax, min(tols))]['iterations_per_step']:.0f} with the banded mass)."
    )
    return text, ratios


def print_table(rows, front):
    ref = {(r["segments"], r["tol"]): r["solve_s"] for r in rows
           if (r["method"], r["mass"]) == ("fire", "banded") and not r["failed"]}
    hdr = (f"{'method':18s} {'N':>4s} {'tol':>6s} {'max err FA':>10s} {'free':>8s} {'contact':>8s} {'solve ms':>9s} "
           f"{'ratio':>6s} {'iter/step':>9s} {'evals/step':>10s} {'unconv':>6s} {'front':>5s}")
    print(hdr)
    print("-" * len(hdr))
    for i, r in enumerate(rows):
        if r["failed"]:
            print(f"{label(r['method'], r['mass']):18s} {r['segments']:4d} {r['tol']:6.0e} failed at step {r['failed_step']}")
            continue
        ratio = r["solve_s"] / ref[(r["segments"], r["tol"])] if (r["segments"], r["tol"]) in ref else float("nan")
        print(f"{label(r['method'], r['mass']):18s} {r['segments']:4d} {r['tol']:6.0e} {r['max_rel_error_FA']:10.2e} "
              f"{r['max_rel_error_FA_free']:8.1e} {r['max_rel_error_FA_contact']:8.1e} {1e3 * r['solve_s']:9.2f} "
              f"{ratio:6.2f} {r['iterations_per_step']:9.1f} {r['force_evaluations_per_step']:10.1f} "
              f"{r['unconverged_steps']:6d} {'*' if i in front else '':>5s}")


def friction_summary(rows, front, tols):
    """The friction cycle's result in numbers: time ratios to FIRE (banded), its error at each N, and
    which methods hold the front."""
    ok = [r for r in rows if not r["failed"] and r["unconverged_steps"] == 0]
    key = lambda r: (r["method"], r["mass"])
    by = {(key(r), r["segments"], r["tol"]): r for r in ok}
    ref = ("fire", "banded")
    ratios = {v: geomean([by[(v, n, t)]["solve_s"] / by[(ref, n, t)]["solve_s"]
                          for (vv, n, t) in by if vv == v and (ref, n, t) in by]) for v in VARIANTS}
    counts = {}
    for i in front:
        counts[key(rows[i])] = counts.get(key(rows[i]), 0) + 1
    errs = ", ".join(f"N = {r['segments']}: {r['max_rel_error_FA']:.1e}"
                     for r in sorted((r for (v, n, t), r in by.items() if v == ref and t == max(tols)),
                                     key=lambda r: r["segments"]))
    bad = [f"{label(*key(r))} N = {r['segments']} tol {r['tol']:g}" for r in rows if r["failed"] or r["unconverged_steps"]]
    timed = sorted(((v, x) for v, x in ratios.items() if np.isfinite(x)), key=lambda kv: kv[1])
    never = [label(*v) for v, x in ratios.items() if not np.isfinite(x)]
    text = (f"Friction cycle (mu1 = {MU1}): error of FIRE (banded) at tol {max(tols):g}: {errs}. Time relative to "
            f"FIRE (banded), geometric mean over N and tol: "
            + ", ".join(f"{label(*v)} {x:.2f}x" for v, x in timed)
            + (f" ({', '.join(never)}: no configuration converged at every step)" if never else "")
            + ". Pareto points by method: " + ", ".join(f"{label(*k)} {c}" for k, c in sorted(counts.items(), key=lambda kv: -kv[1]))
            + ". " + (f"Unconverged or failed: {'; '.join(bad)}." if bad else "Every configuration converged at every load step."))
    return text, ratios


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer segment counts and tolerances (< 1 min)")
    parser.add_argument("--repeat", type=int, default=2, help="runs per configuration; the best time is kept")
    parser.add_argument("--no-cold-compile", action="store_true", help="skip the cold-cache compile subprocess")
    parser.add_argument("--json", type=Path, default=None,
                        help="default benchmarks/results/speed_accuracy.json (_quick.json with --quick)")
    parser.add_argument("--figure", type=Path, default=None,
                        help="default media/speed_accuracy.png (with --quick: none unless given)")
    args = parser.parse_args(argv)
    if args.json is None:
        args.json = ROOT / "benchmarks" / "results" / ("speed_accuracy_quick.json" if args.quick else "speed_accuracy.json")
    if args.figure is None and not args.quick:
        args.figure = ROOT / "media" / "speed_accuracy.png"
    segments = QUICK_SEGMENTS if args.quick else SEGMENTS
    tols = QUICK_TOLS if args.quick else TOLS

    t_start = time.perf_counter()
    dlA = FEED_H2 * H * H * np.arange(1, STEPS + 1) / STEPS
    theory_FA = elastica_curve(H, dlA).FA

    rows = sweep(segments, tols, args.repeat, theory_FA, scene_for)
    front = pareto(rows)
    cycle = np.r_[dlA, dlA[-2::-1], 0.0]               # the friction cycle's load steps: up and back to 0
    friction_rows = sweep(segments, tols, args.repeat, elastica_curve(H, cycle, mu1=MU1).FA, friction_scene_for)
    friction_front = pareto(friction_rows)

    compile_cold = compile_warm = None
    if not args.no_cold_compile:
        with tempfile.TemporaryDirectory() as cache:
            compile_cold = compile_seconds(cache)
            compile_warm = compile_seconds(cache)
    first_compile = {label(m, ms): next((r["compile_s_first_run"] for r in rows if (r["method"], r["mass"]) == (m, ms)
                                         and not r["failed"]), None) for m, ms in VARIANTS}

    print(f"\nspeed against accuracy: h = {H}, rigid clamp, frictionless, mirror, feed {FEED_H2} h^2, {STEPS} load steps, "
          f"best of {args.repeat}; ratio = time / FIRE (banded) at the same N and tol, this run")
    print_table(rows, front)
    print(f"\nfriction cycle: mu1 = {MU1}, 0 -> {FEED_H2} h^2 -> 0 in {2 * STEPS} load steps, no mirror restriction, "
          f"against the elastica with friction")
    print_table(friction_rows, friction_front)
    print("\ncompile (kernels, first simulate of each variant in this process, Numba cache present): "
          + ", ".join(f"{k} {v:.3f} s" for k, v in first_compile.items() if v is not None))
    if compile_cold is not None:
        print(f"compile in a fresh process: cold (empty cache) {compile_cold:.2f} s, cached {compile_warm:.2f} s, "
              f"ratio {compile_cold / compile_warm:.0f}")
    text, ratios = recommendation(rows, front, tols, VARIANTS)
    print("\nPareto front (time, error): " + ", ".join(
        f"{label(rows[i]['method'], rows[i]['mass'])} N={rows[i]['segments']} tol={rows[i]['tol']:g}"
        for i in sorted(front, key=lambda i: rows[i]["solve_s"])))
    print("\nrecommendation:\n" + text)
    friction_text, friction_ratios = friction_summary(friction_rows, friction_front, tols)
    print("\nPareto front of the friction cycle: " + ", ".join(
        f"{label(friction_rows[i]['method'], friction_rows[i]['mass'])} N={friction_rows[i]['segments']} "
        f"tol={friction_rows[i]['tol']:g}" for i in sorted(friction_front, key=lambda i: friction_rows[i]["solve_s"])))
    print("\n" + friction_text)

    if args.figure is not None:
        plot(rows, front, friction_rows, friction_front, tols, args.figure)
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps({
        "scene": {"h": H, "feed_h2": FEED_H2, "steps": STEPS, "clamp": "rigid", "walls_mu": 0.0, "symmetry": "mirror",
                  "theory": "rodsim.theory.elastica_curve"},
        "quick": args.quick, "repeat": args.repeat, "segments": segments, "tols": tols,
        "machine": machine(),
        "rows": rows, "pareto": front,
        "friction_scene": {"h": H, "feed_h2": FEED_H2, "steps": 2 * STEPS, "clamp": "rigid", "walls_mu": MU1,
                           "symmetry": "none", "theory": "rodsim.theory.elastica_curve (mu1, tracked)"},
        "friction_rows": friction_rows, "friction_pareto": friction_front,
        "friction_time_ratio_to_fire_banded_geomean": {label(*k): v for k, v in friction_ratios.items()},
        "friction_summary": friction_text,
        "compile": {"first_run_in_process_s": first_compile, "cold_s": compile_cold, "cached_s": compile_warm},
        "time_ratio_to_fire_banded_geomean": {label(*k): v for k, v in ratios.items()},
        "recommendation": text, "benchmark_wall_s": time.perf_counter() - t_start}, indent=2))
    print(f"\nwrote {args.json}" + (f" and {args.figure}" if args.figure is not None else "")
          + f" ({time.perf_counter() - t_start:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
