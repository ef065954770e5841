"""Write the number tables of docs/*.md from the benchmark results in benchmarks/results/*.json.

    python docs/generate.py           # rewrite the generated blocks in place
    python docs/generate.py --check   # exit 1 (and name the files) if a block is not what the JSON gives

A generated block sits between two markers in a Markdown file::

    <!-- BEGIN GENERATED: NAME -->
    ...
    <!-- END GENERATED: NAME -->

Only the text between the markers is rewritten; everything else in the file is left as it is. Each
block is the table of one benchmark result, the command that reproduces it, and the machine it was
measured on as far as the JSON records it (the machine's load average is printed when the JSON holds
it as ``machine.load_average`` or ``load_average``, and "not recorded" otherwise).
tests/test_docs.py checks that the committed docs are what this script makes of the committed JSON.
"""
from __future__ import annotations

import argparse
import json
import math
import re
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
DOCS = ROOT / "docs"
BLOCK = re.compile(r"(<!-- BEGIN GENERATED: (?P<name>[\w-]+) -->\n)(?P<body>.*?)(<!-- END GENERATED: (?P=name) -->)",
                   re.DOTALL)
METHOD_NAMES = {"fire": "FIRE", "kinetic": "kinetic damping", "viscous": "adaptive viscous damping",
                "newton": "Newton"}


def _load(name: str):
    return json.loads((RESULTS / f"{name}.json").read_text())


def _g(x, digits: int = 3) -> str:
    """A number in ``digits`` significant digits (scientific below 1e-3 and from 1e5 on)."""
    if x is None:
        return "-"
    x = float(x)
    if x == 0.0 or not math.isfinite(x):
        return f"{x:g}"
    if 1e-3 <= abs(x) < 1e5:
        return f"{x:.{digits}g}"
    return f"{x:.{digits - 1}e}"


def _pct(x) -> str:
    return f"{100.0 * float(x):.2f}%"


def _ms(seconds) -> str:
    return f"{1e3 * float(seconds):.1f} ms"


def _table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def _provenance(data, command: str, result: str) -> str:
    """How to reproduce a table and what the JSON says about the machine it was measured on."""
    machine = data.get("machine", {}) if isinstance(data, dict) else {}
    parts = []
    if machine.get("platform"):
        parts.append(machine["platform"])
    if machine.get("cpus"):
        parts.append(f"{machine['cpus']} CPUs")
    python = machine.get("python") or (data.get("versions", {}).get("python") if isinstance(data, dict) else None)
    if python:
        parts.append(f"Python {python}")
    where = ", ".join(parts) if parts else "not recorded"
    load = machine.get("load_average", data.get("load_average") if isinstance(data, dict) else None)
    load_text = ", ".join(f"{x:.2f}" for x in load) if load else "not recorded"
    commit = data.get("git", {}).get("commit") if isinstance(data, dict) else None
    text = (f"Reproduce: `{command}` (writes `benchmarks/results/{result}.json`). "
            f"Machine: {where}; load average: {load_text}.")
    if commit:
        text += f" rodsim commit: `{commit[:10]}`."
    return text


def core_timing() -> str:
    data = _load("core_timing")
    variants = data["variants"]
    base = next(v for v in variants if (v["method"], v["mass"], v["stability"], v["dispersion"])
                == ("fire", "banded", False, True))
    rows = []
    for v in variants:
        options = []
        if v["stability"]:
            options.append("stability indicator on")
        if not v["dispersion"]:
            options.append("`rod.dispersion_correction = false`")
        rows.append([METHOD_NAMES[v["method"]], v["mass"], ", ".join(options) or "-", _ms(v["solve_s"]),
                     f"{v['solve_s'] / base['solve_s']:.2f}", f"{v['iterations_per_step']:.0f}",
                     v["retried_steps"], v["unconverged_steps"], _pct(v["FA_error"])])
    table = _table(["method", "mass", "options", "solve time", "time / FIRE (banded)", "iterations per step",
                    "steps retried", "steps unconverged", "max F_A error"], rows)
    compile_line = (f"Kernel compile time, same run: {data['compile_cold_s']:.2f} s with an empty Numba cache, "
                    f"{data['compile_warm_s']:.2f} s from the cache.")
    return "\n\n".join([table, compile_line,
                        _provenance(data, "python benchmarks/core_timing.py", "core_timing")])


