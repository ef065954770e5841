"""``solver.accuracy``: the segment count and tolerance for a requested relative error in F_A.

A scene with ``[solver] accuracy = e`` (0 < e < 1; 0, the default, turns it off) is resolved by
:func:`resolve`: it sets ``rod.segments`` and ``solver.tol`` (replacing the values the scene gives)
to the cheapest resolution the error model says meets ``e`` (the pattern classifier's line length
follows the segment count, :attr:`~rodsim.scene.Scene.line_length`): the
fewest segments (odd: the segment counts the model was fitted on) and the loosest tolerance
(at most MAX_TOL) whose own error stays within TOL_SHARE of ``e``. ``rodsim.load_scenario`` and
``rodsim.simulate`` apply it (and so every route from a scenario table to a scene,
:func:`rodsim.scenario.scene_from_table`: ``rodsim run``, ``rodsim sweep``), so a run's
``summary.json`` holds the resolved values
(``scenario.rod.segments``, ``scenario.solver.tol``, ``scene.segments``) next to the request
(``scenario.solver.accuracy``). Resolving a resolved scene returns it unchanged.

What it guarantees, and where
-----------------------------
max over the load steps of |F_A / F_A,elastica - 1| <= e, F_A,elastica being the exact elastica of
``rodsim.theory`` (elliptic integrals and shooting, no code shared with the simulator), for

* frictionless walls (``walls.mu = 0``) and a clamp B that does not slip;
* Delta_lA from 0 through free buckling, first contact and point contact, up to 2.8 h^2; the end of
  point contact (~3 h^2) and beyond is not covered: there the symmetric path bifurcates and the
  simulator leaves it for an off-centre contact, not the elastica's line contact (docs/branches.md);
* a rigid clamp (alpha = beta = inf), mirror-symmetric (``solver.symmetry = "mirror"``) or free run:
  fitted at h = 0.01, 0.02, 0.05, 0.1, 0.2 and N = 17..801;
* an elastic clamp with alpha >= 200 and beta >= 5: fitted on (alpha, beta) = (500, 20), (200, 50),
  (inf, 5), (1000, 10), (200, 5), (1e4, 1e3), (200, inf) at h = 0.05 and on (inf, 5), (200, 5) at
  h = 0.01, 0.02, 0.1, 0.2, N = 51..801. The model is the worst of these clamps. Its error falls as
  N^-2, as the rigid clamp's: the contact acts at the extremum of the rod's fillet curve and moves
  continuously along the rod (rodsim/kernels/forces.py: walls), so F_A is smooth along the curve;
* any ``walls.stiffness`` (F_A is linear in 1/k: the error is at most its part at rigid walls plus
  D/k) and any tolerance (its error C_TOL tol / h, fitted for 1e-7 <= tol <= 1e-3).

Not covered (the same resolution is applied, but nothing is promised; the error there may behave
differently): wall friction (mu1 > 0: friction history, stick-slip), line contact, secondary
buckling and jumps, a slipping clamp B (protrusion), softer elastic clamps (several equilibria,
docs/validation.md: tested ranges), h < 0.01 (extrapolated with the constants of h = 0.01).

Error model (benchmarks/accuracy_model.py, data and fit in benchmarks/results/accuracy_model.json)
---------------------------------------------------------------------------------------------------
    err(N, tol) = SAFETY * (C(h) N^-p + D(h) / walls.stiffness) + C_TOL * tol / h

with N = rod.segments and (C(h), p) for the scene's :func:`regime`:

* ``rigid_free``: rigid clamp fed no further than FREE_MARGIN x the elastica's first contact (free
  buckling only, no wall penalty): the bending energy's dispersion correction, on by default, makes
  the free phases fourth order, so p is close to 4;
* ``rigid_contact``: rigid clamp through point contact. The error peaks just after first contact,
  where F_A(Delta_lA) is steep. Its discretization part (F_A extrapolated to rigid walls, 1/k = 0,
  from runs at two wall stiffnesses) falls as N^-2: the error there comes with the contact, not from
  the bending's dispersion. The penalty part D/k does not fall with N and peaks later in point
  contact than the discretization part, so their sum bounds the measured error from above. The
  mirror-symmetric contact is one fillet extremum (the level middle segment), one penalty spring;
* ``elastic``: any finite alpha or beta: p close to 2. Its penalty part is the rigid clamp's D, the
  largest of any clamp (an elastic clamp's D grows toward it as the clamp stiffens).

C(h) is the upper envelope of the measured discretization errors times N^p, per fitted h, corrected
for peaks between load steps (measured on finer load-step grids); between fitted h the larger
neighbour is used. D(h) is the largest over N and clamps. SAFETY covers interpolation in h and N and
clamps between the fitted ones. The model's ratio to the measured error, and its check on held-out
scenes, are in benchmarks/results/accuracy_model.json (tabulated in docs/performance.md). The wall
penalty sets the finest reachable accuracy (:func:`smallest_accuracy`).
"""
from __future__ import annotations

