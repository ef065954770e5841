"""Special points between two consecutive points of a branch, and their location.

Each is found by a change between the points a and b and located on the arc between them (the
points at arclength sigma in [0, sigma_b] from a, continuation.corrector.correct_along):
- ``fold``: the tangent's Delta_lA component t_l changes sign (a limit point; Illinois on t_l);
- ``bifurcation``: the Morse index changes without a fold (an eigenvalue of the constrained
  stiffness crosses zero; Illinois on that eigenvalue); where it changes with a fold, that
  eigenvalue's zero is the fold;
- contact changes, from the contact regions (rodsim.contact.find_regions): ``first_contact`` (none
  -> one), ``contact_lost`` (fewer regions), ``second_contact`` (more, same wall), ``other_wall``
  (a region on a wall that had none while the other had one), ``point_to_line`` / ``line_to_point``
  (a region's pattern changes); located by bisection on the region signature (a step function);
- ``B_slips``: |F_B| reaches the clamp's capacity F_Bmax (secant on |F_B| - F_Bmax).
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass


LOCATE_ITER = 40          # secant / bisection iterations of one location at most
LOCATE_RTOL = 1e-6        # ... stopped when the bracket is this fraction of the step
END_EVENTS = ("contact_lost", "second_contact", "other_wall", "B_slips")   # a branch ends at these


@dataclass(frozen=True)
class Event:
    """A located special point: its kind (module docstring), the index of the branch point at which
    it was located (inserted into the branch), Delta_lA (L) and F_A (EI/L^2) there."""
    kind: str
    index: int
    dlA: float
    FA: float


def signature(regions) -> tuple:
    """The contact regions in a comparable form: ((wall, is_line), ...) ordered by wall then x."""
    return tuple((r.wall, r.is_line) for r in regions)


def contact_change(before: tuple, after: tuple) -> str | None:
    """The contact event between two region signatures (module docstring), None if equal."""
    if before == after:
        return None
    if not before:
        return "first_contact"
    if len(after) < len(before):
        return "contact_lost"
    walls_before = {w for w, _ in before}
    if len(after) > len(before):
        return "other_wall" if any(w not in walls_before for w, _ in after) else "second_contact"
    return "point_to_line" if sum(line for _, line in after) > sum(line for _, line in before) else "line_to_point"


def illinois(f: Callable[[float], float], a: float, fa: float, b: float, fb: float, width: float) -> float:
    """A root of f between a and b (fa, fb of opposite signs) by the Illinois false position,
    stopped when an iterate moves less than LOCATE_RTOL * width."""
    c_prev, kept = b, 0
    for _ in range(LOCATE_ITER):
        c = b - fb * (b - a) / (fb - fa)
        fc = f(c)
        if fc == 0.0 or abs(c - c_prev) < LOCATE_RTOL * width:
            return c
        if (fc > 0) == (fb > 0):      # c replaces b; a is kept: halve its value if kept twice
            kept += 1
            if kept >= 2:
                fa *= 0.5
        else:
            a, fa, kept = b, fb, 0
        b, fb, c_prev = c, fc, c
    return c


def bisect(same: Callable[[float], bool], a: float, b: float, width: float) -> float:
    """The switch of a step function between a (same(a) true) and b (false), to LOCATE_RTOL * width."""
    for _ in range(LOCATE_ITER):
        if abs(b - a) < LOCATE_RTOL * width:
            break
        c = 0.5 * (a + b)
        if same(c):
            a = c
        else:
            b = c
    return 0.5 * (a + b)
