"""Every branch reachable from the straight rod up to the scene's feed, and the result record.

:func:`trace_branches` starts on the first buckling mode just past the straight rod (Delta_lA =
START_FEED h^2, where the free buckled rod is the only equilibrium near the mode), follows that
branch (continuation.trace), switches at each bifurcation onto the branches leaving it
(continuation.switch) and follows those, breadth first, up to ``max_branches``. Frictionless walls,
B never slipping (a finite F_Bmax ends a branch where B would start to slip: event ``B_slips``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ContinuationError
from ..scene import Scene
from .corrector import Scaling, at_length
from .model import RodModel, one_blas_thread
from .stability import decide
from .switch import switch
from .trace import Limits, Point, Trace, follow, make_point

START_FEED = 0.05      # first point at Delta_lA = START_FEED h^2 (first contact is near 2.47 h^2)
MAX_BRANCHES = 8
SYMMETRY_TOL = 1e-3    # a branch whose max |y(x) - y(1 - x)| stays below this fraction of h is symmetric
                       # (an off-centre branch has O(h); round-off near a bifurcation leaves a trace)
PATTERN_WORDS = {"none": "free", "rolling_point": "point contact", "rolling_sliding_point": "point contact",
                 "rolling_line": "line contact", "sliding_line": "line contact", "multiple": "multiple contacts"}


@dataclass(frozen=True)
class BranchInfo:
    """One branch: id, kind in words, start and end ({event, dlA, FA}; dlA in L, FA in EI/L^2),
    the events along it (same form) and the parent branch it was switched from (-1: none)."""
    id: int
    kind: str
    start: dict
    end: dict
    events: tuple
    parent: int


@dataclass(frozen=True)
class Branches:
    """The continuation's result: one entry per point in the per-point arrays (shape (P,)), the
    shapes x, y (P, n+1; L), and one BranchInfo per branch. ``morse_index`` counts the negative
    eigenvalues of the constrained stiffness; ``stability`` is the simulator's indicator
    (rodsim.stability.stability_margin, dimensionless); ``stable`` what decided_by decided."""
    branch: np.ndarray
    dlA: np.ndarray
    FA: np.ndarray
    PA: np.ndarray
    FB: np.ndarray
    dlB: np.ndarray
    pattern: np.ndarray
    morse_index: np.ndarray
    stability: np.ndarray
    stable: np.ndarray
    decided_by: np.ndarray
    x: np.ndarray
    y: np.ndarray
    branches: tuple
    h: float

    COLUMNS = ("branch", "dlA", "FA", "PA", "FB", "dlB", "pattern", "morse_index", "stability", "stable",
               "decided_by")


def trace_branches(scene: Scene, limits: Limits | None = None, max_branches: int = MAX_BRANCHES) -> Branches:
    """Trace the branches of ``scene`` (module docstring); ``limits`` default to the scene's feed."""
    model = RodModel.from_scene(scene)
    sc = Scaling.for_model(model)
    limits = limits or Limits(feed=scene.loading.feed)
    h = model.rod.h
    traces: list[tuple[Trace, dict, int]] = []
    with one_blas_thread():
        l0 = model.rod.L + START_FEED * h ** 2
        c = at_length(model, model.first_mode(l0), l0)
        if not c.converged:
            raise ContinuationError(f"continuation: no buckled equilibrium found at Delta_lA = {START_FEED} h^2 "
                               f"(residual {c.residual:.3g})")
        first = make_point(model, sc, c, (np.zeros_like(c.z), 1.0))
        queue = [(first, _event_dict("buckling", first), -1)]
        while queue and len(traces) < max_branches:
            start, start_event, parent = queue.pop(0)
            tr = follow(model, sc, start, limits)
            traces.append((tr, start_event, parent))
            for e in tr.events:
                if e.kind == "bifurcation":
                    p = tr.points[e.index]
                    parent_id = len(traces) - 1
                    for s in switch(model, sc, p, tr.points[e.index - 1].t):
                        queue.append((s, _event_dict("bifurcation", p) | {"from_branch": parent_id}, parent_id))
    return _record(traces, h)


def _event_dict(kind: str, p: Point) -> dict:
    return {"event": kind, "dlA": float(p.dlA), "FA": float(p.state.FA)}


def _kind(tr: Trace, h: float) -> str:
    """The branch in words: symmetric, or off-centre with the side of its last contact, and the
    patterns along it in order."""
    asym = max(float(np.max(np.abs(p.state.y - p.state.y[::-1]))) for p in tr.points)
    words = []
    for p in tr.points:
        w = PATTERN_WORDS.get(p.state.pattern, p.state.pattern)
        if not words or words[-1] != w:
            words.append(w)
    if asym < SYMMETRY_TOL * h:
        side = "symmetric"
    else:
        regions = next((p.state.regions for p in reversed(tr.points) if p.state.regions), ())
        side = "off-centre" if not regions else f"off-centre (x_c {'>' if regions[0].x0 > 0.5 else '<'} 1/2)"
    return f"{side} " + ", then ".join(words)


def _record(traces, h: float) -> Branches:
    cols = {k: [] for k in Branches.COLUMNS}
    xs, ys, infos = [], [], []
    for bid, (tr, start, parent) in enumerate(traces):
        for p in tr.points:
            stable, by = decide(p.state.pattern, p.spec.morse_index)
            for k, v in (("branch", bid), ("dlA", p.dlA), ("FA", p.state.FA), ("PA", p.state.PA), ("FB", p.state.FB),
                         ("dlB", 0.0), ("pattern", p.state.pattern), ("morse_index", p.spec.morse_index),
                         ("stability", p.indicator), ("stable", stable), ("decided_by", by)):
                cols[k].append(v)
            xs.append(p.state.x)
            ys.append(p.state.y)
        last = tr.points[-1]
        end = _event_dict(tr.end, last)
        events = tuple({"event": e.kind, "dlA": e.dlA, "FA": e.FA} for e in tr.events)
        infos.append(BranchInfo(bid, _kind(tr, h), start, end, events, parent))
    arrays = {k: np.array(v, dtype=object if k in ("pattern", "decided_by") else None) for k, v in cols.items()}
    return Branches(**arrays, x=np.array(xs), y=np.array(ys), branches=tuple(infos), h=h)
