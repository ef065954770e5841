"""The continuation (rodsim.continuation) against the elastica (rodsim.theory) on scenarios/default.toml.

    python benchmarks/continuation_validation.py [--segments 50 100 200]
        [--json benchmarks/results/continuation_validation.json]

For each segment count: the branches of the default scene (h = 0.05, rigid clamp, frictionless, fed to
5 h^2) and
- the symmetric branch's F_A against rodsim.theory.elastica_curve below its bifurcation: at the 28
  load steps to 2.8 h^2 of the convergence table of docs/validation.md (the branch interpolated in
  Delta_lA) and at every continuation point (steep just after first contact, where a small shift in
  Delta_lA is a large error at equal Delta_lA);
- the off-centre branch's fold (the lowest Delta_lA of its folds) against
  rodsim.theory.branches.AsymmetricBranch (2.93296 h^2 at h = 0.05), and its F_A against
  asymmetric_curve beyond the fold;
- the bifurcation where the symmetric branch loses stability against the elastica's point-to-line
  transition (where the theory's pitchfork is) and against the load step where rodsim.simulate (same
  scene and segment count, solver.stability on) first jumps.
Prints a table and writes the JSON (with the machine's load average).
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import time
from pathlib import Path

import numpy as np

import rodsim
from rodsim import Contact, Rod
from rodsim.continuation.branches import trace_branches
from rodsim.theory import elastica_curve
from rodsim.theory.branches import AsymmetricBranch, asymmetric_curve
from provenance import machine

ROOT = Path(__file__).resolve().parents[1]
GRID_STEPS, GRID_FEED = 28, 2.8   # the convergence table of docs/validation.md: 28 load steps to 2.8 h^2


def study(scene, n: int, theory: dict) -> dict:
    scene = dataclasses.replace(scene, rod=Rod(n), contact=Contact.for_segments(n))
    h = scene.channel.h
    t0 = time.perf_counter()
    res = trace_branches(scene)
    seconds = time.perf_counter() - t0
    sym = res.branches[0]
    bif = next(e for e in sym.events if e["event"] == "bifurcation")
    on0 = (res.branch == 0) & (res.dlA < bif["dlA"])
    d0, f0 = res.dlA[on0], res.FA[on0]
    grid = GRID_FEED * h ** 2 * np.arange(1, GRID_STEPS + 1) / GRID_STEPS
    grid_err = np.abs(np.interp(grid, d0, f0) / elastica_curve(h, grid).FA - 1.0)
    point_err = np.abs(f0 / elastica_curve(h, d0).FA - 1.0)
    off = [b for b in res.branches if b.parent == 0]
    folds = [e for b in off[:1] for e in b.events if e["event"] == "fold"]
    fold = min(folds, key=lambda e: e["dlA"])
    idx = np.flatnonzero(res.branch == off[0].id)
    last_fold = idx[np.isin(res.dlA[idx], [e["dlA"] for e in folds])].max()
    outer = idx[(idx > last_fold) & (res.dlA[idx] >= theory["e_fold"] * h ** 2)]
    off_err = np.abs(res.FA[outer] / asymmetric_curve(h, res.dlA[outer]).FA - 1.0)
    run = rodsim.simulate(scene.with_(**{"solver.stability": True}))
    step_len = scene.loading.feed / scene.loading.steps
    jumps = run.solver_stats["jumps"]
    return {
        "segments": n, "seconds": seconds, "points": int(res.branch.size), "branches": len(res.branches),
        "symmetric_FA_error_grid": float(grid_err.max()),
        "symmetric_FA_error_points": float(point_err.max()),
        "symmetric_FA_error_points_at_dlA_h2": float(d0[np.argmax(point_err)] / h ** 2),
        "fold_dlA_h2": fold["dlA"] / h ** 2, "fold_FA": fold["FA"], "fold_count": len(folds),
        "fold_dlA_error": fold["dlA"] / h ** 2 / theory["e_fold"] - 1.0,
        "offcentre_FA_error": float(off_err.max()) if off_err.size else math.nan,
        "bifurcation_dlA_h2": bif["dlA"] / h ** 2, "bifurcation_FA": bif["FA"],
        "bifurcation_vs_point_to_line": bif["dlA"] / h ** 2 / theory["e_tr"] - 1.0,
        "bifurcation_step": math.ceil(bif["dlA"] / step_len),
        "quasi_static_first_jump_step": jumps[0]["step"] if jumps else None,
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--segments", type=int, nargs="+", default=[50, 100, 200])
    parser.add_argument("--json", type=Path, default=ROOT / "benchmarks" / "results" / "continuation_validation.json")
    args = parser.parse_args(argv)
    scene = rodsim.load_scenario(ROOT / "scenarios" / "default.toml")
    h = scene.channel.h
    br = AsymmetricBranch(h)
    theory = {"e_fold": br.e_fold / h ** 2, "e_tr": br.e_tr / h ** 2}
    rows = [study(scene, n, theory) for n in args.segments]
    for r in rows:
        print(json.dumps(r))
    out = {"scene": "scenarios/default.toml", "theory": theory, "rows": rows,
           "load_average": os.getloadavg(),
           "machine": machine()}
    args.json.write_text(json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
