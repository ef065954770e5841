"""Peer model: the classical extensible node-position rod in the channel, for comparison with rodsim's
exactly inextensible angle coordinates (benchmarks/modelling_choices.py, choice 4).

    python benchmarks/peers/extensible_rod.py      # self-check and a free-buckling point against the elastica

Units and conventions (as rodsim): lengths in L, the distance from the hole A (x = 0) to the clamp B
(x = L = 1); EI = 1, so forces are in EI/L^2, energies in EI/L, EA in EI/L^2 and the wall stiffness
k_wall in EI/L^3 per node; walls at y = +-h. Delta_lA is the length fed at A: the material length
between A and B is l = L + Delta_lA, cut into n edges of rest length ds = l/n. Turning angles are
counter-clockwise positive. F_A > 0 is the compressive force at A (the push needed to feed the rod).

Model. Node positions X = (x_0, y_0, ..., x_n, y_n) are the degrees of freedom; nodes 0 (at A) and n
(at B) are fixed, slope 0 at both ends by half-cell hinges. Energy E = E_bend + E_stretch + E_wall:

* stretching EA/2 sum_j (|e_j| - ds)^2 / ds over the edges e_j = p_{j+1} - p_j;
* bending: the same turning-angle hinges as rodsim, phi_i the angle from edge i-1 to edge i (phi_0
  against the hole's direction (1, 0), phi_n against the clamp's), moments M_0 = 2 phi_0/ds,
  M_i = phi_i/ds, M_n = 2 phi_n/ds, E_bend = sum M_i phi_i / 2; without rodsim's dispersion
  correction (rodsim.kernels.forces.DISPERSION), so its F_A error in free buckling is the discrete
  chain's, -(2 pi / n)^2 / 12 at leading order (tests/test_peer_extensible.py);
* penalty walls k_wall/2 (|y_j| - h)^2 at the nodes 1..n-1 where |y_j| > h (the classical choice;
  rodsim takes contact at the extrema of its smooth fillet curve instead, so in contact the two
  models differ by the contact model as well).

F_A = dE/dl at fixed node positions: the exact derivative of the discrete energy with respect to the
fed length (the analogue of rodsim's F_B), -(sum_j EA (eps_j + eps_j^2/2) + E_bend/ds) / n with
eps_j = |e_j|/ds - 1. The rod's compression shortens its geometric excess length below Delta_lA:
that is the extensibility error, which falls as 1/EA.

Relaxation (:func:`relax`): FIRE with rodsim's parameters (rodsim.solver.FIRE_BITZEK_2006, the FIRE
2.0 half step back, dt_max = rodsim.scene.DEFAULT_DT["fire"], first step and floor of dt as in
rodsim.kernels.relax; the largest node move per iteration is rodsim.solver.MAX_STEP_H h, where rodsim
caps its angle change at MAX_STEP_H h rad), the optional mirror restriction about x = L/2 as rodsim's
``symmetry = "mirror"``, and the classical diagonal Gershgorin mass (:func:`inverse_mass`: row sums of
|K| of the stretching, the Gauss-Newton bending and a bound of its moment term, the wall stiffness of
the nodes within rodsim.kernels.mass.NEAR_WALL h of a wall; recomputed every iteration). No banded
(stiffness-shaped) mass: that is rodsim's preconditioner, and the classical codes this stands for do
not have it. Converged when the largest nodal force per unit length is below ``tol`` (EI/L^2). The
kernels are compiled without cache (nothing written to disk).

Load path (:func:`path`): each load step starts from the last shape with its heights scaled so that
the geometric excess length grows by the feed increment (as rodsim scales its angles); the first from
the first clamped-clamped buckling mode.
"""
from __future__ import annotations

import math
import time

import numpy as np
from numba import njit

import rodsim
from rodsim.kernels.mass import NEAR_WALL
from rodsim.kernels.relax import _FIRE_DT_FLOOR, _FIRE_DT_START
from rodsim.scene import DEFAULT_DT
from rodsim.solver import FIRE_BITZEK_2006, MAX_STEP_H

