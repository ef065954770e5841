"""The banded LDL^T, its inertia count and the bordered solve, against numpy's dense algebra."""
import numpy as np
import pytest

from rodsim.kernels.banded import band_product, bordered_solve, factor, solve, symmetric_negatives


def _random_band(rng, m, w, shift):
    """A random symmetric matrix of half-bandwidth w (dense) and its lower band storage."""
    B = np.zeros((m, m))
    for d in range(w + 1):
        v = rng.normal(size=m - d)
        B += np.diag(v, -d) + (np.diag(v, d) if d else 0.0)
    B += shift * np.eye(m)
    A = np.zeros((m, w + 1))
    for d in range(w + 1):
        A[d:, d] = np.diag(B, -d)
    return B, A


@pytest.mark.parametrize("w", [1, 2, 3])
@pytest.mark.parametrize("shift", [0.0, 4.0])   # indefinite, and positive definite
def test_factor_solve_and_inertia_match_the_dense_matrix(w, shift):
    rng = np.random.default_rng(w)
    m = 41
    B, A = _random_band(rng, m, w, shift)
    b = rng.normal(size=m)
    y = np.empty(m)
    band_product(A, w, b, y)
    np.testing.assert_allclose(y, B @ b, rtol=0, atol=1e-12 * np.abs(B).max() * np.abs(b).max() * m)
    negatives = factor(A, w)
    assert negatives == int(np.sum(np.linalg.eigvalsh(B) < 0.0))
    x = np.empty(m)
    solve(A, w, b, x)
    cond = np.linalg.cond(B)
    np.testing.assert_allclose(x, np.linalg.solve(B, b), rtol=0, atol=1e-13 * cond * np.abs(x).max())


def test_a_zero_pivot_is_reported():
    A = np.array([[0.0, 0.0], [1.0, 1.0]])   # [[0, 1], [1, 1]]: indefinite, no LDL^T without pivoting
    assert factor(A, 1) == -1


@pytest.mark.parametrize("symmetric", [True, False])
def test_bordered_solve_is_the_dense_solve_and_its_inertia_the_whole_matrix(symmetric):
    rng = np.random.default_rng(7)
    m, w, k = 30, 3, 3
    B, A = _random_band(rng, m, w, 0.5)
    P = rng.normal(size=(k, m))
    R = P.copy() if symmetric else rng.normal(size=(k, m))
    T = np.diag([0.0, 0.0, -1.0])
    whole = np.block([[B, P.T], [R, T]])
    rhs = np.r_[rng.normal(size=m), np.zeros(k)]
    neg_b = factor(A, w)
    x, S = np.empty(m), np.empty((k, k))
    y = bordered_solve(A, w, P, R, T, rhs[:m], x, S)
    exact = np.linalg.solve(whole, rhs)
    scale = np.linalg.cond(whole) * np.abs(exact).max()
    np.testing.assert_allclose(np.r_[x, y], exact, rtol=0, atol=1e-13 * scale)
    if symmetric:
        assert neg_b + symmetric_negatives(S) == int(np.sum(np.linalg.eigvalsh(whole) < 0.0))
