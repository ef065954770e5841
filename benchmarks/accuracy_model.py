"""The error model behind ``solver.accuracy``: F_A error against the exact elastica, fitted and verified.

    python benchmarks/accuracy_model.py [--quick] [--workers 2] [--cache FILE] [--no-verify | --verify-only]

A few minutes on 2 cores (--quick: a check of the script). Writes benchmarks/results/accuracy_model.json
(``accuracy_model_quick.json`` with --quick), prints the tables and the constants of rodsim/accuracy.py.
Workflow: run it (or ``--no-verify``), copy the printed constants into rodsim/accuracy.py, then
``--verify-only`` (keeps the JSON's measurements and fit) checks the shipped constants against the fit
and verifies them on held-out scenes. Runs are deterministic, so the fit reproduces exactly.

Every error is max |F_A / F_A,elastica - 1| over the load steps of a frictionless load curve
0 -> 2.8 h^2 (free buckling, first contact, point contact; the end of point contact is at ~3 h^2), the
reference being ``rodsim.theory.elastica_curve`` (elliptic integrals and shooting, no code shared with
the simulator); elastica states whose shooting residual exceeds THEORY_RESIDUAL are left out and
counted (seen only with alpha = 200, beta = inf: for ~0.01 h^2 after first contact it returns the onset
state with a residual of ~3e-5, a defect of rodsim.theory). The error peaks just after first contact,
where F_A(Delta_lA) is steep, so every grid (rigid or elastic clamp) has a load step at 1.001 x that
clamp's elastica first contact, then GRID_SPACING_H2 (F_A is smooth along the curve: the contact point
moves continuously along the rod, rodsim/kernels/forces.py: walls). A few runs on DENSE_SPACING_H2
grids measure what the grids miss between steps (a correction factor on C).

The error splits into a discretization part and the wall penalty's: every convergence run is made at
the two stiffest PENALTY_K, F_A is linear in 1/k (checked at N = PENALTY_N with the softest one), so
the two extrapolate step by step to rigid walls, F_A,inf. The discretization error is
max |F_A,inf / F_A,elastica - 1| and the penalty constant D = max |F_A(k) - F_A,inf| / F_A,elastica * k
(at k = K_REF); by the triangle inequality the error at any k is at most their sum, which is the model.
(Taking err(K_REF) - D/K_REF as the discretization part instead is wrong once the two are of one size:
their maxima lie at different load steps, the first just after first contact, the second later in point
contact, so the difference underestimates the discretization error and steepens the fitted order.)

Stages (FIRE, banded mass, solver.tol = TOL_REF_H * h unless said):

1. ``rigid``: rigid clamp (``symmetry = "mirror"``), h in H_RIGID, odd N in N_RIGID.
2. ``elastic``: elastic clamps (symmetry none), (h, alpha, beta) in ELASTIC, odd N in N_ELASTIC.
3. ``penalty`` (from the runs of 1 and 2): D(h), the largest over N and clamps (the rigid clamp's is the
   largest: a clamp's D grows toward it as alpha, beta grow), and the 1/k law checked at N = PENALTY_N.
4. ``tol``: F_A against the tol-1e-9 run at the same N, for tol in TOLS (h in H_TOL, N in N_TOL): the
   tolerance part, bounded by C_TOL tol / h (C_TOL the largest measured err h / tol).
5. ``dense``: the sampling check above.
6. ``fit`` per regime (rigid clamp fed only to FREE_MARGIN x first contact, rigid clamp through point
   contact, elastic clamp = the worst clamp per h and N): the discretization error = C(h) N^-p with p
   by least squares of its log on log N over N >= FIT_MIN_N (one p, an intercept per h), and C(h) the
   upper envelope max_N err N^p x sampling factor, so that the model bounds every measured point;
   beyond the largest fitted N the slope is min(p, ORDER). rodsim/accuracy.py multiplies the model by
   its SAFETY margin.
7. ``verify``: scenes not used in the fit (other h, other clamps, a free rigid run), resolved by the
   *shipped* rodsim.accuracy for several requested accuracies; the measured error must be <= the request.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np
from provenance import machine

ROOT = Path(__file__).resolve().parents[1]
FEED_H2 = 2.8          # load curve 0 -> 2.8 h^2: free buckling, first contact, point contact
K_REF = 1e7            # walls.stiffness of the fit (the default)
TOL_REF_H = 1e-5       # solver.tol of the convergence runs = TOL_REF_H * h: its own error C_TOL tol / h < 1e-7
MAX_ITER = 100000      # per relaxation (unconverged steps are recorded, not hidden)
H_RIGID = [0.01, 0.02, 0.05, 0.1, 0.2]
N_RIGID = [17, 25, 51, 101, 201, 401, 801]
GRID_SPACING_H2 = 0.02    # load-step spacing after the step at first contact (the error is smooth there)
FREE_MARGIN = 0.99     # the free regime: feeds up to this fraction of the elastica's first contact
PENALTY_K = (1e6, 3e6, 1e7)  # walls.stiffness: every run at the two stiffest (extrapolated to rigid walls),
PENALTY_N = 101              # at this N also at the softest (checks the 1/k law)
H_TOL = [0.01, 0.05, 0.2]
N_TOL = [51, 201]
TOLS = [1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 1e-6, 1e-7]
# (h, alpha, beta): the three clamps of tests/test_validation.py and scenarios/elastic_clamp.toml at
# h = 0.05, the softest corner (200, 5), a nearly rigid one, a transverse spring alone; the softest
# rotational spring with and without the transverse one at four more h
ELASTIC = ([(0.05, a, b) for a, b in [(500.0, 20.0), (200.0, 50.0), (math.inf, 5.0), (1000.0, 10.0),
                                      (200.0, 5.0), (1e4, 1e3), (200.0, math.inf)]]
           + [(h, a, b) for h in (0.01, 0.02, 0.1, 0.2) for a, b in [(math.inf, 5.0), (200.0, 5.0)]])
N_ELASTIC = [51, 101, 201, 401, 801]
# the sampling check: the peaks between grid points (the steep rise after first contact), from grids of
# spacing DENSE_SPACING_H2; the ratio corrects C of that clamp kind
DENSE = [(0.05, math.inf, 5.0, 51), (0.05, math.inf, 5.0, 201), (0.05, 1000.0, 10.0, 51),
         (0.05, math.inf, math.inf, 17), (0.05, math.inf, math.inf, 51), (0.2, math.inf, math.inf, 51)]
ORDER = 2.0            # the scheme's order: beyond the largest fitted N no steeper slope is assumed
DENSE_SPACING_H2 = 1e-3
FIT_MIN_N = 51         # slopes from N >= this (the envelope C uses every N)
THEORY_RESIDUAL = 1e-9  # elastica states with a larger shooting residual are no reference (left out, counted)
# held-out scenes for the verification: (h, alpha, beta, symmetry), and the accuracies requested
VERIFY_SCENES = [(0.03, math.inf, math.inf, "mirror"), (0.15, math.inf, math.inf, "mirror"),
                 (0.07, math.inf, math.inf, "none"), (0.05, 300.0, 30.0, "none"), (0.03, 2000.0, 8.0, "none"),
                 (0.08, math.inf, 10.0, "none")]
VERIFY_ACCURACY = {"rigid": [1e-2, 3e-3, 1e-3, 8e-4], "elastic": [1e-2, 3e-3, 1e-3]}  # the finest just above the
# wall penalty's floor at K_REF (rodsim.accuracy.smallest_accuracy)

QUICK = dict(H_RIGID=[0.01, 0.05, 0.2], N_RIGID=[17, 25, 51, 101, 201], H_TOL=[0.05], N_TOL=[51],
             ELASTIC=[(0.05, math.inf, 5.0), (0.05, 500.0, 20.0)], N_ELASTIC=[51, 101],
             DENSE=[(0.05, math.inf, 5.0, 51), (0.05, math.inf, math.inf, 51)],
             VERIFY_SCENES=[(0.03, math.inf, math.inf, "mirror"), (0.05, 300.0, 30.0, "none")],
             VERIFY_ACCURACY={"rigid": [1e-2], "elastic": [1e-2]})


# ----------------------------------------------------------------------------- measurement
def _scene(h, n, feed, steps, tol, k=K_REF, alpha=math.inf, beta=math.inf, max_iter=MAX_ITER):
    import rodsim
    rigid = math.isinf(alpha) and math.isinf(beta)
    return rodsim.Scene(channel=rodsim.Channel(h), rod=rodsim.Rod(n), clamp=rodsim.Clamp(alpha=alpha, beta=beta),
                        walls=rodsim.Walls(stiffness=k),
                        loading=rodsim.Loading(feed=feed, steps=steps, unload=False),
                        solver=rodsim.Solver(tol=tol, max_iter=max_iter, allow_unconverged=True,
                                             symmetry="mirror" if rigid else "none"),
                        contact=rodsim.Contact.for_segments(n))


def first_contact(h, alpha=math.inf, beta=math.inf):
    from rodsim.theory import elastica_curve
    th = elastica_curve(h, [1e-3 * h * h], alpha=alpha, beta=beta)
    return next(t["dlA"] for t in th.transitions if t["event"] == "first_contact")


def contact_grid(h, alpha=math.inf, beta=math.inf, feed_h2=FEED_H2, spacing_h2=GRID_SPACING_H2, eps=1e-3):
    """(feed, steps) of a uniform grid with a step at (1 + eps) x the elastica's first contact (of that clamp)."""
    d_c = first_contact(h, alpha, beta) * (1.0 + eps)
    j = max(1, round(d_c / (spacing_h2 * h * h)))
    step = d_c / j
    steps = int(math.ceil(feed_h2 * h * h / step))
    return step * steps, steps


