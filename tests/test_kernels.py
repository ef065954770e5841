"""Each kernel alone: forces are minus the gradient of the energy, the mass solves are exact."""
import numpy as np
import pytest

from rodsim.kernels.fillet import extremum_weight
from rodsim.kernels.forces import generalized_forces, work_arrays
from rodsim.kernels.mass import apply_inverse, assemble_banded, diagonal_mass, factor_banded, mass_arrays, stick_springs
from rodsim.kernels.params import RodParams

N = 24


def _params(rigid=True, alpha=0.0, beta=0.0, mu=0.0):
    return RodParams(N, 0.05, 1e4, 1e4, mu, alpha, beta, rigid, rigid, 1.0)


def _energy_and_forces(q, l, p):
    n = p.n
    arrays = work_arrays(n)
    Q = np.empty(n + 1)
    zeros = np.zeros(n + 1)
    e = generalized_forces(q, l, p, zeros, zeros, arrays, Q)
    return e, Q


@pytest.mark.parametrize("rigid", [True, False])
def test_forces_are_minus_energy_gradient(rigid):
    rng = np.random.default_rng(1)
    p = _params(rigid, alpha=30.0, beta=5.0)
    s = (np.arange(N) + 0.5) / N
    q = 0.2 * np.sin(2 * np.pi * s) + 0.02 * rng.standard_normal(N + 1)[:N]
    q = np.append(q, 0.0 if rigid else 0.05)
    e0, Q = _energy_and_forces(q, 1.01, p)
    y = np.cumsum(np.sin(q[:N])) * 1.01 / N
    assert np.max(np.abs(y)) > p.h, "the test shape must touch a wall"
    eps = 1e-7
    for i in range(N + (0 if rigid else 1)):
        dq = np.zeros(N + 1)
        dq[i] = eps
        grad = (_energy_and_forces(q + dq, 1.01, p)[0] - _energy_and_forces(q - dq, 1.01, p)[0]) / (2 * eps)
        assert Q[i] == pytest.approx(-grad, rel=1e-5, abs=1e-6)


def test_bending_of_a_circular_arc():
    """Constant turning angle: every interior hinge carries the moment EI * kappa."""
    p = _params()
    kappa = 2.0
    l = 1.0
    ds = l / N
    q = np.append(kappa * ds * (np.arange(N) + 0.5), 0.0)
    _, Q = _energy_and_forces(q, l, p._replace(h=10.0))
    # interior hinges balance: Q_i = M_{i+1} - M_i = 0
    assert np.allclose(Q[1:N - 1], 0.0, atol=1e-10)
    # at A the half-cell spring (2 theta_0 / ds = kappa) balances the first interior hinge
    assert Q[0] == pytest.approx(0.0, abs=1e-10)
    assert np.max(np.abs(Q[:N - 1])) < 1e-10 < abs(Q[N - 1])  # the clamp (theta_B = 0) does not


def _dense_mass(p, l, near, q=None):
    n = p.n
    ds = l / n
    q = np.zeros(n + 1) if q is None else q
    dh = ds * np.cos(q[:n])
    b0, b1, b2 = np.empty(n + 1), np.empty(n + 1), np.empty(n + 1)
    assemble_banded(n, ds, dh, q, p.rigid_rot, p.beta, p.rigid_y, p.alpha, near, p.k_wall, b0, b1, b2)
    A = np.diag(b0) + np.diag(b1[:n], 1) + np.diag(b1[:n], -1) + np.diag(b2[:n - 1], 2) + np.diag(b2[:n - 1], -2)
    C = np.zeros((n + 1, n + 1))
    C[:n, :n] = np.tril(np.ones((n, n))) * dh[None, :]
    C[n, n] = 1.0
    return C.T @ A @ C, (b0, b1, b2), dh


def _contact_heights(q, l, p):
    arrays = work_arrays(p.n)
    zeros = np.zeros(p.n + 1)
    generalized_forces(q, l, p._replace(h=10.0), zeros, zeros, arrays, np.empty(p.n + 1))
    return arrays.ycon.copy()


