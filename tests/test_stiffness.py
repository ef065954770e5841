"""The tangent stiffness's structure (kernels.stiffness): its band in the node heights and its
low-rank friction rows are the dense matrix, and Newton's banded KKT solve takes the dense solve's
iterates."""
import numpy as np
import pytest

import rodsim
import rodsim.solver as solver
from rodsim.kernels import newton as newton_kernels
from rodsim.kernels.forces import DISPERSION, friction_history, generalized_forces, work_arrays
from rodsim.kernels.params import RodParams
from rodsim.kernels.stiffness import WZ, dense_diagonal, height_band, stiffness, structured_stiffness

from tests.helpers import scene

N = 40


def _wavy_state(mu, rigid, dispersion):
    """The shape of test_newton's derivative test: contacts, dips, stuck and slipping friction."""
    rng = np.random.default_rng(1)
    p = RodParams(N, 0.008, 1e5, 3e4, mu, 50.0, 7.0, rigid, rigid, 1.0, dispersion)
    l = 1.01
    s = (np.arange(N) + 0.5) / N
    q = np.append(0.3 * np.sin(10 * np.pi * s) + 0.2 * np.sin(40 * np.pi * s + 0.3), 0.0 if rigid else 0.05)
    xref = np.linspace(0.0, l, N + 1) + rng.normal(0.0, 1e-3, N + 1)
    tprev = rng.normal(0.0, 0.05, N + 1)
    work = work_arrays(N)
    generalized_forces(q, l, p, xref, tprev, work, np.empty(N + 1))
    return q, l, p, xref, tprev, work


@pytest.mark.parametrize("mu, rigid, dispersion", [(0.0, True, 0.0), (0.3, True, DISPERSION),
                                                (0.3, False, DISPERSION), (0.0, False, 0.0)])
def test_the_height_band_and_friction_rows_are_the_dense_stiffness(mu, rigid, dispersion):
    q, l, p, xref, tprev, work = _wavy_state(mu, rigid, dispersion)
    cs = work[3]
    if mu > 0:
        assert 0 < np.sum(work[10]) < np.sum(work[6] > 0), "stuck and slipping contacts"
    K = stiffness(q, l, p, xref, tprev, work)
    parts = structured_stiffness(q, l, p, work[6] != 0.0, work, friction_history(p, xref, tprev)[0])
    diag = np.empty(N + 1)
    dense_diagonal(parts, N, l / N, cs, diag)
    np.testing.assert_allclose(diag, np.diag(K), rtol=0, atol=1e-13 * np.abs(K).max())
    Kz, Uz, Vz = height_band(parts, N, l / N, cs, p.rigid_rot)
    B = sum(np.diag(Kz[d:, d], -d) + (np.diag(Kz[d:, d], d) if d else 0.0) for d in range(WZ + 1))
    ds = l / N
    E = np.diag(np.r_[1.0 / (ds * cs), 1.0]) - np.diag(np.r_[1.0 / (ds * cs[1:]), 0.0], -1)
    ref = E.T @ K @ E
    if rigid:     # theta_B is no unknown
        ref[N, :] = ref[:, N] = 0.0
        ref[N, N] = 1.0
    np.testing.assert_allclose(B + Uz.T @ Vz, ref, rtol=0, atol=1e-13 * np.abs(ref).max())
    assert Uz.shape[0] == (np.sum(work[6] > 0) if mu > 0 else 0)


@pytest.mark.parametrize("changes", [{}, {"walls.mu": 0.2}, {"clamp.alpha": 300.0, "clamp.beta": 30.0}])
def test_newton_banded_takes_the_dense_iterates(monkeypatch, changes):
    """Up to the point-to-line transition (where Newton falls back on FIRE) the banded and the dense
    KKT solves give the same iterations and curves to round-off while the rod is free; from first
    contact on, an iterate deep in a wall is where an extremum hops between nodes (the wall force
    jumps with a round-off change of the angles), so there the iterations may differ and the curves
    agree to the solver's tolerance."""
    h = 0.05
    sc = scene(**{"solver.method": "newton", "loading.feed": 2.8 * h * h, "loading.steps": 28,
                  "loading.unload": False, **changes})
    runs = []
    for dense in (False, True):
        monkeypatch.setattr(solver, "newton", lambda q, l, p, r, xref, tprev, dense=dense: newton_kernels._newton(
            q, l, p, r, *friction_history(p, xref, tprev), dense))
        runs.append(rodsim.simulate(sc).history)
    banded, dense = runs
    assert banded["retries"].sum() == 0 and banded["converged"].all()
    free = banded["pattern"] == "none"
    np.testing.assert_array_equal(banded["iterations"][free], dense["iterations"][free])
    np.testing.assert_allclose(banded["FA"][free], dense["FA"][free], rtol=1e-9, atol=0)
    np.testing.assert_allclose(banded["FA"], dense["FA"], rtol=1e-6, atol=0)
