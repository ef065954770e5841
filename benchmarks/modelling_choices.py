"""Modelling choices: what each one costs and what accuracy it buys.

    python benchmarks/modelling_choices.py [--quick] [--repeat 3] [--json PATH] [--figure PATH]

For each modelling choice this script measures the cost (solve time after compilation, iterations per
load step) and the accuracy in F_A, and keeps the cheapest choice that meets TARGET (0.3% in F_A).

Scenes. The validation load curve (tests/test_validation.py): h = 0.05, rigid clamp, frictionless
walls, mirror symmetry, 2.8 h^2 in 28 load steps, FIRE with the banded mass, tol 1e-5; error = max over
the load steps of |F_A / F_A,elastica - 1| (rodsim.theory.elastica_curve). The friction cycle
scenarios/hysteresis.toml: loop area and F_A on both branches against a reference run at the stiffest
setting, and against the elastica with friction.

Choices.
1. ``walls.stiffness``, at several segment counts: error, penetration (of the smooth fillet curve the
   penalty acts on, and the solver's ``max_penetration`` at the nodes), cost. The limit k -> inf is
   extrapolated per load step from the two stiffest converged runs (F_A(k) = F_inf - c/k); the
   penalty stops mattering once it changes the error by less than NEGLIGIBLE. Runs keep
   ``allow_unconverged`` so that a stiffness the relaxation cannot handle is reported as unconverged
   steps, never used for accuracy.
2. ``walls.stick_stiffness`` on the friction cycle, against the stiffest value.
3. ``rod.segments``: error and cost per N from benchmarks/results/speed_accuracy.json; its power law
   gives the N for the target, which one run checks (and which enters sweep 1).
4. rodsim's exactly inextensible angles against the extensible node-position rod of
   benchmarks/peers/extensible_rod.py (the model is described there), over EA, on 10 equal load steps
   to 2.8 h^2 (rodsim runs them with the banded and the diagonal mass). The extensibility error is
   measured against the node model's own EA -> inf limit (F_A(EA) = F_inf + c/EA from the two stiffest
   EA); the rest of its difference to rodsim is the contact model's (nodal against fillet walls).
   The F_A change from a tighter residual is measured for both models.
5. Exact wall projection (estimated by the k -> inf limit of 1) and material outside the channel (not
   modelled, not measured).

Writes benchmarks/results/modelling_choices.json (``--quick``: modelling_choices_quick.json; its
``summary_table`` is the table of docs/performance.md, via docs/generate.py) and
media/modelling_choices.png (``--quick``: only with ``--figure``); prints one line per run, the summary
table and the conclusions (the JSON's ``text``). One run on a shared machine: compare ratios, not
absolute times.
"""
from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

import rodsim
from rodsim import metrics
from rodsim.kernels.fillet import extremum_weight, fillet_offset
from rodsim.theory import elastica_curve

from peers import extensible_rod as ext   # benchmarks/peers: this script's directory is on sys.path
from provenance import machine

ROOT = Path(__file__).resolve().parents[1]
H = 0.05
FEED_H2 = 2.8
STEPS = 28
TOL = 1e-5
TARGET = 3e-3           # accuracy asked for: relative error in F_A
NEGLIGIBLE = 0.1        # a choice stops mattering when it moves the error by less than this fraction
WALL_K = [1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10]
WALL_N = [100, 200, 400]
QUICK_WALL_K = [1e5, 1e6, 1e7, 1e8, 1e9]
QUICK_WALL_N = [100, 200]
DEFAULT_K = 1e7
STICK_K = [1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9]
QUICK_STICK_K = [1e3, 1e5, 1e7, 1e9]
HYSTERESIS = ROOT / "scenarios" / "hysteresis.toml"
SPEED_JSON = ROOT / "benchmarks" / "results" / "speed_accuracy.json"
EXT_N = [50, 100]
EXT_EA = [1e4, 1e5, 1e6, 1e7, 1e8]
QUICK_EXT_N = [50]
QUICK_EXT_EA = [1e4, 1e6, 1e8]
EXT_STEPS = 10
REPEAT_BELOW_S = 2.0    # runs slower than this are not repeated


def geomean(v):
    v = [x for x in v if x is not None and x > 0]
    return float(np.exp(np.mean(np.log(v)))) if v else None


def validation_scene(n, k=DEFAULT_K, steps=STEPS, tol=TOL, mass="banded"):
    return rodsim.Scene(channel=rodsim.Channel(H), rod=rodsim.Rod(n), walls=rodsim.Walls(stiffness=k),
                        loading=rodsim.Loading(feed=FEED_H2 * H * H, steps=steps, unload=False),
                        solver=rodsim.Solver(tol=tol, mass=mass, symmetry="mirror", allow_unconverged=True),
                        contact=rodsim.Contact.for_segments(n))


def run(scene, repeat):
    """Best-of-``repeat`` rodsim run (slow runs once): (result of the fastest run, all solve times) or
    (None, error message). ``result.cpu_s`` is the smallest CPU time of this thread over the runs of the
    whole ``simulate`` call (a check on the wall times of a shared machine)."""
    best, times, cpus = None, [], []
    for _ in range(repeat):
        try:
            c0 = time.thread_time()
            r = rodsim.simulate(scene)
            cpus.append(time.thread_time() - c0)
        except rodsim.RelaxationError as exc:
            return None, str(exc)
        r.cpu_s = min(cpus)
        times.append(r.timings["solve_s"])
        if best is None or r.timings["solve_s"] < best.timings["solve_s"]:
            best = r
        if r.timings["solve_s"] > REPEAT_BELOW_S:
            break
    return best, times


def curve_penetration(r):
    """Largest penetration of the rod's smooth curve into a wall over the load steps (L): at the fillet
    extrema the penalty acts on (rodsim.kernels.forces.walls), from the shapes' node positions."""
    h, worst = r.scene.channel.h, 0.0
    for x, y in zip(r.shapes["x"], r.shapes["y"]):
        dx, dy = np.diff(x), np.diff(y)
        n = len(dx)
        q = np.append(np.arctan2(dy, dx), 0.0)
        ds = float(np.mean(np.hypot(dx, dy)))
        for j in range(1, n):
            if extremum_weight(q, j, n) > 0.0:
                worst = max(worst, abs(y[j] + fillet_offset(q[j - 1], q[j], ds)[0]) - h)
        worst = max(worst, abs(y[-1]) - h)                 # the clamp node counts as an extremum
    return worst


def stats_of(r, times):
    st = r.solver_stats
    return {"solve_s": min(times), "solve_s_all": times, "cpu_s": r.cpu_s, "iterations_per_step": st["iterations_per_step"],
            "unconverged_steps": st["unconverged_steps"], "retried_steps": st["retried_steps"],
            "max_penetration_h": curve_penetration(r) / r.scene.channel.h,
            "max_penetration_nodes_h": st["max_penetration"] / r.scene.channel.h}


# ---------------------------------------------------------------------------------------------------
# 1. wall penalty stiffness
# ---------------------------------------------------------------------------------------------------

