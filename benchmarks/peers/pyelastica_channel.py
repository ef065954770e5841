"""Peer benchmark: rodsim against PyElastica on the frictionless channel, at equal accuracy in F_A.

    .venv-peer/bin/python benchmarks/peers/pyelastica_channel.py [--quick] [--repeat 5] [--json PATH]

Needs PyElastica (``pip install -e ".[bench]"``; keep it in a separate venv, see benchmarks/peers/README.md).

Scene (both codes): h = 0.05, rigid clamp at B (position and slope fixed), frictionless walls y = +-h,
Delta_lA fed quasi-statically at A (slope 0 at A); F_A compared with the exact elastica
(``rodsim.theory.elastica_curve``) at Delta_lA = 1.0, 2.0 h^2 (free buckling) and 2.6, 2.8 h^2 (symmetric
point contact), where the symmetric branch both codes follow is the elastica's. Error of a run = max over
those points of |F_A / F_A,elastica - 1|. Everything printed is measured in this run.

rodsim: public API (``rodsim.simulate``), FIRE with the banded mass, tol 1e-5 (the loosest tolerance of
docs/performance.md), no symmetry restriction, odd segment counts, 14 equal load steps to 2.8 h^2 (the four points lie
on that grid; rodsim solves all 14, PyElastica only the four). Time: wall time of ``simulate`` after
compilation, median of ``--repeat``.

PyElastica (1.0), set up as its users do: a ``CosseratRod`` (slender, r = h/10, EI = 1, mass per length 1,
G = E/3), both ends clamped (node position and end-element director fixed), the walls as two ``Plane``
systems with ``RodPlaneContact`` (penalty k = 1e7 as rodsim's wall stiffness; contact damping nu = 100:
with the docstring's nu = 10 the two mid-span elements chattered on the wall in a limit cycle; surface
tolerance 1e-7 instead of the library's fixed 1e-4 = 2e-3 h), ``AnalyticalLinearDamper`` (uniform, 4x the
lowest bending frequency: the fastest of 0.5x-8x tried) for the quasi-static relaxation, ``PositionVerlet``
at 0.8 of its stability limit. Feeding: PyElastica's rod has a fixed set of material elements, so the fed
length is added as growth of the rest length between the clamps (rodsim does the same: its n segments
span l = L + Delta_lA). The Cosserat rod is extensible: under F_A ~ 100 its strain F_A r^2 / 4 EI ~ 1e-3
is of the order of the feed itself (7e-3), so the rest length is corrected (secant) until the rod's actual
length inside matches the target within 0.02 h^2, and the elastica is evaluated at the rod's actual
Delta_lA and span. Each relaxation runs until F_A changes by less than 1e-5 (relative) over 0.05 time
units; the kinetic energy and the force residual at the end are reported. F_A = P_A - EI kappa_A^2 / 2
(docs/model.md): P_A the horizontal force in the first element, kappa_A the curvature extrapolated to A.
Variants: clamp placement ``plain`` (the clamped element starts at A, as in the library's examples: its
rotation is held at its centre, ds/2 inside, so the span is effectively L - ds and F_A converges at first
order) or ``centred`` (the rod extends ds/2 past A and B so the clamped elements are centred on them);
r = h/10 (main) or h/20 (shows the extensibility floor); and ``J scaled``, a tuned variant outside
PyElastica's usual use: the rotational inertia scaled up until the element rotation-shear mode no longer
limits the time step (the statics do not depend on it). Even element counts: PyElastica's contact acts
at element centres, and with a centre at mid-span the symmetric point contact is unstable (a contact
held at one discrete point, as a node-centred apex in rodsim: docs/model.md, walls).

Ratio at equal accuracy: for each PyElastica run, rodsim's time at the same error is interpolated
log-log along rodsim's error-time front; ratio = PyElastica time / that time ('upper bound' in the table:
PyElastica's error is above rodsim's coarsest, so the ratio is a lower bound). Also in CPU time.
Writes benchmarks/results/peer_pyelastica.json (``--quick``: peer_pyelastica_quick.json).
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import time
from pathlib import Path

import numpy as np

import rodsim
from rodsim.theory import elastica_curve

try:
    import elastica as ea
    from elastica.boundary_conditions import ConstraintBase
    from numba import njit
except ImportError as exc:  # pragma: no cover
    raise SystemExit(f"PyElastica is not installed ({exc}); see benchmarks/peers/README.md") from exc

ROOT = Path(__file__).resolve().parents[2]
H = 0.05
TARGETS_H2 = (1.0, 2.0, 2.6, 2.8)
FEED_H2, RODSIM_STEPS = 2.8, 14
RODSIM_SEGMENTS = (17, 25, 35, 51, 71, 101, 141, 201, 281, 401)
RODSIM_SEGMENTS_QUICK = (17, 25, 51, 101, 201)
# (clamp placement, radius / h, rotational inertia scaled (tuned), element counts)
PE_SWEEP = (("centred", 0.1, False, (26, 50, 100, 200)), ("plain", 0.1, False, (26, 50, 100)),
            ("centred", 0.05, False, (100,)), ("centred", 0.1, True, (26, 50, 100, 200)))
PE_SWEEP_QUICK = (("centred", 0.1, False, (26, 50)), ("plain", 0.1, False, (26,)), ("centred", 0.1, True, (26, 50)))

# PyElastica setup (see the docstring for the reasons)
EI = 1.0
MASS_PER_LENGTH = 1.0
WALL_K = 1e7
WALL_NU = 100.0           # about 0.1-0.2 of critical for one element on the wall spring (less lets it chatter)
SURFACE_TOL = 1e-7
DAMPING = 4 * 22.4        # 1/time: 4x the lowest clamped-clamped bending frequency (the fastest multiple tried)
CFL = 0.8                 # fraction of the PositionVerlet stability limit 2 / omega_max
CHECK_DT = 0.01           # time between convergence checks
WINDOW = 5                # checks in the convergence window
FTOL = 1e-5               # relative change of F_A allowed over the window
MAX_RELAX_TIME = 5.0      # per relaxation (the lowest period is about 0.3)
DL_TOL_H2 = 0.02          # |Delta_lA actual - target| accepted, in h^2
MAX_RELAXATIONS = 6       # per load point (length corrections)


# ----------------------------------------------------------------------------------------------- rodsim
def rodsim_scene(n: int) -> rodsim.Scene:
    return rodsim.Scene(channel=rodsim.Channel(H), rod=rodsim.Rod(n),
                        loading=rodsim.Loading(feed=FEED_H2 * H * H, steps=RODSIM_STEPS, unload=False),
                        solver=rodsim.Solver(method="fire", mass="banded", tol=1e-5, symmetry="none"),
                        contact=rodsim.Contact.for_segments(n))


def run_rodsim(n: int, repeat: int) -> dict:
    walls, cpus, best = [], [], None
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        r = rodsim.simulate(rodsim_scene(n))
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
        if best is None:
            best = r            # rodsim runs are deterministic: the same history every repeat
    d = best.history["dlA"]
    idx = [int(np.argmin(np.abs(d - x * H * H))) for x in TARGETS_H2]
    th = elastica_curve(H, d[idx])
    fa, pa = best.history["FA"][idx], best.history["PA"][idx]
    err = np.abs(fa / th.FA - 1.0)
    st = best.solver_stats
    return {"code": "rodsim", "setup": "fire-banded", "segments": n,
            "dlA_h2": (d[idx] / H**2).tolist(), "FA": fa.tolist(), "FA_elastica": th.FA.tolist(),
            "err_FA": err.tolist(), "max_err_FA": float(err.max()),
            "max_err_PA": float(np.max(np.abs(pa / th.PA - 1.0))),
            "pattern": [str(p) for p in best.history["pattern"][idx]],
            "wall_s": float(np.median(walls)), "wall_s_min": min(walls), "wall_s_all": walls,
            "cpu_s": float(np.median(cpus)), "solve_s": best.timings["solve_s"],
            "load_steps": RODSIM_STEPS, "iterations_per_step": st["iterations_per_step"],
            "max_residual": st["max_residual"], "unconverged_steps": st["unconverged_steps"],
            "max_asymmetry_h": float(np.max(best.history["asymmetry"])),
            "max_penetration_h": st["max_penetration"] / H, "failed": False}


# ------------------------------------------------------------------------------------------- PyElastica
class Simulator(ea.BaseSystemCollection, ea.Constraints, ea.Contact, ea.Damping):
    pass


class ChannelWall(ea.RodPlaneContact):
    """RodPlaneContact with the surface tolerance as a parameter (the library fixes it at 1e-4, 2e-3 h here)."""

    def __init__(self, k, nu, surface_tol):
        super().__init__(k=k, nu=nu)
        self.surface_tol = np.float64(surface_tol)


@njit(cache=True)
def _clamp_values(position, director, x0, x1):
    n = position.shape[1] - 1
    position[0, 0], position[1, 0], position[2, 0] = x0, 0.0, 0.0
    position[0, n], position[1, n], position[2, n] = x1, 0.0, 0.0
    for k in (0, director.shape[2] - 1):          # d1 = z (bending axis), d2 = -y, d3 = x (tangent)
        for i in range(3):
            for j in range(3):
                director[i, j, k] = 0.0
        director[0, 2, k], director[1, 1, k], director[2, 0, k] = 1.0, -1.0, 1.0


@njit(cache=True)
def _clamp_rates(velocity, omega):
    n, m = velocity.shape[1] - 1, omega.shape[1] - 1
    for i in range(3):
        velocity[i, 0] = velocity[i, n] = 0.0
        omega[i, 0] = omega[i, m] = 0.0


class CentredClamps(ConstraintBase):
    """Both ends clamped, the clamped elements centred on A (x = 0) and B (x = L): end nodes at
    x0 = -ds/2 and x1 = L + ds/2 (moved with ds as the rod grows), end elements horizontal."""

    def __init__(self, x0, x1, registry, **kwargs):
        super().__init__(**kwargs)
        self.x = np.array([x0, x1], dtype=np.float64)
        registry.append(self)

    def constrain_values(self, system, time):
        _clamp_values(system.position_collection, system.director_collection, self.x[0], self.x[1])

    def constrain_rates(self, system, time):
        _clamp_rates(system.velocity_collection, system.omega_collection)


class PyElasticaChannel:
    """The channel scene in PyElastica: one rod, two clamps, two wall planes, a damper."""

    def __init__(self, n: int, r_over_h: float, placement: str, dlA0: float, inertia_scale: bool = False):
        self.n, self.placement, self.centred = n, placement, placement == "centred"
        self.r = r = r_over_h * H
        area, inertia = np.pi * r * r, np.pi * r**4 / 4
        E = EI / inertia
        rho = MASS_PER_LENGTH / area
        G = E / 3.0                                   # Poisson's ratio 0.5, PyElastica's default assumption
        self.EA = E * area
        self.ds0 = 1.0 / (n - 1) if self.centred else 1.0 / n
        x0 = -0.5 * self.ds0 if self.centred else 0.0
        rod = ea.CosseratRod.straight_rod(n, np.array([x0, 0.0, 0.0]), np.array([1.0, 0.0, 0.0]),
                                          np.array([0.0, 0.0, 1.0]), n * self.ds0, r, rho,
                                          youngs_modulus=E, shear_modulus=G)
        # PositionVerlet limit: the highest mode couples element rotation against shear (sqrt(alpha_c G A / rho J))
        # and the zig-zag of bending/stretching at the element scale (2 sqrt(E / rho) / ds)
        w_shear, w_zigzag = 2.0 * np.sqrt(27.0 / 28.0 * G / E) / r, 2.0 / self.ds0
        self.inertia_factor = 1.0
        if inertia_scale:   # tuned variant: rotational inertia scaled up until the rotational modes are no
            # faster than the axial zig-zag (statics do not depend on J; the bending modes barely do)
            self.inertia_factor = 1.0 + (w_shear / w_zigzag) ** 2
            rod.mass_second_moment_of_inertia[:] *= self.inertia_factor
            rod.inv_mass_second_moment_of_inertia[:] /= self.inertia_factor
        omega_max = np.sqrt(E / rho) * max(np.hypot(w_shear, w_zigzag) / np.sqrt(self.inertia_factor), w_zigzag)
        self.dt = CFL * 2.0 / omega_max
        sim = Simulator()
        sim.append(rod)
        self.clamps = []
        if self.centred:
            sim.constrain(rod).using(CentredClamps, x0=x0, x1=x0 + n * self.ds0, registry=self.clamps)
        else:   # the library's clamp, as in its examples (fixed at the straight state of finalize())
            sim.constrain(rod).using(ea.FixedConstraint, constrained_position_idx=(0, -1),
                                     constrained_director_idx=(0, -1))
        for sign in (1.0, -1.0):   # centreline touches at |y| = h: planes one radius further out
            plane = ea.Plane(plane_origin=np.array([0.0, sign * (H + r), 0.0]),
                             plane_normal=np.array([0.0, -sign, 0.0]))
            sim.append(plane)
            sim.detect_contact_between(rod, plane).using(ChannelWall, k=WALL_K, nu=WALL_NU, surface_tol=SURFACE_TOL)
        sim.dampen(rod).using(ea.AnalyticalLinearDamper, uniform_damping_constant=DAMPING, time_step=self.dt)
        sim.finalize()
        self.sim, self.rod, self.stepper, self.time = sim, rod, ea.PositionVerlet(), 0.0
        self.last = None          # (rest length, Delta_lA, slope) of the last equilibrium
        # initial guess: the first buckling mode (1 - cos 2 pi x) with about the first feed, ends straight
        a = min(2.0 * np.sqrt(dlA0) / np.pi, 0.95 * H)
        x = rod.position_collection[0].copy()
        y = 0.5 * a * (1.0 - np.cos(2.0 * np.pi * np.clip(x, 0.0, 1.0)))
        y[[0, 1, -2, -1]] = 0.0
        rod.position_collection[1, :] = y
        d = np.diff(rod.position_collection, axis=1)
        phi = np.arctan2(d[1], d[0])
        Q = rod.director_collection
        Q[0, 0], Q[0, 1], Q[0, 2] = 0.0, 0.0, 1.0
        Q[1, 0], Q[1, 1], Q[1, 2] = np.sin(phi), -np.cos(phi), 0.0
        Q[2, 0], Q[2, 1], Q[2, 2] = np.cos(phi), np.sin(phi), 0.0

    def set_inside_length(self, l_in: float) -> None:
        """Grow (or shrink) the rest length between the clamps to l_in (the feed)."""
        rod = self.rod
        ds = l_in / (self.n - 1) if self.centred else l_in / self.n
        scale = ds / rod.rest_lengths[0]
        rod.rest_lengths[:] *= scale
        rod.rest_voronoi_lengths[:] *= scale
        rod.volume[:] *= scale                       # keeps the radius (from volume / length) at r
        if self.centred:
            self.clamps[0].x[:] = (-0.5 * ds, 1.0 + 0.5 * ds)

    def measure(self) -> dict:
        """Delta_lA and span between the clamp points, P_A, kappa_A, F_A = P_A - EI kappa_A^2 / 2."""
        rod = self.rod
        p = rod.position_collection
        le = np.linalg.norm(np.diff(p, axis=1), axis=0)
        if self.centred:
            span = 0.5 * (p[0, -2] + p[0, -1]) - 0.5 * (p[0, 0] + p[0, 1])
            arc = le[1:-1].sum() + 0.5 * (le[0] + le[-1])
        else:
            span, arc = p[0, -1] - p[0, 0], le.sum()
        Q = rod.director_collection
        force0 = Q[:, :, 0].T @ rod.internal_stress[:, 0] / rod.dilatation[0]   # lab frame, tension +
        PA = -force0[0]
        kappa = rod.kappa[0] / rod.voronoi_dilatation      # curvature at nodes 1..n-1 (bending about z)
        # voronoi 0 and 1 sit at nodes 1 and 2: ds/2, 3ds/2 from A (centred) or ds, 2ds (plain)
        kA = 1.5 * kappa[0] - 0.5 * kappa[1] if self.centred else 2.0 * kappa[0] - kappa[1]
        return {"dlA": arc - span, "span": span, "PA": PA, "kappaA": kA, "FA": PA - 0.5 * EI * kA * kA}

    def relax(self) -> tuple[int, bool]:
        """PositionVerlet with the damper until F_A is stationary; returns (steps, converged)."""
        m = max(1, int(round(CHECK_DT / self.dt)))
        hist, steps, t_start = [], 0, self.time
        while self.time - t_start < MAX_RELAX_TIME:
            for _ in range(m):
                self.time = self.stepper.step(self.sim, self.time, self.dt)
            steps += m
            fa = self.measure()["FA"]
            if not np.isfinite(fa):
                return steps, False
            hist.append(fa)
            if len(hist) >= WINDOW and max(hist[-WINDOW:]) - min(hist[-WINDOW:]) < FTOL * abs(fa):
                return steps, True
        return steps, False

    def equilibrium(self, dlA_target: float, PA_guess: float) -> dict:
        """Feed to dlA_target: set the rest length (the first point: strain predicted from PA_guess; then
        from the last point with its slope d(Delta_lA)/d(rest length)), relax, correct the rest length
        (secant on the actual Delta_lA) until within DL_TOL_H2."""
        if self.last is None:
            rest, slope = (1.0 + dlA_target) * (1.0 + PA_guess / self.EA), 1.0
        else:
            rest0, dl0, slope = self.last
            rest = rest0 + (dlA_target - dl0) / slope
        tried, steps, converged = [], 0, True
        while True:
            self.set_inside_length(rest)
            s, ok = self.relax()
            steps += s
            converged &= ok
            m = self.measure()
            tried.append((rest, m["dlA"]))
            if not np.isfinite(m["FA"]) or abs(m["dlA"] - dlA_target) < DL_TOL_H2 * H * H \
                    or len(tried) >= MAX_RELAXATIONS:
                break
            if len(tried) >= 2 and tried[-1][1] != tried[-2][1]:
                (r0, d0), (r1, d1) = tried[-2], tried[-1]
                slope = (d1 - d0) / (r1 - r0)
            rest = tried[-1][0] + (dlA_target - m["dlA"]) / slope
        self.last = (tried[-1][0], m["dlA"], slope)
        within = abs(m["dlA"] - dlA_target) < DL_TOL_H2 * H * H
        m.update(steps=steps, relaxations=len(tried), converged=bool(converged and within))
        return m

    def at_rest(self) -> dict:
        """Kinetic energy against the elastic energy, and the force residual of the state (one extra
        force evaluation: internal forces and wall contact), per unit length."""
        rod, sim, t = self.rod, self.sim, self.time
        ke = float(rod.compute_translational_energy() + rod.compute_rotational_energy())
        sim.constrain_values(np.float64(t))
        rod.compute_internal_forces_and_torques(np.float64(t))
        sim.synchronize(np.float64(t))
        f = rod.internal_forces + rod.external_forces
        tq = rod.internal_torques + rod.external_torques
        rod.zeroed_out_external_forces_and_torques(np.float64(t))
        w = float(rod.compute_bending_energy() + rod.compute_shear_energy())
        ds = rod.rest_lengths[0]
        y = rod.position_collection[1]
        centres = 0.5 * (y[1:] + y[:-1])
        return {"kinetic_energy": ke, "elastic_energy": w, "ke_over_elastic": ke / w if w > 0 else float("nan"),
                "residual_force_per_length": float(np.abs(f[:, 1:-1]).max() / ds),
                "residual_moment_per_length": float(np.abs(tq[:, 1:-1]).max() / ds),
                "max_strain": float(np.max(np.abs(rod.dilatation - 1.0))),
                "max_penetration_h": float((np.abs(centres).max() - H) / H),
                "asymmetry_h": float(np.abs(y - y[::-1]).max() / H)}


def run_pyelastica(placement: str, r_over_h: float, n: int, inertia_scale: bool = False) -> dict:
    t_build = time.perf_counter()
    scene = PyElasticaChannel(n, r_over_h, placement, TARGETS_H2[0] * H * H, inertia_scale)
    build_s = time.perf_counter() - t_build
    points, wall, cpu, PA = [], 0.0, 0.0, 4.0 * np.pi**2
    for x in TARGETS_H2:
        t0, c0 = time.perf_counter(), time.process_time()
        m = scene.equilibrium(x * H * H, PA)
        dt_wall = time.perf_counter() - t0
        wall += dt_wall
        cpu += time.process_time() - c0
        PA = m["PA"]
        m.update(scene.at_rest(), wall_s=dt_wall, target_h2=x)
        points.append(m)
        if not np.isfinite(m["FA"]):
            break
    row = {"code": "pyelastica", "setup": f"{placement}, r = {r_over_h:g} h" + (", J scaled" if inertia_scale else ""),
           "placement": placement, "r_over_h": r_over_h, "inertia_scaled": inertia_scale,
           "inertia_factor": scene.inertia_factor, "tuned": inertia_scale, "segments": n, "dt": scene.dt, "build_s": build_s, "wall_s": wall, "cpu_s": cpu,
           "steps": int(sum(p["steps"] for p in points)), "points": points}
    if len(points) < len(TARGETS_H2) or not all(np.isfinite(p["FA"]) for p in points):
        row.update(failed=True)
        return row
    # the elastica at the rod's actual length inside and span (scaled to L = 1: F ~ EI / L^2)
    fa_th, pa_th = [], []
    for p in points:
        s = p["span"]
        th = elastica_curve(H / s, np.array([p["dlA"] / s]))
        fa_th.append(th.FA[0] / s**2)
        pa_th.append(th.PA[0] / s**2)
        p.update(FA_elastica=fa_th[-1], PA_elastica=pa_th[-1], pattern_elastica=str(th.pattern[0]))
    fa = np.array([p["FA"] for p in points])
    err = np.abs(fa / np.array(fa_th) - 1.0)
    row.update(failed=False, dlA_h2=[p["dlA"] / H**2 for p in points], FA=fa.tolist(), FA_elastica=fa_th,
               err_FA=err.tolist(), max_err_FA=float(err.max()),
               max_err_PA=float(np.max(np.abs(np.array([p["PA"] for p in points]) / np.array(pa_th) - 1.0))),
               converged=all(p["converged"] for p in points),
               max_ke_over_elastic=max(p["ke_over_elastic"] for p in points),
               max_residual_force_per_length=max(p["residual_force_per_length"] for p in points),
               max_residual_moment_per_length=max(p["residual_moment_per_length"] for p in points),
               max_asymmetry_h=max(p["asymmetry_h"] for p in points),
               max_penetration_h=max(p["max_penetration_h"] for p in points),
               max_strain=max(p["max_strain"] for p in points),
               relaxations=int(sum(p["relaxations"] for p in points)))
    return row


def warm_up() -> float:
    """Compile PyElastica's Numba kernels (and the clamp's) once, outside the timed runs."""
    t0 = time.perf_counter()
    for placement in ("centred", "plain"):
        s = PyElasticaChannel(26, 0.1, placement, H * H)
        for _ in range(20):
            s.time = s.stepper.step(s.sim, s.time, s.dt)
        s.measure()
        s.at_rest()
    return time.perf_counter() - t0


# ------------------------------------------------------------------------------------ equal accuracy
def front(rows, key="wall_s"):
    """rodsim's error-time front: sorted by time, each point more accurate than all faster ones."""
    pts = sorted((r[key], r["max_err_FA"], r["segments"]) for r in rows if not r["failed"])
    out, best = [], np.inf
    for t, e, n in pts:
        if e < best:
            out.append((t, e, n))
            best = e
    return out


