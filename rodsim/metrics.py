"""Metrics of one run, computed from its per-step history (the rows of ``history.csv``).

Units are the nondimensional ones of model.md: lengths (Delta_lA, Delta_lB) in L, forces in EI/L^2,
work and energy in EI/L, the transmission d(Delta_lB)/d(Delta_lA) is a pure number.

The path starts from the straight, unloaded rod (Delta_lA = Delta_lB = 0, F_A = 0, stored energy 0),
which is not a row of the history. Row k is "loading" when Delta_lA_k > Delta_lA_{k-1} and "unloading"
when it is smaller. The turn-around is the first row at the largest Delta_lA.

:func:`compute` returns a dict (``None`` where a metric does not exist in the run, e.g. no slip at B);
:func:`flatten` turns it into the scalar columns of a sweep table (:data:`COLUMNS`).
"""
from __future__ import annotations

import math

import numpy as np

from .contact import transitions as _transitions

#: Scalar metrics, in the order of the sweep table's columns (see :func:`compute` for their meaning).
COLUMNS = ["buckling_load", "first_contact_dlA", "first_contact_FA", "n_transitions", "transitions",
           "lost_motion", "slip_row_dlA", "slip_FA", "pattern_at_protrusion", "transmission",
           "max_thrust", "max_thrust_dlA", "max_dlA", "max_dlB", "loop_area", "backlash",
           "work_A", "wall_work", "clamp_work", "energy_change", "snap_energy", "snaps", "energy_imbalance",
           "energy_imbalance_rel",
           "steps", "converged"]


def _f(v):
    return None if v is None else float(v)


def _slope(x, y):
    """Least-squares slope of y against x (None with fewer than two distinct x)."""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    if len(x) < 2 or np.ptp(x) <= 0.0:
        return None
    xm = x - x.mean()
    return float(np.dot(xm, y - y.mean()) / np.dot(xm, xm))