def wall_sweep(ns, ks, repeat, theory):
    rows, curves = [], {}
    for n in ns:
        for k in ks:
            r, times = run(validation_scene(n, k), repeat)
            row = {"segments": n, "stiffness": k}
            if r is None:
                row.update(failed=True, error=times)
                rows.append(row)
                print(f"  N={n} k={k:.0e}: FAILED {times[:100]}", flush=True)
                continue
            fa = np.asarray(r.history["FA"], float)
            err = np.abs(fa / theory - 1.0)
            contact = np.asarray(r.history["pattern"]) != "none"
            row.update(failed=False, **stats_of(r, times), max_rel_error_FA=float(err.max()),
                       max_rel_error_FA_free=float(err[~contact].max()) if (~contact).any() else None,
                       max_rel_error_FA_contact=float(err[contact].max()) if contact.any() else None,
                       signed_error_worst=float((fa / theory - 1.0)[np.argmax(err)]))
            rows.append(row)
            curves[(n, k)] = fa
            print(f"  N={n:4d} k={k:.0e}: err {row['max_rel_error_FA']:.3e} pen {row['max_penetration_h']:.2e} h "
                  f"(nodes {row['max_penetration_nodes_h']:.2e} h) "
                  f"{1e3 * row['solve_s']:8.1f} ms {row['iterations_per_step']:7.0f} it/step unconv "
                  f"{row['unconverged_steps']}", flush=True)
    return rows, curves


def stiff_wall_tolerance(n, ks, tol, theory):
    """The stiff walls at a tighter tolerance: does the relaxation still converge within max_iter?"""
    rows = []
    for k in ks:
        r, times = run(validation_scene(n, k, tol=tol), 1)
        if r is None:
            rows.append({"segments": n, "stiffness": k, "tol": tol, "failed": True, "error": times})
            continue
        err = np.abs(np.asarray(r.history["FA"]) / theory - 1.0)
        rows.append({"segments": n, "stiffness": k, "tol": tol, "failed": False, **stats_of(r, times),
                     "max_rel_error_FA_converged_steps": float(err[np.asarray(r.history["converged"])].max())})
        print(f"  N={n} k={k:.0e} tol={tol:g}: {rows[-1]['unconverged_steps']} unconverged steps, "
              f"{rows[-1]['iterations_per_step']:.0f} it/step, {1e3 * min(times):.0f} ms", flush=True)
    return rows


def usable(row):
    return not row["failed"] and row["unconverged_steps"] == 0


def penalty_limit(rows, curves, theory):
    """Per N: F_A extrapolated to k -> inf from the two stiffest converged runs, its error (what an exact
    wall projection would give), the penalty's own error at each k, and where it stops mattering."""
    out = {}
    for n in sorted({r["segments"] for r in rows}):
        good = sorted((r for r in rows if r["segments"] == n and usable(r)), key=lambda r: r["stiffness"])
        if len(good) < 2:
            continue
        ka, kb = good[-2]["stiffness"], good[-1]["stiffness"]
        fa, fb = curves[(n, ka)], curves[(n, kb)]
        f_inf = fb + (fb - fa) / (kb / ka - 1.0)
        err_inf = float(np.max(np.abs(f_inf / theory - 1.0)))
        per_k = {}
        for r in good:
            pen = float(np.max(np.abs(curves[(n, r["stiffness"])] / f_inf - 1.0)))
            r["penalty_error_FA"] = pen
            r["error_minus_limit"] = r["max_rel_error_FA"] - err_inf
            per_k[r["stiffness"]] = pen
        # power law of the penalty error over the stiff runs (k >= 1e6) not used in the extrapolation
        fit_k = [k for k in per_k if 1e6 <= k < ka and per_k[k] > 0]
        slope = (float(np.polyfit(np.log(fit_k), np.log([per_k[k] for k in fit_k]), 1)[0])
                 if len(fit_k) >= 2 else None)
        stop = next((r["stiffness"] for r in good
                     if abs(r["max_rel_error_FA"] - err_inf) <= NEGLIGIBLE * err_inf), None)
        unconverged = [r["stiffness"] for r in rows if r["segments"] == n and not usable(r)]
        out[n] = {"extrapolated_from": [ka, kb], "error_at_infinite_stiffness": err_inf,
                  "penalty_error_by_stiffness": {f"{k:.0e}": v for k, v in per_k.items()},
                  "penalty_error_slope_in_k": slope,
                  "stiffness_where_it_stops_mattering": stop,
                  "stiffness_not_converged": unconverged}
    return out


# ---------------------------------------------------------------------------------------------------
# 2. friction regularization
# ---------------------------------------------------------------------------------------------------

def stick_sweep(ks, repeat):
    base = rodsim.load_scenario(HYSTERESIS)
    rows, curves, dlA = [], {}, None
    for kt in ks:
        scene = base.with_(**{"walls.stick_stiffness": kt, "solver.allow_unconverged": True})
        r, times = run(scene, repeat)
        row = {"stick_stiffness": kt}
        if r is None:
            row.update(failed=True, error=times)
            rows.append(row)
            print(f"  k_t={kt:.0e}: FAILED {times[:100]}", flush=True)
            continue
        m = metrics.compute(r)
        dlA = np.asarray(r.history["dlA"], float)
        curves[kt] = np.asarray(r.history["FA"], float)
        row.update(failed=False, **stats_of(r, times), loop_area=m["loop_area"], FA=curves[kt].tolist(),
                   wall_work=float(r.history["wall_work"][-1]),
                   patterns=sorted(set(str(p) for p in r.history["pattern"])))
        rows.append(row)
    ok = [r for r in rows if usable(r)]
    ref = max(ok, key=lambda r: r["stick_stiffness"])
    f_ref = curves[ref["stick_stiffness"]]
    top = int(np.argmax(dlA))
    load = np.arange(dlA.size) <= top
    live = np.abs(f_ref) > 1e-9                     # dlA = 0 at the end of the cycle: F_A = 0
    theory, theory_error = None, None
    try:
        t0 = time.perf_counter()
        theory = elastica_curve(base.channel.h, dlA, mu1=base.walls.mu).FA
        theory_s = time.perf_counter() - t0
    except Exception as exc:                        # noqa: BLE001 - reported, not hidden
        theory_error, theory_s = f"{type(exc).__name__}: {exc}", None
    for r in rows:
        if r["failed"]:
            continue
        fa = curves[r["stick_stiffness"]]
        d = np.abs(fa / np.where(live, f_ref, 1.0) - 1.0)
        r["max_rel_change_FA_loading"] = float(d[load & live].max())
        r["max_rel_change_FA_unloading"] = float(d[~load & live].max())
        r["rel_change_loop_area"] = r["loop_area"] / ref["loop_area"] - 1.0
        r["rel_change_wall_work"] = r["wall_work"] / ref["wall_work"] - 1.0
        if theory is not None:
            ok_t = live & np.isfinite(theory) & (np.abs(theory) > 1e-9)
            e = np.abs(fa[ok_t] / theory[ok_t] - 1.0)
            r["max_rel_error_FA_vs_elastica"] = float(e.max())
        print(f"  k_t={r['stick_stiffness']:.0e}: loop {r['loop_area']:.6f} ({_pct(r['rel_change_loop_area'])}) "
              f"dF_A load {r['max_rel_change_FA_loading']:.1e} unload {r['max_rel_change_FA_unloading']:.1e} "
              f"{1e3 * r['solve_s']:7.1f} ms {r['iterations_per_step']:5.0f} it/step unconv {r['unconverged_steps']}",
              flush=True)
    scene_info = {"file": str(HYSTERESIS.relative_to(ROOT)), "h": base.channel.h, "mu1": base.walls.mu,
                  "segments": base.rod.segments, "wall_stiffness": base.walls.stiffness,
                  "feed": base.loading.feed, "steps_each_way": base.loading.steps, "tol": base.solver.tol,
                  "reference_stick_stiffness": ref["stick_stiffness"], "theory_s": theory_s,
                  "theory_error": theory_error}
    return rows, scene_info