@pytest.mark.parametrize("rigid", [True, False])
def test_banded_mass_is_the_linearized_stiffness_and_solves_exactly(rigid):
    """At a wavy shape: M = bending Hessian + k_wall sum_j w_j c_j c_j^T (+ clamp springs), c_j the
    gradient of the height of node j's contact point (the fillet extremum), and M^-1 is exact."""
    p = _params(rigid, alpha=30.0, beta=5.0)
    l = 1.0
    s = (np.arange(N) + 0.5) / N
    q = np.append(0.3 * np.sin(6 * np.pi * s + 0.2), 0.0 if rigid else 0.05)
    near = np.array([extremum_weight(q, j, N) if 0 < j < N else 0.0 for j in range(N + 1)])
    assert np.sum(near > 0) >= 4, "the shape must have several extrema"
    M, (b0, b1, b2), dh = _dense_mass(p, l, near, q)
    eps = 1e-6
    H = np.empty((N + 1, N + 1))
    G = np.empty((N + 1, N + 1))      # G[j, i] = d ycon_j / d q_i
    for i in range(N + 1):
        dq = np.zeros(N + 1)
        dq[i] = eps
        H[:, i] = -(_energy_and_forces(q + dq, l, p._replace(h=10.0))[1] - _energy_and_forces(q - dq, l, p._replace(h=10.0))[1]) / (2 * eps)
        G[:, i] = (_contact_heights(q + dq, l, p) - _contact_heights(q - dq, l, p)) / (2 * eps)
    expected = H.copy()
    expected += p.k_wall * G.T @ np.diag(near) @ G
    if rigid:
        expected[N, N] = 1.0
    assert np.allclose(M, expected, rtol=1e-6, atol=1e-6 * np.abs(M).max())
    mm = mass_arrays(N)._replace(dh=dh, b0=b0, b1=b1, b2=b2)
    factor_banded(b0, b1, b2, mm.d, mm.l1, mm.l2)
    v = np.random.default_rng(2).standard_normal(N + 1)
    out = np.empty(N + 1)
    apply_inverse(N, 0, mm, v, out)
    assert np.allclose(M @ out, v, rtol=1e-8, atol=1e-8 * np.abs(v).max())


def test_diagonal_mass_bounds_the_spectrum():
    """Gershgorin masses: every eigenvalue of M_diag^-1 K is at most 1."""
    p = _params(False, alpha=30.0, beta=5.0)
    near = np.zeros(N + 1)
    near[[5, 6, 12]] = 1.0
    M, _, _ = _dense_mass(p, 1.0, near)
    minv = np.empty(N + 1)
    diagonal_mass(N, 1.0 / N, p.rigid_rot, p.beta, p.rigid_y, p.alpha, near, p.k_wall, minv)
    ev = np.linalg.eigvals(np.diag(np.sqrt(minv)) @ M @ np.diag(np.sqrt(minv)))
    assert ev.real.max() <= 1.0 + 1e-12


def test_stick_springs_read_only_the_segment_angles():
    """The Woodbury rows of stuck contacts, ``U_c = d x(contact material) / dq``, are built from the n
    segment sines alone: a contact at the clamp node (n) or next to it must not read past them (a NaN
    planted right after the array stays out of U, W and s_inv)."""
    n = N
    ds = 1.0 / n
    s = (np.arange(n) + 0.5) / n
    q = np.append(0.3 * np.sin(6 * np.pi * s + 0.2), 0.0)
    memory = np.full(n + 1, np.nan)
    memory[:n] = np.sin(q[:n])
    sn = memory[:n]                                   # the element after sn in memory is NaN
    normal = np.zeros(n + 1)
    contacts = [j for j in range(1, n) if extremum_weight(q, j, n) > 0][-2:] + [n]
    normal[contacts] = 10.0
    slip = np.zeros(n + 1, dtype=np.bool_)
    mm = mass_arrays(n)._replace(dh=ds * np.cos(q[:n]))
    assemble_banded(n, ds, mm.dh, q, True, 0.0, True, 0.0, np.zeros(n + 1), 1e4, mm.b0, mm.b1, mm.b2)
    factor_banded(mm.b0, mm.b1, mm.b2, mm.d, mm.l1, mm.l2)
    work = work_arrays(n)._replace(sn=sn, normal=normal, slip=slip)
    rank = stick_springs(q, ds, _params(mu=0.3), work, 0, mm)
    assert rank == len(contacts)
    assert np.all(np.isfinite(mm.U[:rank])) and np.all(np.isfinite(mm.W[:rank]))
    assert np.all(np.isfinite(mm.s[:rank, :rank]))


def test_the_kernel_decorator_skips_an_option_numba_lacks(monkeypatch):
    """kernels.jit uses no_cfunc_wrapper, an option outside Numba's public documentation, only where
    Numba's CPU target has it: an unknown option fails every kernel at its first call."""
    import numba.core.cpu
    from rodsim.kernels import jit
    assert jit._has_option("no_cfunc_wrapper") and not jit._has_option("no_such_option")
    monkeypatch.setattr(numba.core.cpu, "CPUTargetOptions", type("Options", (), {}))   # a Numba without it
    assert not jit._has_option("no_cfunc_wrapper")
