"""Which branch a quasi-static run follows (model.md, 'Stability and more than one equilibrium').

Rigid clamp, frictionless walls, h = 0.05. Measured with the stability indicator (rodsim.stability):
the free and point-contact phases are stable, the margin falls to zero at the end of point contact,
the symmetric continuation is unstable against asymmetric perturbations, and a free run (which leaves
an unstable state along its unstable mode) jumps to one off-centre contact there, at every segment
count: physics, not an artifact of the mesh.
"""
import numpy as np
import pytest

import rodsim

from tests.helpers import SCENARIOS

H = 0.05


def _run(n, symmetry, feed_h2=3.6, steps=36):
    scene = rodsim.Scene(channel=rodsim.Channel(H), rod=rodsim.Rod(n),
                         loading=rodsim.Loading(feed=feed_h2 * H * H, steps=steps, unload=False),
                         solver=rodsim.Solver(symmetry=symmetry, stability=True))
    return rodsim.simulate(scene)


@pytest.fixture(scope="module")
def mirror101():
    return _run(101, "mirror")


def test_stability_along_the_symmetric_branch(mirror101):
    h = mirror101.history
    d = h["dlA"] / H ** 2
    free = h["pattern"] == "none"
    assert np.all(h["stability"][free] > 0.4)
    point = (d > 2.5) & (d < 2.95)
    s = h["stability"][point]
    assert np.all(s > 0.0) and np.all(np.diff(s) <= 1e-6), "point contact: stable, margin shrinking"
    beyond = d > 3.15
    assert np.all(h["stability"][beyond] < 0.0), "the symmetric continuation is unstable"
    assert np.all(h["asymmetry"] < 1e-9)


@pytest.mark.parametrize("n", [101, 201])
def test_free_run_leaves_the_symmetric_branch_at_every_mesh(n):
    r = _run(n, "none")
    h = r.history
    jumps = r.solver_stats["jumps"]
    assert len(jumps) >= 1
    d_jump = jumps[0]["dlA"] / H ** 2
    print(f"n={n}: jump at {d_jump:.2f} h^2, F_A {jumps[0]['FA_before']:.1f} -> {jumps[0]['FA_after']:.1f}")
    assert 2.85 <= d_jump <= 3.1          # the end of point contact (elastica: 2.995 h^2)
    after = h["dlA"] / H ** 2 > d_jump
    assert np.all(h["asymmetry"][after] > 0.1)
    assert np.all(h["stability"][after] > 0.0), "the off-centre state is stable"
    assert np.all(h["FA"][after] < jumps[0]["FA_before"])


def test_with_sliding_friction_the_indicator_flags_no_stable_state():
    """mu1 = 0.3 (scenarios/rolling_sliding_point.toml): the sliding contact makes the stiffness
    non-symmetric, and its symmetric part has negative eigenvalues on stable sliding states (states the
    relaxation returns to when kicked), so it would flag false jumps. The indicator is the lowest real part of the
    non-symmetric problem: positive along the symmetric sliding contact, falling towards the end of
    point contact, positive again on the off-centre branch; the run takes the one jump a run without
    the indicator takes, at the same step, with the same curve."""
    scene = rodsim.load_scenario(SCENARIOS / "rolling_sliding_point.toml")
    plain = rodsim.simulate(scene.with_(**{"solver.stability": False}))
    r = rodsim.simulate(scene.with_(**{"solver.stability": True}))
    s = r.history["stability"]
    assert np.nanmin(s) > 0.0
    assert [j["step"] for j in r.solver_stats["jumps"]] == [j["step"] for j in plain.solver_stats["jumps"]]
    np.testing.assert_allclose(r.history["FA"], plain.history["FA"], rtol=1e-7)
    d = r.history["dlA"] / H ** 2
    point = (r.history["pattern"] != "none") & (d < 2.95)
    assert np.all(np.diff(s[point]) < 0), "the margin shrinks towards the end of point contact"


def _fd_stiffness(q, l, p, xref, tprev, step=1e-7):
    """-dQ/dq by central differences of the generalized forces: the exact tangent stiffness's reference."""
    from rodsim.kernels.forces import generalized_forces, work_arrays
    n = p.n

    def forces(qq):
        work, Q = work_arrays(n), np.empty(n + 1)
        generalized_forces(qq, l, p, xref, tprev, work, Q)
        return Q, work.ycon
    K = np.empty((n + 1, n + 1))
    for i in range(n + 1):
        dq = np.zeros(n + 1)
        dq[i] = step
        K[:, i] = -(forces(q + dq)[0] - forces(q - dq)[0]) / (2 * step)
    return K, forces(q)[1]