# ---------------------------------------------------------------------------------------------------
# 3. segment count (from speed_accuracy.json)
# ---------------------------------------------------------------------------------------------------

def segment_count(repeat, theory):
    if not SPEED_JSON.exists():
        return {"source": str(SPEED_JSON.relative_to(ROOT)), "missing": True}, None
    data = json.loads(SPEED_JSON.read_text())
    tols = sorted({r["tol"] for r in data["rows"] if r["method"] == "fire" and r["mass"] == "banded"})
    tol = TOL if TOL in tols else max(tols)
    rows = sorted((r for r in data["rows"] if r["method"] == "fire" and r["mass"] == "banded" and r["tol"] == tol
                   and not r["failed"] and r["unconverged_steps"] == 0), key=lambda r: r["segments"])
    ns = np.array([r["segments"] for r in rows], float)
    errs = np.array([r["max_rel_error_FA"] for r in rows])
    order = float(-np.polyfit(np.log(ns), np.log(errs), 1)[0])
    table = [{"segments": r["segments"], "max_rel_error_FA": r["max_rel_error_FA"], "solve_s": r["solve_s"],
              "iterations_per_step": r["iterations_per_step"]} for r in rows]
    # the N for the target: the local power law between the two counts that bracket it
    n_target = None
    for a, b in zip(rows, rows[1:]):
        if a["max_rel_error_FA"] > TARGET >= b["max_rel_error_FA"]:
            p = math.log(a["max_rel_error_FA"] / b["max_rel_error_FA"]) / math.log(b["segments"] / a["segments"])
            n_target = a["segments"] * (a["max_rel_error_FA"] / TARGET) ** (1.0 / p)
            break
    check = []
    n_pick = None
    if n_target is not None:
        n = int(math.ceil(n_target))
        for _ in range(10):                         # verify; 5% more segments while it misses
            r, times = run(validation_scene(n), repeat)
            if r is None:
                break
            err = float(np.max(np.abs(np.asarray(r.history["FA"]) / theory - 1.0)))
            check.append({"segments": n, "max_rel_error_FA": err, **stats_of(r, times)})
            print(f"  N={n}: err {err:.3e} {1e3 * min(times):.1f} ms", flush=True)
            if err <= TARGET and r.solver_stats["unconverged_steps"] == 0:
                n_pick = n
                break
            n = int(math.ceil(1.05 * n))
    return {"source": str(SPEED_JSON.relative_to(ROOT)), "tol": tol, "source_quick": data.get("quick"),
            "rows": table, "order": order, "segments_for_target_interpolated": n_target,
            "check_runs": check, "segments_for_target": n_pick}, n_pick


# ---------------------------------------------------------------------------------------------------
# 4. exactly inextensible angles against the extensible node-position rod (benchmarks/peers)
# ---------------------------------------------------------------------------------------------------

def rodsim_rows(n, theory, repeat):
    """rodsim on the extensible rod's load steps, banded and diagonal mass."""
    rows = {}
    for mass in ("banded", "diagonal"):
        # the denominators of the ratios: cheap, so best of 3x more runs against the shared machine's noise
        r, times = run(validation_scene(n, steps=EXT_STEPS, mass=mass), 3 * repeat)
        fa = np.asarray(r.history["FA"], float)
        rows[(n, mass)] = {"segments": n, "mass": mass, "FA": fa.tolist(), **stats_of(r, times),
                           "time_per_equilibrium_s": min(times) / EXT_STEPS,
                           "cpu_per_equilibrium_s": r.cpu_s / EXT_STEPS,
                           "max_rel_error_FA": float(np.max(np.abs(fa / theory - 1.0)))}
    return rows


def best_path(n, ea, dl, repeat):
    """Best-of-``repeat`` load path of the extensible rod (slow paths once), as :func:`run` for rodsim."""
    steps, runs = None, []
    for _ in range(repeat):
        st = ext.path(n, ea, dl, H, k_wall=DEFAULT_K)
        runs.append(sum(s["solve_s"] for s in st))
        if steps is None or runs[-1] < sum(s["solve_s"] for s in steps):
            steps = st
        if runs[-1] > REPEAT_BELOW_S:
            break
    return steps, runs


def ext_row(n, ea, dl, theory, free, rod_rows, repeat):
    steps, runs = best_path(n, ea, dl, repeat)
    ref_fa = np.array(rod_rows[(n, "banded")]["FA"])
    fa = np.array([s["FA"] for s in steps])
    conv = all(s["status"] == ext.CONVERGED for s in steps)
    geo = np.array([s["geometric_excess"] for s in steps])
    err = np.abs(fa / theory - 1.0)
    # the same error with the elastica at the rod's actual (compressed) excess length
    pos = geo > 0
    th_geo = np.full(dl.size, np.nan)
    if pos.any():
        th_geo[pos] = elastica_curve(H, geo[pos]).FA
    row = {"segments": n, "EA": ea, "converged": conv, "steps": steps,
           "time_per_equilibrium_s": float(np.mean([s["solve_s"] for s in steps])),
           "cpu_per_equilibrium_s": float(np.mean([s["cpu_s"] for s in steps])), "path_solve_s_all": runs,
           "iterations_per_step": float(np.mean([s["iterations"] for s in steps])),
           "max_rel_error_FA": float(err.max()) if conv else None,
           "max_rel_error_FA_free": float(err[free].max()) if conv else None,
           "max_rel_error_FA_contact": float(err[~free].max()) if conv else None,
           "FA": fa.tolist(),
           "difference_to_rodsim_FA": float(np.max(np.abs(fa / ref_fa - 1.0))) if conv else None,
           "max_rel_error_FA_at_geometric_excess": (float(np.nanmax(np.abs(fa / th_geo - 1.0)))
                                                    if conv and pos.all() else None),
           "max_strain": max(s["max_strain"] for s in steps),
           "capped_moves": sum(s["capped_moves"] for s in steps)}
    for mass in ("banded", "diagonal"):
        row[f"time_ratio_to_rodsim_{mass}"] = row["time_per_equilibrium_s"] / rod_rows[(n, mass)]["time_per_equilibrium_s"]
        row[f"cpu_ratio_to_rodsim_{mass}"] = row["cpu_per_equilibrium_s"] / rod_rows[(n, mass)]["cpu_per_equilibrium_s"]
    print(f"  N={n:4d} EA={ea:.0e}: err {row['max_rel_error_FA']} vs rodsim {row['difference_to_rodsim_FA']} "
          f"{1e3 * row['time_per_equilibrium_s']:.1f} ms/eq ({row['time_ratio_to_rodsim_banded']:.0f}x rodsim) "
          f"{row['iterations_per_step']:.0f} it/step", flush=True)
    return row


def node_model_limit(n, rows, ref_fa, theory, free):
    """The node model's inextensible limit: Richardson per load step on F_A(EA) = F_inf + c/EA from the two
    stiffest converged EA, and its difference to rodsim (the contact model's: nodal against fillet walls).
    None with fewer than two converged EA."""
    good = sorted((r for r in rows if r["segments"] == n and r["converged"]), key=lambda r: r["EA"])
    if len(good) < 2:
        return None
    ea_a, ea_b = good[-2]["EA"], good[-1]["EA"]
    fa_a, fa_b = np.array(good[-2]["FA"]), np.array(good[-1]["FA"])
    limit = fa_b + (fa_b - fa_a) / (ea_b / ea_a - 1.0)
    d = np.abs(limit / ref_fa - 1.0)
    row = {"segments": n, "extrapolated_from_EA": [ea_a, ea_b], "FA": limit.tolist(),
           "contact_model_difference_FA": float(d.max()),
           "contact_model_difference_FA_free": float(d[free].max()) if free.any() else None,
           "contact_model_difference_FA_contact": float(d[~free].max()) if (~free).any() else None,
           "max_rel_error_FA": float(np.max(np.abs(limit / theory - 1.0)))}
    print(f"  N={n:4d} EA -> inf (from {ea_a:.0e}, {ea_b:.0e}): error {row['max_rel_error_FA']:.2e}, "
          f"vs rodsim (nodal against fillet walls) {d[free].max() if free.any() else 0:.1e} free, "
          f"{d[~free].max():.1e} in contact", flush=True)
    return limit, row