def _theory(h, dlA, alpha, beta):
    """F_A of the elastica, nan where its shooting did not converge (residual > THEORY_RESIDUAL: seen
    with alpha = 200, beta = inf for ~0.01 h^2 after first contact, where it returns the onset state)."""
    from rodsim.theory import elastica_curve
    th = elastica_curve(h, dlA, alpha=alpha, beta=beta)
    return np.where(th.residual <= THEORY_RESIDUAL, th.FA, np.nan), float(np.max(th.residual))


def run_case(case):
    """One simulation against the elastica; returns a JSON-able row."""
    import rodsim
    kind, h, n, alpha, beta, feed, steps, tol, k = (case[key] for key in
                                                   ("kind", "h", "n", "alpha", "beta", "feed", "steps", "tol", "k"))
    scene = case.get("scene") or _scene(h, n, feed, steps, tol=tol, k=k, alpha=alpha, beta=beta)
    t0 = time.perf_counter()
    r = rodsim.simulate(scene)
    wall = time.perf_counter() - t0
    fa_th, th_residual = _theory(h, r.history["dlA"], alpha, beta)
    bad = np.isnan(fa_th)
    rel = np.where(bad, 0.0, r.history["FA"] / np.where(bad, 1.0, fa_th) - 1.0)
    free = r.history["dlA"] <= FREE_MARGIN * first_contact(h, alpha, beta)   # the elastica's, not the rod's
    i = int(np.argmax(np.abs(rel)))
    row = {key: case[key] for key in ("kind", "h", "n", "alpha", "beta", "feed", "steps", "tol", "k")}
    row.update({
        "feed_h2": feed / h / h, "err": float(np.abs(rel).max()),
        "err_free": float(np.abs(rel[free]).max()) if free.any() else 0.0,
        "err_contact": float(np.abs(rel[~free]).max()) if (~free).any() else 0.0,
        "worst_dlA_h2": float(r.history["dlA"][i] / h / h), "worst_sign": int(np.sign(rel[i])),
        "unconverged_steps": int(r.solver_stats["unconverged_steps"]),
        "max_penetration_h": float(r.solver_stats["max_penetration"] / h),
        "iterations_per_step": float(r.solver_stats["iterations_per_step"]),
        "solve_s": float(r.timings["solve_s"]), "wall_s": wall,
        "patterns": sorted(str(p) for p in set(r.history["pattern"])),
        "jumps": len(r.solver_stats.get("jumps", []) or []),
        "theory_unconverged_steps": int(bad.sum()), "theory_max_residual": th_residual,
    })
    if case.get("keep_FA"):
        row["dlA"] = r.history["dlA"].tolist()
        row["FA"] = r.history["FA"].tolist()
        row["FA_theory"] = fa_th.tolist()      # (nan, written as NaN, where the elastica is not a reference)
    for key in ("accuracy", "resolved_tol", "symmetry", "predicted"):
        if key in case:
            row[key] = case[key]
    return row


