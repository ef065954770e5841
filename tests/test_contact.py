"""Classification of constructed nodal states (rodsim.contact.find_regions, pattern_label).

The states are built the way the penalty model produces them (walls y = +-h, penalty stiffness k per
node): a smooth rod shape, and normal forces k * penetration at the nodes that pass a wall, or for a
flat segment the two end forces that hold it (its interior carries no force: zero curvature), each put
on the two nodes around its point of application by the lever rule (consistent nodal loads). The labels
and flat lengths must not depend on the segment count, down to meshes too coarse for the default line
length (the scene then classifies with 1.5 segments, Scene.line_length).
"""
import numpy as np
import pytest

import rodsim
from rodsim.contact import find_regions, pattern_label

from tests.helpers import SCENARIOS

H = 0.05
K = 1e7                # penalty stiffness per node (EI/L^3), the model's default
GAP_TOL = 0.01         # contact.gap_tol default
# a point contact spreads over up to two nodes, one segment: it is told from a line where segments are
# shorter than the line length, so below 100 segments the scene's line length is 1.5 segments
SEGMENTS = (40, 50, 100, 200, 400)


def _nodes(n):
    return np.linspace(0.0, 1.0, n + 1)


def _penalty(y, h=H):
    """Normal forces and wall flags of the nodes that pass a wall."""
    pen_up, pen_lo = y - h, -h - y
    normal = K * np.maximum(np.maximum(pen_up, pen_lo), 0.0)
    wall = np.where(pen_up > 0, 1, np.where(pen_lo > 0, -1, 0)).astype(np.int8)
    return normal, wall


def point_contact(n, x0=0.4321, width=0.15, side=1):
    """A bent rod touching wall ``side`` at x0 (off the nodes): a bump of width ``width`` whose apex
    (curvature kappa) passes the wall by kappa/2 * ds^2, so the one or two nodes within a segment of x0
    carry penalty forces; elsewhere the rod stays inside the channel."""
    x = _nodes(n)
    ds = 1.0 / n
    kappa = 2.0 * H / width ** 2
    y = side * (H + 0.5 * kappa * ds ** 2) * np.exp(-((x - x0) / width) ** 2)
    normal, wall = _penalty(y)
    return x, y, normal, wall


def _lever(x, xp, force, normal):
    """Add a point force at xp to the two nodes around it (lever rule)."""
    ds = x[1] - x[0]
    j = min(int(np.floor(xp / ds)), len(x) - 2)
    t = (xp - x[j]) / ds
    normal[j] += (1.0 - t) * force
    normal[j + 1] += t * force


def line_contact(n, a=0.3537, b=0.4537, end_force=30.0, kappa=40.0, side=1):
    """A flat segment on wall ``side`` from x = a to x = b (flat length b - a), curving away outside it
    (parabolas of curvature kappa, continuous slope), held by two equal end forces."""
    x = _nodes(n)
    c = 0.5 * kappa
    gap = np.where(x < a, c * (x - a) ** 2, np.where(x > b, c * (x - b) ** 2, 0.0))
    y = side * (H - gap)
    normal = np.zeros_like(x)
    _lever(x, a, end_force, normal)
    _lever(x, b, end_force, normal)
    wall = np.where(normal > 0, side, 0).astype(np.int8)
    return x, y, normal, wall


def _classify(x, y, normal, wall, slip=None, mu=0.0, h=H):
    """Regions and label with the line length a scene of len(x) - 1 segments uses."""
    slip = np.zeros(x.shape, bool) if slip is None else slip
    line_length = rodsim.Scene(rod=rodsim.Rod(len(x) - 1)).line_length
    regions = find_regions(x, y, normal, wall, slip, h, mu, line_length, GAP_TOL)
    return regions, pattern_label(regions)


def test_no_contact_is_none():
    x = _nodes(100)
    y = 0.5 * H * np.sin(np.pi * x) ** 2
    normal, wall = _penalty(y)
    regions, label = _classify(x, y, normal, wall)
    assert regions == [] and label == "none"


@pytest.mark.parametrize("n", SEGMENTS)
@pytest.mark.parametrize("side,wall_name", [(1, "upper"), (-1, "lower")])
def test_point_contact(n, side, wall_name):
    x, y, normal, wall = point_contact(n, side=side)
    assert 1 <= np.count_nonzero(normal) <= 2
    regions, label = _classify(x, y, normal, wall)
    assert label == "rolling_point"
    (r,) = regions
    assert r.wall == wall_name and not r.is_line
    assert r.flat_length <= 1.0 / n
    assert r.x0 - 1.0 / n <= 0.4321 <= r.x1 + 1.0 / n
    assert r.force == pytest.approx(normal.sum())


@pytest.mark.parametrize("n", SEGMENTS)
def test_line_contact_same_flat_length_at_every_segment_count(n):
    a, b = 0.3537, 0.4537
    x, y, normal, wall = line_contact(n, a, b)
    regions, label = _classify(x, y, normal, wall)
    assert label == "rolling_line"
    (r,) = regions
    assert r.is_line and r.wall == "upper"
    ds = 1.0 / n
    assert abs(r.flat_length - (b - a)) <= ds
    assert r.x0 <= a + ds and r.x1 >= b - ds
    assert r.force == pytest.approx(60.0)