def tolerance_check(n, dl, rod_fa):
    """F_A change with a 10x tighter residual (extensible rod, EA = 1e6) and 100x (rodsim)."""
    ea = 1e6
    loose = np.array([s["FA"] for s in ext.path(n, ea, dl, H, tol=ext.TOL, k_wall=DEFAULT_K)])
    tight = np.array([s["FA"] for s in ext.path(n, ea, dl, H, tol=ext.TOL / 10, k_wall=DEFAULT_K)])
    r_tight = rodsim.simulate(validation_scene(n, steps=EXT_STEPS, tol=TOL / 100))
    return {"extensible": {"segments": n, "EA": ea, "tol": ext.TOL, "tighter": ext.TOL / 10,
                           "max_rel_change_FA": float(np.max(np.abs(loose / tight - 1.0)))},
            "rodsim": {"segments": n, "tol": TOL, "tighter": TOL / 100,
                       "max_rel_change_FA": float(np.max(np.abs(np.asarray(rod_fa) / r_tight.history["FA"] - 1.0)))}}


def extensibility_slopes(ns, rows):
    """Log-log slope of the extensibility error in EA per N (-1 expected: the strain is F/EA), over
    EA >= 1e6 without the stiffest EA, whose error follows from the extrapolation's own 1/EA assumption."""
    slopes = {}
    for n in ns:
        top = max((r["EA"] for r in rows if r["segments"] == n and r["converged"]), default=None)
        pts = [(r["EA"], r["extensibility_error_FA"]) for r in rows if r["segments"] == n and r["converged"]
               and r["extensibility_error_FA"] and r["EA"] >= 1e6 and r["EA"] < top]
        if len(pts) >= 2:
            slopes[n] = float(np.polyfit(np.log([p[0] for p in pts]), np.log([p[1] for p in pts]), 1)[0])
    return slopes


def extensible(ns, eas, repeat):
    dl = FEED_H2 * H * H * np.arange(1, EXT_STEPS + 1) / EXT_STEPS
    curve = elastica_curve(H, dl)
    theory = curve.FA
    free = dl < curve.transitions[0]["dlA"]                 # before the elastica's first contact
    compile_s = ext.compile_kernels(H, DEFAULT_K)
    check = ext.self_check()
    print(f"  extensible rod: compile {compile_s:.1f} s; finite-difference check: forces {check['force_rel_error']:.1e}, "
          f"F_A {check['FA_rel_error']:.1e} (relative)", flush=True)
    rows, rod_rows, inf_rows = [], {}, {}
    for n in ns:
        rod_rows.update(rodsim_rows(n, theory, repeat))
        ref_fa = np.array(rod_rows[(n, "banded")]["FA"])
        rows += [ext_row(n, ea, dl, theory, free, rod_rows, repeat) for ea in eas]
        found = node_model_limit(n, rows, ref_fa, theory, free)
        limit = None
        if found is not None:
            limit, inf_rows[n] = found
            rod_rows[(n, "banded")]["node_model_limit"] = inf_rows[n]
        for r in rows:
            if r["segments"] == n:
                r["extensibility_error_FA"] = (float(np.max(np.abs(np.array(r["FA"]) / limit - 1.0)))
                                               if r["converged"] and limit is not None else None)
    tol_check = tolerance_check(ns[0], dl, rod_rows[(ns[0], "banded")]["FA"])
    slopes = extensibility_slopes(ns, rows)
    scene = {"h": H, "feed_h2": FEED_H2, "steps": EXT_STEPS, "dlA_h2": (dl / H / H).tolist(), "wall_stiffness": DEFAULT_K,
             "ext_tol": ext.TOL, "rodsim_tol": TOL, "mirror": True, "ext_compile_s": compile_s,
             "ext_max_iter": ext.MAX_ITER, "walls": "nodal penalty at nodes 1..n-1 (rodsim: fillet extrema)",
             "inextensible_limit": {str(n): v for n, v in inf_rows.items()}}
    return rows, rod_rows, scene, tol_check, slopes, check


# ---------------------------------------------------------------------------------------------------
# conclusions: the JSON's ``conclusions`` and ``text``
# ---------------------------------------------------------------------------------------------------

def conclusions(wall_rows, limit, stick_rows, seg, ext_rows, rod_rows, ext_slopes, tol_check, tight):
    """(the derived numbers, one paragraph per choice), from this run's rows."""
    out, text = {}, []
    t, best = wall_conclusions(out, wall_rows, limit, tight)
    text.append(t)
    text.append(stick_conclusions(out, stick_rows))
    if not seg.get("missing"):
        text.append(segment_text(seg))
    if ext_rows:
        text.append(extensible_conclusions(out, ext_rows, rod_rows, ext_slopes, tol_check))
    text.append(exact_wall_conclusions(out, limit, best))
    return out, text


def _ratio_to_default(ok, key):
    """Per stiffness: ``key`` relative to the run at DEFAULT_K of the same N, geometric mean over N."""
    ratios = {}
    for n in sorted({r["segments"] for r in ok}):
        base = next((r for r in ok if r["segments"] == n and r["stiffness"] == DEFAULT_K), None)
        if base:
            for r in ok:
                if r["segments"] == n:
                    ratios.setdefault(r["stiffness"], []).append(r[key] / base[key])
    return {f"{k:.0e}": geomean(v) for k, v in sorted(ratios.items())}


def wall_conclusions(out, wall_rows, limit, tight):
    """Choice 1: fills ``out``; returns (its paragraph, the cheapest run of the sweep meeting the target)."""
    ok = [r for r in wall_rows if usable(r)]
    # cheapest (N, k) of the sweep meeting the target; per k, is the target reachable?
    meet = [r for r in ok if r["max_rel_error_FA"] <= TARGET]
    best = min(meet, key=lambda r: r["solve_s"]) if meet else None
    out["cheapest_wall_run_meeting_target"] = best and {k: best[k] for k in ("segments", "stiffness", "solve_s",
                                                                              "max_rel_error_FA")}
    # penalty error alone, per k (largest over N): a k whose own error exceeds the target never meets it
    pen_by_k = {}
    for r in ok:
        if "penalty_error_FA" in r:
            pen_by_k[r["stiffness"]] = max(pen_by_k.get(r["stiffness"], 0.0), r["penalty_error_FA"])
    out["penalty_error_by_stiffness_max_over_N"] = {f"{k:.0e}": v for k, v in sorted(pen_by_k.items())}
    # per k: the segment counts of the sweep at which it meets the target, and the cheapest of them
    by_k = {}
    for k in sorted({r["stiffness"] for r in ok}):
        m = [r for r in meet if r["stiffness"] == k]
        by_k[k] = (sorted(r["segments"] for r in m), min(m, key=lambda r: r["solve_s"]) if m else None)
    out["wall_meets_target_at_segments"] = {f"{k:.0e}": v[0] for k, v in by_k.items()}
    out["wall_iterations_ratio_to_default_geomean"] = _ratio_to_default(ok, "iterations_per_step")
    out["wall_time_ratio_to_default_geomean"] = _ratio_to_default(ok, "solve_s")
    t = _penalty_text(out, ok, limit) + _wall_cost_text(out, wall_rows, by_k)
    if tight:
        t += (f"At tol {tight[0]['tol']:g} (N = {tight[0]['segments']}): " + ", ".join(
            f"k = {r['stiffness']:.0e} " + ("failed" if r["failed"] else
                                           f"{r['unconverged_steps']} unconverged steps, {r['iterations_per_step']:.0f} it/step")
            for r in tight) + ": the stiffer the wall, the harder the relaxation's last digits. ")
    if best:
        t += (f"Cheapest run of the sweep meeting {100 * TARGET:.1f}%: N = {best['segments']}, k = {best['stiffness']:.0e} "
              f"({1e3 * best['solve_s']:.1f} ms, error {best['max_rel_error_FA']:.2e}).")
    return t, best


