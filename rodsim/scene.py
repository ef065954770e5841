"""The scene: frozen, validated dataclasses, one per scenario-file section.

All values are nondimensional (EI = 1, L = 1 = distance from the feed hole A to the clamp B):
lengths in L, forces in EI/L^2, moments in EI/L, translational stiffnesses in EI/L^3, rotational
stiffness in EI/L. ``inf`` is allowed where a limit makes sense (rigid clamp, no slip at B).
Every check raises :class:`~rodsim.errors.ScenarioError` naming the parameter as ``section.key``.
"""
from __future__ import annotations

import dataclasses
import math
import numbers
import warnings
from dataclasses import dataclass, field

from .errors import ScenarioError
from .kernels.params import MASSES as KERNEL_MASSES, METHODS as KERNEL_METHODS

MIN_SEGMENTS = 16
MIN_LINE_SEGMENTS = 1.5    # the classifier's line length spans at least this many segments (a point contact
                           # spreads over 2-3 nodes, one segment of force-weighted spread)
LINE_LENGTH = 0.015        # L: the classifier's line length where contact.line_length is 0 (not set) and the mesh
                           # resolves it (rod.segments >= MIN_LINE_SEGMENTS / LINE_LENGTH = 100)
MAX_SEGMENTS = 5000        # the solves are O(n); the stability indicator's dense fall-back is O(n^3)
MIN_LINE_LENGTH = MIN_LINE_SEGMENTS / MAX_SEGMENTS   # L: no allowed mesh resolves a shorter line length
MAX_STEPS = 1_000_000
MAX_CYCLES = 1000
MAX_TOL = 1e-3             # EI/L^2: a looser residual no longer describes an equilibrium
WALL_STIFFNESS_RANGE = (1e3, 1e12)   # EI/L^3 per node: below, the rod passes through the walls
MAX_H = 0.2
METHODS = tuple(KERNEL_METHODS)
MASSES = tuple(KERNEL_MASSES)
SYMMETRIES = ("none", "mirror")
DEFAULT_DT = {"fire": 1.0, "kinetic": 0.5, "viscous": 1.0,   # pseudo-time steps, in units of the banded mass
              "newton": 1.0}                              # (Newton: that of its FIRE fallback)


def _number(name, value, *, low=None, low_open=False, allow_inf=False, integer=False, high=None):
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ScenarioError(f"{name} must be a number, got {value!r}")
    try:
        as_float = float(value)
    except OverflowError:
        raise ScenarioError(f"{name} is too large, got an integer of {len(str(value))} digits") from None
    if math.isnan(as_float):
        raise ScenarioError(f"{name} must not be NaN")
    if math.isinf(value) and not (allow_inf and value > 0):
        raise ScenarioError(f"{name} must be finite, got {value!r}")
    if integer and not (isinstance(value, numbers.Integral) or float(value).is_integer()):
        raise ScenarioError(f"{name} must be an integer, got {value!r}")
    if low is not None and (value <= low if low_open else value < low):
        raise ScenarioError(f"{name} must be {'>' if low_open else '>='} {low}, got {value!r}")
    if high is not None and value > high:
        raise ScenarioError(f"{name} must be <= {high:g}, got {value!r}")
    return int(value) if integer else as_float


@dataclass(frozen=True)
class Channel:
    """Straight channel of clearance 2h: rigid walls y = +h and y = -h for 0 <= x <= L."""
    h: float = 0.05

    def __post_init__(self):
        h = _number("channel.h", self.h, low=0.0, low_open=True)
        if h > MAX_H:
            raise ScenarioError(f"channel.h must be <= {MAX_H} (a narrow channel, h << L), got {h}")
        object.__setattr__(self, "h", h)


