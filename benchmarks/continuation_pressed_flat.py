"""What goes wrong at a pressed flat: the continuation's corrector on the symmetric line contact.

    python benchmarks/continuation_pressed_flat.py [--json benchmarks/results/continuation_pressed_flat.json]

At Delta_lA = 3.5 h^2 (h = 0.05, rigid clamp, frictionless; the line-contact range of the elastica
is 3-4.5 h^2) the guess is the small-deformation line contact: two spans of length a = 1.5 h^2 / e
(y = h (t - sin t) / 2 pi, t = 2 pi x / a) beside a flat on y = h. From it, for N = 100 and 200:
the continuation's corrector at fixed length (continuation.corrector.at_length: undamped Newton,
the residual of every iterate; reactions by least squares at the guess), rodsim.kernels.newton.newton
(the simulator's damped Newton with its active-set contact step), and the corrector again from where
that Newton stopped (on a flat). Reported: convergence, the residual history, the
nodes with a wall force and the penetration of the first iterates, the lowest eigenvalue of the
constrained stiffness at the guess, the contacts at the end (nodes with a wall force, nodes within
1e-3 h of the wall), and, where it converges, the Morse index and the pattern.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
from pathlib import Path

import numpy as np

import rodsim
from rodsim import Contact, Rod
from rodsim.continuation.corrector import at_length
from rodsim.continuation.model import RodModel, one_blas_thread
from rodsim.continuation.stability import spectrum
from rodsim.kernels.newton import newton
from rodsim.solver import kernel_params
from provenance import machine

ROOT = Path(__file__).resolve().parents[1]


def line_guess(n: int, h: float, e: float) -> np.ndarray:
    """Segment angles of the linear line-contact shape at feed e (module docstring)."""
    a = 1.5 * h ** 2 / e
    s = (np.arange(n) + 0.5) / n * (1.0 + e)
    x = s / (1.0 + e)
    k = 2.0 * np.pi / a
    slope = np.where(x < a, h * k * (1 - np.cos(k * x)) / (2 * np.pi), 0.0)
    slope = np.where(x > 1 - a, -h * k * (1 - np.cos(k * (1 - x))) / (2 * np.pi), slope)
    q = np.zeros(n + 1)
    q[:n] = np.arctan(slope)
    return q


def with_reactions(model: RodModel, q, l) -> np.ndarray:
    """z at the angles q with the least-squares end reactions (min |dLambda/dq|)."""
    z = model.unknowns(q, np.zeros(2))
    J = model.constraint_jacobian(z, l)
    z[model.dof:] = np.linalg.lstsq(J.T, -model.residual(z, l)[:model.dof], rcond=None)[0]
    return z


def attempt(n: int, e_h2: float) -> dict:
    base = rodsim.load_scenario(ROOT / "scenarios" / "default.toml")
    scene = dataclasses.replace(base, rod=Rod(n), contact=Contact.for_segments(n))
    model = RodModel.from_scene(scene)
    h = model.rod.h
    e = e_h2 * h ** 2
    l = 1.0 + e
    q = line_guess(n, h, e)
    log: list = []
    c = at_length(model, with_reactions(model, q, l), l, log)
    st = model.state(c.z, c.l)
    guess_stiffness = spectrum(model, log[0][1], l).values[0]
    iterates = [model.state(zi, li) for _, zi, li in log[:4]]
    out = {"segments": n, "dlA_h2": e_h2, "corrector_converged": c.converged,
           "corrector_residuals": [r for r, _, _ in log],
           "guess_wall_nodes": int(np.count_nonzero(iterates[0].normal)),
           "guess_lowest_eigenvalue": float(guess_stiffness),
           "iterate_penetration_h": [float(np.max(np.abs(s.y)) / h - 1.0) for s in iterates],
           "iterate_contact_nodes": [int(np.count_nonzero(s.normal)) for s in iterates],
           "contact_nodes": int(np.count_nonzero(st.normal)),
           "nodes_on_wall": int(np.sum(np.abs(st.y) > (1 - 1e-3) * h)),
           "max_penetration_h": float(np.max(np.abs(st.y)) / h - 1.0), "pattern": st.pattern}
    if c.converged:
        out["morse_index"] = spectrum(model, c.z, c.l).morse_index
        out["FA"] = st.FA
    rod, rp = kernel_params(scene.with_(**{"solver.method": "newton", "solver.tol": 1e-9}))
    qk = q.copy()
    zeros = np.zeros(n + 1)
    status, iters, res, *_ = newton(qk, l, rod, rp, zeros, zeros)
    zk = with_reactions(model, qk, l)
    kst = model.state(zk, l)
    out["kernel_newton"] = {"status": int(status), "iterations": int(iters), "residual": float(res),
                            "pattern": kst.pattern, "nodes_on_wall": int(np.sum(np.abs(kst.y) > (1 - 1e-3) * h)),
                            "contact_nodes": int(np.count_nonzero(kst.normal))}
    log = []
    c = at_length(model, zk, l, log)
    out["corrector_from_kernel_end"] = {"converged": c.converged, "residuals": [r for r, _, _ in log],
                                        "contact_nodes": [int(np.count_nonzero(model.state(zi, li).normal))
                                                          for _, zi, li in log]}
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path, default=ROOT / "benchmarks" / "results" / "continuation_pressed_flat.json")
    args = parser.parse_args(argv)
    with one_blas_thread():
        rows = [attempt(n, e) for n in (100, 200) for e in (3.2, 3.5, 4.0)]
    for r in rows:
        print(json.dumps({k: v for k, v in r.items() if k != "corrector_residuals"}), r["corrector_residuals"][:4])
    out = {"rows": rows, "load_average": os.getloadavg(),
           "machine": machine()}
    args.json.write_text(json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