def _penalty_text(out, ok, limit):
    """Penetration and the penalty's own error against k, and where it stops mattering."""
    stops = {n: d["stiffness_where_it_stops_mattering"] for n, d in limit.items()}
    share = {n: next((r["penalty_error_FA"] / TARGET for r in ok if r["segments"] == n and r["stiffness"] == DEFAULT_K
                      and "penalty_error_FA" in r), None) for n in limit}
    nodes = ", ".join(f"{max((r for r in ok if r['segments'] == n), key=lambda r: r['stiffness'])['max_penetration_nodes_h']:.1e}"
                      f" h at N = {n}" for n in sorted({r['segments'] for r in ok}))
    pen = ", ".join(f"{v:.1e} at k = {float(k):.0e}" for k, v in out["penalty_error_by_stiffness_max_over_N"].items())
    at_default = ", ".join(f"{r['penalty_error_FA']:.1e} at N = {r['segments']}" for r in ok
                           if r["stiffness"] == DEFAULT_K and "penalty_error_FA" in r)
    return (f"Wall penalty: the penetration of the rod's smooth curve falls as k^{_pen_slope(ok)} (k >= 1e6; slope per N; "
            f"the solver's max_penetration, at the nodes, stays at {nodes} for the stiffest k: at even N the apex is "
            "a node, whose corner stands above the fillet by ~ds^2), and so does the error it adds "
            f"to F_A: {pen} (largest over N; slope in k {_slopes(limit)}). At k = {DEFAULT_K:.0e} it is {at_default}"
            ": it does not fall as the segment-count error does, so the stiffness where the penalty "
            f"stops mattering (changes the error by < {100 * NEGLIGIBLE:.0f}%) grows with N: "
            + ", ".join(f"N = {n}: {('%.0e' % k) if k else 'beyond the range'}" for n, k in stops.items())
            + f". At the default k = {DEFAULT_K:.0e} the penalty takes "
            + ", ".join(f"{100 * s:.0f}%" for s in share.values() if s is not None)
            + f" of the {100 * TARGET:.1f}% budget. ")


def _wall_cost_text(out, wall_rows, by_k):
    """Segment counts meeting the target per k, cost against the default, runs without a result."""
    unconv = sorted({r["stiffness"] for r in wall_rows if not r["failed"] and not usable(r)})
    failed = sorted({r["stiffness"] for r in wall_rows if r["failed"]})
    fail_msg = next((r["error"] for r in wall_rows if r["failed"]), "")
    t = (f"Segment counts of the sweep meeting {100 * TARGET:.1f}%: "
         + "; ".join(f"k = {k:.0e}: " + (f"N = {', '.join(str(n) for n in v[0])} (cheapest N = {v[1]['segments']}, "
                                          f"{1e3 * v[1]['solve_s']:.0f} ms)" if v[0] else "none")
                     for k, v in by_k.items()) + ". "
         + "Cost relative to the default (geometric mean over N): "
         + ", ".join(f"{float(k):.0e} {v:.2f}x" for k, v in out["wall_time_ratio_to_default_geomean"].items())
         + " (iterations per step: "
         + ", ".join(f"{float(k):.0e} {v:.2f}x" for k, v in out["wall_iterations_ratio_to_default_geomean"].items())
         + "). ")
    if unconv:
        t += (f"k = {', '.join('%.0e' % k for k in unconv)} left load steps unconverged within max_iter at some N "
              "(listed in the JSON; not used for accuracy). ")
    if failed:
        t += (f"k = {', '.join('%.0e' % k for k in failed)} stopped with a RelaxationError ("
              + ", ".join(f"N = {r['segments']}" for r in wall_rows if r["failed"])
              + f": {fail_msg.split(': ')[1] if ': ' in fail_msg else fail_msg}). ")
    return t


def stick_conclusions(out, stick_rows):
    """Choice 2: fills ``out``; returns its paragraph."""
    sok = [r for r in stick_rows if usable(r)]
    budget = NEGLIGIBLE * TARGET
    meets = [r for r in sok if max(r["max_rel_change_FA_loading"], r["max_rel_change_FA_unloading"]) <= budget]
    ref = max(sok, key=lambda r: r["stick_stiffness"])
    smallest = min(meets, key=lambda r: r["stick_stiffness"]) if meets else None
    tr = {r["stick_stiffness"]: r["solve_s"] / ref["solve_s"] for r in sok}
    out["stick_smallest_meeting"] = smallest and smallest["stick_stiffness"]
    out["stick_time_ratio_to_reference"] = {f"{k:.0e}": v for k, v in tr.items()}
    noise = _spread(sok) <= 1.1
    t = ("Friction regularization (hysteresis cycle, reference k_t = %.0e): " % ref["stick_stiffness"]
         + "; ".join(f"k_t = {r['stick_stiffness']:.0e}: loop area {_pct(r['rel_change_loop_area'])}, F_A "
                     f"{max(r['max_rel_change_FA_loading'], r['max_rel_change_FA_unloading']):.1e}"
                     for r in sok if r is not ref)
         + ". " + (f"From k_t = {smallest['stick_stiffness']:.0e} on, F_A moves by less than {budget:.0e} "
                   f"({100 * NEGLIGIBLE:.0f}% of the budget) on both branches. " if smallest else "")
         + f"Iterations per step {min(r['iterations_per_step'] for r in sok):.0f}-"
           f"{max(r['iterations_per_step'] for r in sok):.0f} at every k_t"
         + (" (within 10%: the time ratios to the reference, " if noise else " (time ratios to the reference ")
         + ", ".join(f"{k:.0e} {v:.2f}x" for k, v in tr.items())
         + (", are the shared machine's noise, not cost): the stick stiffness costs nothing, so keep the default "
            "(equal to walls.stiffness)." if noise else ")."))
    if "max_rel_error_FA_vs_elastica" in ref and smallest:
        t += (f" Against the elastica with friction every k_t >= {smallest['stick_stiffness']:.0e} is within "
              f"{max(r['max_rel_error_FA_vs_elastica'] for r in meets):.1e} (the N = 100 segment error).")
    return t


def segment_text(seg):
    """Choice 3's paragraph."""
    t = (f"Segment count ({seg['source']}, tol {seg['tol']:g}): error "
         + ", ".join(f"{r['max_rel_error_FA']:.1e} at N = {r['segments']}" for r in seg["rows"])
         + f" (order {seg['order']:.2f}), time "
         + ", ".join(f"{1e3 * r['solve_s']:.0f} ms" for r in seg["rows"]) + ". ")
    if seg["segments_for_target"]:
        c = seg["check_runs"][-1]
        t += (f"The power law puts {100 * TARGET:.1f}% at N = {seg['segments_for_target_interpolated']:.0f}; the run at "
              f"N = {c['segments']} (k = {DEFAULT_K:.0e}) gives {c['max_rel_error_FA']:.2e} in {1e3 * c['solve_s']:.1f} ms.")
    return t