TOL = 1e-4               # nodal force residual per unit length, EI/L^2
MAX_ITER = 3_000_000     # FIRE iterations per load step
K_WALL = rodsim.Walls().stiffness   # rodsim's default wall penalty, EI/L^3 per node
CONVERGED, MAX_ITER_REACHED, DIVERGED = 0, 1, 2   # status of relax
_SQRT2 = math.sqrt(2.0)


@njit(cache=False)
def forces(X, n, ds0, EA, h, k_wall, F, moment):
    """F = -dE/dX of the extensible rod (X[2j], X[2j+1] = x_j, y_j; F of the fixed nodes 0 and n are
    reactions). Returns (E_bend, E_stretch, E_wall, sum_i EA (eps_i + eps_i^2 / 2)).

    Bending: turning angles phi_i between consecutive edges (phi_0 against the hole's direction (1, 0),
    phi_n against the clamp's), E = phi_0^2/ds0 + sum phi_i^2/(2 ds0) + phi_n^2/ds0: rodsim's hinges.
    ``moment[j]`` = dE_bend/dtheta_j of edge j (used by the mass)."""
    for k in range(2 * (n + 1)):
        F[k] = 0.0
    e_b = 0.0
    e_s = 0.0
    s_eps = 0.0
    kb = 1.0 / ds0
    th_prev = 0.0
    m_prev = 0.0
    th = 0.0
    for i in range(n + 1):
        if i < n:
            ex = X[2 * i + 2] - X[2 * i]
            ey = X[2 * i + 3] - X[2 * i + 1]
            c = math.cos(th_prev)
            s = math.sin(th_prev)
            phi = math.atan2(c * ey - s * ex, c * ex + s * ey)
            th = th_prev + phi
            k = 2.0 * kb if i == 0 else kb
        else:
            phi = -th_prev
            k = 2.0 * kb
        m = k * phi
        e_b += 0.5 * k * phi * phi
        if i > 0:
            j = i - 1                                  # edge j = i - 1: dE/dtheta_j = M_j - M_{j+1}
            ex = X[2 * j + 2] - X[2 * j]
            ey = X[2 * j + 3] - X[2 * j + 1]
            l2 = ex * ex + ey * ey
            t = m_prev - m
            moment[j] = t
            gx = -ey / l2                              # d theta_j / d e_j
            gy = ex / l2
            lam = math.sqrt(l2)
            eps = (lam - ds0) / ds0
            e_s += 0.5 * EA * eps * eps * ds0
            s_eps += EA * (eps + 0.5 * eps * eps)
            tn = EA * eps                              # tension
            fx = t * gx + tn * ex / lam                # dE/de_j
            fy = t * gy + tn * ey / lam
            F[2 * j + 2] -= fx
            F[2 * j + 3] -= fy
            F[2 * j] += fx
            F[2 * j + 1] += fy
        if i < n:
            th_prev = th
        m_prev = m
    e_w = 0.0
    for j in range(1, n):
        y = X[2 * j + 1]
        pen = abs(y) - h
        if pen > 0.0:
            F[2 * j + 1] -= (1.0 if y > 0.0 else -1.0) * k_wall * pen
            e_w += 0.5 * k_wall * pen * pen
    return e_b, e_s, e_w, s_eps