@dataclass(frozen=True)
class Rod:
    """The discretization: number of segments between A and B, and whether the bending energy carries
    the dispersion correction that makes the free phases fourth-order accurate (kernels.forces)."""
    segments: int = 100
    dispersion_correction: bool = True

    def __post_init__(self):
        n = _number("rod.segments", self.segments, integer=True, high=MAX_SEGMENTS)
        if n < MIN_SEGMENTS:
            raise ScenarioError(f"rod.segments must be >= {MIN_SEGMENTS} to resolve the scene, got {n}")
        object.__setattr__(self, "segments", n)
        if not isinstance(self.dispersion_correction, bool):
            raise ScenarioError(f"rod.dispersion_correction must be true or false, got {self.dispersion_correction!r}")


@dataclass(frozen=True)
class Clamp:
    """Clamp B at x = L: transverse spring alpha (EI/L^3), rotational spring beta (EI/L), both pads
    pressing with preload F1 (EI/L^2) and friction coefficient mu_B: F_Bmax = 2 mu_B F1."""
    alpha: float = math.inf
    beta: float = math.inf
    preload: float = math.inf
    mu: float = 1.0

    def __post_init__(self):
        for key in ("alpha", "beta", "preload", "mu"):
            object.__setattr__(self, key, _number(f"clamp.{key}", getattr(self, key), low=0.0, allow_inf=True))

    @property
    def FBmax(self) -> float:
        """Static friction capacity at B, 2 mu_B F1 (EI/L^2); 0 if either factor is 0."""
        if self.mu == 0.0 or self.preload == 0.0:
            return 0.0
        return 2.0 * self.mu * self.preload


@dataclass(frozen=True)
class Walls:
    """Wall contact: Coulomb coefficient mu1, penalty stiffness per node (EI/L^3), and the stiffness of
    the tangential stick spring that regularizes Coulomb friction (EI/L^3; exact Coulomb as it -> inf).
    ``stick_stiffness = 0`` means: equal to ``stiffness``."""
    mu: float = 0.0
    stiffness: float = 1e7
    stick_stiffness: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "mu", _number("walls.mu", self.mu, low=0.0))
        object.__setattr__(self, "stiffness", _number("walls.stiffness", self.stiffness, low=WALL_STIFFNESS_RANGE[0],
                                                      high=WALL_STIFFNESS_RANGE[1]))
        k_t = _number("walls.stick_stiffness", self.stick_stiffness, low=0.0, high=WALL_STIFFNESS_RANGE[1])
        object.__setattr__(self, "stick_stiffness", k_t if k_t > 0.0 else self.stiffness)


@dataclass(frozen=True)
class Loading:
    """Quasi-static feeding at A: Delta_lA from 0 to ``feed`` (L) in ``steps`` equal steps, and back to 0
    in as many again when ``unload``; the whole path repeated ``cycles`` times."""
    feed: float = 0.02
    steps: int = 100
    unload: bool = True
    cycles: int = 1

    def __post_init__(self):
        object.__setattr__(self, "feed", _number("loading.feed", self.feed, low=0.0, low_open=True))
        object.__setattr__(self, "steps", _number("loading.steps", self.steps, low=1, integer=True, high=MAX_STEPS))
        object.__setattr__(self, "cycles", _number("loading.cycles", self.cycles, low=1, integer=True, high=MAX_CYCLES))
        if not isinstance(self.unload, bool):
            raise ScenarioError(f"loading.unload must be true or false, got {self.unload!r}")


