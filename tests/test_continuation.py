"""rodsim.continuation: the adapter's derivatives, the corrector, the Morse index, the events, branch
switching, the writer; and the branches of the default scene against the elastica (rodsim.theory)
and against the quasi-static run."""
import dataclasses
import functools
import json
import math

import numpy as np
import pytest

import rodsim
from rodsim import Contact, Rod
from rodsim.continuation import events as ev
from rodsim.continuation.branches import trace_branches
from rodsim.continuation.corrector import Scaling, at_length, correct_along
from rodsim.continuation.model import RodModel, one_blas_thread
from rodsim.continuation.trace import Limits, follow, make_point
from rodsim.continuation.writer import write_branches
from rodsim.outdir import OutputError
from rodsim.errors import ScenarioError
from rodsim.theory.branches import AsymmetricBranch

from tests.helpers import scene

H = 0.05


@pytest.fixture(scope="module")
def default_branches():
    """The branches of scenarios/default.toml (N = 100, to 5 h^2)."""
    return trace_branches(scene())


def _coarse(n=40, **changes):
    """The default scene at N = n (its pattern classification widened to n, Contact.for_segments)."""
    return dataclasses.replace(scene(**changes), rod=Rod(n), contact=Contact.for_segments(n))


@functools.lru_cache(maxsize=1)
def _contact_point(n=40, dlA=2.8 * H ** 2):
    """The symmetric branch at N = n from free buckling to dlA (model, scaling, Trace), computed once."""
    model = RodModel.from_scene(_coarse(n))
    sc = Scaling.for_model(model)
    with one_blas_thread():
        l0 = 1.0 + 0.05 * H ** 2
        p = make_point(model, sc, at_length(model, model.first_mode(l0), l0), (np.zeros(model.dof + model.k), 1.0))
        tr = follow(model, sc, p, Limits(feed=dlA))
    return model, sc, tr


def test_jacobian_is_the_derivative_of_the_residual():
    """dG/dz (the exact stiffness bordered by the constraints) against central differences of G, at a
    state in wall contact; symmetric (frictionless)."""
    model, _, tr = _contact_point()
    p = tr.points[-1]
    assert p.state.pattern != "none"
    A = model.jacobian(p.z, p.l)
    eps = 1e-7
    fd = np.empty_like(A)
    for i in range(p.z.size):
        e = np.zeros_like(p.z)
        e[i] = eps
        fd[:, i] = (model.residual(p.z + e, p.l) - model.residual(p.z - e, p.l)) / (2 * eps)
    # the central difference's error is its round-off, ~1e-16 |terms of G| / eps, about 1e-6 absolute
    # here; a missing stiffness term (the fillet's, the axial load's) is O(1) relative in its entries
    err = np.max(np.abs(A - fd))
    print(f"max |dG/dz - central difference| = {err:.3g}, max |dG/dz| = {np.max(np.abs(A)):.3g}")
    assert err < 5e-8 * np.max(np.abs(A))
    assert np.allclose(A, A.T, atol=1e-9 * np.max(np.abs(A)))


def test_thrust_is_the_work_conjugate_of_the_feed():
    """F_A = dE/d(Delta_lA) along the branch: the stored energy's change between consecutive points
    equals the trapezoidal work of F_A (second-order in the step), through free buckling and contact."""
    _, _, tr = _contact_point()
    d = np.array([p.dlA for p in tr.points])
    E = np.array([p.state.energy for p in tr.points])
    F = np.array([p.state.FA for p in tr.points])
    work = np.cumsum(0.5 * (F[1:] + F[:-1]) * np.diff(d))
    assert np.max(np.abs((E[1:] - E[0]) - work)) < 2e-3 * (E[-1] - E[0])


def test_point_is_the_simulators_equilibrium():
    """A continuation point is the equilibrium rodsim.simulate finds at the same feed (Newton, same
    N): F_A agrees to the solvers' tolerances."""
    model, _, tr = _contact_point()
    p = tr.points[-1]
    feed = p.dlA
    run = rodsim.simulate(_coarse(40, **{"loading.feed": feed, "loading.steps": 40, "loading.unload": False,
                                         "solver.method": "newton", "solver.tol": 1e-9, "solver.symmetry": "mirror"}))
    assert run.history["FA"][-1] == pytest.approx(p.state.FA, rel=1e-6)


def test_corrector_lands_on_the_arclength_plane():
    model, sc, tr = _contact_point()
    a = tr.points[-1]
    with one_blas_thread():
        c = correct_along(model, sc, a.z, a.l, a.t, 0.05)
    assert c.converged
    assert sc.norm(c.z - a.z, c.l - a.l) == pytest.approx(0.05, rel=0.05)
    row = sc.row(*a.t)
    assert row @ np.r_[c.z - a.z, c.l - a.l] == pytest.approx(0.05, rel=1e-9)


def test_contact_change_names():
    up, low = ("upper", False), ("lower", False)
    assert ev.contact_change((), (up,)) == "first_contact"
    assert ev.contact_change((up,), ()) == "contact_lost"
    assert ev.contact_change((up,), (up, up)) == "second_contact"
    assert ev.contact_change((up,), (low, up)) == "other_wall"
    assert ev.contact_change((up,), (("upper", True),)) == "point_to_line"
    assert ev.contact_change((up,), (up,)) is None


