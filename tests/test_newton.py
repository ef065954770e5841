"""The Newton method: its tangent stiffness is the exact derivative of the forces, it reaches the
equilibria the relaxations reach, it also converges to unstable ones, and its failures fall back on
FIRE (recorded as retries)."""
import math

import numpy as np
import pytest

import rodsim
from rodsim.kernels.forces import DISPERSION, generalized_forces, work_arrays
from rodsim.kernels.newton import newton
from rodsim.kernels.stiffness import stiffness
from rodsim.kernels.params import RodParams
from rodsim.solver import kernel_params
from rodsim.stability import stability_margin

from tests.helpers import SCENARIOS, scene

N = 40


def _forces(q, l, p, xref, tprev):
    work = work_arrays(p.n)
    Q = np.empty(p.n + 1)
    generalized_forces(q, l, p, xref, tprev, work, Q)
    return Q, work


@pytest.mark.parametrize("mu, rigid, dispersion", [(0.0, True, 0.0), (0.3, True, 0.0), (0.3, False, 0.0),
                                                (0.0, True, DISPERSION), (0.3, False, DISPERSION)])
def test_stiffness_is_the_derivative_of_the_forces(mu, rigid, dispersion):
    """K = -dQ/dq against central differences, on a wavy shape pressed into both walls: contacts at
    fillet extrema, dips between touching tops, stuck and slipping wall nodes (friction), the
    clamp springs (elastic clamp) and the bending energy's dispersion correction."""
    rng = np.random.default_rng(1)
    p = RodParams(N, 0.008, 1e5, 3e4, mu, 50.0, 7.0, rigid, rigid, 1.0, dispersion)
    l = 1.01
    s = (np.arange(N) + 0.5) / N
    q = np.append(0.3 * np.sin(10 * np.pi * s) + 0.2 * np.sin(40 * np.pi * s + 0.3), 0.0 if rigid else 0.05)
    xref = np.linspace(0.0, l, N + 1) + rng.normal(0.0, 1e-3, N + 1)
    tprev = rng.normal(0.0, 0.05, N + 1)
    Q, work = _forces(q, l, p, xref, tprev)
    x, y, sn, cs, fx, fy, normal, wall, ycon, tfric, slip = work
    assert np.sum(normal > 0) >= 5 and np.sum(normal < 0) >= 2, "contacts and dips"
    if mu > 0:
        assert 0 < np.sum(slip) < np.sum(normal > 0), "the shape must have stuck and slipping nodes"
    K = stiffness(q, l, p, xref, tprev, work)
    dof = N if rigid else N + 1
    fd = np.empty((dof, dof))
    eps = 1e-7
    for i in range(dof):
        dq = np.zeros(N + 1)
        dq[i] = eps
        fd[:, i] = -(_forces(q + dq, l, p, xref, tprev)[0] - _forces(q - dq, l, p, xref, tprev)[0])[:dof] / (2 * eps)
    assert np.max(np.abs(K[:dof, :dof] - fd)) < 1e-6 * np.max(np.abs(fd))


def _validation_scene(method, **changes):
    h = 0.05
    return rodsim.Scene(channel=rodsim.Channel(h), rod=rodsim.Rod(100),
                        loading=rodsim.Loading(feed=2.8 * h * h, steps=28, unload=False),
                        solver=rodsim.Solver(method=method, symmetry="mirror", **changes))


@pytest.mark.parametrize("dispersion", [False, True])
def test_newton_reaches_the_equilibria_fire_reaches(dispersion):
    """Free buckling and symmetric point contact: the same F_A at every step, in a few iterations,
    no step retried, with and without the dispersion correction. The hard step is the first-contact
    step, whose free prediction passes the wall: there the active-set loop would cycle between holding
    the contact and not, and converges because it then holds both sets and the line search shortens
    the step (kernels.newton._contact_step)."""
    changes = {"rod.dispersion_correction": dispersion}
    fire = rodsim.simulate(_validation_scene("fire").with_(**changes)).history
    result = rodsim.simulate(_validation_scene("newton").with_(**changes))
    h = result.history
    assert list(h["pattern"]) == list(fire["pattern"]) and "rolling_point" in set(h["pattern"])
    assert np.max(np.abs(h["FA"] / fire["FA"] - 1.0)) < 1e-6
    assert result.solver_stats["retried_steps"] == 0
    assert result.solver_stats["iterations_per_step"] < 5          # FIRE needs about 85


def test_newton_converges_to_an_unstable_equilibrium():
    """Past 3 h^2 the symmetric point contact (half spans buckling further) is unstable against
    asymmetric shapes: Newton on the full space, started on it, stays there; FIRE would leave it."""
    mirror = _validation_scene("fire").with_(**{"loading.feed": 3.5 * 0.05 ** 2, "loading.steps": 35})
    r = rodsim.simulate(mirror)
    x, y = r.shapes["x"][-1], r.shapes["y"][-1]
    q = np.append(np.arctan2(np.diff(y), np.diff(x)), 0.0)
    full = mirror.with_(**{"solver.symmetry": "none", "solver.method": "newton"})
    rod, rp = kernel_params(full)
    l = float(np.sum(np.hypot(np.diff(x), np.diff(y))))
    zeros, xref = np.zeros(rod.n + 1), np.linspace(0.0, l, rod.n + 1)
    status, _, residual, mux, muy, _ = newton(q, l, rod, rp, xref, zeros)
    assert status == 0 and residual < rp.tol
    ds = l / rod.n
    y_new = np.concatenate([[0.0], np.cumsum(np.sin(q[:-1]))]) * ds
    assert np.max(np.abs(y_new - y_new[::-1])) < 1e-6 * 0.05         # still mirror-symmetric
    assert stability_margin(q, l, rod, xref, zeros, mux, muy) < -1e-4


def test_a_failed_newton_solve_is_retried_and_recorded(monkeypatch):
    """A Newton solve that fails is retried from the last shape, then with FIRE: with every Newton
    solve failing, the curve is FIRE's (to its tolerance: the fallback starts from Newton's linear
    prediction, FIRE's own run from its quadratic one) and every step counts as retried."""
    import rodsim.equilibrium as equilibrium
    from rodsim.kernels.status import NO_DESCENT

    def failing(q, l, rod, rp, xref, tprev):
        return NO_DESCENT, 1, 1.0, 0.0, 0.0, 1

    fire = rodsim.simulate(_validation_scene("fire")).history
    monkeypatch.setattr(equilibrium, "newton", failing)
    r = rodsim.simulate(_validation_scene("newton"))
    assert np.all(r.history["converged"])
    np.testing.assert_allclose(r.history["FA"], fire["FA"], rtol=1e-7)
    assert np.all(r.history["retries"] == 2)
    assert r.solver_stats["retried_steps"] == len(fire["FA"])


def test_newton_with_friction_matches_fire():
    """Wall friction (stick springs, return mapping): the consistent tangent of the slipping nodes
    gives the same hysteresis loop as FIRE."""
    base = rodsim.load_scenario(SCENARIOS / "hysteresis.toml").with_(**{"solver.stability": False})
    fire = rodsim.simulate(base).history
    newt = rodsim.simulate(base.with_(**{"solver.method": "newton"})).history
    assert list(newt["pattern"]) == list(fire["pattern"])
    assert np.max(np.abs(newt["FA"] - fire["FA"])) < 1e-5 * np.max(np.abs(fire["FA"]))


def test_newton_is_a_valid_method_name():
    assert scene(**{"solver.method": "newton"}).solver.method == "newton"
    assert math.isfinite(kernel_params(scene(**{"solver.method": "newton"}))[1].dt)
