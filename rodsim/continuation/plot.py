"""The bifurcation diagram: F_A against Delta_lA / h^2, stable parts solid, unstable dashed, events
marked, and optionally a quasi-static path (dlA, FA) overlaid."""
from __future__ import annotations

import numpy as np

from .branches import Branches

MARKERS = {"fold": "o", "bifurcation": "s", "first_contact": "^", "contact_lost": "v", "second_contact": "D",
           "other_wall": "X", "point_to_line": "P", "line_to_point": "P", "B_slips": "*"}


def bifurcation_figure(res: Branches, path, quasi_static=None) -> None:
    """Draw res to ``path`` (PNG); ``quasi_static`` an optional (dlA, FA) pair of arrays."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    h2 = res.h ** 2
    fig, ax = plt.subplots(figsize=(7.5, 5.0))
    for info in res.branches:
        sel = res.branch == info.id
        d, f, st = res.dlA[sel] / h2, res.FA[sel], res.stable[sel].astype(bool)
        color = f"C{info.id % 10}"
        for part, style in ((st, "-"), (~st, "--")):
            ax.plot(d, np.where(_runs(part), f, np.nan), style, color=color, lw=1.6,
                    label=f"{info.id}: {info.kind}" if style == "-" or not st.any() else None)
        for e in info.events:
            ax.plot(e["dlA"] / h2, e["FA"], MARKERS.get(e["event"], "x"), color=color, ms=6, mfc="none")
    if quasi_static is not None:
        ax.plot(np.asarray(quasi_static[0]) / h2, quasi_static[1], ":", color="k", lw=1.0, label="quasi-static run")
    for kind, m in MARKERS.items():
        if any(e["event"] == kind for b in res.branches for e in b.events):
            ax.plot([], [], m, color="0.3", mfc="none", ls="none", label=kind)
    ax.set_xlabel(r"$\Delta l_A / h^2$")
    ax.set_ylabel(r"$F_A$ ($EI/L^2$)")
    ax.set_title("equilibrium branches (solid: stable, dashed: unstable)")
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _runs(mask: np.ndarray) -> np.ndarray:
    """mask widened by one point at each end of its runs, so that solid and dashed parts meet."""
    out = mask.copy()
    out[1:] |= mask[:-1]
    out[:-1] |= mask[1:]
    return out