import math

from .errors import ScenarioError
from .scene import MAX_SEGMENTS, MIN_SEGMENTS, MAX_TOL, Scene, line_length_for

# ---- fitted by benchmarks/accuracy_model.py (python benchmarks/accuracy_model.py); its data and
# ---- fit: benchmarks/results/accuracy_model.json. Constants rounded up from the fit, p to 2 decimals.
# (p, ((h, C), ...), n_max, p_beyond): relative F_A error (max over the load curve) at rigid walls (the
# discretization part) = C(h) N^-p up to the largest fitted segment count n_max, as N^-p_beyond beyond it
RIGID_FREE = (3.66, ((0.01, 6.53), (0.02, 6.53), (0.05, 6.53), (0.1, 10.6), (0.2, 28.0)), 801, 2.0)
RIGID_CONTACT = (2.0, ((0.01, 49.2), (0.02, 49.3), (0.05, 49.6), (0.1, 50.8), (0.2, 55.8)), 801, 2.0)
ELASTIC = (2.01, ((0.01, 60.6), (0.02, 60.7), (0.05, 61.2), (0.1, 62.7), (0.2, 68.4)), 801, 2.0)
# ((h, D), ...): the wall-penalty error D(h) / walls.stiffness (with wall contact; the rigid clamp's, the
# largest of any clamp)
PENALTY_D = ((0.01, 4210.0), (0.02, 4200.0), (0.05, 4140.0), (0.1, 3930.0), (0.2, 3230.0))
# the tolerance error: C_TOL * solver.tol / h
C_TOL = 0.0155
# ((h, Delta_lA / h^2 at the elastica's first contact, rigid clamp), ...): rounded down
FIRST_CONTACT_H2 = ((0.01, 2.4671), (0.02, 2.4664), (0.05, 2.4617), (0.1, 2.4449), (0.2, 2.3822))
# ---- choices
SAFETY = 1.5        # margin on the fitted model (not on the tolerance part, which is an envelope already)
TOL_SHARE = 0.1     # at most this fraction of the requested error goes to the solver tolerance
FREE_MARGIN = 0.99  # the free regime: feed <= FREE_MARGIN x first contact (as in the fit)

REGIMES = {"rigid_free": RIGID_FREE, "rigid_contact": RIGID_CONTACT, "elastic": ELASTIC}


def _at(table, h):
    """A tabulated value at h: the larger of the two neighbouring entries (conservative between fitted
    h), the nearest entry outside the table."""
    hs = [x for x, _ in table]
    values = [v for _, v in table]
    if h <= hs[0]:
        return values[0]
    if h >= hs[-1]:
        return values[-1]
    i = next(i for i, x in enumerate(hs) if x >= h)
    return values[i] if hs[i] == h else max(values[i - 1], values[i])


def _first_contact_h2(h):
    """The elastica's first contact (rigid clamp) in h^2, never overestimated: it falls with h, so the
    entry of the next larger tabulated h."""
    for x, v in FIRST_CONTACT_H2:
        if x >= h:
            return v
    return FIRST_CONTACT_H2[-1][1]


def regime(scene: Scene) -> str:
    """Which fitted regime the scene falls in: ``rigid_free``, ``rigid_contact`` or ``elastic``."""
    c, h = scene.clamp, scene.channel.h
    if not (math.isinf(c.alpha) and math.isinf(c.beta)):
        return "elastic"
    if scene.loading.feed <= FREE_MARGIN * _first_contact_h2(h) * h * h:
        return "rigid_free"
    return "rigid_contact"


def _discretization(name: str, h: float, n: float) -> float:
    """C(h) N^-p, continued as N^-p_beyond past the largest fitted N."""
    p, table, n_max, p_beyond = REGIMES[name]
    c = _at(table, h)
    return c * n ** -p if n <= n_max else c * n_max ** -p * (n / n_max) ** -p_beyond