def extensible_conclusions(out, ext_rows, rod_rows, ext_slopes, tol_check):
    """Choice 4: fills ``out``; returns its paragraph."""
    ns = sorted({r["segments"] for r in ext_rows})
    t = "Node coordinates with stretching springs (FIRE, Gershgorin mass) against rodsim's angles, 10 load steps: "
    parts = []
    for n in ns:
        rb = rod_rows[(n, "banded")]
        rd = rod_rows[(n, "diagonal")]
        rs = [r for r in ext_rows if r["segments"] == n]
        parts.append(f"N = {n}: rodsim {1e3 * rb['time_per_equilibrium_s']:.2f} ms per equilibrium (banded; "
                     f"diagonal {1e3 * rd['time_per_equilibrium_s']:.2f} ms), error {rb['max_rel_error_FA']:.1e}; "
                     + ", ".join(f"EA = {r['EA']:.0e}: {_fmt_err(r['max_rel_error_FA'])} "
                                 f"({_fmt_err(r['extensibility_error_FA'])} from extensibility), "
                                 f"{r['time_ratio_to_rodsim_banded']:.0f}x the time (CPU {r['cpu_ratio_to_rodsim_banded']:.0f}x)"
                                 for r in rs))
    t += "; ".join(parts) + ". "
    lims = [d for d in (rod_rows[(n, "banded")].get("node_model_limit") for n in ns) if d]
    if lims:
        t += ("The extensibility error is measured against the node model's own EA -> inf limit (Richardson on "
              "the two stiffest EA); that limit differs from rodsim by the contact model (nodal walls against "
              "rodsim's fillet extrema): " + ", ".join(
                  f"N = {d['segments']}: {_fmt_err(d['contact_model_difference_FA_free'])} free, "
                  f"{_fmt_err(d['contact_model_difference_FA_contact'])} in contact (its error against the elastica "
                  f"{d['max_rel_error_FA']:.1e})" for d in lims) + ". ")
    if ext_slopes:
        t += ("The extensibility error falls as EA^" + "/".join(f"{s:.2f}" for s in ext_slopes.values())
              + " (the strain F/EA shortens the excess length, and F_A is steep in it in point contact) and "
              "the iterations per step grow with EA (the stiffness gap of the diagonal mass). ")
    t += _ea_needed_text(out, ext_rows, ns, ext_slopes)
    return (t + ". rodsim's time includes its Python load-path overhead (contact regions, outputs), the node model's "
            "only its kernel, so the ratios favour the node model"
            f". Tolerances: 10x tighter changes the extensible rod's F_A by "
            f"{tol_check['extensible']['max_rel_change_FA']:.1e}, 100x tighter rodsim's by "
            f"{tol_check['rodsim']['max_rel_change_FA']:.1e}.")


def _ea_needed_text(out, ext_rows, ns, ext_slopes):
    """The EA at which the extensibility error becomes negligible: measured, else extrapolated."""
    budget = NEGLIGIBLE * TARGET
    ext_need = {}
    for n in ns:
        pts = [r for r in ext_rows if r["segments"] == n and r["converged"] and r["extensibility_error_FA"] is not None]
        ext_need[n] = min((r["EA"] for r in pts if r["extensibility_error_FA"] <= budget), default=None)
    out["extensible_EA_with_negligible_extensibility"] = ext_need
    it_slope, ea_need = {}, {}
    for n in ns:
        pts = [r for r in ext_rows if r["segments"] == n and r["converged"] and r["EA"] >= 1e6]
        if len(pts) >= 2:
            it_slope[n] = float(np.polyfit(np.log([r["EA"] for r in pts]), np.log([r["iterations_per_step"] for r in pts]), 1)[0])
            top = max(pts, key=lambda r: r["EA"])
            if n in ext_slopes and top["extensibility_error_FA"] > budget:
                ea_need[n] = top["EA"] * (top["extensibility_error_FA"] / budget) ** (-1.0 / ext_slopes[n])
    out["extensible_iterations_slope_in_EA"] = it_slope
    out["extensible_EA_needed_extrapolated"] = ea_need
    t = ("EA needed for the extensibility to use < 10% of the budget: "
         + ", ".join(f"N = {n}: {('%.0e' % v) if v else 'beyond 1e8'}" for n, v in ext_need.items()))
    if ea_need:
        t += (" (extrapolated along the fitted power law: " + ", ".join(
            f"N = {n}: EA ~ {v:.0e}, where the iterations per step, growing as EA^{it_slope[n]:.2f}, would be "
            f"{(v / max(r['EA'] for r in ext_rows if r['segments'] == n)) ** it_slope[n]:.1f}x those at the largest EA measured"
            for n, v in ea_need.items()) + ")")
    return t


def exact_wall_conclusions(out, limit, best):
    """Choice 5: fills ``out``; returns its paragraph."""
    n_exact = segments_with_exact_walls(limit)
    out["segments_for_target_with_exact_walls"] = n_exact
    t = ("An exact wall projection (not implemented; estimated as k -> inf) would give the errors "
         + ", ".join(f"N = {n}: {d['error_at_infinite_stiffness']:.2e}" for n, d in limit.items()) + ". ")
    if n_exact and best:
        t += (f"It would meet {100 * TARGET:.1f}% from N = {n_exact:.0f} instead of N = {best['segments']} with k = "
              f"{best['stiffness']:.0e}: {100 * (1 - n_exact / best['segments']):.0f}% fewer segments, at a cost per "
              "iteration and an iteration count that are not measured. ")
    return t + "Material outside the channel (upstream of A, beyond B) is not modelled and not measured."


def _pct(x):
    """A relative change in percent, readable at any size."""
    return f"{100 * x:+.2f}%" if abs(100 * x) >= 0.01 or x == 0 else f"{100 * x:+.0e}%"


def _spread(rows):
    it = [r["iterations_per_step"] for r in rows]
    return max(it) / min(it)


def _pen_slope(ok):
    out = []
    for n in sorted({r["segments"] for r in ok}):
        rr = [r for r in ok if r["segments"] == n and r["stiffness"] >= 1e6 and r["max_penetration_h"] > 0]
        if len(rr) >= 2:
            out.append(np.polyfit(np.log([r["stiffness"] for r in rr]), np.log([r["max_penetration_h"] for r in rr]), 1)[0])
    return "/".join(f"{x:.2f}" for x in out) if out else "n/a"


def segments_with_exact_walls(limit):
    """N at which the k -> inf error meets the target: local power law between the bracketing counts."""
    pts = sorted((n, d["error_at_infinite_stiffness"]) for n, d in limit.items())
    for (na, ea), (nb, eb) in zip(pts, pts[1:]):
        if ea > TARGET >= eb:
            p = math.log(ea / eb) / math.log(nb / na)
            return na * (ea / TARGET) ** (1.0 / p)
    return None


def _slopes(limit):
    s = [d["penalty_error_slope_in_k"] for d in limit.values() if d["penalty_error_slope_in_k"] is not None]
    return "/".join(f"{x:.2f}" for x in s) if s else "n/a"


def _fmt_err(e):
    return "n/c" if e is None else f"{e:.1e}"