@pytest.mark.parametrize("n", SEGMENTS)
def test_short_flat_below_line_length_is_a_point(n):
    """A flat segment shorter than the line length (here 0.01 < 0.015) is a point at every n."""
    x, y, normal, wall = line_contact(n, 0.4, 0.41)
    regions, label = _classify(x, y, normal, wall)
    assert label == "rolling_point"
    assert abs(regions[0].flat_length - 0.01) <= 1.0 / n


def test_line_flat_length_converges_with_segments():
    flats = [_classify(*line_contact(n))[0][0].flat_length for n in SEGMENTS]
    assert np.ptp(flats) <= 1.0 / SEGMENTS[0]
    assert abs(flats[-1] - 0.1) <= 1.0 / SEGMENTS[-1]


@pytest.mark.parametrize("n", SEGMENTS)
def test_two_wall_contact_is_multiple(n):
    """A rod in an S touching the upper wall near x = 0.3 and the lower wall near x = 0.7."""
    x = _nodes(n)
    amp = H + 0.5 * (2 * np.pi / 0.8) ** 2 * H * (1.0 / n) ** 2   # both crests pass the wall by ~ one segment
    y = amp * np.cos(2 * np.pi * (x - 0.3) / 0.8)
    y[x < 0.05] = amp * np.cos(2 * np.pi * (0.05 - 0.3) / 0.8)
    normal, wall = _penalty(y)
    regions, label = _classify(x, y, normal, wall)
    assert label == "multiple"
    assert [r.wall for r in regions] == ["upper", "lower"]
    assert regions[0].x0 < 0.5 < regions[1].x0


@pytest.mark.parametrize("n", SEGMENTS)
def test_two_contacts_on_one_wall_are_multiple(n):
    """Two point contacts on the upper wall with the rod clear of the wall between them (after the
    flat segment buckles)."""
    x1, y1, n1, w1 = point_contact(n, x0=0.3)
    _, y2, n2, w2 = point_contact(n, x0=0.7)
    y = np.maximum(y1, y2)
    regions, label = _classify(x1, y, n1 + n2, np.maximum(w1, w2))
    assert label == "multiple" and len(regions) == 2
    assert all(r.wall == "upper" and not r.is_line for r in regions)


@pytest.mark.parametrize("n", SEGMENTS)
def test_slipping_versus_sticking_point(n):
    x, y, normal, wall = point_contact(n)
    contact = normal > 0
    assert _classify(x, y, normal, wall, slip=np.zeros_like(contact), mu=0.3)[1] == "rolling_point"
    assert _classify(x, y, normal, wall, slip=contact.copy(), mu=0.3)[1] == "rolling_sliding_point"
    # without wall friction nothing can be saturated: a point is rolling whatever the flags say
    assert _classify(x, y, normal, wall, slip=contact.copy(), mu=0.0)[1] == "rolling_point"


@pytest.mark.parametrize("n", SEGMENTS)
def test_slipping_versus_sticking_line(n):
    x, y, normal, wall = line_contact(n)
    contact = normal > 0
    assert _classify(x, y, normal, wall, slip=np.zeros_like(contact), mu=0.3)[1] == "rolling_line"
    assert _classify(x, y, normal, wall, slip=contact.copy(), mu=0.3)[1] == "sliding_line"
    # only one end slipping: the nodes that slip carry half the force or less -> the line rolls
    one_end = contact & (x < 0.4)
    assert normal[one_end].sum() == pytest.approx(0.5 * normal.sum())
    regions, label = _classify(x, y, normal, wall, slip=one_end, mu=0.3)
    assert label == "rolling_line" and not regions[0].sliding


@pytest.mark.parametrize("name", ["default", "secondary_buckling"])
def test_a_coarse_run_classifies_as_the_fine_one(name):
    """rod.segments = 40 or 50 (fewer than the default line length needs) runs, and its patterns are
    those of 100 segments: free, point contact (and two contacts past 10 h^2 in secondary_buckling),
    free again on unloading, step for step. The summary states the line length the mesh gave the
    classifier (1.5 segments where the default 0.015 L is shorter)."""
    base = rodsim.load_scenario(SCENARIOS / f"{name}.toml").with_(**{"solver.stability": False})
    runs = {n: rodsim.simulate(base.with_(**{"rod.segments": n})) for n in (40, 50, 100)}
    labels = {n: list(r.history["pattern"]) for n, r in runs.items()}
    assert {n: r.summary()["scene"]["line_length"] for n, r in runs.items()} == \
        pytest.approx({40: 1.5 / 40, 50: 1.5 / 50, 100: 0.015})
    assert labels[40] == labels[50] == labels[100]
    assert labels[100][0] == labels[100][-1] == "none" and "rolling_point" in labels[100]
