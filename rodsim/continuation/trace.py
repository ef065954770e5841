"""Following one branch: the predictor-corrector loop with step control, events and end events.

A branch is followed from a start point along its tangent, point by point (continuation.corrector),
with the arclength step sigma (scaled units, see corrector.Scaling) halved when a correction fails
or turns the tangent by more than MAX_TURN, and grown by GROW after an easy one. Between two points
the events of continuation.events are detected and located; each located event becomes a point of
the branch. The branch ends at the first end event (events.END_EVENTS), at the feed limit, back at
the straight rod (Delta_lA <= 0), or when the step falls below ``sigma_min`` (status 'step_failed':
a branch the corrector cannot follow further, reported, never hidden).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import ContinuationError
from . import events as ev
from .corrector import Correction, Scaling, correct_along, tangent
from .model import RodModel, State
from .stability import Spectrum, spectrum

MAX_TURN = 0.9    # a step whose tangent's cosine to the last one is below this is halved (unless the
                  # contacts change in it: see _same_contacts)
GROW = 1.5        # step growth after a correction in at most EASY iterations
EASY = 3


@dataclass(frozen=True)
class Limits:
    """How far and how finely to follow a branch: ``feed`` the largest Delta_lA (L); arclength steps
    (scaled units) ``sigma0`` first, ``sigma_max``, ``sigma_min`` (below it the branch fails);
    ``max_points`` per branch."""
    feed: float
    sigma0: float = 0.05
    sigma_max: float = 0.2
    sigma_min: float = 1e-6
    max_points: int = 2000


@dataclass(frozen=True)
class Point:
    """An equilibrium of a branch: unknowns z, length l, unit tangent (tz, tl), its State, the
    Spectrum of its constrained stiffness and the simulator's stability indicator."""
    z: np.ndarray
    l: float
    t: tuple
    state: State
    spec: Spectrum
    indicator: float

    @property
    def dlA(self) -> float:
        return self.l - 1.0


@dataclass
class Trace:
    """A followed branch: points, located events, and why it ended (an end event, 'feed_reached',
    'straight', 'max_points' or 'step_failed')."""
    points: list
    events: list = field(default_factory=list)
    end: str = ""


def make_point(model: RodModel, sc: Scaling, c: Correction, t_prev) -> Point:
    """The Point at the converged correction c, its tangent oriented along t_prev."""
    t = tangent(model, sc, c.z, c.l, t_prev)
    return Point(c.z, c.l, t, model.state(c.z, c.l), spectrum(model, c.z, c.l), model.indicator(c.z, c.l))


def follow(model: RodModel, sc: Scaling, start: Point, limits: Limits) -> Trace:
    """Follow the branch from ``start`` along start.t (module docstring)."""
    tr = Trace([start])
    sigma = limits.sigma0
    while not tr.end:
        a = tr.points[-1]
        c = correct_along(model, sc, a.z, a.l, a.t, sigma)
        b = make_point(model, sc, c, a.t) if c.converged else None
        if b is None or (_cosine(sc, a.t, b.t) < MAX_TURN and _same_contacts(a, b)):
            sigma *= 0.5
            if sigma < limits.sigma_min:
                tr.end = "step_failed"
            continue
        for kind, p in _located(model, sc, a, b, sigma):
            tr.points.append(p)
            tr.events.append(ev.Event(kind, len(tr.points) - 1, p.dlA, p.state.FA))
            if kind in ev.END_EVENTS:
                tr.end = kind
                return tr
        if b.dlA > limits.feed:      # end exactly at the feed
            b = _at_feed(model, sc, a, b, sigma, limits.feed)
        tr.points.append(b)
        tr.end = _limit_reached(b, limits, len(tr.points))
        if c.iterations <= EASY:
            sigma = min(sigma * GROW, limits.sigma_max)
    return tr


def _cosine(sc: Scaling, t1, t2) -> float:
    return float(np.sum((sc.w * t1[0]) * (sc.w * t2[0])) + sc.wl ** 2 * t1[1] * t2[1])


def _same_contacts(a: Point, b: Point) -> bool:
    """Whether a and b have the same wall contacts (nodes with a force): where they differ the path
    has a corner (the penalty's stiffness makes it sharp), and the tangent may turn at any step."""
    return bool(np.array_equal(a.state.normal != 0.0, b.state.normal != 0.0))


def _limit_reached(p: Point, limits: Limits, count: int) -> str:
    if p.dlA >= limits.feed * (1.0 - ev.LOCATE_RTOL):
        return "feed_reached"
    if p.dlA <= 0.0:
        return "straight"
    return "max_points" if count >= limits.max_points else ""


def _along(model, sc, a: Point):
    """The function sigma -> the Point at arclength sigma from a (for locating events)."""
    def along(s):
        c = correct_along(model, sc, a.z, a.l, a.t, s)
        if not c.converged:
            raise ContinuationError(f"continuation: the corrector failed while locating an event at Delta_lA ~ {a.dlA:.6g}")
        return make_point(model, sc, c, a.t)
    return along


def _at_feed(model, sc, a: Point, b: Point, width: float, feed: float) -> Point:
    """The point between a and b where Delta_lA = feed."""
    along = _along(model, sc, a)
    return along(ev.illinois(lambda s: along(s).dlA - feed, 0.0, a.dlA - feed, width, b.dlA - feed, width))


def _located(model, sc, a: Point, b: Point, width: float) -> list:
    """The events between a and b (at arclength width from a), located and sorted along the arc:
    [(kind, Point)]."""
    along = _along(model, sc, a)
    found = []
    fold = (a.t[1] > 0) != (b.t[1] > 0)
    if fold:
        found.append(("fold", ev.illinois(lambda s: along(s).t[1], 0.0, a.t[1], width, b.t[1], width)))
    if a.spec.morse_index != b.spec.morse_index and not fold:
        m = min(a.spec.morse_index, b.spec.morse_index)
        s = ev.illinois(lambda s: along(s).spec.values[m], 0.0, a.spec.values[m], width, b.spec.values[m], width)
        found.append(("bifurcation", s))
    before, after = ev.signature(a.state.regions), ev.signature(b.state.regions)
    kind = ev.contact_change(before, after)
    if kind is not None:
        found.append((kind, ev.bisect(lambda s: ev.signature(along(s).state.regions) == before, 0.0, width, width)))
    cap = model.FBmax
    if np.isfinite(cap) and abs(b.state.FB) >= cap > abs(a.state.FB):
        found.append(("B_slips", ev.illinois(lambda s: abs(along(s).state.FB) - cap, 0.0, abs(a.state.FB) - cap,
                                             width, abs(b.state.FB) - cap, width)))
    return [(k, along(s)) for k, s in sorted(found, key=lambda e: e[1])]