def _case(kind, h, n, feed, steps, tol=None, k=K_REF, alpha=math.inf, beta=math.inf, **extra):
    tol = TOL_REF_H * h if tol is None else tol
    return dict(kind=kind, h=h, n=n, alpha=alpha, beta=beta, feed=feed, steps=steps, tol=tol, k=k, **extra)


def _convergence(kind, h, n, alpha=math.inf, beta=math.inf):
    """The runs of one convergence point: at the two stiffest PENALTY_K (at PENALTY_N all three)."""
    ks = PENALTY_K if n == PENALTY_N else PENALTY_K[1:]
    return [_case(kind, h, n, *contact_grid(h, alpha, beta), k=k, alpha=alpha, beta=beta, keep_FA=True) for k in ks]


def measure(cfg, workers, cache=None):
    cases = []
    for h in cfg["H_RIGID"]:
        for n in sorted(set(cfg["N_RIGID"]) | {PENALTY_N}):
            cases += _convergence("rigid", h, n)
    for h in cfg["H_TOL"]:
        feed, steps = contact_grid(h, spacing_h2=0.05)
        for n in cfg["N_TOL"]:
            cases += [_case("tol", h, n, feed, steps, tol=t, keep_FA=True) for t in cfg["TOLS"] + [1e-9]]
    for h, a, b, n in cfg["DENSE"]:          # (compared with the K_REF convergence run of that h, clamp and N)
        steps = int(round(FEED_H2 / DENSE_SPACING_H2))
        cases.append(_case("dense", h, n, FEED_H2 * h * h, steps, alpha=a, beta=b))
    for h, a, b in cfg["ELASTIC"]:
        for n in sorted(set(cfg["N_ELASTIC"]) | {PENALTY_N}):
            cases += _convergence("elastic", h, n, a, b)
    # the slow ones first, so that the pool stays busy
    cases.sort(key=lambda c: -c["n"] * c["steps"] * (1 if math.isinf(c["alpha"]) else 4))
    return _run_all(cases, workers, cache)