def summary_table(out, limit, stick_rows, seg, ext_rows, wall_rows):
    """One row per choice: the JSON's ``summary_table``, which docs/generate.py puts in docs/performance.md."""
    ok = [r for r in wall_rows if usable(r)]
    lines = ["| choice | measured | what it buys | what it costs | cheapest meeting 0.3% in F_A |", "|---|---|---|---|---|"]
    pen = out["penalty_error_by_stiffness_max_over_N"]
    cr = out["wall_time_ratio_to_default_geomean"]
    ks = list(pen)
    best = out["cheapest_wall_run_meeting_target"]
    bad = sorted({r["stiffness"] for r in wall_rows if not r["failed"] and not usable(r)})
    failed = sorted({r["stiffness"] for r in wall_rows if r["failed"]})
    lines.append(f"| walls.stiffness | {ks[0]}-{ks[-1]}"
                 + (f" ({', '.join('%.0e' % k for k in bad)}: unconverged steps)" if bad else "")
                 + (f" ({', '.join('%.0e' % k for k in failed)}: RelaxationError)" if failed else "")
                 + f", N = {', '.join(str(n) for n in limit)} | "
                 f"penalty error {pen[ks[0]]:.0e} .. {pen[ks[-1]]:.0e} (~1/k) | {cr.get(ks[0], float('nan')):.2f}x .. "
                 f"{cr.get(ks[-1], float('nan')):.2f}x the time of 1e7 | "
                 + (f"k = {best['stiffness']:.0e} (with N = {best['segments']})" if best else "not met") + " |")
    sok = [r for r in stick_rows if usable(r)]
    sm = out["stick_smallest_meeting"]
    tr = out["stick_time_ratio_to_reference"]
    lines.append(f"| walls.stick_stiffness | {sok[0]['stick_stiffness']:.0e}-{sok[-1]['stick_stiffness']:.0e}, friction cycle | "
                 f"loop area {100 * sok[0]['rel_change_loop_area']:+.0f}% at {sok[0]['stick_stiffness']:.0e}, "
                 f"< {max(abs(r['rel_change_loop_area']) for r in sok if r['stick_stiffness'] >= (sm or np.inf)) * 100:.1g}% from "
                 f"{(sm or 0):.0e} on | {min(r['iterations_per_step'] for r in sok):.0f}-"
                 f"{max(r['iterations_per_step'] for r in sok):.0f} iterations per step at every k_t (time "
                 f"{min(tr.values()):.2f}x-{max(tr.values()):.2f}x the reference) | "
                 + (f"any k_t >= {sm:.0e}; default (= walls.stiffness) |" if sm else "not met |"))
    if not seg.get("missing"):
        rows = seg["rows"]
        lines.append(f"| rod.segments | {rows[0]['segments']}-{rows[-1]['segments']} ({seg['source'].split('/')[-1]}) | "
                     f"error ~ N^-{seg['order']:.2f} | time ~ N^{_time_slope(rows):.2f} | "
                     + (f"N = {seg['segments_for_target']} |" if seg["segments_for_target"] else "- |"))
    if ext_rows:
        big = max(r["EA"] for r in ext_rows)
        rr = [r for r in ext_rows if r["EA"] == big]
        lines.append(f"| angles vs node coordinates | EA = {min(r['EA'] for r in ext_rows):.0e}-{big:.0e}, N = "
                     f"{', '.join(str(r['segments']) for r in rr)} | exact inextensibility: no extensibility error "
                     f"(node model at EA = {big:.0e}: " + ", ".join(_fmt_err(r["extensibility_error_FA"]) for r in rr)
                     + f") | node model {', '.join('%.0fx' % r['time_ratio_to_rodsim_banded'] for r in rr)} the time "
                     f"(CPU {', '.join('%.0fx' % r['cpu_ratio_to_rodsim_banded'] for r in rr)}) at EA = {big:.0e} | "
                     f"angles (rodsim) |")
    lines.append("| exact wall projection | k -> inf extrapolation | "
                 + ", ".join(f"{d['error_at_infinite_stiffness']:.1e}" for d in limit.values())
                 + " (vs " + ", ".join(
                     f"{next(r['max_rel_error_FA'] for r in ok if r['segments'] == n and r['stiffness'] == DEFAULT_K):.1e}"
                     for n in limit if any(r['segments'] == n and r['stiffness'] == DEFAULT_K for r in ok))
                 + f" at k = 1e7), N = {', '.join(str(n) for n in limit)} | not implemented | "
                 + (f"not needed: would save N {best['segments']} -> {out['segments_for_target_with_exact_walls']:.0f} |"
                    if best and out.get("segments_for_target_with_exact_walls") else "- |"))
    lines.append("| material outside the channel | not measured | - | - | - |")
    return "\n".join(lines)


def _time_slope(rows):
    return float(np.polyfit(np.log([r["segments"] for r in rows]), np.log([r["solve_s"] for r in rows]), 1)[0])



# ---------------------------------------------------------------------------------------------------
# figure
# ---------------------------------------------------------------------------------------------------

def plot(path, wall_rows, limit, stick_rows, seg, ext_rows, rod_rows):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(2, 2, figsize=(12, 9))
    _plot_walls(ax[0, 0], plt.cm.viridis, wall_rows, limit)
    _plot_stick(ax[0, 1], stick_rows)
    if not seg.get("missing"):
        _plot_segments(ax[1, 0], seg)
    if ext_rows:
        _plot_extensible(ax[1, 1], ext_rows, rod_rows)
    fig.suptitle("Modelling choices: cost and accuracy (h = 0.05, one run)")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _plot_walls(a, cmap, wall_rows, limit):
    ns = sorted({r["segments"] for r in wall_rows})
    colors = {n: cmap(i / max(1, len(ns) - 1)) for i, n in enumerate(ns)}
    for n in ns:
        rr = [r for r in wall_rows if r["segments"] == n and usable(r)]
        a.loglog([r["stiffness"] for r in rr], [r["max_rel_error_FA"] for r in rr], "o-", color=colors[n], label=f"N = {n}")
        bad = [r for r in wall_rows if r["segments"] == n and not usable(r)]
        if bad:
            a.plot([r["stiffness"] for r in bad], [TARGET * 10] * len(bad), "x", color=colors[n], ms=9)
        if n in limit:
            a.axhline(limit[n]["error_at_infinite_stiffness"], color=colors[n], ls=":", lw=1)
    a.axhline(TARGET, color="r", ls="--", lw=1, label="target 0.3%")
    a.set_xlabel("walls.stiffness (EI/L^3 per node)")
    a.set_ylabel("max |F_A / F_A,elastica - 1|")
    a.set_title("1. wall penalty: error (dotted: k -> inf; x: no result)", fontsize=10)
    a.legend(fontsize=8)
    b = a.twinx()
    for n in ns:
        rr = [r for r in wall_rows if r["segments"] == n and usable(r)]
        b.loglog([r["stiffness"] for r in rr], [r["solve_s"] * 1e3 for r in rr], "s--", color=colors[n], alpha=0.5, ms=3)
    b.set_ylabel("solve time, ms (dashed)")