def newton_reference() -> str:
    data = _load("newton_reference")
    rows = [[r["scenario"], r["segments"], r["load_steps"], f"{r['ratio']:.2f}",
             f"{r['fire_iterations_per_step']:.0f} / {r['newton_iterations_per_step']:.1f}",
             r["newton_retried_steps"], _g(r["max_dFA_rel"], 2), "equal" if r["patterns_equal"] else "differ"]
            for r in (data["rows"] if isinstance(data, dict) else data)]
    table = _table(["scenario", "N", "load steps", "time Newton / FIRE", "iterations per step FIRE / Newton",
                    "steps Newton retried", "max dF_A (rel.)", "patterns"], rows)
    return "\n\n".join([table, _provenance(data, "python benchmarks/newton_reference.py", "newton_reference")])


def _speed_table(rows: list[dict], tol: float) -> str:
    """Error and time of FIRE (banded) per segment count, and every other method's time as a ratio."""
    variants = [("fire", "banded"), ("kinetic", "banded"), ("viscous", "banded"), ("fire", "diagonal"),
                ("newton", "banded")]
    by = {(r["method"], r["mass"], r["segments"]): r for r in rows if r["tol"] == tol and not r["failed"]}
    out = []
    for n in sorted({r["segments"] for r in rows}):
        base = by.get(("fire", "banded", n))
        if base is None:
            continue
        line = [n, _g(base["max_rel_error_FA"]), _ms(base["solve_s"])]
        for method, mass in variants[1:]:
            r = by.get((method, mass, n))
            line.append("failed" if r is None else f"{r['solve_s'] / base['solve_s']:.2f}x")
        out.append(line)
    return _table(["N", "error in F_A", "FIRE (banded)", "kinetic", "viscous", "FIRE (diagonal mass)", "Newton"], out)


def speed_accuracy() -> str:
    data = _load("speed_accuracy")
    tol = min(data["tols"], key=lambda t: -t)     # the loosest tolerance of the run
    compile_s = data["compile"]
    parts = [f"Frictionless load curve (tol {tol:g}):", _speed_table(data["rows"], tol),
             f"Friction cycle, mu1 = {data['friction_scene']['walls_mu']:g} (tol {tol:g}):",
             _speed_table(data["friction_rows"], tol),
             "Time relative to FIRE (banded), geometric mean over N and tol: frictionless "
             + ", ".join(f"{k} {v:.2f}x" for k, v in data["time_ratio_to_fire_banded_geomean"].items())
             + "; friction cycle "
             + ", ".join(f"{k} {v:.2f}x" for k, v in data["friction_time_ratio_to_fire_banded_geomean"].items())
             + ".",
             f"Compile, same run (subprocesses): {compile_s['cold_s']:.2f} s cold, {compile_s['cached_s']:.2f} s cached.",
             _provenance(data, "python benchmarks/speed_accuracy.py", "speed_accuracy")]
    return "\n\n".join(parts)


def convergence() -> str:
    data = _load("speed_accuracy")
    tol = min(data["tols"], key=lambda t: -t)
    rows = sorted((r for r in data["rows"] if (r["method"], r["mass"], r["tol"]) == ("fire", "banded", tol)),
                  key=lambda r: r["segments"])
    n = np.array([r["segments"] for r in rows], float)
    err = np.array([r["max_rel_error_FA"] for r in rows])
    order = -np.polyfit(np.log(n), np.log(err), 1)[0]
    table = _table(["segments"] + [str(int(x)) for x in n], [["max F_A error"] + [_g(e) for e in err]])
    scene = data["scene"]
    return "\n\n".join([
        table,
        f"Scene: h = {scene['h']:g}, {scene['clamp']} clamp, frictionless, {scene['symmetry']} symmetry, "
        f"{scene['feed_h2']:g} h^2 in {scene['steps']} load steps, FIRE (banded), tol {tol:g}; error = max over "
        f"the load steps of |F_A / F_A,elastica - 1|. Observed order over N = {int(n[0])}-{int(n[-1])}: {order:.2f}.",
        _provenance(data, "python benchmarks/speed_accuracy.py", "speed_accuracy")])


