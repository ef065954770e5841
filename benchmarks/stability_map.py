"""Stability map: where each equilibrium method fails, and whether the failure is reported.

    python benchmarks/stability_map.py [--quick] [--methods fire,kinetic]

For every method of ``rodsim.kernels.params.METHODS`` (read at run time: a method added later is mapped
too) and six failure axes, one run per cell:

* ``dt``         pseudo-time step ``solver.dt`` = 0.25 .. 64 x the method's default (DEFAULT_DT);
* ``stiffness``  wall penalty ``walls.stiffness`` = 1e4 .. 1e11 at the default step;
* ``stick``      friction regularization: ``walls.mu`` = 0.2, ``walls.stick_stiffness`` = 1e2 .. 1e12
                 (stick-slip chatter: non-convergence, retries, loop-area or friction-work anomalies);
* ``damping``    fixed viscous damping ``solver.damping`` = 1e-3 .. 1e2 (F_A must not depend on it; a
                 method without a damping parameter must be unaffected);
* ``snap``       snap-through: scenarios/secondary_buckling.toml (the jump to one off-centre contact
                 at 3 h^2 and its return), ``loading.steps`` = 15 .. 120, stability indicator on (the
                 documented way to follow a stable branch); the jump must be flagged;
* ``branch``     the end of point contact at 3 h^2 on a coarse mesh (N = 51, to 3.4 h^2, stability on),
                 ``loading.steps`` = 9 .. 68: a change of branch must be flagged.

Each cell is compared step by step with a reference run of the same scene and parameter value (FIRE at a
quarter of its default step and a tight tolerance, cross-checked by kinetic damping at a quarter step;
where neither converges, see ``reference`` in the JSON). On the frictionless snap and branch axes the
reference is FIRE at 4x finer load steps (at most 240 each way; the quasi-static continuation, compared
at the cells' steps), and a same-step reference tells a deviation set by the load step (the same-step
reference agrees with the cell: ``SILENT (load step)``) from one set by the method. With friction the
reference must take the same steps: the friction history is advanced per load step. Outcome of a cell:

* ``ok``: completed, no flag, F_A within RTOL of the reference at every load step (and, with friction,
  loop area and wall friction work within their tolerances);
* ``flagged``: a RelaxationError (naming step and method), or the run flags steps (``retries`` > 0,
  ``converged`` false, or a ``jump`` the reference does not have); subclassed by whether F_A still
  agrees (``flagged_ok``) or not (``flagged_off``), or the run stopped (``error``);
* ``SILENT``: completed, and some load step differs from the reference by more than RTOL while neither
  that step (the first of the deviating stretch) nor the run carries any flag; or a friction anomaly
  (loop area below -LOOP_ATOL, or loop area / wall friction work off the reference's) in a run without
  flags. Either the cell or the reference took another equilibrium without saying so. The stability
  indicator is not a flag here: a step that ends on an equilibrium the indicator scores as neutral
  (|indicator| < rodsim.solver.UNSTABLE_TOL) but whose F_A differs is SILENT.
* ``crash``: an exception other than RelaxationError (a bug).

Writes benchmarks/results/stability_map.json (``_quick.json`` with --quick) and media/stability.png (with
--quick: none unless --figure), and prints a markdown table (outcome ranges per method and axis), the
list of SILENT cells with reproducers, and the damping spread max |dF_A|. No timing asserts anywhere.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))   # the repository's rodsim, whatever is installed

import rodsim  # noqa: E402
from rodsim.kernels.params import METHODS  # noqa: E402
from rodsim.metrics import compute as metrics  # noqa: E402
from rodsim.scene import DEFAULT_DT  # noqa: E402
from provenance import machine

H = 0.05
RTOL, ATOL = 1e-3, 1e-6        # |F_A - F_A,ref| <= RTOL |F_A,ref| + ATOL at every load step (tests/test_core.py)
LOOP_RTOL = 2e-2               # friction: loop area within 2% of the reference's (or LOOP_ATOL) ...
LOOP_ATOL = 1e-6               # ... and not below -LOOP_ATOL (EI/L). Where the stick spring never saturates
                               # the loop collapses to an elastic round trip whose tiny area is the load-step
                               # discretization of the friction history (it halves with twice the steps, the
                               # same in the reference and every method; the JSON lists these cells in
                               # negative_loops_within_atol). LOOP_ATOL lies far below this scene's saturated
                               # loop area, and far above that discretization noise, so energy-creating
                               # chatter shows above it.
WALL_WORK_RTOL = 1e-2          # ... and wall friction work within 1%
REF_DT_FACTOR = 0.25           # reference runs: a quarter of the default pseudo-time step ...
REF_TOLS = (1e-9, 1e-8, 1e-7)  # ... at the tightest tolerance both reference methods reach
REF_METHODS = ("fire", "kinetic")
PENALTY_LIMIT = 1e8            # a stiffness whose reference does not converge is compared with the stiffest
                               # converged reference at or above this one, where the penalty no longer changes
                               # F_A by RTOL (penalty_effect_vs_1e7 in the JSON)


# --- scenes -----------------------------------------------------------------------------------------
def frictionless(**changes) -> rodsim.Scene:
    """Rigid clamp that never slips, frictionless, N = 51, fed to 2.8 h^2 in 14 steps (free buckling and
    symmetric point contact, below the branch point at 3 h^2)."""
    n = 51
    base = rodsim.Scene(channel=rodsim.Channel(H), rod=rodsim.Rod(n),
                        loading=rodsim.Loading(feed=2.8 * H * H, steps=14, unload=False),
                        contact=rodsim.Contact.for_segments(n))
    return base.with_(**changes) if changes else base


def friction(**changes) -> rodsim.Scene:
    """mu1 = 0.2, rigid clamp, N = 101, 2.9 h^2 in 56 steps and back (the energy-balance case of tests/test_metrics.py)."""
    n = 101
    base = rodsim.Scene(channel=rodsim.Channel(H), rod=rodsim.Rod(n), walls=rodsim.Walls(mu=0.2),
                        loading=rodsim.Loading(feed=2.9 * H * H, steps=56, unload=True),
                        contact=rodsim.Contact.for_segments(n))
    return base.with_(**changes) if changes else base


def snap(**changes) -> rodsim.Scene:
    """scenarios/secondary_buckling.toml (N = 100, 12 h^2 and back) with the stability indicator on."""
    base = rodsim.load_scenario(ROOT / "scenarios" / "secondary_buckling.toml").with_(**{"solver.stability": True})
    return base.with_(**changes) if changes else base


def branch(**changes) -> rodsim.Scene:
    """The end of point contact: rigid clamp, frictionless, N = 51, fed to 3.4 h^2 (load only), stability
    indicator on. At N = 51 the symmetric point contact loses stability near 2.9 h^2 (the elastica: 3 h^2;
    the off-centre branch folds at 2.933 h^2): the stability indicator kicks the rod off it (a flagged
    jump) and the contact rolls off centre, F_A falling from its peak. Held symmetric
    (solver.symmetry = "mirror") the rod stays in point contact, unstable from 3 h^2 on (indicator < 0):
    no stable symmetric line contact appears."""
    base = frictionless(**{"loading.feed": 3.4 * H * H, "loading.steps": 17, "solver.stability": True})
    return base.with_(**changes) if changes else base


def half_decades(lo, hi):
    e = np.arange(round(2 * math.log10(lo)), round(2 * math.log10(hi)) + 1) / 2
    return [float(f"{10 ** x:.3g}") for x in e]


def decades(lo, hi):
    return [10.0 ** k for k in range(round(math.log10(lo)), round(math.log10(hi)) + 1)]


AXES = {
    # name: (scene builder, dotted key, label, full values, quick values); dt values are x DEFAULT_DT[method]
    "dt": (frictionless, "solver.dt", "solver.dt / default", [0.25 * 2 ** k for k in range(9)],
           [0.25, 1.0, 4.0, 16.0, 64.0]),
    "stiffness": (frictionless, "walls.stiffness", "walls.stiffness (EI/L^3)", half_decades(1e4, 1e11),
                  decades(1e4, 1e11)),
    "stick": (friction, "walls.stick_stiffness", "walls.stick_stiffness, mu1 = 0.2 (EI/L^3)",
              half_decades(1e2, 1e12), decades(1e2, 1e12)),
    "damping": (frictionless, "solver.damping", "solver.damping (fixed, EI/L^2 units of the mass)",
                half_decades(1e-3, 1e2), decades(1e-3, 1e2)),
    "snap": (snap, "loading.steps", "loading.steps of secondary_buckling.toml (snap-through)", [15, 30, 60, 120],
             [15, 60]),
    "branch": (branch, "loading.steps", "loading.steps to 3.4 h^2, N = 51 (end of point contact)", [9, 17, 34, 68],
               [9, 34]),
}
REFINE = {"snap": 4, "branch": 4}   # frictionless paths: the reference takes 4x finer load steps (the
                                    # quasi-static continuation) and is compared at the cells' load steps
MAX_REFINED_STEPS = 240             # ... at most this many load steps each way
TITLES = {"dt": "pseudo-time step beyond the stable limit", "stiffness": "penalty stiffness too high for the step",
          "stick": "friction regularization too sharp", "damping": "fixed damping (result must not depend on it)",
          "snap": "snap-through events (jump must be flagged)",
          "branch": "branch choice at the end of point contact (a switch must be flagged)"}


def default_dt(method):
    return DEFAULT_DT.get(method, 1.0)


def changes_for(axis, method, value):
    key = AXES[axis][1]
    if axis == "dt":
        return {"solver.method": method, key: value * default_dt(method)}
    return {"solver.method": method, key: value}


# --- one run ----------------------------------------------------------------------------------------
def run(scene):
    """(result, None) or (None, exception record)."""
    t0 = time.perf_counter()
    try:
        r = rodsim.simulate(scene)
        return r, None, time.perf_counter() - t0
    except rodsim.RelaxationError as exc:
        return None, {"kind": "RelaxationError", "message": str(exc), "step": exc.step, "method": exc.method}, \
            time.perf_counter() - t0
    except Exception as exc:      # a bug: reported as a crash, never hidden
        return None, {"kind": type(exc).__name__, "message": str(exc)[:500], "step": None, "method": None}, \
            time.perf_counter() - t0


def friction_metrics(r):
    if r.scene.walls.mu <= 0.0:
        return {}
    m = metrics(r)
    return {"loop_area": m["loop_area"], "wall_work": m["wall_work"],
            "energy_imbalance_rel": m["energy_imbalance_rel"]}


class Subsampled:
    """Every ``r``-th row of a run at r x finer load steps: the reference at the coarse load steps."""

    def __init__(self, fine, r):
        rows = np.arange(r - 1, len(fine.history["step"]), r)
        self.scene = fine.scene
        self.history = {k: v[rows] for k, v in fine.history.items()}
        self.history["step"] = np.arange(1, len(rows) + 1)
        coarse = lambda s: (int(s) - 1) // r + 1        # fine step -> the coarse step that contains it
        self.solver_stats = {**fine.solver_stats,
                             "jumps": [{**j, "step": coarse(j["step"])} for j in fine.solver_stats["jumps"]]}


def reference(build, changes, tried=REF_TOLS, refine=1, methods=REF_METHODS):
    """The reference of one scene: FIRE at a quarter step, cross-checked by kinetic damping at a quarter
    step, at the tightest tolerance both converge at (else the one that converges). Returns a dict with
    ``result`` (or None), ``tol``, ``methods`` and ``agreement`` (max relative F_A difference between the two)."""
    for tol in tried:
        got = {}
        for m in methods:
            ch = {**changes, "solver.method": m, "solver.tol": tol}
            if "solver.dt" not in changes:
                ch["solver.dt"] = REF_DT_FACTOR * default_dt(m)
            ch.pop("solver.damping", None)
            if refine > 1:
                ch["loading.steps"] = refine * build(**changes).loading.steps
            r, err, _ = run(build(**ch))
            if r is not None:
                got[m] = r if refine == 1 else Subsampled(r, refine)
        if got:
            main = got.get("fire") or next(iter(got.values()))
            agreement = None
            if len(got) == 2:
                a, b = got["fire"].history["FA"], got["kinetic"].history["FA"]
                agreement = float(np.max(np.abs(a - b) / (np.abs(a) + ATOL)))
            return {"result": main, "tol": tol, "methods": sorted(got), "agreement": agreement,
                    "disputed": agreement is not None and agreement > RTOL}
    return {"result": None, "tol": None, "methods": [], "agreement": None, "disputed": False}


# --- classification ---------------------------------------------------------------------------------
def classify(r, err, ref_result):
    """Outcome of one cell (see the module docstring)."""
    if err is not None:
        if err["kind"] != "RelaxationError":
            return {"outcome": "crash", "detail": err["kind"]}
        return {"outcome": "flagged", "detail": "error", "failed_step": err["step"]}
    h, st = r.history, r.solver_stats
    out = {"iterations_per_step": st["iterations_per_step"], "retried_steps": st["retried_steps"],
           "unconverged_steps": st["unconverged_steps"], "jumps": [j["step"] for j in st["jumps"]],
           "max_penetration_h": st["max_penetration"] / r.scene.channel.h, **friction_metrics(r)}
    ref_jumps = set() if ref_result is None else {j["step"] for j in ref_result.solver_stats["jumps"]}
    step_flag = (h["retries"] > 0) | ~h["converged"] | (h["jump"] & ~np.isin(h["step"], list(ref_jumps)))
    out["flagged_steps"] = [int(s) for s in h["step"][step_flag]]
    if ref_result is None:
        out.update(outcome="flagged" if step_flag.any() else "no_reference", detail="no reference")
        return out
    FA, FR = h["FA"], ref_result.history["FA"]
    dev = np.abs(FA - FR)
    off = dev > RTOL * np.abs(FR) + ATOL
    out["max_rel_dev"] = float(np.max(dev / (np.abs(FR) + ATOL)))
    out["deviating_steps"] = [int(s) for s in h["step"][off]]
    # stretches of consecutive deviating steps; one is explained when its first step is flagged
    silent = []
    k = 0
    while k < len(off):
        if off[k]:
            j = k
            while j + 1 < len(off) and off[j + 1]:
                j += 1
            if not step_flag[k]:
                silent.append({"steps": [int(h["step"][k]), int(h["step"][j])], "dlA_h2": float(h["dlA"][k] / H ** 2),
                               "FA": float(FA[k]), "FA_ref": float(FR[k]),
                               "pattern": str(h["pattern"][k]), "pattern_ref": str(ref_result.history["pattern"][k]),
                               "stability": float(h["stability"][k]),
                               "stability_ref": float(ref_result.history["stability"][k]),
                               "max_rel_dev": float(np.max(dev[k:j + 1] / (np.abs(FR[k:j + 1]) + ATOL)))})
            k = j + 1
        else:
            k += 1
    anomalies = []
    if r.scene.walls.mu > 0.0:
        ref_m = friction_metrics(ref_result)
        if out["loop_area"] is not None and out["loop_area"] < -LOOP_ATOL:
            anomalies.append(f"negative loop area {out['loop_area']:.3g}")
        elif out["loop_area"] is not None and out["loop_area"] < 0.0:
            out["negative_loop_within_atol"] = out["loop_area"]      # reported, not an anomaly (LOOP_ATOL)
        if ref_m.get("loop_area") and abs(out["loop_area"] - ref_m["loop_area"]) > max(LOOP_RTOL * abs(ref_m["loop_area"]),
                                                                                      LOOP_ATOL):
            anomalies.append(f"loop area {out['loop_area']:.4g} vs reference {ref_m['loop_area']:.4g}")
        if ref_m.get("wall_work") and abs(out["wall_work"] - ref_m["wall_work"]) > WALL_WORK_RTOL * ref_m["wall_work"]:
            anomalies.append(f"wall friction work {out['wall_work']:.4g} vs reference {ref_m['wall_work']:.4g}")
    out["silent_stretches"] = silent
    out["anomalies"] = anomalies
    flagged = bool(step_flag.any())
    if silent or (anomalies and not flagged):
        out.update(outcome="SILENT", detail="unflagged deviation" if silent else "unflagged anomaly")
    elif flagged:
        out.update(outcome="flagged", detail="flagged_off" if (off.any() or anomalies) else "flagged_ok")
    else:
        out.update(outcome="ok", detail="ok")
    return out


def category(cell):
    """One colour class per cell."""
    o, d = cell["outcome"], cell.get("detail")
    if o == "flagged":
        return {"error": "error", "flagged_ok": "flagged_ok", "flagged_off": "flagged_off"}.get(d, "flagged_off")
    return o


CATEGORIES = [("ok", "#5cb85c", "ok (converged, = reference)"),
              ("flagged_ok", "#f7dc6f", "flagged (retried / jump), F_A = reference"),
              ("flagged_off", "#f0a04b", "flagged, F_A differs"),
              ("error", "#d9534f", "RelaxationError (step, method named)"),
              ("SILENT", "#8e24aa", "SILENTLY WRONG (unflagged deviation)"),
              ("no_reference", "#9e9e9e", "no reference converged"),
              ("crash", "#000000", "crash (other exception)")]


# --- the map ----------------------------------------------------------------------------------------
def build_map(methods, axes, quick, log):
    cells, refs = [], {}
    for axis in axes:
        build, key, label, full, short = AXES[axis]
        values = short if quick else full
        for value in values:
            if axis in ("dt", "damping"):
                ref_key = (axis, None)
                if ref_key not in refs:
                    refs[ref_key] = refs.get(("dt", None)) or reference(build, {})
            elif axis == "stiffness":
                ref_key = (axis, value)
                refs[ref_key] = reference(build, {key: value})
                if refs[ref_key]["result"] is None:
                    # round-off keeps the residual above every tolerance: compare with the stiffest
                    # reference that converged, where the penalty changes F_A by < RTOL (JSON: penalty_effect)
                    done = [v for (a, v), rf in refs.items() if a == axis and rf["result"] is not None
                            and rf.get("from_stiffness") is None and v >= PENALTY_LIMIT]
                    if done:
                        rf = dict(refs[(axis, max(done))])
                        rf["from_stiffness"] = max(done)
                        refs[ref_key] = rf
            elif axis in REFINE:
                ref_key = (axis, value)
                refine = max(1, min(REFINE[axis], MAX_REFINED_STEPS // int(value)))
                # FIRE only: kinetic damping needs 4x finer load steps than these to follow the continuation
                # (tests/test_failure_detection.py::test_reference_is_the_continuation); the same-step
                # references below are cross-checked
                refs[ref_key] = {**reference(build, {key: value}, refine=refine, methods=("fire",)), "refine": refine}
                # the same-step reference tells a load-step effect (it agrees with the cell) from a method's
                refs[(axis + "@same_steps", value)] = reference(build, {key: value})
            else:
                ref_key = (axis, value)
                refs[ref_key] = reference(build, {key: value})
            ref = refs[ref_key]
            same = refs.get((axis + "@same_steps", value))
            for method in methods:
                r, err, seconds = run(build(**changes_for(axis, method, value)))
                cell = {"axis": axis, "method": method, "key": key, "value": value, "seconds": seconds,
                        **classify(r, err, ref["result"])}
                if err is not None:
                    cell["error"] = err
                if same is not None and r is not None and same["result"] is not None:
                    FS = same["result"].history["FA"]
                    d = np.abs(r.history["FA"] - FS) / (np.abs(FS) + ATOL)
                    cell["max_rel_dev_same_steps"] = float(d.max())
                    for st in cell.get("silent_stretches", []):
                        st["same_step_reference_agrees"] = bool(d[st["steps"][0] - 1:st["steps"][1]].max() <= RTOL)
                    if cell["outcome"] == "SILENT":
                        by_step = all(st["same_step_reference_agrees"] for st in cell["silent_stretches"])
                        cell["detail"] += (" (load step: the same-step reference agrees with the cell)" if by_step
                                           else " (method: differs from the same-step reference too)")
                cell["set"] = {k: v for k, v in changes_for(axis, method, value).items()}
                cells.append(cell)
                log(f"  {axis:9s} {method:8s} {value:10.4g}: {cell['outcome']:8s} {cell.get('detail', ''):12s} "
                    f"{seconds:6.2f} s" + (f"  max dev {cell['max_rel_dev']:.1e}" if "max_rel_dev" in cell else "")
                    + (f"  [{err['message'][:80]}]" if err else ""))
    return cells, refs


def ranges(values, labels):
    """'label v0-v1; label v2' over consecutive equal labels."""
    parts, k = [], 0
    fmt = lambda v: f"{v:g}"
    while k < len(values):
        j = k
        while j + 1 < len(values) and labels[j + 1] == labels[k]:
            j += 1
        span = fmt(values[k]) if j == k else f"{fmt(values[k])}-{fmt(values[j])}"
        parts.append(f"{labels[k]} {span}")
        k = j + 1
    return "; ".join(parts)


SHORT = {"ok": "ok", "flagged_ok": "retried/jump (F_A ok)", "flagged_off": "flagged (F_A off)",
         "error": "RelaxationError", "SILENT": "**SILENT**", "no_reference": "no ref", "crash": "CRASH"}


def cell_label(c):
    cat = category(c)
    if cat == "flagged_ok":
        kinds = []
        if c.get("retried_steps"):
            kinds.append("retried")
        if any(s in c.get("jumps", []) for s in c.get("flagged_steps", [])):
            kinds.append("jump")
        return "/".join(kinds) + " (F_A ok)" if kinds else SHORT[cat]
    if cat == "flagged_off":
        kinds = ["retried"] if c.get("retried_steps") else []
        if any(s in c.get("jumps", []) for s in c.get("flagged_steps", [])):
            kinds.append("jump")
        return ("/".join(kinds) or "flagged") + " (F_A off)"
    if cat == "SILENT" and "load step" in c.get("detail", ""):
        return "**SILENT** (load step)"
    return SHORT[cat]


def table(cells, methods):
    """Markdown: one row per failure axis, one column per method, outcome ranges along the parameter."""
    lines = ["| failure axis (parameter) | " + " | ".join(methods) + " |", "|" + "---|" * (len(methods) + 1)]
    for a in [a for a in AXES if any(c["axis"] == a for c in cells)]:
        row = [f"{a}: {AXES[a][2]}"]
        for m in methods:
            cs = sorted((c for c in cells if c["method"] == m and c["axis"] == a), key=lambda c: c["value"])
            row.append(ranges([c["value"] for c in cs], [cell_label(c) for c in cs]))
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def damping_spread(cells, methods):
    out = {}
    for m in methods:
        done = [c for c in cells if c["axis"] == "damping" and c["method"] == m and "max_rel_dev" in c]
        out[m] = {"completed": len(done),
                  "max_rel_dFA": max((c["max_rel_dev"] for c in done), default=None),
                  "values_completed": [c["value"] for c in done]}
    return out


# --- the figure -------------------------------------------------------------------------------------
def plot(cells, methods, quick, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    names = [c[0] for c in CATEGORIES]
    cmap = ListedColormap([c[1] for c in CATEGORIES])
    axes_names = [a for a in AXES if any(c["axis"] == a for c in cells)]
    fig, axs = plt.subplots(len(axes_names), 1, figsize=(12, 2.0 + 1.55 * len(axes_names) * max(1, len(methods)) / 4))
    for ax, a in zip(np.atleast_1d(axs), axes_names):
        values = sorted({c["value"] for c in cells if c["axis"] == a})
        lv = np.log10(values)
        step = np.diff(lv).min() if len(lv) > 1 else 1.0
        edges = 10 ** np.r_[lv[0] - step / 2, (lv[1:] + lv[:-1]) / 2, lv[-1] + step / 2]
        grid = np.full((len(methods), len(values)), np.nan)
        for c in cells:
            if c["axis"] != a or c["method"] not in methods:
                continue
            i, j = methods.index(c["method"]), values.index(c["value"])
            grid[i, j] = names.index(category(c))
            x = math.sqrt(edges[j] * edges[j + 1])
            if category(c) == "error":
                txt = f"E{c.get('failed_step') or ''}"
            elif "iterations_per_step" in c:
                it = c["iterations_per_step"]
                txt = f"{it:.0f}" if it < 1e4 else f"{it / 1e3:.0f}k"
                if a in REFINE:
                    txt += f" J{len(c.get('jumps', []))}"
                if category(c) == "SILENT":
                    txt = ("!L" if "load step" in c.get("detail", "") else "!") + txt
            else:
                txt = "?"
            ax.text(x, i + 0.5, txt, ha="center", va="center", fontsize=6.5,
                    color="white" if category(c) in ("SILENT", "crash", "error") else "black")
        ax.pcolormesh(edges, np.arange(len(methods) + 1), np.ma.masked_invalid(grid), cmap=cmap,
                      vmin=-0.5, vmax=len(names) - 0.5, edgecolors="white", linewidth=0.8)
        ax.set_xscale("log")
        ax.set_xlim(edges[0], edges[-1])
        ax.set_yticks(np.arange(len(methods)) + 0.5, methods)
        ax.invert_yaxis()
        ax.set_xlabel(AXES[a][2], fontsize=8.5)
        ax.set_title(f"{a}: {TITLES[a]}", fontsize=9.5, loc="left")
        ax.tick_params(labelsize=8)
        if a == "dt" or a in REFINE:
            ax.set_xticks(values, [f"{v:g}" for v in values])
            ax.minorticks_off()
    handles = [Patch(color=col, label=lab) for n, col, lab in CATEGORIES
               if any(category(c) == n for c in cells) or n in ("ok", "flagged_ok", "error", "SILENT")]
    fig.legend(handles=handles, loc="lower center", ncol=4, fontsize=8, frameon=False)
    fig.suptitle("Stability map: outcome per method and parameter" + (" [quick]" if quick else "") + "\n"
                 "cell text: iterations per load step; E<step>: RelaxationError at that step; J<n>: jumps flagged; "
                 "!: silently wrong (!L: the same-step reference agrees: set by the load step)", fontsize=9.5)
    fig.tight_layout(rect=(0, 0.05, 1, 0.96))
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def jsonable(x):
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, (np.floating, float)):
        return None if not math.isfinite(float(x)) else float(x)
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x


def reproducer(cell):
    build = {"dt": "frictionless", "stiffness": "frictionless", "damping": "frictionless",
             "stick": "friction", "snap": "snap", "branch": "branch"}[cell["axis"]]
    return (f"import sys; sys.path.insert(0, 'benchmarks'); import rodsim, stability_map as sm; "
            f"rodsim.simulate(sm.{build}(**{cell['set']!r}))")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="decades instead of half decades (~1/3 of the cells)")
    parser.add_argument("--methods", default=None, help="comma-separated subset of the methods (default: all)")
    parser.add_argument("--json", type=Path, default=None,
                        help="default benchmarks/results/stability_map.json (_quick.json with --quick)")
    parser.add_argument("--figure", type=Path, default=None, help="default media/stability.png (--quick: none)")
    parser.add_argument("--axes", default=None, help=f"comma-separated subset of the axes ({', '.join(AXES)}; "
                        "default: all; a subset writes no figure or JSON unless --figure / --json are given)")
    parser.add_argument("--quiet", action="store_true", help="no line per cell")
    args = parser.parse_args(argv)
    axes = list(AXES) if args.axes is None else [a for a in args.axes.split(",") if a]
    if any(a not in AXES for a in axes):
        parser.error(f"unknown axes {[a for a in axes if a not in AXES]}; known: {list(AXES)}")
    subset = axes != list(AXES)
    if args.json is None and not subset:
        args.json = ROOT / "benchmarks" / "results" / ("stability_map_quick.json" if args.quick else "stability_map.json")
    if args.figure is None and not args.quick and not subset:
        args.figure = ROOT / "media" / "stability.png"
    methods = list(METHODS) if args.methods is None else [m for m in args.methods.split(",") if m]
    unknown = [m for m in methods if m not in METHODS]
    if unknown:
        parser.error(f"unknown methods {unknown}; known: {list(METHODS)}")
    log = (lambda s: None) if args.quiet else (lambda s: print(s, flush=True))

    t0 = time.perf_counter()
    # compile (or load) the kernels of every method once, outside the timings of the cells
    for m in methods:
        run(frictionless(**{"solver.method": m, "loading.steps": 2}))
    print(f"methods (rodsim.kernels.params.METHODS): {', '.join(methods)}; warm-up {time.perf_counter() - t0:.1f} s")
    cells, refs = build_map(methods, axes, args.quick, log)
    wall = time.perf_counter() - t0

    ref0 = refs.get(("dt", None), {}).get("result")
    penalty = {}
    for (a, v), rf in refs.items():
        if a == "stiffness" and rf["result"] is not None and ref0 is not None:
            fa, f0 = rf["result"].history["FA"], ref0.history["FA"]
            penalty[v] = float(np.max(np.abs(fa - f0) / (np.abs(f0) + ATOL)))
    md = table(cells, methods)
    silent = [c for c in cells if c["outcome"] == "SILENT"]
    crashes = [c for c in cells if c["outcome"] == "crash"]
    spread = damping_spread(cells, methods)

    print(f"\nstability map: {len(cells)} cells, {len(methods)} methods, {wall:.0f} s; tolerance |dF_A| <= "
          f"{RTOL:g} |F_A,ref| + {ATOL:g} at every load step\n")
    print(md)
    if any(c["axis"] == "damping" for c in cells):
        print("\ndamping axis, max |F_A/F_A,ref - 1| over the runs that completed:")
    for m, s in (spread.items() if any(c["axis"] == "damping" for c in cells) else ()):
        v = s["max_rel_dFA"]
        print(f"  {m}: {s['completed']} of {sum(1 for c in cells if c['axis'] == 'damping' and c['method'] == m)} "
              f"completed, max |dF_A| = {'-' if v is None else f'{v:.1e}'}")
    disputed = {f"{a}={v}": rf["agreement"] for (a, v), rf in refs.items() if rf["disputed"]}
    if disputed:
        print("\nreferences where FIRE and kinetic damping (quarter step, tight tol) disagree by more than RTOL: "
              + ", ".join(f"{k} ({v:.1e})" for k, v in disputed.items()))
    print(f"\nSILENT cells: {len(silent)}" + ("" if silent else " (none)"))
    for c in silent:
        print(f"  {c['axis']} {c['method']} {c['key']}={c['value']:g}: {c.get('detail')}; "
              + "; ".join(f"steps {s['steps'][0]}-{s['steps'][1]} (Delta_lA {s['dlA_h2']:.3f} h^2): F_A {s['FA']:.4f} vs "
                          f"{s['FA_ref']:.4f} (max {s['max_rel_dev']:.1e}), {s['pattern']} vs {s['pattern_ref']}, "
                          f"stability indicator {s['stability']:.3g} vs {s['stability_ref']:.3g}"
                          + {True: " [load step]", False: " [method]"}.get(s.get("same_step_reference_agrees"), "")
                          for s in c.get("silent_stretches", []))
              + ("; " + "; ".join(c["anomalies"]) if c.get("anomalies") else ""))
        print(f"      python3 -c \"{reproducer(c)}\"")
    collapsed = [c for c in cells if "negative_loop_within_atol" in c]
    if collapsed:
        print(f"\nnegative loop areas within LOOP_ATOL = {LOOP_ATOL:g} (a collapsed loop; not counted): "
              + ", ".join(f"{c['method']} {c['value']:g}: {c['negative_loop_within_atol']:.2g}" for c in collapsed))
    if crashes:
        print(f"\nCRASHES: {len(crashes)}")
        for c in crashes:
            print(f"  {c['axis']} {c['method']} {c['value']:g}: {c['error']['kind']}: {c['error']['message'][:200]}")

    if args.figure is not None:
        plot(cells, methods, args.quick, args.figure)
    if args.json is None:
        print(f"\n({time.perf_counter() - t0:.0f} s; no JSON written for a subset of the axes)")
        return 0
    args.json.parent.mkdir(parents=True, exist_ok=True)
    ref_out = {f"{a}={v}" if v is not None else f"{a}": {
        "tol": rf["tol"], "methods": rf["methods"], "agreement": rf["agreement"], "disputed": rf["disputed"],
        "refine": rf.get("refine", 1),
        "from_stiffness": rf.get("from_stiffness"), "converged": rf["result"] is not None,
        "jumps": None if rf["result"] is None else [j["step"] for j in rf["result"].solver_stats["jumps"]]}
        for (a, v), rf in refs.items()}
    args.json.write_text(json.dumps(jsonable({
        "scenes": {"frictionless": frictionless.__doc__, "friction": friction.__doc__, "snap": snap.__doc__,
                   "branch": branch.__doc__},
        "axes": {a: {"key": k, "label": lab, "values": (q if args.quick else f), "title": TITLES[a]}
                 for a, (_, k, lab, f, q) in AXES.items()},
        "methods": methods, "default_dt": {m: default_dt(m) for m in methods}, "quick": args.quick,
        "tolerance": {"rtol": RTOL, "atol": ATOL, "loop_rtol": LOOP_RTOL, "loop_atol": LOOP_ATOL,
                      "wall_work_rtol": WALL_WORK_RTOL},
        "reference": {"dt_factor": REF_DT_FACTOR, "refine_load_steps": REFINE, "tols": REF_TOLS, "methods": REF_METHODS,
                      "penalty_limit": PENALTY_LIMIT, "per_scene": ref_out,
                      "penalty_effect_vs_1e7": penalty},
        "cells": cells, "table_markdown": md, "damping_spread": spread,
        "silent": [{**c, "reproducer": reproducer(c)} for c in silent],
        "negative_loops_within_atol": [{k: c[k] for k in ("axis", "method", "value", "negative_loop_within_atol")}
                                       for c in cells if "negative_loop_within_atol" in c],
        "crashes": crashes,
        "machine": machine(),
        "wall_s": wall}), indent=1))
    print(f"\nwrote {args.json}" + (f" and {args.figure}" if args.figure is not None else "")
          + f" ({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
