"""The simulator against the elastica branches beyond the symmetric path (rodsim.theory.branches):
rigid clamp, frictionless walls, h = 0.05, the default scenario's load cycle (5 h^2 in 100 steps
and back), stability indicator off (tests/helpers.scene).

(i) Mirror-restricted run (solver.symmetry = "mirror") past the point-to-line transition e_tr
    against the half-span branch (a).
(ii) Free run on its asymmetric part, loading and unloading, against the asymmetric branch (b) on
    the side (x_c or 1 - x_c) the run took, read from its recorded contact forces; it must leave
    the symmetric path just past e_tr and drop off (b) in the load step that contains its fold.

The tolerances are the errors measured here (MEASURED, one place) times a margin (MARGIN); after a
change to the simulator (the wall-contact model, say) re-measure with
``python tests/test_validation_branches.py [N ...]`` and update MEASURED. N = 400 is behind the
``slow`` marker.
"""
import functools
import sys

import numpy as np
import pytest

import rodsim
from rodsim.theory import elastica_curve
from rodsim.theory import branches as br

from tests.helpers import scene

H = 0.05
STEP = 0.05 * H**2  # load step of the default cycle
ASYMMETRIC = 0.1  # history "asymmetry" (max |y - y mirrored| / h) above which a step is off the symmetric path
KINK = STEP  # (a) is compared from e_tr + KINK on: see _half_span_errors
FAR = 4.0 * H**2  # (a) far from the transition (its convergence order is fitted there)
#: Measured max |F_A / F_A,theory - 1| (x_c: max |x_c - x_c,theory|) per segment count, with the
#: scene's settings (wall contact at the rod's fillet extrema, walls.stiffness 1e7, solver.tol 1e-7,
#: the bending energy's dispersion correction on, the default): half_span_FA over dlA >= e_tr + KINK,
#: half_span_FA_far over dlA >= FAR, asymmetric_* over the free run's asymmetric steps (loading and
#: unloading), after_drop_FA on the first step after it drops off (b) while unloading (symmetric
#: point contact, against elastica_curve). after_drop_FA and asymmetric_* at N >= 200 sit at the wall
#: penalty's floor (D / walls.stiffness ~ 3e-4, rodsim.accuracy).
MEASURED = {
    "half_span_FA": {100: 2.60e-3, 200: 6.68e-4, 400: 1.68e-4},
    "half_span_FA_far": {100: 6.17e-4, 200: 1.53e-4, 400: 3.75e-5},
    "asymmetric_FA": {100: 1.28e-3, 200: 2.68e-4, 400: 1.98e-4},
    "asymmetric_xc": {100: 1.06e-4, 200: 7.53e-5, 400: 8.06e-5},
    "after_drop_FA": {100: 7.28e-5, 200: 1.96e-4, 400: 2.54e-4},
}
#: The runs are deterministic; the margin covers floating-point differences between platforms: 25%.
MARGIN = {key: 1.25 for key in MEASURED}
#: Required orders (fit of log error against log 1/N): both errors come from a second-order scheme
#: (the correction cancels the bending's O(ds^2) error, not the contact's), so >= 1.5. asymmetric_FA
#: is fitted over N = 100-200 only: at N = 400 it is at the wall penalty's floor, reached on unloading
#: next to the fold, where F_A is steepest.
MIN_ORDER = {"half_span_FA_far": 1.5, "asymmetric_FA": 1.5}
FIRST_OFF_SYMMETRIC = 3 * STEP  # the free run leaves the symmetric path within this past e_tr


def tolerance(key, n):
    return MEASURED[key][n] * MARGIN[key]


@functools.lru_cache(maxsize=None)
def _run(n, symmetry):
    sc = scene(**{"rod.segments": n, "solver.symmetry": symmetry})
    assert sc.channel.h == H and sc.loading.feed == pytest.approx(5 * H**2) and sc.loading.steps == 100
    return rodsim.simulate(sc)


@functools.lru_cache(maxsize=None)
def _branches():
    return {1: br.AsymmetricBranch(H, 1), -1: br.AsymmetricBranch(H, -1)}, br.HalfSpanBranch(H)


def _contacts(r):
    """Contact abscissa (normal-force weighted mean of the contact points) and total normal force
    per step; nan where there is no single contact region."""
    N = r.shapes["normal_force"]
    tot = N.sum(axis=1)
    one = (r.history["n_regions"] == 1) & (tot > 0)
    xc = np.where(one, (N * r.shapes["contact_x"]).sum(axis=1) / np.where(tot > 0, tot, 1.0), np.nan)
    return xc, np.where(one, tot, np.nan)


def _theory(d, curve):
    """A theory curve on the distinct feeds of d, mapped back onto d (unloading repeats loading)."""
    u, inv = np.unique(d, return_inverse=True)
    return curve(u), inv