@njit(cache=False)
def inverse_mass(X, n, ds0, EA, h, k_wall, moment, minv):
    """Inverse diagonal masses: Gershgorin row sums of |K|, K = stretching (EA/ds0 u u^T + |N|/lam (I - u u^T)
    per edge) + bending (Gauss-Newton k g g^T per hinge, plus |M| |d2 theta/de2| <= |M| sqrt2/lam^2) + the
    wall stiffness of nodes within NEAR_WALL h of a wall (as rodsim's diagonal mass)."""
    m = 2 * (n + 1)
    for k in range(m):
        minv[k] = 0.0
    kb = 1.0 / ds0
    for j in range(n):
        ex = X[2 * j + 2] - X[2 * j]
        ey = X[2 * j + 3] - X[2 * j + 1]
        lam = math.sqrt(ex * ex + ey * ey)
        ux = ex / lam
        uy = ey / lam
        a = EA / ds0
        g = abs(EA * (lam - ds0) / ds0) / lam
        kxx = a * ux * ux + g * (1.0 - ux * ux)
        kyy = a * uy * uy + g * (1.0 - uy * uy)
        kxy = abs((a - g) * ux * uy)
        b = 2.0 * abs(moment[j]) * _SQRT2 / (lam * lam)
        minv[2 * j] += 2.0 * (kxx + kxy) + b
        minv[2 * j + 1] += 2.0 * (kyy + kxy) + b
        minv[2 * j + 2] += 2.0 * (kxx + kxy) + b
        minv[2 * j + 3] += 2.0 * (kyy + kxy) + b
    gv = np.zeros(6)
    for i in range(n + 1):
        k = 2.0 * kb if (i == 0 or i == n) else kb
        for c in range(6):
            gv[c] = 0.0
        if i < n:                                      # + d theta_i: edge i = (p_i, p_{i+1})
            ex = X[2 * i + 2] - X[2 * i]
            ey = X[2 * i + 3] - X[2 * i + 1]
            l2 = ex * ex + ey * ey
            gv[4] += -ey / l2
            gv[5] += ex / l2
            gv[2] += ey / l2
            gv[3] -= ex / l2
        if i > 0:                                      # - d theta_{i-1}: edge i-1 = (p_{i-1}, p_i)
            ex = X[2 * i] - X[2 * i - 2]
            ey = X[2 * i + 1] - X[2 * i - 1]
            l2 = ex * ex + ey * ey
            gv[2] += ey / l2
            gv[3] -= ex / l2
            gv[0] += -ey / l2
            gv[1] += ex / l2
        tot = 0.0
        for c in range(6):
            tot += abs(gv[c])
        for c in range(6):
            node = i - 1 + c // 2
            if 0 <= node <= n:
                minv[2 * node + (c % 2)] += k * abs(gv[c]) * tot
    for j in range(1, n):
        if abs(X[2 * j + 1]) > h * (1.0 - NEAR_WALL):
            minv[2 * j + 1] += k_wall
    for k in range(m):
        minv[k] = 1.0 / minv[k] if minv[k] > 0.0 else 0.0


