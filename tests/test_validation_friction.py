"""The simulator against the elastica with wall friction in point contact (issue 3).

Rigid clamp, B stuck, h = 0.05, feed 2.8 h^2, load then unload, N = 201, mu1 in {0.1, 0.2}; and the
elastic clamp alpha = 1000, beta = 10 (that of scenarios/elastic_clamp.toml: off-centre contact at
x ~ 0.54) with mu1 = 0.2, same checks (test_friction_elastic_clamp).
The elastica (rodsim.theory, tracked by return mapping on the slip of the material at the contact)
slides from first contact on (a rolling contact would need |f|/N ~ 2.2 at h = 0.05), sticks
(rolls) after the turn-around until f has reversed from +mu N to -mu N, and slides back.
Checked: F_A within 2% on the loading and unloading branches (56 steps per half-cycle) and the
unloading rolling -> rolling+sliding switch within 5% in Delta_lA: the rolling range is shorter
than one of those steps, so the switch is read from the labels of a run with 10x finer steps
(the regularized stick spring at its default stiffness resolves it; no refinement was needed).
"""
import numpy as np
import pytest

import rodsim
from rodsim.theory import elastica_curve

H = 0.05
FEED = 2.8 * H * H


def _sim(mu, steps, alpha=np.inf, beta=np.inf):
    scene = rodsim.Scene(channel=rodsim.Channel(H), rod=rodsim.Rod(201), walls=rodsim.Walls(mu=mu),
                         clamp=rodsim.Clamp(alpha=alpha, beta=beta),
                         loading=rodsim.Loading(feed=FEED, steps=steps, unload=True))
    return rodsim.simulate(scene)


def _sim_switch(r):
    """Delta_lA of the unloading rolling -> sliding switch from the simulator's labels: midway between
    the last rolling_point step after the turn-around and the first sliding step after it."""
    d, pat = np.asarray(r.history["dlA"]), np.asarray(r.history["pattern"])
    k = int(np.argmax(d))
    roll = [j for j in range(k + 1, d.size) if pat[j] == "rolling_point"]
    assert roll, "no rolling step after the turn-around"
    j = roll[-1]
    assert pat[j + 1] == "rolling_sliding_point"
    return 0.5 * (d[j] + d[j + 1])


@pytest.mark.parametrize("mu", [0.1, pytest.param(0.2, marks=pytest.mark.slow)])
def test_friction_branches_and_stick_slip_switch(mu):
    r = _sim(mu, 56)
    d = np.asarray(r.history["dlA"])
    th = elastica_curve(H, d, mu1=mu)
    k = int(np.argmax(d))
    fa = np.asarray(r.history["FA"])
    load = np.abs(fa[1:k + 1] / th.FA[1:k + 1] - 1.0)  # dlA = 0 (F = 0) at both ends left out
    unload = np.abs(fa[k + 1:-1] / th.FA[k + 1:-1] - 1.0)
    print(f"mu1={mu}: max F_A error loading {load.max():.2e}, unloading {unload.max():.2e}")
    assert load.max() < 0.02 and unload.max() < 0.02
    # friction sum and slip direction: F_A - F_B = f, + while loading, - while sliding back
    pat = np.asarray(r.history["pattern"])
    f_sim = np.asarray(r.history["FA"]) - np.asarray(r.history["FB"])
    both = (pat == "rolling_sliding_point") & (th.pattern == "rolling_sliding_point")
    assert both.sum() > 6
    assert np.all(np.sign(f_sim[both]) == np.sign(th.friction[both]))
    assert np.max(np.abs(f_sim[both] - th.friction[both])) < 0.02 * np.max(np.abs(th.friction))
    # first contact: both slide at once
    assert th.transition("first_contact")["to"] == "rolling_sliding_point"
    first = int(np.argmax(pat != "none"))
    assert pat[first] == "rolling_sliding_point"
    # rolling -> rolling+sliding after the turn-around
    d_th = th.transition("stick_to_slip")["dlA"]
    d_sim = _sim_switch(_sim(mu, 560))
    print(f"stick->slip: theory {d_th / H**2:.4f} h^2, simulator {d_sim / H**2:.4f} h^2")
    assert abs(d_sim / d_th - 1.0) < 0.05


@pytest.mark.parametrize("alpha, beta", [(1000.0, 10.0)])
def test_friction_elastic_clamp(alpha, beta):
    """Elastic clamp, B stuck, mu1 = 0.2: the contact slides from first contact on (the stick branch
    would need |f|/N ~ 6 there), rolls after the turn-around for only ~0.013 h^2 (stiffer in f than
    with the rigid clamp), then slides back."""
    mu = 0.2
    r = _sim(mu, 56, alpha, beta)
    d = np.asarray(r.history["dlA"])
    th = elastica_curve(H, d, alpha, beta, mu1=mu)
    k = int(np.argmax(d))
    fa = np.asarray(r.history["FA"])
    load = np.abs(fa[1:k + 1] / th.FA[1:k + 1] - 1.0)
    unload = np.abs(fa[k + 1:-1] / th.FA[k + 1:-1] - 1.0)
    print(f"alpha={alpha}, beta={beta}, mu1={mu}: max F_A error loading {load.max():.2e}, "
          f"unloading {unload.max():.2e}")
    assert load.max() < 0.02 and unload.max() < 0.02
    pat = np.asarray(r.history["pattern"])
    f_sim = fa - np.asarray(r.history["FB"])
    both = (pat == "rolling_sliding_point") & (th.pattern == "rolling_sliding_point")
    assert both.sum() > 6
    assert np.all(np.sign(f_sim[both]) == np.sign(th.friction[both]))
    assert np.max(np.abs(f_sim[both] - th.friction[both])) < 0.02 * np.max(np.abs(th.friction))
    assert np.all(np.abs(th.contact_x[both, 0] - 0.5) > 0.02)  # off-centre contact
    assert th.transition("first_contact")["to"] == "rolling_sliding_point"
    assert pat[int(np.argmax(pat != "none"))] == "rolling_sliding_point"
    d_th = th.transition("stick_to_slip")["dlA"]
    d_sim = _sim_switch(_sim(mu, 560, alpha, beta))
    print(f"stick->slip: theory {d_th / H**2:.4f} h^2, simulator {d_sim / H**2:.4f} h^2 "
          f"(rolling range {(FEED - d_th) / H**2:.4f} against {(FEED - d_sim) / H**2:.4f} h^2)")
    assert abs(d_sim / d_th - 1.0) < 0.05
