"""The simulator against the independent exact elastica (rodsim.theory), issue 3.

The discrete rod follows the elastica along free buckling and point contact; the convergence test
fits the observed order in the segment length. Beyond the end of point contact the symmetric path
bifurcates (docs/branches.md), so the comparison stops at 2.8 h^2 for the rigid clamp.
The full sweep (more segment counts, refined penalty) is marked slow: ``pytest -m slow``.
"""
import numpy as np
import pytest

import rodsim
from rodsim.theory import buckling_load, elastica_curve


def _der(h, n, feed_h2, steps, mirror=True, **clamp):
    scene = rodsim.Scene(channel=rodsim.Channel(h), rod=rodsim.Rod(n), clamp=rodsim.Clamp(**clamp),
                         loading=rodsim.Loading(feed=feed_h2 * h * h, steps=steps, unload=False),
                         solver=rodsim.Solver(symmetry="mirror" if mirror else "none", tol=3e-8),
                         contact=rodsim.Contact.for_segments(n))
    return rodsim.simulate(scene)


def _first_contact(result, h):
    """Delta_lA where the free buckle first reaches a wall: the free branch's amplitude squared grows
    linearly with Delta_lA, so extrapolate max|y|^2 from the last two free load steps to h^2."""
    ymax = np.max(np.abs(result.shapes["y"]), axis=1)
    k = int(np.argmax(result.history["pattern"] != "none"))
    (d0, d1), (a0, a1) = result.history["dlA"][k - 2:k], ymax[k - 2:k] ** 2
    (f0, f1) = result.history["FA"][k - 2:k]
    d_c = d1 + (h * h - a1) * (d1 - d0) / (a1 - a0)
    return d_c, f1 + (f1 - f0) * (d_c - d1) / (d1 - d0)


@pytest.mark.parametrize("h", [0.01, 0.05, 0.1])
def test_rigid_clamp_curve_and_first_contact(h):
    """N = 200: F_A within 0.3% of the elastica along free buckling and point contact; first contact
    within 1% in Delta_lA and in F_A."""
    r = _der(h, 200, 2.8, 56)
    th = elastica_curve(h, r.history["dlA"])
    err = np.abs(r.history["FA"] / th.FA - 1.0)
    print(f"h={h}: max |F_A/F_A,elastica - 1| = {err.max():.2e}")
    assert err.max() < 3e-3
    t_th = th.transitions[0]
    d_c, f_c = _first_contact(r, h)
    print(f"first contact: DER {d_c / h**2:.4f} h^2, {f_c:.3f}; elastica {t_th['dlA'] / h**2:.4f} h^2, {t_th['FA']:.3f}")
    assert abs(d_c / t_th["dlA"] - 1.0) < 0.01
    assert abs(f_c / t_th["FA"] - 1.0) < 0.01


@pytest.mark.parametrize("alpha, beta", [pytest.param(500.0, 20.0, marks=pytest.mark.slow), (200.0, 50.0), (np.inf, 5.0)])
def test_elastic_clamp_buckling_load_and_curve(alpha, beta):
    """Elastic clamp: the buckling load (linear characteristic equation) and F_A through first contact
    and along the off-centre point contact."""
    h = 0.05
    r = _der(h, 200, 2.8, 56, mirror=False, alpha=alpha, beta=beta)
    assert r.history["FA"][0] == pytest.approx(buckling_load(alpha, beta), rel=2e-3)
    d, fa = r.history["dlA"], r.history["FA"]
    th = elastica_curve(h, d, alpha=alpha, beta=beta)
    assert np.all(np.isfinite(th.FA))
    # distance to the theory curve: within 0.3% in F_A at the same Delta_lA, or (where the curve is
    # steep, just after contact) the theory curve passes the point within 0.3% in Delta_lA
    lo = elastica_curve(h, d * (1 - 3e-3), alpha=alpha, beta=beta).FA
    hi = elastica_curve(h, d * (1 + 3e-3), alpha=alpha, beta=beta).FA
    close = (np.abs(fa / th.FA - 1.0) < 3e-3) | ((np.minimum(lo, hi) <= fa) & (fa <= np.maximum(lo, hi)))
    print(f"alpha={alpha}, beta={beta}: max F_A error {np.max(np.abs(fa / th.FA - 1)):.2e}, "
          f"off the curve at {np.count_nonzero(~close)} of {close.size} steps")
    assert close.all()
    assert "rolling_point" in set(r.history["pattern"])


def _errors(h, segment_counts):
    out = []
    for n in segment_counts:
        scene_err = _der(h, n, 2.8, 28)
        th = elastica_curve(h, scene_err.history["dlA"])
        out.append(np.max(np.abs(scene_err.history["FA"] / th.FA - 1.0)))
    return np.array(out)


def test_convergence_order_in_segment_length():
    """Error in F_A (max over free buckling and point contact, h = 0.05) against segment length:
    observed order >= 1.5 (the scheme is second order; the penalty and the tolerance set a floor
    near 3e-4 that the slow study shows)."""
    counts = np.array([50, 100, 200])
    err = _errors(0.05, counts)
    order = np.polyfit(np.log(1.0 / counts), np.log(err), 1)[0]
    print(f"errors {err}, observed order {order:.2f}")
    assert order >= 1.5


@pytest.mark.slow
def test_convergence_study_full():
    counts = np.array([25, 50, 100, 200, 400])
    err = _errors(0.05, counts)
    order = np.polyfit(np.log(1.0 / counts), np.log(err), 1)[0]
    print(f"errors {err}, observed order {order:.2f}")
    assert order >= 1.5
