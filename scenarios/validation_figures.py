"""Theory against simulation: writes media/theory_vs_simulation.png and media/convergence.png and prints
the theory's transition table (docs/validation.md).

    python scenarios/validation_figures.py

For h in {0.01, 0.05, 0.1}: the exact elastica, the small-deformation (linear) theory and the discrete
rod (N = 200), F_A against Delta_lA, both scaled by the linear theory's h^2 law. The discrete rod runs
mirror-symmetric through point contact (where the symmetric branch is stable) and free beyond, where
it leaves the symmetric branch (docs/branches.md).
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import rodsim
from rodsim.render.atomic import atomic_path
from rodsim.theory import elastica_curve, linear_curve

MEDIA = Path(__file__).resolve().parents[1] / "media"
HS = (0.01, 0.05, 0.1)
F16 = 16 * np.pi ** 2


def _der(h, n, feed_h2, steps, symmetry, tol=3e-8, allow_unconverged=False):
    scene = rodsim.Scene(channel=rodsim.Channel(h), rod=rodsim.Rod(n),
                         loading=rodsim.Loading(feed=feed_h2 * h * h, steps=steps, unload=False),
                         solver=rodsim.Solver(symmetry=symmetry, tol=tol, allow_unconverged=allow_unconverged),
                         contact=rodsim.Contact.for_segments(n))
    return rodsim.simulate(scene).history


def _save(fig, path: Path):
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)


def curves_figure():
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.2), sharey=True)
    rows = []
    for ax, h in zip(axes, HS):
        grid = np.linspace(0.02, 4.4, 300) * h * h
        el, li = elastica_curve(h, grid), linear_curve(h, grid)
        ax.plot(grid / h ** 2, li.FA / F16, color="0.55", lw=2, label="small-deformation theory")
        ax.plot(grid / h ** 2, el.FA / F16, color="k", lw=1.2, label="elastica (symmetric)")
        sym = _der(h, 200, 2.8, 56, "mirror")
        free = _der(h, 200, 4.4, 88, "none", tol=1e-7, allow_unconverged=True)
        ax.plot(sym["dlA"] / h ** 2, sym["FA"] / F16, "o", ms=3, color="tab:blue", label="rodsim, mirror-symmetric")
        beyond = free["dlA"] > 2.8 * h * h
        ok = beyond & free["converged"]
        ax.plot(free["dlA"][ok] / h ** 2, free["FA"][ok] / F16, "s", ms=3, color="tab:red",
                label="rodsim, free (off-centre contact)")
        bad = np.count_nonzero(beyond & ~free["converged"])
        if bad:
            ax.text(0.97, 0.90, f"free run: {bad} steps beyond 3 h$^2$\ndid not converge (omitted)",
                    transform=ax.transAxes, ha="right", va="top", fontsize=8, color="tab:red")
        ax.set_title(f"h = {h} L")
        ax.set_ylim(0, 2.5)
        ax.set_xlabel(r"$\Delta l_A / h^2$")
        ax.grid(alpha=0.3)
        for t_el, t_li in zip(el.transitions, li.transitions):
            rows.append((h, f"{t_el['from']} -> {t_el['to']}", t_el["dlA"] / h ** 2, t_el["FA"],
                         t_li["dlA"] / h ** 2, t_li["FA"]))
    axes[0].set_ylabel(r"$F_A / (16\pi^2 EI/L^2)$")
    axes[0].legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    _save(fig, MEDIA / "theory_vs_simulation.png")
    return rows


def convergence_figure():
    h = 0.05
    counts = np.array([25, 50, 100, 200, 400])
    err = []
    for n in counts:
        hist = _der(h, n, 2.8, 28, "mirror")
        err.append(np.max(np.abs(hist["FA"] / elastica_curve(h, hist["dlA"]).FA - 1.0)))
    err = np.array(err)
    order = np.polyfit(np.log(1.0 / counts), np.log(err), 1)[0]
    fig, ax = plt.subplots(figsize=(5, 4))
    ax.loglog(1.0 / counts, err, "o-", label=f"rodsim (observed order {order:.2f})")
    ax.loglog(1.0 / counts, err[2] * (counts[2] / counts) ** 2, "k--", lw=0.8, label="second order")
    ax.set_xlabel("segment length ds / L")
    ax.set_ylabel(r"max $|F_A/F_A^{elastica} - 1|$, free + point contact")
    ax.set_title("h = 0.05, frictionless, rigid clamp")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    _save(fig, MEDIA / "convergence.png")
    return counts, err, order


def main():
    MEDIA.mkdir(exist_ok=True)
    rows = curves_figure()
    print("| h | transition | elastica dlA/h^2 | elastica F_A | linear dlA/h^2 | linear F_A |")
    print("|---|---|---|---|---|---|")
    for h, name, de, fe, dl, fl in rows:
        print(f"| {h} | {name} | {de:.4f} | {fe:.2f} | {dl:.4f} | {fl:.2f} |")
    counts, err, order = convergence_figure()
    print("segments", counts.tolist(), "errors", [f"{e:.2e}" for e in err], f"order {order:.2f}")


if __name__ == "__main__":
    main()