def _segments_for(name: str, h: float, budget: float) -> float:
    """The (real) segment count at which _discretization falls to ``budget``."""
    p, table, n_max, p_beyond = REGIMES[name]
    c = _at(table, h)
    n = (c / budget) ** (1.0 / p)
    return n if n <= n_max else n_max * (c * n_max ** -p / budget) ** (1.0 / p_beyond)


def _penalty(name: str, h: float, k: float) -> float:
    """The wall-penalty part D(h) / k (none without wall contact)."""
    return 0.0 if name == "rigid_free" else _at(PENALTY_D, h) / k


def predicted_error(scene: Scene, segments: int | None = None, tol: float | None = None) -> float:
    """The model's bound on the relative F_A error of ``scene`` (at its own segments and tol unless given)."""
    h = scene.channel.h
    n = scene.rod.segments if segments is None else segments
    tol = scene.solver.tol if tol is None else tol
    name = regime(scene)
    return SAFETY * (_discretization(name, h, n) + _penalty(name, h, scene.walls.stiffness)) + C_TOL * tol / h


def _tolerance(e: float, h: float) -> float:
    """The loosest tolerance whose error C_TOL tol / h stays within TOL_SHARE e (one significant digit,
    rounded down), at most the scene's limit MAX_TOL."""
    tol = min(MAX_TOL, TOL_SHARE * e * h / C_TOL)
    exponent = math.floor(math.log10(tol))
    return float(f"{math.floor(tol / 10.0 ** exponent + 1e-9)}e{exponent}")


def smallest_accuracy(scene: Scene) -> float:
    """The finest accuracy the model promises for ``scene`` (at MAX_SEGMENTS, rounded up)."""
    h, name = scene.channel.h, regime(scene)
    n = MAX_SEGMENTS - 1 + MAX_SEGMENTS % 2
    e = SAFETY * (_discretization(name, h, n) + _penalty(name, h, scene.walls.stiffness)) / (1.0 - TOL_SHARE)
    exponent = math.floor(math.log10(e)) - 1
    return float(f"{math.ceil(e / 10.0 ** exponent) * 10.0 ** exponent:.2g}")     # 2 digits, rounded up


def plan(scene: Scene) -> dict:
    """The resolution for ``scene.solver.accuracy`` without building the scene: ``segments``, ``tol``,
    ``line_length`` (the classifier's, at those segments), ``regime`` and the model's ``predicted`` error. Raises ScenarioError if the
    accuracy is out of reach (wall penalty, MAX_SEGMENTS)."""
    e, h, k = scene.solver.accuracy, scene.channel.h, scene.walls.stiffness
    if e <= 0.0:
        raise ValueError("solver.accuracy is off (0)")
    name = regime(scene)
    tol = _tolerance(e, h)
    penalty = SAFETY * _penalty(name, h, k)
    budget = e - penalty - C_TOL * tol / h
    if budget <= 0.0:
        raise ScenarioError(
            f"solver.accuracy={e:g} is out of reach at walls.stiffness={k:g}: the wall penalty alone costs "
            f"{penalty:.2g} of F_A at channel.h={h:g} (safety margin included); ask for solver.accuracy >= "
            f"{smallest_accuracy(scene):.2g}, or raise walls.stiffness (the relaxation then needs many more "
            f"iterations)")
    n = max(MIN_SEGMENTS, math.ceil(_segments_for(name, h, budget / SAFETY) - 1e-9))
    n += 1 - n % 2                                      # odd, as the fitted segment counts
    if n > MAX_SEGMENTS:
        raise ScenarioError(
            f"solver.accuracy={e:g} needs rod.segments={n} at channel.h={h:g} ({name.replace('_', ' ')} model), "
            f"more than the maximum {MAX_SEGMENTS}; ask for solver.accuracy >= {smallest_accuracy(scene):.2g}")
    return {"segments": n, "tol": tol, "line_length": line_length_for(n, scene.contact.line_length), "regime": name,
            "predicted": predicted_error(scene, segments=n, tol=tol)}


def resolve(scene: Scene) -> Scene:
    """``scene`` with the segment count and tolerance that meet ``solver.accuracy`` (the same scene
    when it is 0). Idempotent."""
    if scene.solver.accuracy == 0.0:
        return scene
    r = plan(scene)
    if (scene.rod.segments, scene.solver.tol) == (r["segments"], r["tol"]):
        return scene
    return scene.with_(**{"rod.segments": r["segments"], "solver.tol": r["tol"]})