def _half_span_errors(n):
    """Mirror run against (a) for dlA >= e_tr + KINK. Within one load step of e_tr the error
    measures the shift of the discrete rod's own transition, not the branch: F_A changes slope
    there from +106 to -1.3 (EI/L^2 per h^2), so a shift of the discrete e_tr by 0.003 h^2 alone
    gives 0.2%. Steps the run spends in line contact, if any, are compared with the line contact."""
    r = _run(n, "mirror")
    d, fa, pat = r.history["dlA"], r.history["FA"], r.history["pattern"]
    half = _branches()[1]
    on = d >= half.e_tr + KINK
    line = on & np.char.endswith(pat.astype(str), "_line")
    a = on & ~line
    th, inv = _theory(d[a], lambda u: br.half_span_curve(H, u))
    err = np.abs(fa[a] / th.FA[inv] - 1)
    out = {"half_span_FA": np.max(err), "half_span_FA_far": np.max(err[d[a] >= FAR]),
           "half_span_steps": int(a.sum()), "line_steps": int(line.sum())}
    if line.any():
        out["line_FA"] = np.max(np.abs(fa[line] / elastica_curve(H, d[line]).FA - 1))
    out["asymmetry"] = float(np.max(r.history["asymmetry"]))
    return out


def _asymmetric_errors(n):
    """Free run on its asymmetric steps against (b) on the side it took."""
    r = _run(n, "none")
    h = r.history
    d, fa = h["dlA"], h["FA"]
    xc, N = _contacts(r)
    off = h["asymmetry"] > ASYMMETRIC
    assert np.all(np.isfinite(xc[off])), "an asymmetric step without a single contact region"
    sides = np.unique(np.sign(xc[off] - 0.5))
    assert sides.size == 1, f"the run changed sides: {sides}"
    side = int(sides[0])
    asym, half = _branches()
    b = asym[side]
    th, inv = _theory(d[off], lambda u: br.asymmetric_curve(H, u, side=side, branch=b))
    err = fa[off] / th.FA[inv] - 1
    dx = xc[off] - th.contact_x[inv, 0]
    k = np.flatnonzero(off)
    loading = k < d.size // 2
    i_last = k[~loading][-1]  # last asymmetric step on unloading
    return {"asymmetric_FA": np.max(np.abs(err)), "asymmetric_xc": np.max(np.abs(dx)),
            "asymmetric_FA_load": np.max(np.abs(err[loading])), "asymmetric_FA_unload": np.max(np.abs(err[~loading])),
            "asymmetric_N": np.max(np.abs(N[off] / th.contact_N[inv, 0] - 1)),
            "side": side, "e_fold_h2": b.e_fold / H**2, "e_tr_h2": half.e_tr / H**2,
            "first_off_h2": d[k[loading][0]] / H**2, "last_on_unloading_h2": d[i_last] / H**2,
            "after_drop_h2": d[i_last + 1] / H**2,
            "after_drop_asymmetry": h["asymmetry"][i_last + 1], "after_drop_pattern": h["pattern"][i_last + 1],
            "after_drop_FA": abs(fa[i_last + 1] / elastica_curve(H, [d[i_last + 1]]).FA[0] - 1),
            "steps": int(off.sum())}


def measure(n):
    return {**_half_span_errors(n), **_asymmetric_errors(n)}


def _order(key, counts):
    err = np.array([measure(n)[key] for n in counts])
    return np.polyfit(np.log(1.0 / np.asarray(counts)), np.log(err), 1)[0]


def _check(n):
    m = measure(n)
    print(f"N = {n}: " + ", ".join(f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}" for k, v in m.items()))
    for key in MEASURED:
        assert m[key] <= tolerance(key, n), f"{key} at N = {n}: {m[key]:.3e} > {tolerance(key, n):.3e}"
    assert m["asymmetry"] < 1e-9  # the mirror restriction holds
    assert m.get("line_FA", 0.0) < 1e-3  # where the mirror run is in line contact, it is on it
    # the free run leaves the symmetric path once the point contact has ended ...
    assert m["e_tr_h2"] < m["first_off_h2"] <= m["e_tr_h2"] + FIRST_OFF_SYMMETRIC / H**2
    # ... and drops off the asymmetric branch in the unloading step that contains its fold
    assert m["after_drop_h2"] < m["e_fold_h2"] <= m["last_on_unloading_h2"]
    # onto the symmetric point contact (not the free rod)
    assert m["after_drop_asymmetry"] < ASYMMETRIC and m["after_drop_pattern"] != "none"
    return m


@pytest.mark.parametrize("n", [100, pytest.param(200, marks=pytest.mark.slow)])
def test_branches_followed(n):
    _check(n)


def test_convergence_order():
    for key in MIN_ORDER:
        order = _order(key, [100, 200])
        print(f"{key}: observed order {order:.2f} (N = 100, 200)")
        assert order >= MIN_ORDER[key]


@pytest.mark.slow
def test_branches_followed_fine_mesh():
    _check(400)
    for key in MIN_ORDER:   # (b) at N = 400 is at the wall penalty's floor (see MIN_ORDER)
        order = _order(key, [100, 200, 400] if key == "half_span_FA_far" else [100, 200])
        print(f"{key}: observed order {order:.2f}")
        assert order >= MIN_ORDER[key]


if __name__ == "__main__":  # re-measure: python tests/test_validation_branches.py [N ...]
    for n in [int(a) for a in sys.argv[1:]] or [100, 200, 400]:
        print(n, {k: (float(v) if isinstance(v, (float, np.floating)) else v) for k, v in measure(n).items()})
