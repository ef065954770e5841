"""The output directory of a continuation: branches.csv, branches.npz, summary.json, bifurcation.png.

Written by rodsim.outdir's policy, as a run directory of its own kind (``branches``): completely or
not at all (staged beside the target, renamed onto it when complete); an existing target is replaced
only if it is a previous branches directory holding nothing else, or with ``replace``; never one
holding an input, the current directory or a parent of it.
"""
from __future__ import annotations

import csv
import io
import json
from dataclasses import asdict
from pathlib import Path

import numpy as np

from ..outdir import BRANCHES, staged_run_dir
from .branches import Branches


def _csv(res: Branches) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(Branches.COLUMNS)
    cols = [getattr(res, k) for k in Branches.COLUMNS]
    for row in zip(*cols):
        w.writerow([("true" if v else "false") if isinstance(v, (bool, np.bool_)) else
                    (repr(float(v)) if isinstance(v, (float, np.floating)) else v) for v in row])
    return buf.getvalue()


def summary(res: Branches) -> dict:
    """summary.json's content: ``h``, the number of ``points`` and the ``branches`` (id, kind, start,
    end, events, parent)."""
    return {"h": res.h, "points": int(res.branch.size),
            "branches": [asdict(b) | {"events": list(b.events)} for b in res.branches]}


def write_branches(res: Branches, out_dir, plot: bool = True, inputs=(), replace: bool = False) -> Path:
    """Write the result to ``out_dir`` (module docstring; ``inputs``: the files it was computed from);
    returns its path. Refusals raise rodsim.outdir.OutputError."""
    with staged_run_dir(out_dir, inputs, replace, kind=BRANCHES) as tmp:
        (tmp / "branches.csv").write_text(_csv(res))
        np.savez_compressed(tmp / "branches.npz", x=res.x, y=res.y, branch=res.branch)
        (tmp / "summary.json").write_text(json.dumps(summary(res), indent=2) + "\n")
        if plot:
            from .plot import bifurcation_figure
            bifurcation_figure(res, tmp / "bifurcation.png")
    return Path(out_dir)