@dataclass(frozen=True)
class Solver:
    """The equilibrium solve at each load step.

    method: ``fire`` (Bitzek et al. 2006), ``kinetic`` (kinetic damping) or ``viscous`` (adaptive viscous
    damping), the dynamic relaxations, or ``newton`` (rodsim.kernels.newton: the implicit static solve,
    which also converges to unstable equilibria; a step where it fails is retried with FIRE); mass: ``banded`` (stiffness-shaped fictitious mass) or ``diagonal`` (Gershgorin scaling);
    tol: residual generalized force per unit length (EI/L^2); dt: pseudo-time step (FIRE: its maximum;
    0 = the method's default, :data:`DEFAULT_DT`);
    damping: viscous coefficient (0 = adaptive); max_iter: per relaxation; allow_unconverged: keep
    going (flagging the step) instead of failing when a step does not converge; symmetry: ``none``, or
    ``mirror`` to restrict the relaxation to shapes symmetric about x = L/2 (follows the symmetric branch
    of a mirror-symmetric scene: rigid clamp, frictionless walls; the stability indicator tells whether
    that branch is stable against asymmetric perturbations); stability: compute the stability indicator
    of every step (rodsim.stability; costs about 2n force evaluations and an n x n eigenproblem a step);
    accuracy: requested relative error in F_A (0 = off): with accuracy > 0, rodsim.accuracy.resolve sets
    rod.segments and solver.tol (and contact.line_length if the segments need it) from an error model
    fitted against the elastica; the scenario loader and rodsim.simulate apply it.
    """
    method: str = "fire"
    tol: float = 1e-7
    dt: float = 0.0
    mass: str = "banded"
    damping: float = 0.0
    max_iter: int = 20000
    allow_unconverged: bool = False
    symmetry: str = "none"
    stability: bool = False
    accuracy: float = 0.0

    def __post_init__(self):
        if self.method not in METHODS:
            raise ScenarioError(f"solver.method must be one of {', '.join(METHODS)}, got {self.method!r}")
        if self.symmetry not in SYMMETRIES:
            raise ScenarioError(f"solver.symmetry must be one of {', '.join(SYMMETRIES)}, got {self.symmetry!r}")
        if self.mass not in MASSES:
            raise ScenarioError(f"solver.mass must be one of {', '.join(MASSES)}, got {self.mass!r}")
        object.__setattr__(self, "tol", _number("solver.tol", self.tol, low=0.0, low_open=True, high=MAX_TOL))
        object.__setattr__(self, "dt", _number("solver.dt", self.dt, low=0.0, high=100.0))
        object.__setattr__(self, "damping", _number("solver.damping", self.damping, low=0.0))
        object.__setattr__(self, "max_iter", _number("solver.max_iter", self.max_iter, low=1, integer=True, high=10**9))
        if not isinstance(self.stability, bool):
            raise ScenarioError(f"solver.stability must be true or false, got {self.stability!r}")
        if not isinstance(self.allow_unconverged, bool):
            raise ScenarioError(f"solver.allow_unconverged must be true or false, got {self.allow_unconverged!r}")
        accuracy = _number("solver.accuracy", self.accuracy, low=0.0)
        if accuracy >= 1.0:
            raise ScenarioError(f"solver.accuracy is a relative error in F_A and must be < 1 (0 = off), got {accuracy!r}")
        object.__setattr__(self, "accuracy", accuracy)


class CoarseMeshWarning(UserWarning):
    """A requested value is finer than the mesh resolves; the run uses the resolvable one instead."""


def line_length_for(segments: int, line_length: float = 0.0) -> float:
    """The line length (L) the classifier uses on a rod of ``segments`` segments: ``line_length``
    (LINE_LENGTH when 0, not set), raised to the shortest flat the mesh tells from a point contact,
    MIN_LINE_SEGMENTS segment lengths (MIN_LINE_SEGMENTS L / segments)."""
    return max(line_length if line_length > 0.0 else LINE_LENGTH, MIN_LINE_SEGMENTS / segments)


