"""Hash the history and shape arrays of every scenario (and of method variants), to check that a
restructuring of the solver leaves the load path bit-identical.

    python benchmarks/history_hashes.py --write hashes.json   # on the reference code
    python benchmarks/history_hashes.py --check hashes.json   # on the changed code: exit 1 on a change
    python benchmarks/history_hashes.py --check hashes.json --ignore substeps,method,fallback
                                                              # ... leaving out columns a change added

Each case is a scenario file with optional ``--set`` overrides; its hash is the SHA-256 of every
history column and shape array, in key order, as raw bytes (strings UTF-8 encoded).
"""
from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path

import numpy as np

import rodsim

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = sorted((ROOT / "scenarios").glob("*.toml"))
# the other methods and the diagonal mass on one frictionless and one friction scenario, fewer steps
VARIANTS = [(name, (f"solver.method={method!r}".replace("'", '"'), "loading.steps=20"))
            for name in ("default", "hysteresis") for method in ("kinetic", "viscous", "newton")]
VARIANTS += [(name, ('solver.mass="diagonal"', "loading.steps=20")) for name in ("default", "hysteresis")]


def cases():
    """(label, scenario path, overrides) of every case hashed."""
    out = [(p.stem, p, ()) for p in SCENARIOS]
    out += [(f"{name}[{','.join(sets)}]", ROOT / "scenarios" / f"{name}.toml", sets) for name, sets in VARIANTS]
    return out


def digest(result, ignore=()) -> str:
    """SHA-256 over the history columns and shape arrays of a Result, in key order, but ``ignore``."""
    h = hashlib.sha256()
    for group in (result.history, result.shapes):
        for key in sorted(set(group) - set(ignore)):
            a = np.asarray(group[key])
            h.update(key.encode())
            h.update("\n".join(map(str, a.ravel())).encode() if a.dtype.kind in "UO"
                     else np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def run(label, path, sets, ignore=()) -> str:
    try:
        return digest(rodsim.simulate(rodsim.load_scenario(path, sets)), ignore)
    except rodsim.RelaxationError as exc:
        return f"RelaxationError: {exc}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    group = ap.add_mutually_exclusive_group(required=True)
    group.add_argument("--write", type=Path, help="write the hashes to this JSON file")
    group.add_argument("--check", type=Path, help="compare with the hashes in this JSON file")
    ap.add_argument("--ignore", default="", help="comma-separated history columns left out (columns a change adds)")
    args = ap.parse_args(argv)
    ignore = [c for c in args.ignore.split(",") if c]
    hashes = {}
    for label, path, sets in cases():
        hashes[label] = run(label, path, sets, ignore)
        print(f"{hashes[label][:16]}  {label}", flush=True)
    if args.write:
        args.write.write_text(json.dumps(hashes, indent=1) + "\n")
        return 0
    ref = json.loads(args.check.read_text())
    changed = [k for k in hashes if ref.get(k) != hashes[k]]
    for k in changed:
        print(f"CHANGED {k}: {ref.get(k, 'missing')[:16]} -> {hashes[k][:16]}")
    print(f"{len(hashes) - len(changed)} of {len(hashes)} identical")
    return 1 if changed else 0


if __name__ == "__main__":
    sys.exit(main())
