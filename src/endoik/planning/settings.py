"""The planner's settings: one typed tree, every knob a field with the reason for its default.

:class:`PlannerSettings` is the root; its parts follow the pipeline: the front end's
candidates (:class:`FrontEndSettings`, :class:`Candidate`), the search itself
(:class:`~endoik.planning.search.SearchSettings`, derived from the scene's scale unless
given), the seed (:class:`SeedSettings`), the refinement (:class:`RefineSettings`), the
local planner (:class:`LocalSettings`) and the timing (:class:`TimingSettings`).  No
tuning constant lives in a module: each stage reads its knobs from here.

A user changes them in Python (``PlannerSettings(time_limit=10)``, or
:meth:`PlannerSettings.with_overrides` with dotted names such as
``{"seed.nominal_speed": 2.0, "search.resolution": 0.2}``), at the command line
(``endoik plan SCENE --set seed.nominal_speed=2``) or in a scene's ``[planner]`` table
(``[planner.seed]`` ``nominal_speed = 2.0``).  Scenes describe the problem only.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

from ..common.errors import InputError, brief


@dataclass(frozen=True)
class Candidate:
    """One front-end candidate.

    Attributes
    ----------
    margin : float
        Its clearance, in multiples of the search's margin.
    steering : tuple of float or None
        Fractions of the sharpest arc's curvature it steers at (``None``: the search's).
    lock : float
        Fraction of the steering bound its sharpest arcs use (room for the refinement).
    reversals : int
        The most changes of gear of a path it accepts (more is no manoeuvre a driver makes).
    """

    margin: float = 1.0
    steering: tuple[float, ...] | None = None
    lock: float = 0.9
    reversals: int = 12


@dataclass(frozen=True)
class FrontEndSettings:
    """The front end's candidates and its share of the time.

    Attributes
    ----------
    candidates : tuple of Candidate
        Tried in turn until one gives a plan that passes: the default margin, three times
        it, finer steering close in, and the whole steering range with the many short
        moves that a slot barely longer than the car takes.
    search_share : float
        Fraction of the time limit, split evenly among the candidates, that their searches
        may take (the last may take all that is left): a search that finds a path usually
        does so in a small part of it, and one that does not leaves time for the next.
    margin_extra : float
        Metres the search keeps beyond the scene's margin (room for the refinement).
    """

    candidates: tuple[Candidate, ...] = (
        Candidate(margin=1.0),
        Candidate(margin=3.0),
        Candidate(margin=0.4, steering=(-1.0, -0.5, 0.0, 0.5, 1.0)),
        Candidate(margin=0.4, lock=1.0, reversals=40),
    )
    search_share: float = 1 / 3
    margin_extra: float = 0.03


@dataclass(frozen=True)
class SeedSettings:
    """How a front-end path becomes an endogenous configuration.

    Attributes
    ----------
    nominal_speed : float
        Peak speed of the nominal timing (m/s); the final timing comes from the bounds.
    min_duration : float
        Shortest nominal part (s): a short part still leaves time to steer (the final
        timing shortens it).
    spacing : float
        Largest travel per integration step at the nominal peak speed (m).
    steps : tuple of int
        The fewest and the most integration steps (bounded cost, enough resolution).
    steps_per_half_wave : int
        Steps per half-wave of the fastest basis function of the shortest part (RK4
        keeps its order at the kinks, which fall on grid points).
    """

    nominal_speed: float = 1.0
    min_duration: float = 3.0
    spacing: float = 0.08
    steps: tuple[int, int] = (100, 1600)
    steps_per_half_wave: int = 6


@dataclass(frozen=True)
class RefineSettings:
    """The refinement of a seed.

    Attributes
    ----------
    tracking : tuple of float
        Weights of the path's rows in the stages: fitted to the path, then free.
    fit_tol : float
        A stage that follows the path ends when a step lowers its cost by less than this
        fraction.
    chunk : int
        Iterations between two looks at the clock.
    near : float
        Obstacles farther than this (metres, or half a body length if more) from the
        footprints along the seed are left out of the refinement (the check sees them all).
    margin_guard : float
        Metres added to a margin the scene sets: the exterior penalty ends a little inside
        its constraint, and the body moves between the grid's instants.
    repair : float
        The relaxation of the repair of a plan the check finds infeasible (negative: more
        clearance than asked, in units of the body's size).
    contacts : int
        The deepest obstacle contacts per instant that enter the residual.
    broad_phase : bool
        Each instant of the grid sees only the pieces near its footprint, found again every
        ``chunk`` iterations (a step's cost then follows the path, not the scene).
    check_reserve : float
        Fraction of the time limit the refinement leaves, at its end, to the last retiming
        and check (a plan then ends near its limit, not a check's time after it).
    reach : float
        Metres around an instant's footprint box within which the broad phase gives it a
        piece.  A plan that reaches is looked at again with the pieces near where it then
        runs, so a piece it moved into unseen is found (and the check sees every piece).
    smooth : tuple of float
        ``(s, a, d)``: the weights of the steering effort ``∫ Σ u_i² dt``, the acceleration
        effort ``∫ (dv/dt)² dt`` and the drive's energy ``∫ v² dt`` (which keeps the path
        from growing), lowered once a plan reaches (:mod:`~.effort`); zeros (the default)
        keep the first plan that reaches.  ``(1e-3, 1e-4, 5e-4)`` is what ``make
        bench-driving`` measures: a few per cent less steering effort at the median, for
        about half as much planning time again (its table in the planning docs).
    smooth_length : float
        The fraction by which the smoothing may lengthen the path; a longer one is not kept.
    smooth_iterations : int
        The most iterations of the smoothing's fit.
    """

    tracking: tuple[float, ...] = (1.0, 0.03, 0.0)
    fit_tol: float = 1e-3
    chunk: int = 25
    near: float = 2.0
    margin_guard: float = 0.01
    repair: float = -0.02
    contacts: int = 4
    broad_phase: bool = True
    reach: float = 0.5
    check_reserve: float = 0.05
    smooth: tuple[float, float, float] = (0.0, 0.0, 0.0)
    smooth_length: float = 0.01
    smooth_iterations: int = 25

    def __post_init__(self):
        s = self.smooth
        if not isinstance(s, tuple) or len(s) != 3 or not all(_finite(v) and v >= 0 for v in s):
            raise InputError(
                "refine.smooth", "three weights ≥ 0 (steering, acceleration, drive)", brief(s)
            )


@dataclass(frozen=True)
class LocalSettings:
    """The local planner (no front end; it needs ``T``).

    Attributes
    ----------
    harmonics : tuple of int or None
        Harmonics per input of its Fourier basis (``None``: the vehicle's).
    steps : int
        RK4 steps of the horizon.
    starts : int
        Initial guesses run at once.
    lam0 : tuple of float or None
        The first guess (``None``: a forward-and-back drive).
    relaxation : tuple of float
        The stages of the relaxation continuation (widened bounds, thinner obstacles).
    guess_spread : float
        Standard deviation of the random coefficients of the other guesses.
    guess_seed : int
        Seed of those random coefficients (the same plan every run).
    """

    harmonics: tuple[int, ...] | None = None
    steps: int = 200
    starts: int = 1
    lam0: tuple[float, ...] | None = None
    relaxation: tuple[float, ...] = (2.0, 1.0, 0.5, 0.3, 0.2, 0.12, 0.06, 0.03, 0.0)
    guess_spread: float = 0.1
    guess_seed: int = 0


@dataclass(frozen=True)
class TimingSettings:
    """The timing of a refined path.

    Attributes
    ----------
    safety : float
        Fraction of each bound the retimed plan uses (round-off room for the check).
    samples_per_segment : int
        Samples of each part where the bounds are measured.
    """

    safety: float = 0.995
    samples_per_segment: int = 400


@dataclass(frozen=True)
class ReachSettings:
    """How a scene whose vehicle carries an arm is planned (:mod:`~endoik.planning.reach`).

    Attributes
    ----------
    headings : int
        Headings of the placement seeds, evenly round the circle from the start's.
    postures : int
        Postures of the placement seeds: the rest posture and others within the limits.
    tried : int
        Most placements planned to, in order, before the plan is given up.
    newton_steps : int
        Gauss–Newton steps of the placement and joint solves.
    solved : float
        A placement solves the kinematics when its task-space error is below this.
    """

    headings: int = 16
    postures: int = 6
    tried: int = 3
    newton_steps: int = 40
    solved: float = 1e-10


@dataclass(frozen=True)
class PlannerSettings:
    """Everything the planner may be told.

    Attributes
    ----------
    time_limit : float
        Seconds for the whole plan (search, refinement, checks).
    method : str
        ``"stacked"`` (the default) or ``"penalty"``; ``"local"``
        skips the front end (the local planner, which needs ``T``).
    max_iter : int
        Iterations per refinement stage.
    candidates : int
        How many of :attr:`FrontEndSettings.candidates` are tried.
    weight : float
        Penalty weight of the violations.
    search : SearchSettings or None
        The front end's settings (``None``: derived from the scene's scale,
        :meth:`SearchSettings.for_scene`, with ``search_overrides`` applied).
    search_overrides : tuple of (str, value)
        Fields of the derived search settings given by name.
    front_end, seed, refine, local, timing, reach
        The stages' settings (``reach``: a vehicle with an arm).
    """

    time_limit: float = 60.0
    method: str = "stacked"
    max_iter: int = 300
    candidates: int = 4
    weight: float = 10.0
    search: object = None
    search_overrides: tuple = ()
    front_end: FrontEndSettings = field(default_factory=FrontEndSettings)
    seed: SeedSettings = field(default_factory=SeedSettings)
    refine: RefineSettings = field(default_factory=RefineSettings)
    local: LocalSettings = field(default_factory=LocalSettings)
    timing: TimingSettings = field(default_factory=TimingSettings)
    reach: ReachSettings = field(default_factory=ReachSettings)

    def __post_init__(self):
        from .methods import METHODS

        if self.method not in METHODS + ("local",):
            raise InputError(
                "method", f"one of {', '.join(METHODS + ('local',))}", repr(self.method)
            )
        for name, lo, hi in (
            ("time_limit", 0.1, 86_400.0),
            ("max_iter", 1, 100_000),
            ("candidates", 1, len(self.front_end.candidates)),
            ("weight", 1e-6, 1e6),
        ):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not lo <= v <= hi:
                raise InputError(name, f"a number within [{lo:g}, {hi:g}]", brief(v))

    def with_overrides(self, overrides: dict, where: str = "settings") -> PlannerSettings:
        """These settings with fields given by dotted name (``"seed.nominal_speed"``,
        ``"search.resolution"``, ``"time_limit"``); each value is checked against the
        field's default (its kind, finite, positive where the default is)."""
        out = self
        for name, value in overrides.items():
            label = f"{where} {name}" if where.startswith("--") else f"{where}.{name}"
            _bounded(str(name), value, label)
            out = _override(out, str(name).split("."), value, label)
        return out

    @classmethod
    def from_table(cls, table: dict, where: str = "planner") -> PlannerSettings:
        """Settings from a scene's ``[planner]`` table (nested tables for the parts)."""
        return cls().with_overrides(flat_table(table, where), where)


def flat_table(table, where: str, prefix: str = "") -> dict:
    """A nested settings table as ``{dotted name: value}``."""
    if not isinstance(table, dict):
        raise InputError(where, "a table of planner settings", brief(table))
    out = {}
    for key, value in table.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out |= flat_table(value, f"{where}.{key}", f"{name}.")
        else:
            out[name] = value
    return out


LIMITS = {
    "local.steps": (10, 20_000),
    "local.starts": (1, 64),
    "seed.steps": (10, 20_000),
    "refine.chunk": (1, 100_000),
    "refine.contacts": (1, 64),
    "refine.smooth_iterations": (1, 100_000),
    "timing.samples_per_segment": (10, 100_000),
    "search.max_nodes": (1, 10_000_000),
    "search.heading_bins": (4, 3_600),
    "search.short_steps": (0, 12),
    "local.harmonics": (0, 50),
    "reach.headings": (1, 720),
    "reach.postures": (1, 64),
    "reach.tried": (1, 100),
    "reach.newton_steps": (1, 10_000),
}
"""Bounds of the settings that set how much memory and time a plan takes: counts, so
integers (each entry of a list within them too)."""


def _bounded(name: str, value, where: str) -> None:
    """Each number of a setting in :data:`LIMITS` is an integer within its bounds."""
    if name not in LIMITS:
        return
    lo, hi = LIMITS[name]
    values = value if isinstance(value, list | tuple) else [value]
    for v in values:
        if (
            isinstance(v, bool)
            or not isinstance(v, int | float)
            or not lo <= v <= hi
            or not float(v).is_integer()
        ):
            raise InputError(where, f"integers within [{lo:g}, {hi:g}]", brief(value))


def _override(obj, path: list[str], value, where: str):
    from .search import SearchSettings

    head, rest = path[0], path[1:]
    if isinstance(obj, PlannerSettings) and head == "search" and rest and obj.search is None:
        if len(rest) != 1 or rest[0] not in {f.name for f in dataclasses.fields(SearchSettings)}:
            raise InputError(where, "a field of SearchSettings", ".".join(rest))
        default = getattr(SearchSettings(), rest[0])
        pairs = dict(obj.search_overrides) | {rest[0]: _checked(value, default, where)}
        return dataclasses.replace(obj, search_overrides=tuple(sorted(pairs.items())))
    names = {f.name for f in dataclasses.fields(obj)} - {"search_overrides"}
    if head not in names:
        raise InputError(where, f"a setting ({', '.join(sorted(names))})", repr(head))
    current = getattr(obj, head)
    if rest:
        if not dataclasses.is_dataclass(current):
            raise InputError(where, f"a setting ({head} has no parts)", ".".join(rest))
        return dataclasses.replace(obj, **{head: _override(current, rest, value, where)})
    if dataclasses.is_dataclass(current):
        raise InputError(where, f"a setting of {head} by name ({head}.NAME)", brief(value))
    return dataclasses.replace(obj, **{head: _checked(value, current, where)})


def _finite(v) -> bool:
    """A number that float64 holds, finite (an integer too large for it is not)."""
    if isinstance(v, bool) or not isinstance(v, int | float):
        return False
    try:
        return math.isfinite(v)
    except OverflowError:
        return False


def _checked(value, default, where: str):
    """``value`` as the kind of ``default``: a number (finite; positive where the default
    is), a string, or a tuple of numbers (candidates are set in Python only)."""
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise InputError(where, "true or false", brief(value))
        return value
    if isinstance(default, str):
        if not isinstance(value, str):
            raise InputError(where, "a string", brief(value))
        return value
    if default is None or isinstance(default, tuple):
        if value is None:
            return None
        if isinstance(value, list | tuple) and all(_finite(v) for v in value):
            return tuple(value)
        raise InputError(where, "a list of finite numbers", brief(value))
    if not _finite(value):
        raise InputError(where, "a finite number", brief(value))
    if isinstance(default, int) and not float(value).is_integer():
        raise InputError(where, "an integer", brief(value))
    if default > 0 and value <= 0:
        raise InputError(where, "a positive number", brief(value))
    if abs(value) > 1e9:
        raise InputError(where, "a number within ±1e9", brief(value))
    return type(default)(value)