@dataclass(frozen=True)
class Contact:
    """Pattern classification: a contact region counts as a line when its flat length exceeds the line
    length (L); nodes within ``gap_tol * h`` of a wall join neighbouring contacts into one region.
    ``line_length = 0`` (the default) means: LINE_LENGTH, or on a mesh too coarse to resolve it the
    shortest flat it resolves (:func:`line_length_for`, MIN_LINE_SEGMENTS segments; a point contact
    spreads over one). A line length set below that is raised to it with a CoarseMeshWarning.
    :attr:`Scene.line_length` is the value used."""
    line_length: float = 0.0
    gap_tol: float = 0.01

    @classmethod
    def for_segments(cls, segments: int, line_length: float = 0.0, gap_tol: float = 0.01) -> "Contact":
        """The classification for a rod of ``segments`` segments, with the line length set explicitly to
        :func:`line_length_for` (the value a scene derives)."""
        return cls(line_length=line_length_for(segments, line_length), gap_tol=gap_tol)

    def __post_init__(self):
        line_length = _number("contact.line_length", self.line_length, low=0.0, high=0.5)
        if 0.0 < line_length < MIN_LINE_LENGTH:
            raise ScenarioError(f"contact.line_length={line_length!r} is shorter than any mesh resolves: it needs "
                                f"rod.segments >= {MIN_LINE_SEGMENTS:g} / contact.line_length, more than the maximum "
                                f"{MAX_SEGMENTS}; give contact.line_length >= {MIN_LINE_LENGTH:g}, or 0 to derive it "
                                f"from the mesh")
        object.__setattr__(self, "line_length", line_length)
        object.__setattr__(self, "gap_tol", _number("contact.gap_tol", self.gap_tol, low=0.0, high=1.0))


@dataclass(frozen=True)
class Units:
    """Physical scales: bending stiffness EI (N m^2) and length L (m, from A to B). Every other section
    holds nondimensional values; a scenario file with a ``[units]`` section gives h, alpha, beta,
    preload and feed in SI units instead (converted on loading, see :data:`PHYSICAL_KEYS`), and its
    outputs carry physical columns too."""
    EI: float = 1.0
    L: float = 1.0

    def __post_init__(self):
        object.__setattr__(self, "EI", _number("units.EI", self.EI, low=0.0, low_open=True))
        object.__setattr__(self, "L", _number("units.L", self.L, low=0.0, low_open=True))

    @property
    def physical(self) -> bool:
        return (self.EI, self.L) != (1.0, 1.0)

    @property
    def force(self) -> float:
        """The force unit EI/L^2 in N."""
        return self.EI / self.L ** 2


# key -> (SI unit, exponent of L, exponent of EI) in the nondimensional value = physical * L^a * EI^b
PHYSICAL_KEYS = {"channel.h": ("m", -1, 0), "clamp.alpha": ("N/m", 3, -1), "clamp.beta": ("N m/rad", 1, -1),
                 "clamp.preload": ("N", 2, -1), "loading.feed": ("m", -1, 0)}

SECTIONS = {"channel": Channel, "rod": Rod, "clamp": Clamp, "walls": Walls,
            "loading": Loading, "solver": Solver, "contact": Contact, "units": Units}