@pytest.mark.parametrize("name", ["default", "secondary_buckling", "rolling_sliding_point"])
def test_the_indicator_is_the_finite_difference_one(monkeypatch, name):
    """The dense indicator takes the exact tangent stiffness (kernels.stiffness); with the Hessian
    by finite differences of the generalized forces instead (two force evaluations per unknown) every
    step's indicator agrees to far below the neutral band rodsim.solver.UNSTABLE_TOL (1e-5) and the
    runs are the same: free, point contact, off-centre branch and unloading (default), both walls
    (secondary_buckling), sliding friction, whose tangent is non-symmetric (rolling_sliding_point)."""
    import rodsim.solver as solver
    import rodsim.stability as st
    from rodsim.solver import UNSTABLE_TOL
    scene = rodsim.load_scenario(SCENARIOS / f"{name}.toml").with_(**{"solver.stability": True})
    monkeypatch.setattr(solver, "stability_margin", st.dense_margin)
    exact = rodsim.simulate(scene).history
    monkeypatch.setattr(st, "tangent_stiffness", _fd_stiffness)
    fd = rodsim.simulate(scene).history
    assert list(fd["pattern"]) == list(exact["pattern"])
    ok = np.isfinite(exact["stability"])
    assert np.array_equal(ok, np.isfinite(fd["stability"])) and ok.sum() > 20
    gap = np.max(np.abs(exact["stability"][ok] - fd["stability"][ok]))
    print(f"{name}: largest indicator difference {gap:.1e}")
    assert gap < 1e-2 * UNSTABLE_TOL
    np.testing.assert_allclose(exact["FA"], fd["FA"], rtol=1e-7, atol=1e-9)


def _indicator_calls(monkeypatch):
    """Record (fast, dense) for every indicator call of the runs that follow (the run takes the fast one)."""
    import rodsim.solver as solver
    import rodsim.stability as st
    calls = []

    def both(q, l, p, xref, tprev, mu_x, mu_y, mode=False):
        fast = st.stability_margin(q, l, p, xref, tprev, mu_x, mu_y, mode=True)
        dense = st.dense_margin(q, l, p, xref, tprev, mu_x, mu_y, mode=True)
        calls.append((fast, dense))
        return fast if mode else fast[0]

    monkeypatch.setattr(solver, "stability_margin", both)
    return calls


def _assert_same_indicator(calls):
    """Values within the fast path's certificate (EIG_TOL) plus the dense solver's round-off; the
    modes of the unstable states (the ones kicked along) within what an eigenvalue certified to EIG_TOL
    bounds, sqrt(EIG_TOL / gap), for a gap to the next eigenvalue of at least 1e-2."""
    from rodsim.kernels.spectrum import EIG_TOL
    fast = np.array([f[0] for f, _ in calls])
    dense = np.array([d[0] for _, d in calls])
    assert len(calls) > 20
    np.testing.assert_allclose(fast, dense, rtol=0, atol=10 * EIG_TOL * max(1.0, np.abs(dense).max()))
    for (lam, mode), (_, ref) in calls:
        if lam < 0.0:
            np.testing.assert_allclose(mode, ref, rtol=0, atol=np.sqrt(EIG_TOL / 1e-2))


@pytest.mark.parametrize("path", sorted(SCENARIOS.glob("*.toml")), ids=lambda p: p.stem)
def test_the_fast_indicator_is_the_dense_one_on_every_scenario(monkeypatch, path):
    """kernels.spectrum's O(n) indicator against the dense eigenproblem at every call of the scenario
    run with the indicator on, and the run the same as with the dense indicator (jump steps, patterns,
    curves)."""
    import rodsim.solver as solver
    import rodsim.stability as st
    scene = rodsim.load_scenario(path).with_(**{"solver.stability": True})
    calls = _indicator_calls(monkeypatch)
    fast = rodsim.simulate(scene)
    _assert_same_indicator(calls)
    monkeypatch.setattr(solver, "stability_margin", st.dense_margin)
    dense = rodsim.simulate(scene)
    assert fast.solver_stats["jumps"] == dense.solver_stats["jumps"]
    assert list(fast.history["pattern"]) == list(dense.history["pattern"])
    np.testing.assert_allclose(fast.history["FA"], dense.history["FA"], rtol=1e-9, atol=1e-9)


def test_the_fast_indicator_is_the_dense_one_on_unstable_states(monkeypatch):
    """The mirror-restricted run holds the symmetric branch past its pitchfork: negative indicators
    (the certified shift below lambda_min), their modes, and the Morse index's neighbourhood."""
    calls = _indicator_calls(monkeypatch)
    _run(101, "mirror")
    assert sum(f[0] < -1e-3 for f, _ in calls) >= 5
    _assert_same_indicator(calls)