def _plot_stick(a, stick_rows):
    sok = [r for r in stick_rows if usable(r)]
    ref = max(sok, key=lambda r: r["stick_stiffness"])["stick_stiffness"]
    rr = [r for r in sok if r["stick_stiffness"] != ref]
    kt = [r["stick_stiffness"] for r in rr]
    a.loglog(kt, [max(abs(r["rel_change_loop_area"]), 1e-12) for r in rr], "o-", label="|loop area / ref - 1|")
    a.loglog(kt, [max(r["max_rel_change_FA_loading"], 1e-12) for r in rr], "s-", label="max |dF_A| / F_A, loading")
    a.loglog(kt, [max(r["max_rel_change_FA_unloading"], 1e-12) for r in rr], "^-", label="max |dF_A| / F_A, unloading")
    a.axhline(NEGLIGIBLE * TARGET, color="r", ls="--", lw=1, label="10% of the 0.3% budget")
    a.set_ylim(1e-10, 3)
    a.set_xlabel(f"walls.stick_stiffness (EI/L^3 per node); reference {ref:.0e}")
    a.set_ylabel("change against the reference run")
    a.set_title("2. friction regularization: hysteresis cycle (N = 100)")
    a.legend(fontsize=8, loc="upper right")
    b = a.twinx()
    b.semilogx([r["stick_stiffness"] for r in sok], [1e3 * r["solve_s"] for r in sok], "k--", alpha=0.5)
    b.set_ylim(0, 1.5e3 * max(r["solve_s"] for r in sok))
    b.set_ylabel("solve time, ms (dashed)")


def _plot_segments(a, seg):
    rows = seg["rows"]
    a.loglog([r["segments"] for r in rows], [r["max_rel_error_FA"] for r in rows], "o-", label="error (speed_accuracy.json)")
    for c in seg["check_runs"]:
        a.loglog(c["segments"], c["max_rel_error_FA"], "r*", ms=12, label=f"this run, N = {c['segments']}")
    a.axhline(TARGET, color="r", ls="--", lw=1)
    b = a.twinx()
    b.loglog([r["segments"] for r in rows], [1e3 * r["solve_s"] for r in rows], "s--", color="gray", label="time")
    b.set_ylabel("solve time, ms (gray)")
    a.set_xlabel("segments N")
    a.set_xticks([r["segments"] for r in rows])
    a.set_xticklabels([str(r["segments"]) for r in rows])
    a.minorticks_off()
    a.set_ylabel("max F_A error")
    a.set_title("3. segment count (k = 1e7)")
    a.legend(fontsize=8, loc="lower left")


def _plot_extensible(a, ext_rows, rod_rows):
    for n, mk in zip(sorted({r["segments"] for r in ext_rows}), "os^"):
        rr = [r for r in ext_rows if r["segments"] == n and r["converged"]]
        a.loglog([1e3 * r["time_per_equilibrium_s"] for r in rr], [r["max_rel_error_FA"] for r in rr], mk + "-",
                 color="C1", label=f"nodes + EA springs, N = {n}")
        for r in rr:
            a.annotate(f"{r['EA']:.0e}", (1e3 * r["time_per_equilibrium_s"], r["max_rel_error_FA"]), fontsize=7)
        for mass, c in (("banded", "C0"), ("diagonal", "C2")):
            q = rod_rows[(n, mass)]
            a.loglog(1e3 * q["time_per_equilibrium_s"], q["max_rel_error_FA"], mk, color=c, ms=10,
                     label=f"rodsim angles ({mass} mass), N = {n}")
    a.axhline(TARGET, color="r", ls="--", lw=1)
    a.set_xlabel("time per equilibrium, ms")
    a.set_ylabel("max F_A error vs elastica")
    a.set_title("4. exactly inextensible angles vs node coordinates (labels: EA)")
    a.set_ylim(top=300)
    a.legend(fontsize=6.5, loc="upper left")


# ---------------------------------------------------------------------------------------------------
# driver
# ---------------------------------------------------------------------------------------------------

def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer stiffnesses, segment counts and EA")
    parser.add_argument("--repeat", type=int, default=3, help="rodsim runs per configuration; the best time is kept")
    parser.add_argument("--json", type=Path, default=None)
    parser.add_argument("--figure", type=Path, default=None)
    args = parser.parse_args(argv)
    if args.json is None:
        args.json = ROOT / "benchmarks" / "results" / ("modelling_choices_quick.json" if args.quick else "modelling_choices.json")
    if args.figure is None and not args.quick:
        args.figure = ROOT / "media" / "modelling_choices.png"
    t_start = time.perf_counter()
    dlA = FEED_H2 * H * H * np.arange(1, STEPS + 1) / STEPS
    theory = elastica_curve(H, dlA).FA
    rodsim.simulate(validation_scene(100, steps=2))     # compile / load the kernels once

    print("3. segment count: from speed_accuracy.json, checked at the N it gives for the target", flush=True)
    seg, n_pick = segment_count(args.repeat, theory)
    ns = sorted(set((QUICK_WALL_N if args.quick else WALL_N) + ([n_pick] if n_pick else [])))
    print("1. wall penalty stiffness", flush=True)
    wall_rows, curves = wall_sweep(ns, QUICK_WALL_K if args.quick else WALL_K, args.repeat, theory)
    limit = penalty_limit(wall_rows, curves, theory)
    tight = [] if args.quick else stiff_wall_tolerance(100, [1e7, 1e9, 1e10], TOL / 100, theory)
    print("2. friction regularization", flush=True)
    stick_rows, stick_scene = stick_sweep(QUICK_STICK_K if args.quick else STICK_K, args.repeat)
    print("4. angles against node coordinates", flush=True)
    ext_rows, rod_rows, ext_scene, tol_check, ext_slopes, ext_check = extensible(
        QUICK_EXT_N if args.quick else EXT_N, QUICK_EXT_EA if args.quick else EXT_EA, args.repeat)

    out, text = conclusions(wall_rows, limit, stick_rows, seg, ext_rows, rod_rows, ext_slopes, tol_check, tight)
    summary = summary_table(out, limit, stick_rows, seg, ext_rows, wall_rows)
    print("\n### Summary\n\n" + summary)
    print("\nConclusions (from this run):\n" + "\n".join("* " + t for t in text))
    if args.figure is not None:
        plot(args.figure, wall_rows, limit, stick_rows, seg, ext_rows, rod_rows)
    wall_s = time.perf_counter() - t_start
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps({
        "target_rel_error_FA": TARGET, "negligible_fraction": NEGLIGIBLE, "quick": args.quick, "repeat": args.repeat,
        "validation_scene": {"h": H, "feed_h2": FEED_H2, "steps": STEPS, "clamp": "rigid", "walls_mu": 0.0,
                             "symmetry": "mirror", "method": "fire", "mass": "banded", "tol": TOL,
                             "theory": "rodsim.theory.elastica_curve"},
        "machine": machine(),
        "wall_stiffness": {"rows": wall_rows, "limit_by_segments": {str(n): d for n, d in limit.items()},
                           "tighter_tolerance": tight},
        "stick_stiffness": {"scene": stick_scene, "rows": stick_rows},
        "segments": seg,
        "extensible": {"scene": ext_scene, "finite_difference_check": ext_check, "tolerance_check": tol_check,
                       "extensibility_error_slope_in_EA": {str(n): s for n, s in ext_slopes.items()},
                       "rodsim": list(rod_rows.values()), "rows": ext_rows},
        "not_measured": ["material outside the channel (upstream of A, beyond B): rodsim takes it straight and "
                         "rigidly guided; no model of it to compare with",
                         "exact wall projection: not implemented; its accuracy is estimated by the k -> inf "
                         "extrapolation of the penalty (limit_by_segments), its cost is not measured"],
        "conclusions": out, "summary_table": summary, "text": text, "benchmark_wall_s": wall_s}, indent=2, default=float))
    print(f"\nwrote {args.json}" + (f" and {args.figure}" if args.figure is not None else "") + f" ({wall_s:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