@dataclass(frozen=True)
class Scene:
    """A complete scene; cross-parameter checks happen here."""
    channel: Channel = field(default_factory=Channel)
    rod: Rod = field(default_factory=Rod)
    clamp: Clamp = field(default_factory=Clamp)
    walls: Walls = field(default_factory=Walls)
    loading: Loading = field(default_factory=Loading)
    solver: Solver = field(default_factory=Solver)
    contact: Contact = field(default_factory=Contact)
    units: Units = field(default_factory=Units)

    def __post_init__(self):
        n, h = self.rod.segments, self.channel.h
        asked = self.contact.line_length
        if 0.0 < asked < self.line_length:
            warnings.warn(f"contact.line_length={asked:g} is shorter than {MIN_LINE_SEGMENTS:g} segments of "
                          f"rod.segments={n}, the shortest flat the mesh tells from a point contact: classifying "
                          f"with line length {self.line_length:.4g} (rod.segments >= "
                          f"{math.ceil(MIN_LINE_SEGMENTS / asked - 1e-9)} resolves {asked:g})",
                          CoarseMeshWarning, stacklevel=3)
        if self.solver.symmetry == "mirror" and not (
                math.isinf(self.clamp.alpha) and math.isinf(self.clamp.beta) and self.walls.mu == 0.0):
            raise ScenarioError("solver.symmetry = 'mirror' needs a mirror-symmetric scene: clamp.alpha = "
                                "clamp.beta = inf and walls.mu = 0")
        capacity = self.feed_capacity
        if self.loading.feed > capacity:
            raise ScenarioError(
                f"loading.feed={self.loading.feed} pushes more material than the channel holds at this "
                f"resolution (at most {capacity:.4g} for channel.h={h}, rod.segments={n})")

    @property
    def line_length(self) -> float:
        """The line length (L) the pattern classifier uses: contact.line_length, or LINE_LENGTH if it is
        0, raised to what rod.segments resolves (:func:`line_length_for`)."""
        return line_length_for(self.rod.segments, self.contact.line_length)

    @property
    def feed_capacity(self) -> float:
        """Largest Delta_lA the scene can hold: the extra length of a wave y = h sin(2 pi x / lambda)
        filling the clearance with the shortest wavelength the mesh resolves (lambda = 8 segments),
        pi^2 h^2 L / lambda^2, and never more than L/2."""
        wavelength = 8.0 / self.rod.segments
        return min(0.5, math.pi ** 2 * self.channel.h ** 2 / wavelength ** 2)

    def with_(self, **changes) -> "Scene":
        """A copy with dotted-key changes, e.g. ``scene.with_(**{"channel.h": 0.02})`` or ``with_(h=0.02)``
        for a key whose name is unique across sections. The values are nondimensional, as the scene's
        (changes in a scenario file's units, SI with ``[units]``: rodsim.scenario.scene_from_table);
        ``solver.accuracy`` is not resolved here (rodsim.simulate resolves it)."""
        sections = {name: dataclasses.asdict(getattr(self, name)) for name in SECTIONS}
        for key, value in changes.items():
            section, _, name = key.rpartition(".")
            if not section:
                owners = [s for s, d in sections.items() if name in d]
                if len(owners) != 1:
                    raise ScenarioError(f"key {name!r} is {'ambiguous' if owners else 'unknown'}; use section.key")
                section = owners[0]
            if section not in sections:
                raise ScenarioError(f"unknown section [{section}]")
            if name not in sections[section]:
                raise ScenarioError(f"unknown key {section}.{name}")
            sections[section][name] = value
        return scene_from_dict(sections)

    def to_dict(self) -> dict:
        """The scene as nested sections, nondimensional, with its ``units`` (inf stays float inf)."""
        return {name: dataclasses.asdict(getattr(self, name)) for name in SECTIONS}


def to_nondimensional(data: dict) -> dict:
    """A scenario table with ``[units]``: its PHYSICAL_KEYS converted from SI to nondimensional values."""
    units = data.get("units")
    if not isinstance(units, dict):
        return data
    scale = Units(**{k: v for k, v in units.items() if k in ("EI", "L")})
    out = {k: dict(v) if isinstance(v, dict) else v for k, v in data.items()}
    for key, (_, a, b) in PHYSICAL_KEYS.items():
        section, name = key.split(".")
        table = out.get(section)
        if isinstance(table, dict) and name in table:
            value = _number(key, table[name], allow_inf=True)
            table[name] = value * scale.L ** a * scale.EI ** b
    return out


def scene_from_dict(data: dict) -> Scene:
    """Build a Scene from nondimensional ``{section: {key: value}}``; unknown sections or keys are errors."""
    if not isinstance(data, dict):
        raise ScenarioError("a scenario must be a table of sections")
    parts = {}
    for section, values in data.items():
        cls = SECTIONS.get(section)
        if cls is None:
            raise ScenarioError(f"unknown section [{section}] (known: {', '.join(SECTIONS)})")
        if not isinstance(values, dict):
            raise ScenarioError(f"[{section}] must be a table of keys, got {values!r}")
        known = {f.name for f in dataclasses.fields(cls)}
        for key in values:
            if key not in known:
                raise ScenarioError(f"unknown key {section}.{key} (known: {', '.join(sorted(known))})")
        try:
            parts[section] = cls(**values)
        except TypeError as exc:  # pragma: no cover - guarded by the key check above
            raise ScenarioError(f"[{section}]: {exc}") from None
    return Scene(**parts)