def rodsim_time_at(err: float, fr) -> tuple[float, str]:
    """rodsim time at error ``err``: log-log interpolation on the front ('interpolated'); beyond its
    coarsest point the coarsest time is an upper bound ('upper bound': the ratio is then a lower bound);
    beyond its finest, the last segment extended ('extrapolated')."""
    t = np.log([p[0] for p in fr])
    e = np.log([p[1] for p in fr])
    le = np.log(err)
    if le >= e[0]:
        return float(np.exp(t[0])), "upper bound"
    if le <= e[-1]:
        slope = (t[-1] - t[-2]) / (e[-1] - e[-2])
        return float(np.exp(t[-1] + slope * (le - e[-1]))), "extrapolated"
    k = int(np.searchsorted(-e, -le))            # e decreasing along the front
    w = (le - e[k - 1]) / (e[k] - e[k - 1])
    return float(np.exp(t[k - 1] + w * (t[k] - t[k - 1]))), "interpolated"


def git_state() -> dict:
    def run(*args):
        try:
            return subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True, timeout=10).stdout.strip()
        except Exception:  # pragma: no cover
            return None
    return {"commit": run("rev-parse", "HEAD"), "rodsim_dirty": bool(run("status", "--porcelain", "rodsim"))}


def versions() -> dict:
    import numba
    import scipy
    from importlib.metadata import version
    return {"python": platform.python_version(), "numpy": np.__version__, "numba": numba.__version__,
            "scipy": scipy.__version__, "pyelastica": version("pyelastica"), "rodsim": rodsim.__version__}


