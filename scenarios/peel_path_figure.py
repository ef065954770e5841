"""Why no quasi-static run holds a line contact: writes media/peel_path.png (theory only, seconds).

    python scenarios/peel_path_figure.py

Rigid clamp, frictionless, Delta_lA = 3.5 h^2 (line contact). Left: the stored energy along the peel
path of rodsim.theory.peeling, from the line contact (X = x1, flat from x1 to 1 - x1) to the
half-span state (X = 1/2), for the elastica at h = 0.01, 0.05, 0.1 and the linear theory, scaled by
the linear h^2 law. Right: the linear theory's shapes along the path (y / h against x).
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from rodsim.render.atomic import atomic_path
from rodsim.theory import elastica_curve
from rodsim.theory.peeling import elastica_peel_path, linear_peel_energy, linear_peel_shape

MEDIA = Path(__file__).resolve().parents[1] / "media"
FEED_H2 = 3.5
HS = (0.01, 0.05, 0.1)


def main():
    fig, (ax, ay) = plt.subplots(1, 2, figsize=(11, 4.2))
    t = np.linspace(0.0, 1.0, 41) ** 2          # path parameter (X - x1) / (1/2 - x1), dense near x1
    for h, color in zip(HS, ("tab:blue", "tab:orange", "tab:red")):
        dlA = FEED_H2 * h * h
        x1 = elastica_curve(h, [dlA]).contact_x[0, 0]
        p = elastica_peel_path(h, dlA, x1 + (0.5 - x1) * t)
        ax.plot(t, (p.U - p.U[0]) / (np.pi**2 * h**2), color=color, label=f"elastica, h = {h} L")
        print(f"h = {h}: U {p.U[0]:.6g} (line contact, x1 = {x1:.5f}) -> {p.U[-1]:.6g} EI/L (half-span state)")
    h = 0.05
    dlA = FEED_H2 * h * h
    x1 = 1.5 * h * h / dlA
    U = linear_peel_energy(h, dlA, x1 + (0.5 - x1) * t)
    ax.plot(t, (U - U[0]) / (np.pi**2 * h**2), "k--", lw=1, label="linear theory (any h)")
    ax.set_xlabel(r"peel $(X - x_1)/(1/2 - x_1)$: line contact $\to$ half-span state")
    ax.set_ylabel(r"$(U - U_{line}) / (\pi^2 EI h^2 / L^3)$")
    ax.set_title(rf"energy along the peel path, $\Delta l_A = {FEED_H2}\,h^2$")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    x = np.linspace(0.0, 1.0, 1001)
    for s, shade in zip((0.0, 0.25, 0.5, 1.0), ("k", "0.35", "0.55", "0.75")):
        X = x1 + (0.5 - x1) * s
        y = linear_peel_shape(h, dlA, X, x)[0]
        ay.plot(x, y / h, color=shade, label=f"X = {X:.3f}" + (" (line contact)" if s == 0 else
                                                              " (half-span)" if s == 1 else ""))
    ay.axhline(1.0, color="k", lw=2)
    ay.axhline(-1.0, color="k", lw=2)
    ay.set_xlabel("x / L")
    ay.set_ylabel("y / h")
    ay.set_title("shapes along the path (linear theory)")
    ay.legend(fontsize=8, loc="lower center")
    fig.tight_layout()
    MEDIA.mkdir(exist_ok=True)
    with atomic_path(MEDIA / "peel_path.png") as tmp:
        fig.savefig(tmp, dpi=100)
    plt.close(fig)


if __name__ == "__main__":
    main()
