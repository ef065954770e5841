"""The peel path (rodsim.theory.peeling): from the line contact, at fixed feed, downhill in energy to
the half-span branch, in the linear theory (closed form, checked by quadrature of its shape) and in
the elastica (shooting, its ends checked against the line contact of elastica_curve and the
half-span branch of rodsim.theory.branches, both computed independently of it)."""
import numpy as np
import pytest

from rodsim.theory import elastica_curve, half_span_curve, linear_curve
from rodsim.theory.peeling import elastica_peel_path, linear_peel_energy, linear_peel_shape

PI = np.pi


def _grid(x1, n=21):
    """Span lengths from x1 to 1/2, dense near x1 where the mode grows like sqrt(X - x1)."""
    return x1 + (0.5 - x1) * np.linspace(0.0, 1.0, n) ** 2


@pytest.mark.parametrize("e", [3.1, 3.5, 4.2])
def test_linear_peel_energy_is_the_energy_of_its_shape(e):
    """Quadrature of the constructed shape: the feed is dlA all along the path, no wall is crossed,
    and int y''^2 / 2 is the closed form."""
    h = 0.05
    dlA, M = e * h**2, 20000
    for X in _grid(1.5 * h**2 / dlA, 7):
        # midpoint rule on pieces that end at the junctions, where y'' jumps
        x, w = (np.concatenate(v) for v in zip(*[(a + (b - a) * (np.arange(M) + 0.5) / M, np.full(M, (b - a) / M))
                                                 for a, b in ((0, X), (X, 1 - X), (1 - X, 1))]))
        y, y1, y2 = linear_peel_shape(h, dlA, X, x)
        assert np.sum(w * y1**2 / 2) == pytest.approx(dlA, rel=1e-8)
        assert np.sum(w * y2**2 / 2) == pytest.approx(float(linear_peel_energy(h, dlA, X)), rel=1e-8)
        assert y.max() <= h * (1 + 1e-12) and y.min() >= -h


@pytest.mark.parametrize("e", [3.1, 3.5, 4.2])
def test_linear_peel_path_runs_downhill_from_the_line_contact_to_the_half_span_state(e):
    h = 0.05
    dlA = e * h**2
    x1 = 1.5 * h**2 / dlA
    X = _grid(x1)
    U = linear_peel_energy(h, dlA, X)
    assert U[0] == pytest.approx(linear_curve(h, [dlA]).energy[0], rel=1e-9)   # the line contact
    assert U[-1] == pytest.approx(16 * PI**2 * dlA - 32 * PI**2 * h**2, rel=1e-12)  # half span, F = 16 pi^2
    assert np.all(np.diff(U) < 0)
    d = 1e-4 * x1                           # stationary at x1, with d2U/dX2 = -12 pi^2 h^2 / x1^5 < 0
    U0, U1, U2 = linear_peel_energy(h, dlA, [x1, x1 + d, x1 + 2 * d])
    assert abs(U1 - U0) / d < 1e-3 * abs((U2 - 2 * U1 + U0) / d**2) * x1
    assert (U2 - 2 * U1 + U0) / d**2 == pytest.approx(-12 * PI**2 * h**2 / x1**5, rel=1e-3)


def test_linear_peel_energy_rejects_feeds_and_spans_outside_the_line_contact():
    with pytest.raises(ValueError, match="line-contact range"):
        linear_peel_energy(0.05, 2.9 * 0.05**2, 0.5)
    with pytest.raises(ValueError, match="X must lie"):
        linear_peel_energy(0.05, 3.5 * 0.05**2, 0.3)


@pytest.mark.parametrize("h", [0.01, 0.05, 0.1])
def test_elastica_peel_path_runs_downhill_from_the_line_contact_to_the_half_span_state(h):
    dlA = 3.5 * h**2
    line = elastica_curve(h, [dlA])
    assert line.pattern[0].endswith("line")
    x1 = line.contact_x[0, 0]
    p = elastica_peel_path(h, dlA, _grid(x1))
    assert p.U[0] == pytest.approx(line.energy[0], rel=1e-9)
    assert p.U[-1] == pytest.approx(half_span_curve(h, [dlA]).energy[0], rel=1e-9)
    assert np.all(np.diff(p.U) < 0)
    assert np.all(p.kappa_j[1:] < 0) and np.all(p.max_abs_y <= h * (1 + 1e-9)) and np.all(p.residual < 1e-8)
    # the linear theory's path to O(h^2)
    lin = linear_peel_energy(h, dlA, 1.5 * h**2 / dlA + (0.5 - 1.5 * h**2 / dlA) * np.linspace(0, 1, 21) ** 2)
    assert np.max(np.abs(p.U / lin - 1)) < 0.6 * h


def test_elastica_peel_path_is_unstable_at_fourth_order():
    """U(X) - U(x1) ~ -(6 pi^2 h^2 / x1^5) (X - x1)^2 (the linear coefficient, to O(h^2)): the energy
    falls at second order in the peel X - x1, i.e. at fourth order in the mode's amplitude."""
    h = 0.01
    dlA = 3.5 * h**2
    x1 = elastica_curve(h, [dlA]).contact_x[0, 0]
    d = 3e-4 * np.arange(6)
    p = elastica_peel_path(h, dlA, x1 + d)
    a = np.polyfit(d, p.U - p.U[0], 3)[1]            # the cubic fit's quadratic coefficient
    assert a == pytest.approx(-6 * PI**2 * h**2 / x1**5, rel=0.005)