def _key(case):
    return json.dumps({k: case[k] for k in ("kind", "h", "n", "alpha", "beta", "feed", "steps", "tol", "k")},
                      default=str, sort_keys=True)


def _run_all(cases, workers, cache=None):
    """Run the cases in a process pool, printing each as it finishes; with ``cache`` (a JSON-lines file)
    finished rows are kept and reused (runs are deterministic)."""
    done = {}
    if cache is not None and cache.exists():
        for line in cache.read_text().splitlines():
            entry = json.loads(line)
            done[entry["key"]] = entry["row"]
    rows = {}
    todo = [c for c in cases if _key(c) not in done or c.get("scene") is not None]
    with ProcessPoolExecutor(workers) as pool:
        futures = {pool.submit(run_case, c): c for c in todo}
        for i, f in enumerate(as_completed(futures), 1):
            c, row = futures[f], f.result()
            rows[_key(c)] = row
            print(f"  [{i}/{len(todo)}] {row['kind']} h={row['h']} N={row['n']} alpha={row['alpha']:g} beta={row['beta']:g} "
                  f"k={row['k']:g} tol={row['tol']:.0e} steps={row['steps']}: err {row['err']:.2e}, "
                  f"{row['solve_s']:.1f} s{', %d unconverged' % row['unconverged_steps'] if row['unconverged_steps'] else ''}",
                  flush=True)
            if cache is not None and c.get("scene") is None:
                with cache.open("a") as fh:
                    fh.write(json.dumps({"key": _key(c), "row": _finite(row)}) + "\n")
    return [rows.get(_key(c)) or _unfinite(done[_key(c)]) for c in cases]