def scaling() -> str:
    data = _load("scaling")
    seg = _table(["N", "load steps", "solve time", "iterations per step", "us per force evaluation",
                  "max F_A error", "tracemalloc peak"],
                 [[r["segments"], r["steps"], _ms(r["solve_s"]), f"{r['iterations_per_step']:.0f}",
                   f"{r['us_per_force_evaluation']:.1f}", _g(r["max_rel_error_FA"]),
                   f"{r['tracemalloc_peak_MiB']:.2f} MiB"] for r in data["segments"]])
    steps = _table(["load steps (N = 100)", "solve time", "iterations per step", "max F_A error"],
                   [[r["steps"], _ms(r["solve_s"]), f"{r['iterations_per_step']:.0f}", _g(r["max_rel_error_FA"])]
                    for r in data["steps"]])
    s, t = data["slopes"]["segments"], data["slopes"]["steps"]
    slopes = (f"Log-log slopes: time ~ N^{s['time']:.2f} (iterations per step N^{s['iterations_per_step']:.2f}, "
              f"cost per force evaluation N^{s['time_per_force_evaluation']:.2f}); time ~ steps^{t['time']:.2f} "
              f"(iterations per step steps^{t['iterations_per_step']:.2f}). Process peak resident set: "
              f"{max(r['rss_peak_MiB'] for r in data['segments']):.0f} MiB (the interpreter, NumPy and Numba).")
    return "\n\n".join([seg, steps, slopes, _provenance(data, "python benchmarks/scaling.py", "scaling")])


def accuracy_model() -> str:
    data = _load("accuracy_model")
    rows = []
    for r in data["verification"]:
        clamp = ("rigid clamp" if (r["alpha"], r["beta"]) == ("inf", "inf")
                 else f"alpha = {_g(r['alpha'])}, beta = {_g(r['beta'])}")
        rows.append([f"h = {r['h']:g}, {clamp}", _g(r["accuracy"], 2), r["n"], _g(r["resolved_tol"], 2),
                     _g(r["predicted"], 2), _g(r["err"], 2), "yes" if r["ok"] else "NO"])
    table = _table(["held-out scene", "requested", "segments", "tol", "predicted", "measured error", "within request"],
                   rows)
    return "\n\n".join([
        table, "Constants of `rodsim/accuracy.py` as fitted by this run:",
        "```\n" + data["constants_text"].rstrip() + "\n```",
        _provenance(data, "python benchmarks/accuracy_model.py", "accuracy_model")])


def stability_map() -> str:
    data = _load("stability_map")
    counts = {}
    for cell in data["cells"]:
        counts[cell["outcome"]] = counts.get(cell["outcome"], 0) + 1
    summary = (f"{len(data['cells'])} cells: " + ", ".join(f"{v} {k}" for k, v in sorted(counts.items()))
               + f"; silently wrong: {len(data['silent'])}; crashes: {len(data['crashes'])}.")
    spread = "; ".join(f"{m} {v['max_rel_dFA']:.1e} over {v['completed']} values"
                       for m, v in data["damping_spread"].items())
    return "\n\n".join([data["table_markdown"].rstrip(), summary,
                        f"Largest change of F_A with the fixed damping, over the runs that complete: {spread}.",
                        _provenance(data, "python benchmarks/stability_map.py", "stability_map")])


def modelling_choices() -> str:
    data = _load("modelling_choices")
    return "\n\n".join([data["summary_table"].rstrip(),
                        _provenance(data, "python benchmarks/modelling_choices.py", "modelling_choices")])


