"""Contact regions and pattern labels (named as in docs/model.md) from a nodal state.

A region is a run of contact nodes on one wall; two contact nodes belong to the same region when every
node between them lies within ``gap_tol * h`` of that wall. Its flat length is twice the force-weighted
standard deviation of the contact positions: the distance between the two end forces of a flat segment,
and at most one segment length for a point contact (so the point/line criterion is a fixed physical
length, independent of the segment count once segments are shorter than it; on a coarser mesh the
scene raises it to 1.5 segments, :attr:`rodsim.scene.Scene.line_length`). A region slides when the
nodes whose friction is saturated carry more than half of its normal force (only with mu1 > 0).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

WALL_NAMES = {1: "upper", -1: "lower"}


@dataclass(frozen=True)
class Region:
    """One contact region: wall ``upper``/``lower``, x of its end nodes (L), total normal force (EI/L^2),
    flat length (L), whether it is a line, and whether it slides."""
    wall: str
    x0: float
    x1: float
    force: float
    flat_length: float
    is_line: bool
    sliding: bool

    def encode(self) -> str:
        state = "sliding" if self.sliding else "rolling"
        return f"{self.wall}:{self.x0:.6f}:{self.x1:.6f}:{self.force:.6g}:{state}"


def find_regions(x, y, normal, wall, slip, h, mu, line_length, gap_tol) -> list[Region]:
    """Contact regions of one state, ordered by wall then x."""
    regions = []
    for side, name in WALL_NAMES.items():
        nodes = np.flatnonzero((wall == side) & (normal > 0.0))
        if nodes.size == 0:
            continue
        gap = h - side * y
        groups = [[nodes[0]]]
        for j in nodes[1:]:
            prev = groups[-1][-1]
            if np.all(gap[prev + 1:j] <= gap_tol * h):
                groups[-1].append(j)
            else:
                groups.append([j])
        for g in groups:
            g = np.asarray(g)
            f = normal[g]
            total = float(f.sum())
            xc = float(np.dot(f, x[g]) / total)
            spread = 2.0 * float(np.sqrt(max(np.dot(f, (x[g] - xc) ** 2) / total, 0.0)))
            sliding = bool(mu > 0.0 and f[slip[g]].sum() > 0.5 * total)
            regions.append(Region(name, float(x[g[0]]), float(x[g[-1]]), total, spread,
                                  spread > line_length, sliding))
    return regions


def pattern_label(regions: list[Region]) -> str:
    """The model.md label of a list of regions."""
    if not regions:
        return "none"
    if len(regions) > 1:
        return "multiple"
    r = regions[0]
    if r.is_line:
        return "sliding_line" if r.sliding else "rolling_line"
    return "rolling_sliding_point" if r.sliding else "rolling_point"


def transitions(steps, dlA, FA, labels) -> list[dict]:
    """Every change of label between consecutive rows: ``{step, dlA, FA, from, to}`` at the first row
    with the new label."""
    out = []
    for k in range(1, len(labels)):
        if labels[k] != labels[k - 1]:
            out.append({"step": int(steps[k]), "dlA": float(dlA[k]), "FA": float(FA[k]),
                        "from": labels[k - 1], "to": labels[k]})
    return out