def _unfinite(x):
    if isinstance(x, dict):
        return {k: _unfinite(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_unfinite(v) for v in x]
    return math.inf if x == "inf" else x


# ----------------------------------------------------------------------------- fit
def _slope(ns, errs):
    return -float(np.polyfit(np.log(ns), np.log(errs), 1)[0])


def _split(rows):
    """The convergence points (kind rigid or elastic; h, clamp, N): the K_REF run's row with the error
    split into its discretization part at rigid walls, ``disc`` (F_A extrapolated to 1/k = 0 step by step
    from the two stiffest PENALTY_K, F_A being linear in 1/k), and the penalty constant ``D`` = max over
    steps of |F_A(k) - F_A,inf| / F_A,elastica * k at k = K_REF; at PENALTY_N also ``D_from_softest``, the
    same from the softest stiffness (the check of the 1/k law)."""
    k_lo, k_mid, k_hi = PENALTY_K
    groups = {}
    for r in rows:
        if r["kind"] in ("rigid", "elastic"):
            groups.setdefault((r["kind"], r["h"], r["alpha"], r["beta"], r["n"]), {})[r["k"]] = r
    points = []
    for (kind, h, a, b, n), by_k in groups.items():
        f_mid, f_hi = (np.array(by_k[k]["FA"]) for k in (k_mid, k_hi))
        th = np.array(by_k[k_hi]["FA_theory"], dtype=float)
        f_inf = f_hi + (f_hi - f_mid) * (1 / k_hi) / (1 / k_mid - 1 / k_hi)
        disc = np.abs(f_inf / th - 1.0)
        i = int(np.nanargmax(disc))
        point = {key: by_k[k_hi][key] for key in ("kind", "h", "n", "alpha", "beta", "steps", "err", "err_free",
                                                   "worst_dlA_h2", "max_penetration_h", "patterns")}
        point.update(disc=float(disc[i]), disc_worst_dlA_h2=by_k[k_hi]["dlA"][i] / h / h,
                     D=float(np.nanmax(np.abs(f_hi - f_inf) / th) * k_hi),
                     unconverged_steps=sum(r["unconverged_steps"] for r in by_k.values()),
                     theory_unconverged_steps=by_k[k_hi]["theory_unconverged_steps"],
                     theory_max_residual=by_k[k_hi]["theory_max_residual"])
        if k_lo in by_k:
            point["D_from_softest"] = float(np.nanmax(np.abs(np.array(by_k[k_lo]["FA"]) - f_inf) / th) * k_lo)
        points.append(point)
    return sorted(points, key=lambda q: (q["kind"], q["h"], q["alpha"], q["beta"], q["n"]))


def _penalty(points):
    """D(h): the largest penalty constant at h over every N and clamp (the rigid clamp's, in practice),
    with the elastic clamps' range and the 1/k check of the rigid clamp at PENALTY_N."""
    out = {}
    for h in sorted({q["h"] for q in points}):
        at_h = [q for q in points if q["h"] == h]
        rigid = [q for q in at_h if q["kind"] == "rigid"]
        elastic = [q for q in at_h if q["kind"] == "elastic"]
        ref = next(q for q in rigid if q["n"] == PENALTY_N)
        d = max(q["D"] for q in at_h)
        out[h] = {"D": d, "D_rigid_by_n": {q["n"]: q["D"] for q in rigid},
                  "D_elastic": [min(q["D"] for q in elastic), max(q["D"] for q in elastic)] if elastic else None,
                  "D_at_penalty_n": ref["D"], "D_from_softest": ref["D_from_softest"], f"err_at_{K_REF:g}": d / K_REF,
                  "max_penetration_h": ref["max_penetration_h"]}
    return out


def _tol(rows):
    out = []
    for h in sorted({r["h"] for r in rows if r["kind"] == "tol"}):
        for n in sorted({r["n"] for r in rows if r["kind"] == "tol" and r["h"] == h}):
            grp = {r["tol"]: r for r in rows if r["kind"] == "tol" and r["h"] == h and r["n"] == n}
            ref = np.array(grp[1e-9]["FA"])
            th = np.array(grp[1e-9]["FA_theory"])
            for t, r in sorted(grp.items()):
                if t == 1e-9:
                    continue
                e = float(np.nanmax(np.abs(np.array(r["FA"]) - ref) / th))
                out.append({"h": h, "n": n, "tol": t, "err_tol": e, "c": e * h / t,
                            "iterations_per_step": r["iterations_per_step"], "solve_s": r["solve_s"],
                            "unconverged_steps": r["unconverged_steps"] + grp[1e-9]["unconverged_steps"]})
    return out


def _regime(points, label, factor=lambda n: 1.0):
    """points: list of (h, n, err), err the discretization error, fitted as C(h) N^-p: one p for all h
    (least squares with a free intercept per h, N >= FIT_MIN_N), C(h) the upper envelope over every N of
    the errors times ``factor(N)`` (the sampling correction: peaks between the load steps of the grid).
    Beyond the largest fitted N the slope is min(p, ORDER): a fitted slope steeper than the scheme's order
    is pre-asymptotic and would extrapolate optimistically."""
    hs = sorted({h for h, _, _ in points})
    X, y = [], []
    for h, n, d in points:
        if n >= FIT_MIN_N and d > 0:
            X.append([-math.log(n)] + [1.0 if h == hh else 0.0 for hh in hs])
            y.append(math.log(d))
    coef = np.linalg.lstsq(np.array(X), np.array(y), rcond=None)[0]
    p_fit = float(coef[0])
    p = round(p_fit, 2)                        # shipped with 2 decimals
    table = {}
    for h in hs:
        pts = sorted((n, d) for hh, n, d in points if hh == h)
        ns = [n for n, d in pts if n >= FIT_MIN_N and d > 0]
        ds = [d for n, d in pts if n >= FIT_MIN_N and d > 0]
        table[h] = {"C": max(factor(n) * d * n ** p for n, d in pts if d > 0),
                    "C_lsq": float(math.exp(coef[1 + hs.index(h)])),
                    "p_this_h": _slope(ns, ds) if len(ns) >= 2 else None,
                    "n": [n for n, _ in pts], "err_disc": [d for _, d in pts]}
    return {"regime": label, "p": p, "p_fit": p_fit, "n_max": max(n for _, n, _ in points),
            "p_beyond": min(p, ORDER), "sampling_factor": {n: factor(n) for n in sorted({n for _, n, _ in points})},
            "C": table}


def _model_over_measured(reg, measured, penalty_of_h):
    """[min, max] over (h, n, err) of the fitted model (before SAFETY) at K_REF over the measured error:
    >= 1 by construction; how much larger shows what the sum of two maxima at different steps costs."""
    ratios = [(reg["C"][h]["C"] * n ** -reg["p"] + penalty_of_h(h) / K_REF) / e for h, n, e in measured if e > 0]
    return [min(ratios), max(ratios)]


def fit(rows):
    points = _split(rows)
    pen = _penalty(points)
    d_of_h = lambda h: pen[h]["D"]
    rigid = [q for q in points if q["kind"] == "rigid"]
    dense = {(r["h"], r["alpha"], r["beta"], r["n"]): r["err"] for r in rows if r["kind"] == "dense"}
    sampled = {(q["h"], q["alpha"], q["beta"], q["n"]): q["err"] for q in points}
    sampling = {key: dense[key] / sampled[key] for key in dense}

    def factor(rigid):
        """The sampling ratio measured at the largest dense N <= n (the smallest dense N below it), the
        largest over h and clamps; never below 1."""
        by_n = {}
        for (h, a, b, n), v in sampling.items():
            if (math.isinf(a) and math.isinf(b)) == rigid:
                by_n[n] = max(by_n.get(n, 1.0), v)
        if not by_n:
            return lambda n: 1.0
        return lambda n: by_n[max([m for m in by_n if m <= n] or [min(by_n)])]
    rigid_factor, elastic_factor = factor(True), factor(False)
    contact = _regime([(q["h"], q["n"], q["disc"]) for q in rigid], "rigid clamp, through point contact",
                      factor=rigid_factor)
    contact["model_over_measured"] = _model_over_measured(contact, [(q["h"], q["n"], q["err"]) for q in rigid], d_of_h)
    free = _regime([(q["h"], q["n"], q["err_free"]) for q in rigid],
                   f"rigid clamp, free buckling (feed <= {FREE_MARGIN} x first contact)")
    free["model_over_measured"] = _model_over_measured(free, [(q["h"], q["n"], q["err_free"]) for q in rigid],
                                                       lambda h: 0.0)
    # per h and N the worst clamp (discretization part; the penalty part is bounded by the rigid clamp's D)
    worst, worst_err = {}, {}
    for q in points:
        if q["kind"] == "elastic":
            key = (q["h"], q["n"])
            worst[key] = max(worst.get(key, 0.0), q["disc"])
            worst_err[key] = max(worst_err.get(key, 0.0), q["err"])
    elastic = _regime([(h, n, d) for (h, n), d in worst.items()], "elastic clamp (worst clamp per h)",
                      factor=elastic_factor)
    elastic["model_over_measured"] = _model_over_measured(elastic, [(h, n, e) for (h, n), e in worst_err.items()],
                                                          d_of_h)
    tol = _tol(rows)
    first = {h: first_contact(h) / h / h for h in sorted({q["h"] for q in rigid})}
    return {"penalty": {str(h): v for h, v in pen.items()}, "rigid_contact": contact, "rigid_free": free,
            "elastic": elastic, "points": points,
            "sampling_dense_over_grid": {str(k): v for k, v in sampling.items()}, "tol": tol,
            "C_TOL": max(t["c"] for t in tol), "first_contact_h2": {str(h): v for h, v in first.items()}}


# ----------------------------------------------------------------------------- verification
def verify(cfg, workers):
    import rodsim
    from rodsim import accuracy
    cases = []
    for h, a, b, symmetry in cfg["VERIFY_SCENES"]:
        rigid = math.isinf(a) and math.isinf(b)
        for e in cfg["VERIFY_ACCURACY"]["rigid" if rigid else "elastic"]:
            base = rodsim.Scene(channel=rodsim.Channel(h), clamp=rodsim.Clamp(alpha=a, beta=b),
                                solver=rodsim.Solver(accuracy=e, symmetry=symmetry))
            feed, steps = contact_grid(h, a, b)
            scene = accuracy.resolve(base.with_(**{"loading.feed": feed, "loading.steps": steps,
                                                   "loading.unload": False}))
            cases.append(_case("verify", h, scene.rod.segments, feed, steps, tol=scene.solver.tol,
                               k=scene.walls.stiffness, alpha=a, beta=b, scene=scene, accuracy=e,
                               resolved_tol=scene.solver.tol, symmetry=symmetry,
                               predicted=accuracy.predicted_error(scene)))
    rows = _run_all(cases, workers)
    for r in rows:
        r["ok"] = r["err"] <= r["accuracy"] and r["unconverged_steps"] == 0
    return rows


def shipped_vs_fit(result):
    """The shipped constants (before their safety margin) must be at least the fitted ones."""
    from rodsim import accuracy as acc
    notes = []
    for name, reg in (("RIGID_CONTACT", result["rigid_contact"]), ("RIGID_FREE", result["rigid_free"]),
                      ("ELASTIC", result["elastic"])):
        p, table, n_max, p_beyond = getattr(acc, name)
        if (p, n_max, p_beyond) != (reg["p"], reg["n_max"], reg["p_beyond"]):
            notes.append(f"{name}: shipped p, n_max, p_beyond = {p}, {n_max}, {p_beyond}; "
                         f"fit {reg['p']}, {reg['n_max']}, {reg['p_beyond']}")
        for h, v in reg["C"].items():
            shipped = dict(table).get(float(h))
            if shipped is None or shipped < v["C"] * (1 - 1e-6):
                notes.append(f"{name}: h = {h}: shipped C = {shipped}, fit {v['C']:.4g}")
    for h, v in result["penalty"].items():
        if dict(acc.PENALTY_D).get(float(h), 0.0) < v["D"] * (1 - 1e-6):
            notes.append(f"PENALTY_D: h = {h}: shipped {dict(acc.PENALTY_D).get(float(h))}, fit {v['D']:.4g}")
    if acc.C_TOL < result["C_TOL"] * (1 - 1e-6):
        notes.append(f"C_TOL: shipped {acc.C_TOL}, fit {result['C_TOL']:.4g}")
    for h, v in result["first_contact_h2"].items():
        if dict(acc.FIRST_CONTACT_H2).get(float(h), math.inf) > v:
            notes.append(f"FIRST_CONTACT_H2: h = {h}: shipped {dict(acc.FIRST_CONTACT_H2).get(float(h))}, elastica {v:.6f}")
    return notes


def _constants_text(result):
    def table(reg, digits=3):
        items = ", ".join(f"({float(h)}, {_up(v['C'], digits)})" for h, v in reg["C"].items())
        return f"({reg['p']}, ({items}), {reg['n_max']}, {reg['p_beyond']})"
    pen = ", ".join(f"({float(h)}, {_up(v['D'], 3)})" for h, v in result["penalty"].items())
    return "\n".join([
        f"RIGID_CONTACT = {table(result['rigid_contact'])}",
        f"RIGID_FREE = {table(result['rigid_free'])}",
        f"ELASTIC = {table(result['elastic'])}",
        f"PENALTY_D = ({pen})",
        f"C_TOL = {_up(result['C_TOL'], 3)}",
        "FIRST_CONTACT_H2 = (" + ", ".join(f"({float(h)}, {math.floor(v * 1e4) / 1e4})"
                                           for h, v in result["first_contact_h2"].items()) + ")"])


def _up(x, digits):
    """x rounded *up* to `digits` significant digits (the shipped constants are never below the fit)."""
    if x == 0:
        return 0.0
    e = math.floor(math.log10(abs(x))) - digits + 1
    return float(f"{math.ceil(x / 10.0 ** e) * 10.0 ** e:.{digits}g}")


def _finite(x):
    """JSON without Infinity: inf (a rigid clamp) is written as the string "inf"."""
    if isinstance(x, dict):
        return {str(k): _finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_finite(v) for v in x]
    if isinstance(x, float) and math.isinf(x):
        return "inf"
    return x


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a few h and N (~1 min): checks the script")
    parser.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    parser.add_argument("--no-verify", action="store_true", help="fit only (the first run, before the constants are shipped)")
    parser.add_argument("--verify-only", action="store_true",
                        help="keep the measurements and fit of the existing JSON; check the shipped constants and verify")
    parser.add_argument("--json", type=Path, default=None)
    parser.add_argument("--cache", type=Path, default=None,
                        help="JSON-lines file of finished runs, reused when the script is run again")
    args = parser.parse_args(argv)
    cfg = {k: v for k, v in globals().items() if k in ("H_RIGID", "N_RIGID", "H_TOL", "N_TOL", "TOLS", "ELASTIC",
                                                       "N_ELASTIC", "DENSE", "VERIFY_SCENES", "VERIFY_ACCURACY")}
    if args.quick:
        cfg.update(QUICK)
    if args.json is None:
        args.json = ROOT / "benchmarks" / "results" / ("accuracy_model_quick.json" if args.quick else "accuracy_model.json")
    t0 = time.perf_counter()
    if args.verify_only:
        out = json.loads(args.json.read_text())
        result = out["fit"]
    else:
        out, result = _measure_and_fit(cfg, args)
    if not args.no_verify:
        out.update(_verify_and_report(cfg, args, result))
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(_finite(out), indent=1))
    print(f"\nwrote {args.json} ({time.perf_counter() - t0:.0f} s)")
    return 0