def test_illinois_and_bisect_locate_roots():
    assert ev.illinois(lambda s: s ** 3 - 0.3, 0.0, -0.3, 1.0, 0.7, 1.0) == pytest.approx(0.3 ** (1 / 3), abs=1e-5)
    assert ev.bisect(lambda s: s < 0.37, 0.0, 1.0, 1.0) == pytest.approx(0.37, abs=1e-5)


def test_friction_is_refused():
    with pytest.raises(ScenarioError, match="walls.mu"):
        RodModel.from_scene(scene(**{"walls.mu": 0.2}))


def test_symmetric_branch_events_and_stability(default_branches):
    """The symmetric branch: first contact, then a bifurcation where its Morse index goes 0 -> 1
    (stable before, unstable after), near the elastica's point-to-line transition 2.9953 h^2."""
    res = default_branches
    b0 = res.branches[0]
    assert b0.kind.startswith("symmetric")
    kinds = [e["event"] for e in b0.events]
    assert kinds == ["first_contact", "bifurcation"]
    bif = b0.events[1]["dlA"]
    on = res.branch == 0
    assert np.all(res.morse_index[on & (res.dlA < bif * (1 - 1e-4))] == 0)
    assert np.all(res.morse_index[on & (res.dlA > bif * (1 + 1e-4))] == 1)
    assert np.array_equal(res.stable[on], res.morse_index[on] == 0)
    # the discrete rod's bifurcation lies within 1% of the elastica's pitchfork at N = 100
    assert bif / H ** 2 == pytest.approx(2.9953, rel=1e-2)


def test_switching_finds_the_off_centre_branch_and_its_fold(default_branches):
    """Switching at the bifurcation leaves the symmetric branch (the tangent there is singular: the
    direction must be orthogonal to the branch's own, else the switch slides back onto it): two
    mirror-image off-centre branches, unstable back to their fold, stable beyond it, whose fold lies
    within 0.5% of the elastica's (AsymmetricBranch.e_fold = 2.93296 h^2)."""
    res = default_branches
    off = [b for b in res.branches if b.parent == 0]
    assert {b.kind for b in off} == {"off-centre (x_c > 1/2) point contact", "off-centre (x_c < 1/2) point contact"}
    assert len(off) == 2
    e_fold = AsymmetricBranch(H).e_fold
    for b in off:
        fold = min((e for e in b.events if e["event"] == "fold"), key=lambda e: e["dlA"])
        assert fold["dlA"] == pytest.approx(e_fold, rel=5e-3)
        on = res.branch == b.id
        assert res.morse_index[on][1] == 1           # the inner part, next to the bifurcation: a saddle
        assert res.stable[on][-1] and b.end["event"] == "feed_reached"
    x_c = [np.mean(res.x[res.branch == b.id][-1][res.y[res.branch == b.id][-1] > 0.99 * H]) for b in off]
    assert x_c[0] - 0.5 == pytest.approx(0.5 - x_c[1], abs=1e-6)   # mirror images


def test_loss_of_stability_is_where_the_quasi_static_run_jumps(default_branches):
    """The quasi-static run (stability indicator on) first jumps in the load step that contains the
    symmetric branch's bifurcation."""
    res = default_branches
    bif = next(e for e in res.branches[0].events if e["event"] == "bifurcation")["dlA"]
    run = rodsim.simulate(scene(**{"solver.stability": True}))
    step = run.scene.loading.feed / run.scene.loading.steps
    assert run.solver_stats["jumps"][0]["step"] == math.ceil(bif / step)


def test_writer_outputs_and_atomicity(default_branches, tmp_path):
    out = write_branches(default_branches, tmp_path / "br")
    assert sorted(p.name for p in out.iterdir()) == [".rodsim.json", "bifurcation.png", "branches.csv", "branches.npz",
                                                     "summary.json"]
    header = (out / "branches.csv").read_text().splitlines()[0].split(",")
    assert header[:10] == ["branch", "dlA", "FA", "PA", "FB", "dlB", "pattern", "morse_index", "stability", "stable"]
    with np.load(out / "branches.npz") as z:
        assert z["x"].shape == z["y"].shape == (default_branches.branch.size, 101)
    s = json.loads((out / "summary.json").read_text())
    assert {"id", "kind", "start", "end"} <= set(s["branches"][0])
    write_branches(default_branches, out, plot=False)        # its own directory: replaced
    assert not (out / "bifurcation.png").exists()
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "keep.txt").write_text("x")
    with pytest.raises(OutputError, match="not a rodsim branches directory"):
        write_branches(default_branches, foreign)
    assert (foreign / "keep.txt").read_text() == "x"
    run = rodsim.simulate(scene(**{"loading.steps": 4})).write(tmp_path / "run", plot=False)
    with pytest.raises(OutputError, match="not a rodsim branches directory"):   # a run is not replaced
        write_branches(default_branches, run)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["br", "foreign", "run"]    # no temporary left