def compute(result_or_history, scene=None) -> dict:
    """Metrics of a run.

    ``result_or_history``: a :class:`~rodsim.result.Result`, or its ``history`` dict (column -> array,
    the columns of :data:`rodsim.result.HISTORY_COLUMNS`; ``dlA``, ``dlB``, ``FA``, ``pattern``,
    ``B_state``, ``energy``, ``work_A``, ``wall_work``, ``clamp_work`` are used). ``scene`` is optional
    (taken from the Result) and only used for its F_Bmax (``FBmax`` in the output).

    Returns (lengths in L, forces in EI/L^2, work in EI/L):

    * ``buckling_load``: F_A at the first load step. The rod is inextensible, so it stays straight and
      carries no load until it buckles: F_A(Delta_lA -> 0+) is the buckling load (the clamped-clamped
      elastica's 4 pi^2 for a rigid clamp; lower for an elastic clamp), unless B slips first (then the
      first-row F_A is F_Bmax and ``lost_motion`` is ~0).
    * ``first_contact_dlA``, ``first_contact_FA``: the first row with wall contact (pattern not ``none``).
    * ``transitions``: every change of contact pattern, ``[{step, dlA, FA, from, to}]`` (first row with
      the new label); ``n_transitions`` its length.
    * ``lost_motion`` (Delta_lA*): Delta_lA where B starts to slip outward (protrusion) on the first
      loading; ``None`` if it never does. The first slipping row k is at ``slip_row_dlA`` (an upper bound);
      the onset is estimated inside the step as Delta_lA_k - (Delta_lB_k - Delta_lB_{k-1}) / transmission
      (exact for a frozen shape). ``slip_FA``: F_A at row k.
    * ``pattern_at_protrusion``: the contact pattern at row k.
    * ``transmission``: d(Delta_lB)/d(Delta_lA) while B slips outward, the least-squares slope of
      Delta_lB against Delta_lA over the loading rows where B slips (``None`` with fewer than 2 rows).
    * ``max_thrust``: the largest F_A, at ``max_thrust_dlA``; ``max_dlA``, ``max_dlB`` the largest feeds.
    * ``loop_area``: the closed path integral of F_A dDelta_lA, np.trapezoid over the rows closed back
      to the first row: the work dissipated over the cycle (wall and clamp friction). ``None`` unless the
      run returns to its first row's Delta_lA (an unloading path).
    * ``backlash``: Delta_lA travelled on unloading, from the turn-around, before B moves back (the first
      unloading row with Delta_lB decreasing, onset estimated as for ``lost_motion``); ``None`` if B never
      moves back.
    * Energy balance over the path (the solver's cumulative columns at the last row): ``work_A`` (work
      done at A, trapezoidal rule over the load steps), ``wall_work`` and ``clamp_work`` (friction work at
      the walls and at B), ``energy_change`` (stored energy at the end minus 0 for the initial straight
      rod: bending, clamp springs, wall penalty, stick springs). Each step's work not accounted for,
      its work at A - friction work - stored energy change, is split by the history's ``jump`` flag:
      ``snap_energy`` sums it over the ``snaps`` flagged jumps (a jump between equilibrium branches
      releases stored energy that the quasi-static path does not follow: physics, the kinetic energy
      a snap dissipates; it also holds the trapezoidal rule's error over those steps);
      ``energy_imbalance`` sums it over every other step (the discretization's error: the trapezoidal
      rule of work_A, the solver's tolerance), and ``energy_imbalance_rel`` = energy_imbalance /
      work_A (``None`` when nothing was dissipated: |work_A|, the friction work and the snap energy
      below 1e-9 of the peak stored energy).
    * ``steps`` (rows), ``converged`` (every row converged).
    """
    history = getattr(result_or_history, "history", result_or_history)     # a Result, or its history
    scene = scene if scene is not None else getattr(result_or_history, "scene", None)
    dlA = np.asarray(history["dlA"], float)
    dlB = np.asarray(history["dlB"], float)
    FA = np.asarray(history["FA"], float)
    pattern = [str(p) for p in history["pattern"]]
    slipping = np.array([str(s) == "slipping" for s in history["B_state"]])
    n = len(dlA)
    if n == 0:
        raise ValueError("empty history: no load steps")
    steps = np.asarray(history["step"]) if "step" in history else np.arange(1, n + 1)
    dlA_prev = np.r_[0.0, dlA[:-1]]
    dlB_prev = np.r_[0.0, dlB[:-1]]
    loading = dlA > dlA_prev
    unloading = dlA < dlA_prev
    turn = int(np.argmax(dlA))

    out = {"buckling_load": float(FA[0])}

    contact = [k for k in range(n) if pattern[k] != "none"]
    out["first_contact_dlA"] = float(dlA[contact[0]]) if contact else None
    out["first_contact_FA"] = float(FA[contact[0]]) if contact else None
    trans = _transitions(steps, dlA, FA, pattern)
    out["transitions"] = trans
    out["n_transitions"] = len(trans)

    # B slipping outward on the first loading (up to the turn-around)
    out_rows = [k for k in range(turn + 1) if loading[k] and slipping[k] and dlB[k] > dlB_prev[k]]
    transmission = _slope(dlA[out_rows], dlB[out_rows]) if len(out_rows) >= 2 else None
    out["transmission"] = transmission
    if out_rows:
        k = out_rows[0]
        rate = transmission if transmission is not None and transmission > 0.05 else 1.0
        onset = dlA[k] - (dlB[k] - dlB_prev[k]) / rate
        out["lost_motion"] = float(min(max(onset, dlA_prev[k]), dlA[k]))
        out["slip_row_dlA"] = float(dlA[k])
        out["slip_FA"] = float(FA[k])
        out["pattern_at_protrusion"] = pattern[k]
    else:
        out["lost_motion"] = out["slip_row_dlA"] = out["slip_FA"] = out["pattern_at_protrusion"] = None

    kmax = int(np.argmax(FA))
    out["max_thrust"] = float(FA[kmax])
    out["max_thrust_dlA"] = float(dlA[kmax])
    out["max_dlA"] = float(dlA[turn])
    out["max_dlB"] = float(np.max(dlB))

    closed = n >= 2 and dlA[-1] <= dlA[0] + 1e-15
    if closed:
        out["loop_area"] = float(np.trapezoid(np.r_[FA, FA[0]], np.r_[dlA, dlA[0]]))
    else:
        out["loop_area"] = None

    back_rows = [k for k in range(turn + 1, n) if unloading[k] and dlB[k] < dlB_prev[k]]
    if back_rows:
        k = back_rows[0]
        run = [back_rows[0]]
        for j in back_rows[1:]:
            if j != run[-1] + 1:
                break
            run.append(j)
        rate = _slope(dlA[run], dlB[run]) if len(run) >= 2 else None
        rate = rate if rate is not None and rate > 0.05 else 1.0
        onset = dlA[k] + (dlB_prev[k] - dlB[k]) / rate
        onset = min(max(onset, dlA[k]), dlA_prev[k])
        out["backlash"] = float(dlA[turn] - onset)
    else:
        out["backlash"] = None

    out.update(_energy_balance(history))
    out["steps"] = n
    out["converged"] = bool(np.all(_flags(history["converged"]))) if "converged" in history else None
    if scene is not None:
        FBmax = scene.clamp.FBmax
        out["FBmax"] = FBmax if math.isfinite(FBmax) else math.inf
    return out


def _flags(column) -> np.ndarray:
    """A bool column as a bool array, whether from memory (bool) or from history.csv ("true"/"false")."""
    return np.char.lower(np.asarray(column).astype(str)) == "true"


def _energy_balance(history) -> dict:
    """The energy balance over the path (see :func:`compute`), the snaps apart."""
    work = np.asarray(history["work_A"], float)
    friction = np.asarray(history["wall_work"], float) + np.asarray(history["clamp_work"], float)
    energy = np.asarray(history["energy"], float)
    per_step = np.diff(np.r_[0.0, work - friction - energy])      # each step's work not accounted for
    jumps = _flags(history["jump"]) if "jump" in history else np.zeros(len(work), dtype=bool)
    snap = float(np.sum(per_step[jumps]))
    W, imbalance = float(work[-1]), float(np.sum(per_step[~jumps]))
    tiny = 1e-9 * max(float(np.max(np.abs(energy))), 1e-300)
    dissipated = abs(W) > tiny or float(friction[-1]) + snap > tiny
    return {"work_A": W, "wall_work": float(history["wall_work"][-1]), "clamp_work": float(history["clamp_work"][-1]),
            "energy_change": float(energy[-1]), "snap_energy": snap, "snaps": int(np.sum(jumps)),
            "energy_imbalance": imbalance,
            "energy_imbalance_rel": imbalance / W if dissipated and W != 0.0 else None}


def flatten(metrics: dict) -> dict:
    """The scalar columns of :data:`COLUMNS` (``transitions`` as ``"from>to@dlA;..."``)."""
    row = {}
    for key in COLUMNS:
        value = metrics.get(key)
        if key == "transitions" and value is not None:
            value = ";".join(f"{t['from']}>{t['to']}@{t['dlA']:.6g}" for t in value)
        row[key] = value
    return row
