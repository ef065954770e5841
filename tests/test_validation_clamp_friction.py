"""The simulator against the elastica with wall friction and a slipping clamp B (issue 3).

h = 0.05, N = 201, load then unload; the clamp's capacity F_Bmax = 2 mu_B F1 lies between F_B at
first contact and at the end of point contact, so B starts to slip during point contact. The
elastica (rodsim.theory: return mapping on the slip of the contact material and on the slip of B)
then has a frozen shape: the sliding contact (f = +mu1 N) and F_B = F_Bmax fix the state, F_A stays
at F_Bmax + mu1 N and Delta_lB grows one to one with Delta_lA. On unloading B sticks at once, the
contact rolls, slides back, leaves the wall, and the straight rod is finally pulled back in
(F_A = -F_Bmax). Checked: F_A at every step and Delta_lB within 2% (Delta_lB relative to its
largest value: it starts from 0), and the Delta_lA at which B starts to slip within 2%.
"""
import numpy as np
import pytest

import rodsim
from rodsim.theory import elastica_curve

H = 0.05

SCENES = [  # (alpha, beta, mu1, F_Bmax, feed in h^2, steps)
    (np.inf, np.inf, 0.2, 100.0, 3.0, 60),
    (1000.0, 10.0, 0.1, 60.0, 2.8, 56),
]


@pytest.mark.parametrize("alpha, beta, mu, FBmax, feed, steps", SCENES)
def test_slipping_clamp_with_wall_friction(alpha, beta, mu, FBmax, feed, steps):
    scene = rodsim.Scene(channel=rodsim.Channel(H), rod=rodsim.Rod(201), walls=rodsim.Walls(mu=mu),
                         clamp=rodsim.Clamp(alpha=alpha, beta=beta, preload=FBmax / 2, mu=1.0),
                         loading=rodsim.Loading(feed=feed * H * H, steps=steps, unload=True))
    assert scene.clamp.FBmax == pytest.approx(FBmax)
    r = rodsim.simulate(scene)
    d = np.asarray(r.history["dlA"])
    th = elastica_curve(H, d, alpha, beta, mu1=mu, FBmax=FBmax)
    fa, dlB = np.asarray(r.history["FA"]), np.asarray(r.history["dlB"])
    err_FA = np.abs(fa / th.FA - 1.0)
    err_dlB = np.max(np.abs(dlB - th.dlB)) / np.max(th.dlB)
    k = int(np.argmax(d))
    sim_B = np.asarray(r.history["B_state"])
    pat = np.asarray(r.history["pattern"])
    out = np.flatnonzero((sim_B == "slipping") & (pat != "none"))
    onset_sim = float(np.median(d[out] - dlB[out]))  # frozen shape: dlA - dlB = the onset's dlA
    onset_th = th.transition("protrusion")["dlA"]
    print(f"alpha={alpha}, beta={beta}, mu1={mu}, F_Bmax={FBmax}: max F_A error loading "
          f"{err_FA[:k + 1].max():.2e}, unloading {err_FA[k + 1:].max():.2e}; Delta_lB error "
          f"{err_dlB:.2e} of max {np.max(th.dlB) / H**2:.4f} h^2; slip onset theory {onset_th / H**2:.4f} h^2, "
          f"simulator {onset_sim / H**2:.4f} h^2; F_A while slipping theory {th.FA[out].mean():.4f}, "
          f"simulator {fa[out].mean():.4f}")
    # B slips during point contact, in both, on the loading branch only (then pulled in, straight)
    assert out.size >= 3 and np.all(out <= k) and np.all(th.B_state[out] == "slipping")
    assert np.all(th.pattern[out] == "rolling_sliding_point") and np.all(pat[out] == "rolling_sliding_point")
    assert np.all(sim_B[th.B_state == "stuck"] == "stuck")
    np.testing.assert_allclose(np.asarray(r.history["FB"])[out], FBmax, rtol=1e-5)
    assert err_FA.max() < 0.02
    assert err_dlB < 0.02
    assert abs(onset_sim / onset_th - 1.0) < 0.02
    # the friction sum while B slips: f = F_A - F_Bmax = +mu1 N in the theory (contact slides toward B)
    f_sim = fa[out] - FBmax
    assert np.all(f_sim > 0)
    assert np.max(np.abs(f_sim - th.friction[out])) < 0.02 * np.max(th.friction[out])
    # pulled back in at the end: straight, F_A = -F_Bmax, Delta_lB = Delta_lA
    assert sim_B[-1] == th.B_state[-1] == "slipping" and fa[-1] == pytest.approx(-FBmax)
    assert dlB[-1] == pytest.approx(0.0, abs=1e-12) and th.dlB[-1] == 0.0