@njit(cache=False)
def _mirror(v, n, L, positions):
    """Mirror symmetry about x = L/2 (node j <-> n - j): positions (x, y) -> (L - x, y), vectors
    (vx, vy) -> (-vx, vy)."""
    for j in range(n // 2 + 1):
        k = n - j
        if k == j:
            v[2 * j] = 0.5 * L if positions else 0.0
            continue
        if positions:
            xs = 0.5 * (v[2 * j] + (L - v[2 * k]))
            v[2 * j] = xs
            v[2 * k] = L - xs
        else:
            xs = 0.5 * (v[2 * j] - v[2 * k])
            v[2 * j] = xs
            v[2 * k] = -xs
        ys = 0.5 * (v[2 * j + 1] + v[2 * k + 1])
        v[2 * j + 1] = ys
        v[2 * k + 1] = ys


@njit(cache=False)
def relax(X, n, l, L, EA, h, k_wall, tol, dt_max, nmin, finc, fdec, alpha0, falpha, max_iter, mirror,
          max_step):
    """Relax node positions X (nodes 0 and n fixed) at fed length l with FIRE and the diagonal mass,
    as rodsim.kernels.relax does with angles. Returns (status CONVERGED / MAX_ITER_REACHED / DIVERGED,
    iterations, residual, F_A, capped moves, force evaluations)."""
    m = 2 * (n + 1)
    ds0 = l / n
    F = np.zeros(m)
    a = np.zeros(m)
    v = np.zeros(m)
    minv = np.zeros(m)
    moment = np.zeros(n)
    dt = _FIRE_DT_START * dt_max
    alpha = alpha0
    npos = 0
    capped = 0
    residual = np.inf
    if mirror:
        _mirror(X, n, L, True)
    for it in range(max_iter + 1):
        e_b, e_s, e_w, s_eps = forces(X, n, ds0, EA, h, k_wall, F, moment)
        F[0] = 0.0
        F[1] = 0.0
        F[2 * n] = 0.0
        F[2 * n + 1] = 0.0
        residual = 0.0
        for k in range(m):
            if abs(F[k]) > residual:
                residual = abs(F[k])
        residual /= ds0
        if not np.isfinite(residual):
            return DIVERGED, it, residual, np.nan, capped, it + 1
        if residual < tol:
            return CONVERGED, it, residual, -(s_eps + e_b / ds0) / n, capped, it + 1
        if it == max_iter:
            break
        inverse_mass(X, n, ds0, EA, h, k_wall, moment, minv)
        for k in range(m):
            a[k] = F[k] * minv[k]
        if mirror:
            _mirror(a, n, L, False)
            _mirror(v, n, L, False)
        power = 0.0
        for k in range(m):
            power += F[k] * v[k]
        if power > 0.0:
            vn = 0.0
            an = 0.0
            for k in range(m):
                vn += v[k] * v[k]
                an += a[k] * a[k]
            scale = math.sqrt(vn / an) if an > 0.0 else 0.0
            for k in range(m):
                v[k] = (1.0 - alpha) * v[k] + alpha * scale * a[k]
            if npos > nmin:
                dt = min(dt * finc, dt_max)
                alpha *= falpha
            npos += 1
        else:                                          # FIRE 2.0: half step back over the overshoot
            for k in range(m):
                X[k] -= 0.5 * dt * v[k]
                v[k] = 0.0
            dt = max(dt * fdec, _FIRE_DT_FLOOR * dt_max)
            alpha = alpha0
            npos = 0
        for k in range(m):
            v[k] += dt * a[k]
        big = 0.0
        for j in range(n + 1):
            d = dt * math.sqrt(v[2 * j] * v[2 * j] + v[2 * j + 1] * v[2 * j + 1])
            if d > big:
                big = d
        shrink = 1.0
        if big > max_step:
            shrink = max_step / big
            capped += 1
        for k in range(m):
            X[k] += shrink * dt * v[k]
        if mirror:
            _mirror(X, n, L, True)
    return MAX_ITER_REACHED, max_iter, residual, np.nan, capped, max_iter + 1


def compile_kernels(h, k_wall=K_WALL):
    """Compile the kernels on a small problem; returns the seconds it took."""
    t0 = time.perf_counter()
    X = np.zeros(34)
    X[0::2] = np.linspace(0.0, 1.0, 17)
    X[1::2] = 0.01 * np.sin(np.pi * X[0::2])
    relax(X, 16, 1.001, 1.0, 1e6, h, k_wall, 1e-4, 1.0, *FIRE_BITZEK_2006, 2, True, 0.005)
    return time.perf_counter() - t0


def energy(X, n, l, EA, h, k_wall):
    """(E, F = -dE/dX, F_A = dE/dl at fixed X) of the rod at node positions X and fed length l."""
    F, mo = np.zeros(2 * (n + 1)), np.zeros(n)
    e_b, e_s, e_w, s_eps = forces(X, n, l / n, EA, h, k_wall, F, mo)
    return e_b + e_s + e_w, F, -(s_eps + e_b / (l / n)) / n


def self_check():
    """Central finite differences of :func:`energy` on a random stretched shape pressed into both walls:
    the largest error of the forces -dE/dX (relative to the largest force) and of F_A = dE/dl."""
    rng = np.random.default_rng(1)
    n, l, EA, h, k = 12, 1.004, 1e4, 0.05, 1e5
    xs = np.linspace(0.0, 1.0, n + 1)
    ys = 0.06 * np.sin(np.pi * xs) + 0.002 * rng.standard_normal(n + 1)   # past the walls at h: contact
    xs[1:-1] += 0.003 * rng.standard_normal(n - 1)
    ys[0] = ys[-1] = 0.0
    X = np.zeros(2 * (n + 1))
    X[0::2], X[1::2] = xs, ys
    _, F, FA = energy(X, n, l, EA, h, k)
    eps, worst = 1e-7, 0.0
    for c in range(2, 2 * n):
        Xp, Xm = X.copy(), X.copy()
        Xp[c] += eps
        Xm[c] -= eps
        fd = -(energy(Xp, n, l, EA, h, k)[0] - energy(Xm, n, l, EA, h, k)[0]) / (2 * eps)
        worst = max(worst, abs(fd - F[c]) / max(np.abs(F).max(), 1e-30))
    fa_fd = (energy(X, n, l + 1e-7, EA, h, k)[0] - energy(X, n, l - 1e-7, EA, h, k)[0]) / 2e-7
    return {"force_rel_error": worst, "FA_rel_error": abs(fa_fd / FA - 1.0)}


def path(n, EA, dlAs, h, tol=TOL, k_wall=K_WALL, max_iter=MAX_ITER, mirror=True):
    """The rod (n edges, stretching stiffness EA, channel half-width h) along the load steps dlAs (fed
    lengths Delta_lA, L), each from the last shape. Returns one dict per step: status, iterations,
    residual, F_A, capped moves, solve and CPU seconds, geometric excess length, largest strain and
    penetration (in h)."""
    dt_max = DEFAULT_DT["fire"]
    max_step = MAX_STEP_H * h
    X = np.zeros(2 * (n + 1))
    X[0::2] = np.linspace(0.0, 1.0, n + 1)
    steps, prev = [], None
    for dl in dlAs:
        xs, ys = X[0::2], X[1::2]
        geo = float(np.sum(np.hypot(np.diff(xs), np.diff(ys)))) - 1.0
        if prev is None or geo <= 1e-12:               # first clamped-clamped mode with excess length dl
            X[1::2] = math.sqrt(4.0 * dl) / math.pi * 0.5 * (1.0 - np.cos(2.0 * np.pi * xs))
        else:
            X[1::2] *= math.sqrt(max(geo + dl - prev, 1e-12) / geo)
        prev = dl
        t0, c0 = time.perf_counter(), time.thread_time()
        status, it, res, FA, capped, nev = relax(X, n, 1.0 + dl, 1.0, EA, h, k_wall, tol, dt_max, *FIRE_BITZEK_2006,
                                                 max_iter, mirror, max_step)
        t, cpu = time.perf_counter() - t0, time.thread_time() - c0
        xs, ys = X[0::2], X[1::2]
        seg = np.hypot(np.diff(xs), np.diff(ys))
        steps.append({"dlA": float(dl), "status": int(status), "iterations": int(it), "residual": float(res),
                      "FA": float(FA), "capped_moves": int(capped), "solve_s": t, "cpu_s": cpu,
                      "geometric_excess": float(seg.sum() - 1.0),
                      "max_strain": float(np.max(np.abs(seg / ((1.0 + dl) / n) - 1.0))),
                      "max_penetration_h": float(max(0.0, np.max(np.abs(ys)) - h) / h)})
    return steps


def main() -> int:
    from rodsim.theory import elastica_curve

    h, n, EA = 0.05, 50, 1e8
    compile_s, check = compile_kernels(h), self_check()
    print(f"compile {compile_s:.1f} s; finite differences (relative): forces {check['force_rel_error']:.1e}, "
          f"F_A {check['FA_rel_error']:.1e}")
    dl = np.array([0.5, 1.0]) * h * h
    fa = np.array([s["FA"] for s in path(n, EA, dl, h)])
    print(f"free buckling, N = {n}, EA = {EA:.0e}: F_A / F_A,elastica - 1 = {fa / elastica_curve(h, dl).FA - 1.0} "
          f"(discrete chain: -(2 pi/N)^2/12 = {-(2 * math.pi / n) ** 2 / 12:.3e})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