# ---------------------------------------------------------------------------------------------- main
def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer element counts (about 1-2 min)")
    parser.add_argument("--repeat", type=int, default=5, help="rodsim runs per segment count; the median is kept")
    parser.add_argument("--json", type=Path, default=None,
                        help="default benchmarks/results/peer_pyelastica.json (_quick.json with --quick)")
    args = parser.parse_args(argv)
    if args.json is None:
        args.json = ROOT / "benchmarks" / "results" / ("peer_pyelastica_quick.json" if args.quick else "peer_pyelastica.json")
    sweep = PE_SWEEP_QUICK if args.quick else PE_SWEEP
    segments = RODSIM_SEGMENTS_QUICK if args.quick else RODSIM_SEGMENTS
    t_start = time.perf_counter()

    print(f"scene: h = {H}, rigid clamp, frictionless, F_A at Delta_lA = {', '.join(f'{x:g}' for x in TARGETS_H2)} h^2 "
          f"against rodsim.theory.elastica_curve", flush=True)
    compile_rodsim = rodsim.simulate(rodsim_scene(25)).timings["compile_s"]
    compile_pe = warm_up()
    print(f"compile/warm-up: rodsim {compile_rodsim:.2f} s, PyElastica {compile_pe:.2f} s (excluded from the times)", flush=True)

    rs_rows = [run_rodsim(n, args.repeat) for n in segments]
    pe_rows = []
    for placement, r_over_h, tuned, counts in sweep:
        for n in counts:
            row = run_pyelastica(placement, r_over_h, n, tuned)
            pe_rows.append(row)
            msg = "FAILED" if row["failed"] else (f"max err {row['max_err_FA']:.2e}, {row['wall_s']:.1f} s, "
                                                  f"{row['steps']} steps, {row['relaxations']} relaxations")
            print(f"  PyElastica {row['setup']:30s} N = {n:3d}: {msg}", flush=True)

    fr = front(rs_rows)
    for row in pe_rows:
        if row["failed"]:
            continue
        t_rs, how = rodsim_time_at(row["max_err_FA"], fr)
        row.update(rodsim_time_at_equal_error_s=t_rs, rodsim_time_basis=how, ratio_equal_accuracy=row["wall_s"] / t_rs)
        c_rs, _ = rodsim_time_at(row["max_err_FA"], front(rs_rows, key="cpu_s"))
        row.update(rodsim_cpu_at_equal_error_s=c_rs, ratio_equal_accuracy_cpu=row["cpu_s"] / c_rs)
        same_n = min(rs_rows, key=lambda r: abs(r["segments"] - row["segments"]))
        row.update(rodsim_nearest_segments=same_n["segments"], ratio_same_segments=row["wall_s"] / same_n["wall_s"])

    # ----- tables
    pts = " ".join(f"{'@' + format(x, 'g') + 'h2':>8s}" for x in TARGETS_H2)
    hdr = f"{'code':10s} {'setup':30s} {'N':>4s} {pts} {'max err':>8s} {'err PA':>8s} {'wall s':>9s} {'s/point':>8s} {'steps':>8s}"
    print("\nF_A error |F_A/F_A,elastica - 1| at each point, wall time after compilation (this run):")
    print(hdr)
    print("-" * len(hdr))
    for r in rs_rows:
        print(f"{'rodsim':10s} {'FIRE banded, tol 1e-5':30s} {r['segments']:4d} "
              + " ".join(f"{e:8.1e}" for e in r["err_FA"])
              + f" {r['max_err_FA']:8.1e} {r['max_err_PA']:8.1e} {r['wall_s']:9.4f} {r['wall_s'] / RODSIM_STEPS:8.4f} "
              f"{r['iterations_per_step'] * RODSIM_STEPS:8.0f}")
    for r in pe_rows:
        if r["failed"]:
            print(f"{'PyElastica':10s} {r['setup']:30s} {r['segments']:4d} failed")
            continue
        print(f"{'PyElastica':10s} {r['setup']:30s} {r['segments']:4d} "
              + " ".join(f"{e:8.1e}" for e in r["err_FA"])
              + f" {r['max_err_FA']:8.1e} {r['max_err_PA']:8.1e} {r['wall_s']:9.2f} {r['wall_s'] / len(TARGETS_H2):8.2f} "
              f"{r['steps']:8d}")
    print(f"(rodsim: {RODSIM_STEPS} load steps, 'steps' = FIRE iterations; PyElastica: {len(TARGETS_H2)} load points, "
          f"'steps' = PositionVerlet steps)")

    print("\nPyElastica at rest (worst over its points) and the branch followed:")
    print(f"{'setup':30s} {'N':>4s} {'dt':>9s} {'KE/W_el':>9s} {'res F/len':>9s} {'res M/len':>9s} {'strain':>8s} "
          f"{'penetr/h':>9s} {'asym/h':>8s} {'relax':>5s} {'conv':>5s}")
    for r in pe_rows:
        if not r["failed"]:
            print(f"{r['setup']:30s} {r['segments']:4d} {r['dt']:9.2e} {r['max_ke_over_elastic']:9.1e} "
                  f"{r['max_residual_force_per_length']:9.1e} {r['max_residual_moment_per_length']:9.1e} "
                  f"{r['max_strain']:8.1e} {r['max_penetration_h']:9.1e} {r['max_asymmetry_h']:8.1e} "
                  f"{r['relaxations']:5d} {str(r['converged']):>5s}")
    print("rodsim: max asymmetry/h " + ", ".join(f"N={r['segments']} {r['max_asymmetry_h']:.0e}" for r in rs_rows)
          + "; patterns at the points " + "/".join(rs_rows[-1]["pattern"]))

    print("\nratio of wall times at equal accuracy in F_A (rodsim time interpolated log-log on its error-time front):")
    print(f"{'PyElastica setup':30s} {'N':>4s} {'max err':>8s} {'PyE s':>8s} {'rodsim s':>10s} {'basis':>13s} "
          f"{'ratio':>9s} {'ratio@N':>9s} {'cpu ratio':>9s}")
    for r in pe_rows:
        if not r["failed"]:
            print(f"{r['setup']:30s} {r['segments']:4d} {r['max_err_FA']:8.1e} {r['wall_s']:8.2f} "
                  f"{r['rodsim_time_at_equal_error_s']:10.5f} {r['rodsim_time_basis']:>13s} "
                  f"{('>=' if r['rodsim_time_basis'] == 'upper bound' else '') + format(r['ratio_equal_accuracy'], '.0f'):>9s} "
                  f"{r['ratio_same_segments']:9.0f} {r['ratio_equal_accuracy_cpu']:9.0f}")
    ok = [r for r in pe_rows if not r["failed"]]
    summary = {"target_ratio": 1000.0}
    print()
    for key, label, rows in (("standard", "PyElastica as its users set it up (no J scaling)", [r for r in ok if not r["tuned"]]),
                             ("all", "all PyElastica variants, the tuned J scaling included", ok)):
        if not rows:
            continue
        best = min(rows, key=lambda r: r["ratio_equal_accuracy"])
        interp = [r["ratio_equal_accuracy"] for r in rows if r["rodsim_time_basis"] == "interpolated"]
        summary[key] = {"min_ratio": best["ratio_equal_accuracy"], "min_ratio_run": f"{best['setup']}, N = {best['segments']}",
                        "min_ratio_basis": best["rodsim_time_basis"], "min_ratio_max_err_FA": best["max_err_FA"],
                        "interpolated_ratio_range": [min(interp), max(interp)] if interp else None,
                        "min_ratio_cpu": min(r["ratio_equal_accuracy_cpu"] for r in rows),
                        "target_met": bool(best["ratio_equal_accuracy"] >= 1000.0)}
        sm = summary[key]
        print(f"{label}: smallest ratio {sm['min_ratio']:.0f}x ({sm['min_ratio_run']}, error {sm['min_ratio_max_err_FA']:.1e}, "
              f"{sm['min_ratio_basis']})"
              + (f", interpolated ratios {min(interp):.0f}x-{max(interp):.0f}x" if interp else "")
              + f"; in CPU time the smallest is {sm['min_ratio_cpu']:.0f}x; target >= 1000x "
              + ("met" if sm["target_met"] else "NOT met") + " in this run")

    args.json.parent.mkdir(parents=True, exist_ok=True)
    out = {"scene": {"h": H, "clamp": "rigid", "walls_mu": 0.0, "targets_h2": list(TARGETS_H2),
                     "theory": "rodsim.theory.elastica_curve", "error": "max over the points of |FA/FA_elastica - 1|"},
           "rodsim_setup": {"method": "fire", "mass": "banded", "tol": 1e-5, "symmetry": "none",
                            "feed_h2": FEED_H2, "load_steps": RODSIM_STEPS, "repeat": args.repeat},
           "pyelastica_setup": {"EI": EI, "mass_per_length": MASS_PER_LENGTH, "shear_modulus": "E/3",
                                "wall_k": WALL_K, "wall_nu": WALL_NU, "surface_tol": SURFACE_TOL,
                                "damping": DAMPING, "cfl": CFL, "check_dt": CHECK_DT, "window": WINDOW,
                                "ftol": FTOL, "dlA_tol_h2": DL_TOL_H2, "stepper": "PositionVerlet",
                                "damper": "AnalyticalLinearDamper(uniform_damping_constant)"},
           "quick": args.quick, "versions": versions(), "git": git_state(),
           "machine": {"platform": platform.platform(), "cpus": os.cpu_count()},
           "compile_s": {"rodsim": compile_rodsim, "pyelastica_warm_up": compile_pe},
           "rodsim": rs_rows, "rodsim_front": [{"wall_s": t, "max_err_FA": e, "segments": n} for t, e, n in fr],
           "pyelastica": pe_rows, "summary": summary, "benchmark_wall_s": time.perf_counter() - t_start}
    args.json.write_text(json.dumps(out, indent=2, default=float))
    print(f"\nwrote {args.json} ({time.perf_counter() - t_start:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