def _measure_and_fit(cfg, args):
    t0 = time.perf_counter()
    rows = measure(cfg, args.workers, args.cache)
    t_measure = time.perf_counter() - t0
    result = fit(rows)

    points = result["points"]
    print(f"F_A error against the elastica, frictionless, 0 -> {FEED_H2} h^2, tol {TOL_REF_H:g} h; a load step at "
          f"1.001 x first contact, then {GRID_SPACING_H2:g} h^2")
    print(f"\nrigid clamp (mirror): max error [up to {FREE_MARGIN} x first contact | whole curve at walls.stiffness "
          f"{K_REF:g} | discretization part (rigid walls)], where (Delta_lA/h^2)")
    for h in cfg["H_RIGID"]:
        qs = [q for q in points if q["kind"] == "rigid" and q["h"] == h]
        print(f"  h = {h:<5} " + "  ".join(f"N={q['n']}: {q['err_free']:.2e} | {q['err']:.2e} @{q['worst_dlA_h2']:.3f} "
                                           f"| {q['disc']:.2e} @{q['disc_worst_dlA_h2']:.3f}"
                                           f"{' (%d unconv)' % q['unconverged_steps'] if q['unconverged_steps'] else ''}"
                                           for q in qs))
    print(f"\nelastic clamps (symmetry none): max error [at walls.stiffness {K_REF:g} | discretization part], "
          f"where (Delta_lA/h^2); penalty constant D")
    for h, a, b in cfg["ELASTIC"]:
        qs = [q for q in points if q["kind"] == "elastic" and q["h"] == h and q["alpha"] == a and q["beta"] == b]
        print(f"  h = {h:<5} alpha = {a:<7g} beta = {b:<5g} " + "  ".join(
            f"N={q['n']}: {q['err']:.2e} @{q['worst_dlA_h2']:.3f} | {q['disc']:.2e} @{q['disc_worst_dlA_h2']:.3f}"
            + (f" ({q['unconverged_steps']} unconv)" if q['unconverged_steps'] else "") for q in qs)
            + f"; D = {min(q['D'] for q in qs):.4g}..{max(q['D'] for q in qs):.4g}"
            + f"; patterns {sorted(set(sum((q['patterns'] for q in qs), [])))}"
            + (f"; elastica unconverged at {qs[0]['theory_unconverged_steps']} of {qs[0]['steps']} steps"
               f" (residual up to {qs[0]['theory_max_residual']:.1e}), left out" if qs[0]["theory_unconverged_steps"] else ""))
    print("\nwall penalty: error = D / walls.stiffness, D the largest over N and clamps")
    for h, v in result["penalty"].items():
        el = v["D_elastic"]
        print(f"  h = {h:<5} D = {v['D']:.4g} (rigid clamp by N: " + ", ".join(f"{n}: {d:.4g}" for n, d in v["D_rigid_by_n"].items())
              + f"; from k = {PENALTY_K[0]:g} at N = {PENALTY_N}: {v['D_from_softest']:.4g}"
              + (f"; elastic clamps {el[0]:.4g}..{el[1]:.4g}" if el else "")
              + f"); at {K_REF:g}: {v[f'err_at_{K_REF:g}']:.2e}, penetration {v['max_penetration_h']:.1e} h")
    print("\ntolerance: max |F_A(tol) - F_A(1e-9)| / F_A,elastica   (c = err h / tol)")
    for t in result["tol"]:
        print(f"  h = {t['h']:<5} N = {t['n']:<4} tol {t['tol']:.0e}: {t['err_tol']:.2e}  c = {t['c']:.2e}  "
              f"{t['iterations_per_step']:.0f} it/step, {t['solve_s']:.3f} s")
    print("\nsampling: max error on a %g h^2 grid / on the fit's grid: %s"
          % (DENSE_SPACING_H2, result["sampling_dense_over_grid"]))
    for key in ("rigid_free", "rigid_contact", "elastic"):
        reg = result[key]
        print(f"\nfit {reg['regime']}: p = {reg['p']} (least squares {reg['p_fit']:.3f}, N >= {FIT_MIN_N}; "
              f"beyond N = {reg['n_max']}: {reg['p_beyond']}); "
              f"C(h) envelope (sampling factor by N: "
              + ", ".join(f"{n}: {v:.3f}" for n, v in reg["sampling_factor"].items()) + ") [least squares], slope at this h:")
        for h, v in reg["C"].items():
            print(f"  h = {h:<5} C = {v['C']:.4g} [{v['C_lsq']:.4g}]  p_h = {v['p_this_h'] and round(v['p_this_h'], 3)}")
        print(f"  model (C N^-p + D/k, before SAFETY) / measured error at walls.stiffness {K_REF:g}: "
              f"{reg['model_over_measured'][0]:.2f}..{reg['model_over_measured'][1]:.2f}")
    print(f"\nC_TOL = {result['C_TOL']:.4g}")
    print("\nconstants for rodsim/accuracy.py (rounded up):\n" + _constants_text(result))

    out = {"description": __doc__.split("\n\n")[0], "quick": args.quick, "feed_h2": FEED_H2, "k_ref": K_REF,
           "tol_ref_over_h": TOL_REF_H, "fit_min_n": FIT_MIN_N, "grid_spacing_h2": GRID_SPACING_H2,
           "penalty_k": PENALTY_K,
           "machine": machine(),
           "fit": result, "constants_text": _constants_text(result),
           "rows": [{k: v for k, v in r.items() if k not in ("dlA", "FA", "FA_theory")} for r in rows],
           "measure_wall_s": t_measure}
    return out, result


