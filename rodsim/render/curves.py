"""Force-feed curves of a run: F_A, F_B, P_A against Delta_lA and Delta_lB against Delta_lA.

Units: lengths in L, forces in EI/L^2 (the simulator's nondimensional units).
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from . import style
from .atomic import atomic_path
from .rundata import RunData, load_run

DLA_LABEL = r"$\Delta l_A$  [L]"
FORCE_LABEL = r"force  [EI/L$^2$]"
DLB_LABEL = r"$\Delta l_B$  [L]"


def loading_steps(dlA: np.ndarray) -> np.ndarray:
    """Bool per step: True while loading (Delta_lA grew into this step), False while unloading.

    A step that leaves Delta_lA unchanged keeps the direction of the step before it; the first
    step counts as loading.
    """
    loading = np.empty(len(dlA), dtype=bool)
    loading[0] = True
    for i, s in enumerate(np.sign(np.diff(dlA)), start=1):
        loading[i] = loading[i - 1] if s == 0 else s > 0
    return loading


def direction_runs(dlA: np.ndarray) -> list[tuple[slice, bool]]:
    """Split the steps into runs of loading and unloading (see ``loading_steps``).

    Returns (slice, loading) pairs; each slice also takes the last point of the run before it,
    so the pieces plotted one after the other draw a continuous curve.
    """
    loading = loading_steps(dlA)
    starts = [0] + [i for i in range(1, len(dlA)) if loading[i] != loading[i - 1]]
    ends = starts[1:] + [len(dlA)]
    return [(slice(max(a - 1, 0), b), bool(loading[a])) for a, b in zip(starts, ends)]


def _plot_by_direction(ax: Axes, x: np.ndarray, y: np.ndarray, runs, **style_kw) -> None:
    for piece, loading in runs:
        colour = style.LOADING if loading else style.UNLOADING
        ax.plot(x[piece], y[piece], color=colour, **style_kw)


def _arrows(ax: Axes, x: np.ndarray, y: np.ndarray, runs) -> None:
    """One arrowhead per loading/unloading run, half way along it, pointing the way it goes."""
    for piece, loading in runs:
        i = np.arange(len(x))[piece]
        if len(i) < 3:
            continue
        m = i[len(i) // 2]
        ax.annotate("", xy=(x[m + 1], y[m + 1]), xytext=(x[m], y[m]), zorder=5,
                    arrowprops=dict(arrowstyle="-|>,head_length=0.6,head_width=0.3", mutation_scale=14,
                                    lw=0, shrinkA=0, shrinkB=0,
                                    color=style.LOADING if loading else style.UNLOADING))


def _mark_transitions(ax_force: Axes, ax_shift: Axes, data: RunData, label: bool) -> None:
    """Diamond at each transition; its label (the pattern entered) goes above-left of the point
    while loading and below-right while unloading, the two branches of a hysteresis loop."""
    h = data.history
    loading = loading_steps(h["dlA"])
    for k, tr in enumerate(data.transitions):
        i = data.step_index(int(tr["step"]))
        for ax, y in ((ax_force, h["FA"][i]), (ax_shift, h["dlB"][i])):
            ax.plot(h["dlA"][i], y, "D", ms=3.5, color=style.MUTED, zorder=4)
            if label:
                dy = 9 + 7 * (k % 2)
                dx, dy = (-5, dy) if loading[i] else (5, -dy)
                ax.annotate(str(tr["to"]), (h["dlA"][i], y), xytext=(dx, dy),
                            textcoords="offset points", fontsize=6.5, color="#444444",
                            ha="right" if dx < 0 else "left", va="center",
                            arrowprops=dict(arrowstyle="-", lw=0.5, color=style.MUTED))


def draw_curves(ax_force: Axes, ax_shift: Axes, data: RunData, *, label_transitions: bool = True,
                arrows: bool = True) -> None:
    """Draw the two curve panels of a run into the given axes.

    ax_force: F_A (solid), F_B (dashed) and P_A (thin) [EI/L^2] against Delta_lA [L], with F_Bmax
    as a horizontal line when finite. ax_shift: Delta_lB [L] against Delta_lA [L]. Colour tells
    loading from unloading; transitions are marked (and labelled with the pattern entered when
    ``label_transitions``).
    """
    h = data.history
    dlA = h["dlA"]
    runs = direction_runs(dlA)
    _plot_by_direction(ax_force, dlA, h["PA"], runs, lw=0.6, alpha=0.8)
    _plot_by_direction(ax_force, dlA, h["FB"], runs, lw=1.0, ls="--")
    _plot_by_direction(ax_force, dlA, h["FA"], runs, lw=1.6)
    _plot_by_direction(ax_shift, dlA, h["dlB"], runs, lw=1.6)
    if arrows:
        _arrows(ax_force, dlA, h["FA"], runs)
        _arrows(ax_shift, dlA, h["dlB"], runs)
    handles = [Line2D([], [], color=style.ROD, lw=1.6, label=r"$F_A$"),
               Line2D([], [], color=style.ROD, lw=1.0, ls="--", label=r"$F_B$"),
               Line2D([], [], color=style.ROD, lw=0.6, label=r"$P_A$"),
               Line2D([], [], color=style.LOADING, lw=3, label="loading"),
               Line2D([], [], color=style.UNLOADING, lw=3, label="unloading")]
    if np.isfinite(data.FBmax):
        ax_force.axhline(data.FBmax, color=style.MUTED, lw=0.9, ls=":")
        handles.append(Line2D([], [], color=style.MUTED, lw=0.9, ls=":", label=r"$F_{B\max}$"))
    _mark_transitions(ax_force, ax_shift, data, label_transitions)
    ax_force.legend(handles=handles, fontsize="x-small", loc="lower right", ncol=2, framealpha=0.85,
                    edgecolor="none", handlelength=1.8, columnspacing=1.0)
    ax_force.set(xlabel=DLA_LABEL, ylabel=FORCE_LABEL)
    ax_shift.set(xlabel=DLA_LABEL, ylabel=DLB_LABEL)
    for ax in (ax_force, ax_shift):
        ax.grid(True, lw=0.4, color="#e6e6e6")
        ax.margins(x=0.03, y=0.08)


def plot_curves(run_dir_or_data: str | os.PathLike | RunData, path: str | os.PathLike | None = None
                ) -> Path:
    """Write the curves figure (PNG) of a run and return its path.

    ``path`` defaults to ``<run_dir>/curves.png``. Written atomically (temporary file, then
    os.replace). Left panel F_A, F_B, P_A [EI/L^2] vs Delta_lA [L]; right Delta_lB [L] vs Delta_lA.
    """
    data = run_dir_or_data if isinstance(run_dir_or_data, RunData) else load_run(run_dir_or_data)
    if path is None:
        if data.path is None:
            raise ValueError("plot_curves: give a path for data that was not loaded from a run directory")
        path = data.path / "curves.png"
    path = Path(path)
    fig = Figure(figsize=(10, 4.2), dpi=150, layout="constrained")
    FigureCanvasAgg(fig)
    ax_force, ax_shift = fig.subplots(1, 2)
    draw_curves(ax_force, ax_shift, data)
    ax_force.set_title("feed force", fontsize="medium")
    ax_shift.set_title("protrusion out of the clamp B", fontsize="medium")
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
    return path
