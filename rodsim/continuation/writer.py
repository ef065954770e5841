"""The output directory of a continuation: branches.csv, branches.npz, summary.json, bifurcation.png.

Written completely or not at all: everything goes to a fresh hidden directory beside the target,
renamed onto it when complete. An existing target is replaced only if it is a directory this
writer made (its summary.json says ``"written_by": WRITTEN_BY``); anything else there raises
FileExistsError and stays untouched.
"""
from __future__ import annotations

import csv
import io
import json
import os
import shutil
import uuid
from dataclasses import asdict
from pathlib import Path

import numpy as np

from .branches import Branches

WRITTEN_BY = "rodsim.continuation"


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
    """summary.json's content: ``branches`` (id, kind, start, end, events, parent) and the writer."""
    return {"written_by": WRITTEN_BY, "h": res.h, "points": int(res.branch.size),
            "branches": [asdict(b) | {"events": list(b.events)} for b in res.branches]}


def _ours(path: Path) -> bool:
    try:
        return json.loads((path / "summary.json").read_text()).get("written_by") == WRITTEN_BY
    except (OSError, ValueError, AttributeError):
        return False


def write_branches(res: Branches, out_dir, plot: bool = True) -> Path:
    """Write the result to ``out_dir`` (module docstring); returns its path."""
    out = Path(out_dir)
    if out.exists() and not _ours(out):
        raise FileExistsError(f"{out} exists and was not written by {WRITTEN_BY}: not replacing it")
    out.parent.mkdir(parents=True, exist_ok=True)
    tag = uuid.uuid4().hex[:12]
    tmp = out.with_name(f".{out.name}-{tag}.incomplete")
    tmp.mkdir()
    try:
        (tmp / "branches.csv").write_text(_csv(res))
        np.savez_compressed(tmp / "branches.npz", x=res.x, y=res.y, branch=res.branch)
        (tmp / "summary.json").write_text(json.dumps(summary(res), indent=2) + "\n")
        if plot:
            from .plot import bifurcation_figure
            bifurcation_figure(res, tmp / "bifurcation.png")
        if out.exists():
            old = out.with_name(f".{out.name}-{tag}.old")
            os.replace(out, old)
            os.replace(tmp, out)
            shutil.rmtree(old)
        else:
            os.replace(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out