def _verify_and_report(cfg, args, result):
    notes = shipped_vs_fit(result)
    print("\nshipped constants against this fit: " + ("consistent" if not notes else "; ".join(notes)))
    from rodsim import accuracy
    t1 = time.perf_counter()
    ver = verify(cfg, args.workers)
    print(f"\nverification (held-out scenes, resolved by rodsim.accuracy, safety margin {accuracy.SAFETY}):")
    print(f"  {'h':>5} {'alpha':>7} {'beta':>6} {'symmetry':>8} {'requested':>9} {'N':>5} {'tol':>8} {'predicted':>9} "
          f"{'measured':>9} {'steps':>6} {'solve s':>8}  ok")
    for r in ver:
        print(f"  {r['h']:5g} {r['alpha']:7g} {r['beta']:6g} {r['symmetry']:>8} {r['accuracy']:9.1e} {r['n']:5d} "
              f"{r['resolved_tol']:8.1e} {r['predicted']:9.2e} {r['err']:9.2e} {r['steps']:6d} {r['solve_s']:8.2f}  "
              f"{'yes' if r['ok'] else 'NO'}")
    return {"shipped_vs_fit": notes, "verification": ver, "verify_wall_s": time.perf_counter() - t1,
            "safety": accuracy.SAFETY}


if __name__ == "__main__":
    raise SystemExit(main())
