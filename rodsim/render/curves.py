"""Force-feed curves of a run: F_A, F_B, P_A against Delta_lA and Delta_lB against Delta_lA.

Units: lengths in L, forces in EI/L^2 (the simulator's nondimensional units); in m and N when the
scenario has ``[units]`` (its history has SI columns).
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from . import style
from .atomic import atomic_path
from .rundata import RunData, load_run

#: the contact patterns of model.md (rodsim.contact.pattern_label) as a reader names them
PATTERN_NAMES = {"none": "no contact", "rolling_point": "rolling point",
                 "rolling_sliding_point": "rolling+sliding point", "rolling_line": "rolling line",
                 "sliding_line": "sliding line", "multiple": "multiple contacts"}


def pattern_name(label: str) -> str:
    """The readable name of a pattern label (the label itself if it is not a known one)."""
    return PATTERN_NAMES.get(str(label), str(label))


@dataclass(frozen=True)
class Curves:
    """The plotted columns of a run in its units: feeds Delta_lA, Delta_lB and forces F_A, F_B, P_A,
    the clamp's capacity F_Bmax (inf if it never slips), and the units' names."""
    dlA: np.ndarray
    dlB: np.ndarray
    FA: np.ndarray
    FB: np.ndarray
    PA: np.ndarray
    FBmax: float
    length_unit: str
    force_unit: str

    @classmethod
    def of(cls, data: RunData) -> "Curves":
        """SI (m, N) when the run has SI columns, else L and EI/L^2."""
        h = data.history
        if data.physical:
            return cls(h["dlA [m]"], h["dlB [m]"], h["FA [N]"], h["FB [N]"], h["PA [N]"],
                       float(data.scene["physical"]["FBmax [N]"]), "m", "N")
        return cls(h["dlA"], h["dlB"], h["FA"], h["FB"], h["PA"], float(data.FBmax), "L", "EI/L$^2$")

    @property
    def b_moves(self) -> bool:
        """Whether the clamp end B ever moves (Delta_lB != 0 at some step)."""
        return bool(np.any(self.dlB != 0.0))

    def labels(self) -> tuple[str, str, str]:
        """Axis labels: Delta_lA, force, Delta_lB."""
        return (rf"$\Delta l_A$  [{self.length_unit}]", f"force  [{self.force_unit}]",
                rf"$\Delta l_B$  [{self.length_unit}]")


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


def _mark_transitions(ax_force: Axes, ax_shift: Axes | None, data: RunData, curves: Curves, label: bool) -> None:
    """Diamond at each transition; its label (the pattern entered) goes above-left of the point
    while loading and below-right while unloading, the two branches of a hysteresis loop."""
    loading = loading_steps(curves.dlA)
    panels = [(ax_force, curves.FA)] + ([(ax_shift, curves.dlB)] if ax_shift is not None else [])
    for k, tr in enumerate(data.transitions):
        i = data.step_index(int(tr["step"]))
        for ax, y in panels:
            ax.plot(curves.dlA[i], y[i], "D", ms=3.5, color=style.MUTED, zorder=4)
            if label:
                dy = 9 + 7 * (k % 2)
                dx, dy = (-5, dy) if loading[i] else (5, -dy)
                ax.annotate(pattern_name(tr["to"]), (curves.dlA[i], y[i]), xytext=(dx, dy),
                            textcoords="offset points", fontsize=6.5, color="#444444",
                            ha="right" if dx < 0 else "left", va="center",
                            arrowprops=dict(arrowstyle="-", lw=0.5, color=style.MUTED))


def draw_curves(ax_force: Axes, ax_shift: Axes | None, data: RunData, *, label_transitions: bool = True,
                arrows: bool = True) -> Curves:
    """Draw the curve panels of a run into the given axes; returns the columns drawn (:class:`Curves`).

    ax_force: F_A (solid), F_B (dashed) and P_A (thin) against Delta_lA, with F_Bmax as a horizontal
    line when finite. ax_shift (None to leave it out): Delta_lB against Delta_lA. Colour tells
    loading from unloading; transitions are marked (and labelled with the pattern entered when
    ``label_transitions``). Units: see :meth:`Curves.of`.
    """
    curves = Curves.of(data)
    dla_label, force_label, dlb_label = curves.labels()
    runs = direction_runs(curves.dlA)
    _plot_by_direction(ax_force, curves.dlA, curves.PA, runs, lw=0.6, alpha=0.8)
    _plot_by_direction(ax_force, curves.dlA, curves.FB, runs, lw=1.0, ls="--")
    _plot_by_direction(ax_force, curves.dlA, curves.FA, runs, lw=1.6)
    panels = [(ax_force, curves.FA)]
    if ax_shift is not None:
        _plot_by_direction(ax_shift, curves.dlA, curves.dlB, runs, lw=1.6)
        ax_shift.set(xlabel=dla_label, ylabel=dlb_label)
        panels.append((ax_shift, curves.dlB))
    if arrows:
        for ax, y in panels:
            _arrows(ax, curves.dlA, y, runs)
    handles = [Line2D([], [], color=style.ROD, lw=1.6, label=r"$F_A$"),
               Line2D([], [], color=style.ROD, lw=1.0, ls="--", label=r"$F_B$"),
               Line2D([], [], color=style.ROD, lw=0.6, label=r"$P_A$"),
               Line2D([], [], color=style.LOADING, lw=3, label="loading"),
               Line2D([], [], color=style.UNLOADING, lw=3, label="unloading")]
    if math.isfinite(curves.FBmax):
        ax_force.axhline(curves.FBmax, color=style.MUTED, lw=0.9, ls=":")
        handles.append(Line2D([], [], color=style.MUTED, lw=0.9, ls=":", label=r"$F_{B\max}$"))
    if data.transitions:
        handles.append(Line2D([], [], color=style.MUTED, marker="D", ms=3.5, lw=0, label="pattern change"))
    _mark_transitions(ax_force, ax_shift, data, curves, label_transitions)
    ax_force.legend(handles=handles, fontsize="x-small", loc="lower right", ncol=2, framealpha=0.85,
                    edgecolor="none", handlelength=1.8, columnspacing=1.0)
    ax_force.set(xlabel=dla_label, ylabel=force_label)
    for ax, _ in panels:
        ax.grid(True, lw=0.4, color="#e6e6e6")
        ax.margins(x=0.03, y=0.08)
    return curves


def curves_figure(data: RunData) -> Figure:
    """The curves figure of a run: titled with the scenario's name; left panel F_A, F_B, P_A vs
    Delta_lA, right Delta_lB vs Delta_lA, left out when B never moves (units: :meth:`Curves.of`)."""
    b_moves = Curves.of(data).b_moves
    fig = Figure(figsize=(10, 4.2) if b_moves else (6, 4.2), dpi=150, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, 2 if b_moves else 1, squeeze=False)[0]
    draw_curves(axes[0], axes[1] if b_moves else None, data)
    axes[0].set_title("feed force", fontsize="medium")
    if b_moves:
        axes[1].set_title("protrusion out of the clamp B", fontsize="medium")
    if data.name:
        fig.suptitle(data.name, fontsize="large")
    return fig


def plot_curves(run_dir_or_data: str | os.PathLike | RunData, path: str | os.PathLike | None = None
                ) -> Path:
    """Write the curves figure (PNG, :func:`curves_figure`) of a run and return its path.

    ``path`` defaults to ``<run_dir>/curves.png``. Written atomically (temporary file, then
    os.replace).
    """
    data = run_dir_or_data if isinstance(run_dir_or_data, RunData) else load_run(run_dir_or_data)
    if path is None:
        if data.path is None:
            raise ValueError("plot_curves: give a path for data that was not loaded from a run directory")
        path = data.path / "curves.png"
    path = Path(path)
    fig = curves_figure(data)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
    return path