def peer_pyelastica() -> str:
    data = _load("peer_pyelastica")
    rows = [[r["setup"], r["segments"], _g(r["max_err_FA"]), f"{r['wall_s']:.2f} s",
             f"{r['ratio_equal_accuracy']:.0f}x" + (" (upper bound)" if r["rodsim_time_basis"] == "upper bound" else "")]
            for r in data["pyelastica"]]
    table = _table(["PyElastica setup", "N", "max F_A error", "PyElastica time", "PyElastica / rodsim at equal error"],
                   rows)
    s = data["summary"]
    summary = (f"Smallest ratio, usual setup: {s['standard']['min_ratio']:.0f}x ({s['standard']['min_ratio_run']}); "
               f"over every setup tried: {s['all']['min_ratio']:.0f}x ({s['all']['min_ratio_run']}). "
               "Versions: " + ", ".join(f"{k} {v}" for k, v in data["versions"].items()) + ".")
    return "\n\n".join([table, summary,
                        _provenance(data, "python benchmarks/peers/pyelastica_channel.py", "peer_pyelastica")])


def random_scenes() -> str:
    data = _load("random_scenes")
    records = data["records"]
    rows = []
    for method in METHOD_NAMES:
        runs = [r for r in records if r["changes"]["solver.method"] == method]
        if not runs:
            continue
        ok = [r for r in runs if r["outcome"] == "ok"]
        worst = max(ok, key=lambda r: r["iterations_per_step"]) if ok else None
        rows.append([METHOD_NAMES[method], f"{len(ok)} of {len(runs)}",
                     f"{np.median([r['iterations_per_step'] for r in ok]):.0f}" if ok else "-",
                     f"{worst['iterations_per_step']:.0f} (scene {worst['scene']})" if ok else "-",
                     max((r["worst_step_iterations"] for r in ok), default="-"),
                     sum(r["substepped_steps"] > 0 for r in ok), sum(r["fallback_steps"] > 0 for r in ok),
                     f"{np.median([r['seconds'] for r in ok]):.2f} s" if ok else "-"])
    table = _table(["method", "completed", "median iterations / step", "worst iterations / step",
                    "worst single step", "runs sub-stepped", "runs with a fallback", "median time"], rows)
    failed = [r for r in records if r["outcome"] != "ok"]
    failures = ("Failed runs: " + "; ".join(f"scene {r['scene']} ({r['changes']['solver.method']}): {r['message']}"
                                            for r in failed) + ".") if failed else "No run failed."
    return "\n\n".join([table, f"{data['n']} scenes, seed {data['seed']}. " + failures,
                         _provenance(data, f"python benchmarks/random_scenes.py --n {data['n']} --seed {data['seed']} "
                                           "--method all --out benchmarks/results/random_scenes.json",
                                     "random_scenes")])


BLOCKS = {"core_timing": core_timing, "newton_reference": newton_reference, "speed_accuracy": speed_accuracy,
          "convergence": convergence, "scaling": scaling, "accuracy_model": accuracy_model,
          "stability_map": stability_map, "modelling_choices": modelling_choices,
          "peer_pyelastica": peer_pyelastica, "random_scenes": random_scenes}


def render(text: str) -> str:
    """``text`` with every generated block replaced by what BLOCKS makes of the JSON; an unknown block
    name is an error (a typo would otherwise leave a stale table)."""
    def replace(match):
        name = match.group("name")
        if name not in BLOCKS:
            raise KeyError(f"unknown generated block {name!r} (known: {', '.join(BLOCKS)})")
        return match.group(1) + BLOCKS[name]() + "\n" + match.group(4)
    return BLOCK.sub(replace, text)


def documents() -> list[Path]:
    return sorted(DOCS.glob("*.md")) + [ROOT / "README.md"]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only check; exit 1 if a file would change")
    args = parser.parse_args(argv)
    stale = []
    for path in documents():
        text = path.read_text()
        new = render(text)
        if new != text:
            stale.append(path)
            if not args.check:
                path.write_text(new)
    for path in stale:
        print(f"{'stale' if args.check else 'rewrote'}: {path.relative_to(ROOT)}", file=sys.stderr)
    return 1 if (args.check and stale) else 0


if __name__ == "__main__":
    sys.exit(main())
