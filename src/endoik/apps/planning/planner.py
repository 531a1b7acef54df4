"""Plan a motion for a scene: a global search seeds the endogenous refinement.

The pipeline of :func:`plan`, as hybrid A* + OBCA planners do it:

1. **Front end** (:mod:`~endoik.apps.planning.search`): hybrid A* with
   Reeds–Shepp shots finds a collision-free path of the scene's footprint with
   the gear changes a driver would use, or proves that none exists
   (``no_path``).
2. **Seed** (:mod:`~endoik.apps.planning.seeding`): the path becomes an
   endogenous configuration, one block of controls per forward or reverse
   part, at rest at every change of gear; ``λ0`` is fitted to it.
3. **Refinement**: the stacked Levenberg–Marquardt iteration of the
   constrained end-point map (Janiak & Tchoń's penalty, one residual per
   violation, :mod:`~endoik.apps.planning.methods`) from the seed to the exact
   goal, with every state bound and obstacle, and rest to rest.  It first
   stays near the path (tracking rows with weights :data:`TRACKING`), then
   drops it.
4. **Timing** (:mod:`~endoik.apps.planning.timing`): each part is run as fast
   as the speed, steering-rate and acceleration bounds allow (exact for a
   driftless system), or slowed to the scene's ``T``.
5. **Check** (:mod:`~endoik.apps.planning.checker`): an independent
   re-integration and a swept-footprint geometry check decide the status.

When a candidate fails, the next one comes from the front end with more
clearance.  The car with a trailer is not searched yet: it is planned by the
local planner (:mod:`~endoik.apps.planning.local`), which needs ``T``.
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass, field, replace

import jax
import numpy as np

from ...solving.status import Status
from .checker import Check, check
from .collision import Collider, inscribed_radius
from .search import SearchOutcome, SearchSettings, search, separated
from .seeding import Seed, seed_from_path

CONVERGED_MESSAGE = (
    "converged: the independent check re-integrated the plan; it reaches the goal within the "
    "tolerance, holds every bound, and its footprint meets no obstacle, at the samples or "
    "between them"
)

TRACKING = (1.0, 0.03, 0.0)
"""Weights of the path's rows in the refinement's stages: fitted to the path, then free."""

REFINE = -0.02
"""Relaxation of the last repair of a plan that the check finds infeasible (a corner that
cuts an obstacle between two grid points): 2 cm more clearance and bounds tightened by
1 % of their half-width.  The first repair keeps the scene's bounds and also holds the
states between grid points (:attr:`Constraints.between_points`): a steering angle at its
bound in a tight slot may swing past it between two of them."""

FIT_TOL = 1e-3
"""A stage that follows the path ends when a step lowers its cost by less than this fraction."""

CANDIDATES = (
    dict(margin=1.0),
    dict(margin=3.0),
    dict(margin=0.4, steering=(-1.0, -0.5, 0.0, 0.5, 1.0)),
    dict(margin=0.4, lock=1.0, reversals=40),
)
"""The front end's settings for each candidate: its clearance in multiples of the default
margin, finer steering for the third, and for the last the whole steering range and
the many short moves that a slot barely longer than the car takes (``lock``: the
fraction of the steering bound its sharpest arcs use, :data:`LOCK` unless given;
``reversals``: the most changes of gear, :data:`MAX_REVERSALS` unless given).  A
candidate is skipped when one with no more clearance and at least its steering
found no path."""


@dataclass(frozen=True)
class PlannerSettings:
    """Everything the planner may be told; ``None`` fields are derived from the scene.

    Attributes
    ----------
    time_limit : float
        Seconds for the whole plan (search, refinement, checks).
    method : str
        ``"stacked"`` (the default), ``"penalty"`` or ``"priority"``; ``"local"``
        skips the front end (the local planner, which needs ``T``).
    max_iter : int
        Iterations per refinement stage.
    candidates : int
        Front-end paths tried in turn (:data:`CANDIDATES`).
    weight : float or None
        Penalty weight of the violations (default 10, or the scene's ``weight``).
    search : SearchSettings or None
        The front end's settings (default :meth:`SearchSettings.for_scene`).
    """

    time_limit: float = 60.0
    method: str = "stacked"
    max_iter: int = 300
    candidates: int = 4
    weight: float | None = None
    search: SearchSettings | None = None

    def __post_init__(self):
        from ...common.errors import InputError
        from .methods import METHODS

        if self.method not in METHODS + ("local",):
            raise InputError(
                "method", f"one of {', '.join(METHODS + ('local',))}", repr(self.method)
            )
        for name, lo, hi in (
            ("time_limit", 0.1, 86_400.0),
            ("max_iter", 1, 100_000),
            ("candidates", 1, len(CANDIDATES)),
        ):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not lo <= v <= hi:
                raise InputError(name, f"a number within [{lo:g}, {hi:g}]", repr(v))
        if self.weight is not None and not 1e-6 <= self.weight <= 1e6:
            raise InputError("weight", "a number within [1e-6, 1e6]", self.weight)


@dataclass(frozen=True)
class Plan:
    """A plan and what was measured about it (the scene's local frame; :meth:`to_dict` gives
    world coordinates).

    Attributes
    ----------
    status : Status
        ``converged`` only when the independent check passed.
    message : str
    lam, basis
        The plan's coefficients and basis (``basis.T`` is the horizon used).
    check : Check or None
        The independent check (None when no plan was made).
    path : SearchPath or None
        The front end's path.
    seed : ndarray or None
        ``λ0`` fitted to the path.
    """

    status: Status
    message: str
    scene: object
    method: str
    lam: np.ndarray | None
    basis: object
    iterations: int
    wall_seconds: float
    compile_seconds: float
    check: Check | None
    path: object = None
    seed: np.ndarray | None = None
    search: dict = field(default_factory=dict)

    @property
    def success(self) -> bool:
        return self.status == Status.CONVERGED

    @property
    def exit_code(self) -> int:
        return 0 if self.success else 1

    @property
    def T(self) -> float | None:
        return None if self.basis is None else float(self.basis.T)

    def to_dict(self, samples: bool = True) -> dict:
        from .report import plan_dict

        return plan_dict(self, samples)


class _CompileClock:
    """Seconds JAX spends tracing and compiling while it is installed (jax.monitoring)."""

    total = 0.0
    _installed = False

    @classmethod
    def install(cls):
        if not cls._installed:
            import jax.monitoring

            def listen(name, seconds, **_):
                if name.startswith("/jax/core/compile/"):
                    cls.total += seconds

            jax.monitoring.register_event_duration_secs_listener(listen)
            cls._installed = True
        return cls.total


def plan(scene, settings: PlannerSettings | None = None, throw: bool = False) -> Plan:
    """Plan ``scene`` (a :class:`~endoik.apps.planning.scene.Scene`); a :class:`Plan`.

    ``throw=True`` raises :class:`PlanningError` when the plan is not ``converged``.
    """
    from ...common.errors import InputError
    from .scene import Scene

    if not isinstance(scene, Scene):
        raise InputError(
            "scene", "a Scene (Scene.from_toml, from_dict or from_tpcap)", type(scene).__name__
        )
    settings = PlannerSettings() if settings is None else settings
    if not isinstance(settings, PlannerSettings):
        raise InputError("settings", "a PlannerSettings", type(settings).__name__)
    compile0 = _CompileClock.install()
    t0 = time.perf_counter()
    if settings.method == "local" or scene.vehicle.name == "car-trailer":
        result = _plan_local(scene, settings)
    else:
        result = _plan_global(scene, settings, t0 + settings.time_limit)
    result = replace(
        result,
        wall_seconds=time.perf_counter() - t0,
        compile_seconds=_CompileClock.total - compile0,
    )
    if throw and not result.success:
        raise PlanningError(result)
    return result


class PlanningError(RuntimeError):
    """Raised by ``plan(..., throw=True)`` when the plan is not converged; ``.plan`` holds it."""

    def __init__(self, result: Plan):
        super().__init__(f"{result.status.label}: {result.message}")
        self.plan = result


def _plan_local(scene, settings) -> Plan:
    from .local import plan_local

    method = "stacked" if settings.method == "local" else settings.method
    status, lam, basis, result, k, _, _ = plan_local(scene, method, settings.max_iter)
    return Plan(status, status.message, scene, "local", lam, basis, k, 0.0, 0.0, result)


def search_settings(scene, settings: PlannerSettings) -> tuple[SearchSettings, float]:
    """The front end's settings for ``scene`` and the largest curvature its arcs use."""
    v = scene.vehicle
    body = v.bodies[0]
    if v.name == "unicycle":
        size = length = 2.0 * body.radius
    else:
        size, length = body.width, body.length
    curvature = _curvature(scene, LOCK)
    if settings.search is not None:
        return settings.search, curvature
    lo, hi = search_box(scene, search_pad(scene, curvature))
    extent = float(np.max(hi - lo))
    S = SearchSettings.for_scene(size, length, 1.0 / curvature, extent, margin=scene.margin + 0.03)
    return S, curvature


def _curvature(scene, lock: float) -> float:
    """The largest curvature of the front end's arcs: ``tan(lock · φ_max) / L`` for a car
    (``lock``, a fraction of the steering bound), one over the radius for a unicycle."""
    v = scene.vehicle
    if v.name == "unicycle":
        return 1.0 / max(v.bodies[0].radius, 0.25)
    phi = min(abs(x) for x in scene.bounds.get("phi", (-0.6, 0.6)))
    return math.tan(lock * min(phi, 1.4)) / v.parameters["wheelbase"]


def search_pad(scene, curvature: float) -> float:
    """Room around the start, the goal and the obstacles: two body lengths and a turning
    diameter, or a tenth of the start–goal distance if more."""
    body = scene.vehicle.bodies[0]
    size = body.length if hasattr(body, "length") else 2.0 * body.radius
    far = float(np.linalg.norm(scene.goal[:2] - scene.start[:2]))
    return max(2.0 * size + 2.0 / curvature, 0.1 * far)


def scene_region(scene, pad: float):
    """``(lo, hi)``: the box around the start, the goal and the obstacles, padded by ``pad``
    and cut by the axis-aligned half-planes (walls)."""
    from .geometry import Circle, HalfPlane

    pts = [scene.start[:2], scene.goal[:2]]
    for o in scene.obstacles:
        if isinstance(o, Circle):
            pts += [np.asarray(o.center) - o.radius, np.asarray(o.center) + o.radius]
        elif not isinstance(o, HalfPlane):
            pts += list(o.array)
    pts = np.asarray(pts, dtype=float)
    lo, hi = pts.min(0) - pad, pts.max(0) + pad
    for o in scene.obstacles:
        if isinstance(o, HalfPlane):
            for i in range(2):
                if abs(o.normal[i]) == 1.0 and o.normal[1 - i] == 0.0:
                    if o.normal[i] > 0:
                        lo[i] = max(lo[i], o.offset)
                    else:
                        hi[i] = min(hi[i], -o.offset)
    return lo, hi


def search_box(scene, pad: float):
    """The region the front end searches: :func:`scene_region`, no farther than ``4 pad``
    beyond the start and the goal (far-off obstacles do not widen the search)."""
    lo, hi = scene_region(scene, pad)
    ends = np.stack([scene.start[:2], scene.goal[:2]])
    return np.maximum(lo, ends.min(0) - 4 * pad), np.minimum(hi, ends.max(0) + 4 * pad)


def _plan_global(scene, settings: PlannerSettings, deadline: float) -> Plan:
    base, curvature = search_settings(scene, settings)
    body = scene.vehicle.bodies[0]
    box = search_box(scene, search_pad(scene, curvature))
    if separated(
        scene.start[:2],
        scene.goal[:2],
        Collider(body, scene.obstacles),
        box,
        inscribed_radius(body),
    ):
        (x0, y0), (x1, y1) = box
        msg = (
            f"{Status.NO_PATH.message}; the obstacles, widened by the disc inside the body, "
            f"cut the start off from the goal in the region searched, x in [{x0:.4g}, "
            f"{x1:.4g}], y in [{y0:.4g}, {y1:.4g}] (local frame)"
        )
        return Plan(
            Status.NO_PATH,
            msg,
            scene,
            settings.method,
            None,
            None,
            0,
            0.0,
            0.0,
            None,
            search=dict(outcome="no_path", expansions=0, seconds=0.0),
        )
    total, last, info, failed = 0, None, {}, []
    count = int(settings.candidates)
    share = SEARCH_SHARE * (deadline - time.perf_counter()) / count  # per search, the last: all
    for c in range(count):
        over = dict(CANDIDATES[c])
        lock, most = over.pop("lock", LOCK), over.pop("reversals", MAX_REVERSALS)
        S = replace(base, **(over | dict(margin=base.margin * over["margin"])))
        if any(S.margin >= m and lock <= k and S.steering == st for m, k, st in failed):
            continue
        kappa = _curvature(scene, lock)
        collider = Collider(body, scene.obstacles, S.margin)
        until = deadline if c == count - 1 else min(deadline, time.perf_counter() + share)
        found = search(scene.start[:3], scene.goal[:3], collider, box, kappa, S, until)
        info = _search_info(found, S)
        if found.path is None:
            failed.append((S.margin, lock, S.steering))
        if found.path is not None and found.path.reversals > most:
            info["outcome"] = f"rejected: {found.path.reversals} reversals"
        elif found.path is not None:
            seed = seed_from_path(found.path, scene.vehicle, scene.start, scene.goal)
            result, k = _refine(scene, settings, seed, deadline)
            total += k
            last = replace(result, iterations=total, path=found.path, seed=seed.lam, search=info)
            if last.success:
                break
        if found.reason == "no_path" or time.perf_counter() > deadline:
            break
    if last is None:
        status = {"no_path": Status.NO_PATH, "time_limit": Status.TIME_LIMIT}.get(
            found.reason, Status.NOT_REACHED
        )
        msg = (
            status.message
            if status != Status.NOT_REACHED
            else (f"the front end found no drivable path ({info['outcome']})")
        )
        return Plan(status, msg, scene, settings.method, None, None, 0, 0.0, 0.0, None, search=info)
    if not last.success and time.perf_counter() > deadline:
        last = replace(
            last,
            status=Status.TIME_LIMIT,
            message=f"{Status.TIME_LIMIT.message}; the last plan: {last.message}",
        )
    return last


def _search_info(found: SearchOutcome, S: SearchSettings) -> dict:
    p = found.path
    out = dict(
        outcome=found.reason,
        expansions=found.expansions,
        seconds=found.seconds,
        margin=S.margin,
        resolution=S.resolution,
    )
    if p is not None:
        out |= dict(path_length=p.length, reversals=p.reversals)
    return out


SEARCH_SHARE = 1 / 3
"""Fraction of the time limit, split evenly among the candidates, that their searches may
take (the last candidate's may take all that is left): a search that finds a path
usually does so in a small part of it, and one that does not leaves time for the next."""

LOCK = 0.9
"""Fraction of the steering bound the front end's sharpest arcs use (room for the refinement)."""

MAX_REVERSALS = 12
"""A front-end path with more changes of gear is no manoeuvre a driver makes: the next
candidate is tried instead."""

CHUNK = 25
"""Iterations between two looks at the clock (a stage runs in chunks until its limit)."""


def _stage(problem, cons, lam, settings, tol, deadline, **options):
    """One refinement stage, :data:`CHUNK` iterations at a time while the time lasts:
    ``(λ, code, iterations)``."""
    from .methods import MAX_ITERATIONS, iterate

    done = 0
    while True:
        n = min(CHUNK, settings.max_iter - done)
        lam, code, k, _, _ = iterate(problem, cons, lam, settings.method, tol, n, **options)
        done += int(k)
        if int(code) != MAX_ITERATIONS or done >= settings.max_iter:
            return lam, code, done
        if time.perf_counter() > deadline:
            return lam, code, done


def _refine(scene, settings, seed: Seed, deadline: float):
    """Refine ``seed`` to the exact goal within the constraints, retime it, check it."""
    from .local import constraints_of, make_problem
    from .methods import REACHED
    from .timing import scalable_bounds

    v = scene.vehicle
    scalable = scalable_bounds(v, scene.bounds)
    keep = [k for k in scene.bounds if k not in scalable]
    near = nearby_obstacles(scene, seed.reference)
    cons = replace(constraints_of(scene, settings.weight, names=keep), obstacles=near)
    problem = make_problem(scene, seed.basis, seed.steps, seed.goal)
    tol = 0.1 * scene.tol
    lam, k_total, code = seed.lam, 0, None
    for track in TRACKING:
        lam, code, k = _stage(
            problem,
            cons,
            lam,
            settings,
            tol,
            deadline,
            reference=seed.reference,
            track=track,
            ftol=FIT_TOL if track else 0.0,
        )
        k_total += k
        if int(code) == REACHED or time.perf_counter() > deadline:
            break
    if int(code) != REACHED:
        status = Status(int(code))
        result = check(scene, seed.basis, lam, seed.steps)
        return Plan(
            status,
            status.message,
            scene,
            settings.method,
            lam,
            seed.basis,
            k_total,
            0.0,
            0.0,
            result,
        ), k_total
    basis, lam_t, result = _retime_and_check(scene, seed, problem, lam, scalable)
    if (
        result.status == Status.INFEASIBLE
        and scene.T is not None
        and time.perf_counter() < deadline
    ):
        basis2, lam2, result2, k = _at_horizon(scene, settings, seed, lam, tol, deadline, near)
        k_total += k
        if result2 is not None:
            basis, lam_t, result = basis2, lam2, result2
    fine = replace(cons, between_points=True)
    for repair, relax in ((fine, 0.0), (cons, REFINE)):
        if result.status != Status.INFEASIBLE or time.perf_counter() > deadline:
            break
        lam2, code2, k = _stage(problem, repair, lam, settings, tol, deadline, relax=relax)
        k_total += k
        if int(code2) == REACHED:
            b2, l2, r2 = _retime_and_check(scene, seed, problem, lam2, scalable)
            if r2.status == Status.CONVERGED:
                basis, lam_t, result = b2, l2, r2
    status = result.status
    msg = status.message if result.worst is None else f"{status.message}: {result.worst}"
    if status == Status.CONVERGED:
        msg = CONVERGED_MESSAGE
    return Plan(
        status, msg, scene, settings.method, lam_t, basis, k_total, 0.0, 0.0, result
    ), k_total


def _at_horizon(scene, settings, seed, lam, tol, deadline, near):
    """The plan run uniformly on the scene's ``T`` (the joints stay on the grid) and refined
    there with every bound, speeds and accelerations included: ``(basis, λ, check, k)``,
    or ``None`` for the check when the refinement does not reach.  ``near``: the obstacles
    the refinement keeps (:func:`nearby_obstacles`)."""
    from .local import constraints_of, make_problem
    from .methods import REACHED

    factor = seed.basis.T / scene.T
    alpha = np.full(len(seed.basis.durations), factor)
    basis = seed.basis.scaled(alpha)
    lam = seed.basis.scale_coefficients(lam, alpha)
    problem = make_problem(scene, basis, seed.steps, seed.goal)
    cons = replace(constraints_of(scene, settings.weight), obstacles=near)
    lam, code, k = _stage(problem, cons, lam, settings, tol, deadline)
    if int(code) != REACHED:
        return basis, lam, None, k
    return basis, lam, check(scene, basis, lam, seed.steps), k


NEAR = 2.0
"""Obstacles farther than this (metres, or half the body's length if more) from every
footprint along the seed's path are left out of the refinement (the check sees them all)."""


def nearby_obstacles(scene, reference) -> tuple:
    """The obstacles the refinement needs: those near the footprints along ``reference``."""
    import shapely

    from .checker import body_polygons
    from .geometry import Circle, HalfPlane

    step = max(1, len(reference) // 200)
    shapes = [
        p if not isinstance(p, tuple) else shapely.Point(p[0]).buffer(p[1])
        for q in reference[::step]
        for p in body_polygons(scene.vehicle, q)
    ]
    swept = shapely.union_all(shapes)
    body = scene.vehicle.bodies[0]
    reach = max(NEAR, 0.5 * getattr(body, "length", 0.0))
    out = []
    for o in scene.obstacles:
        if isinstance(o, HalfPlane):
            out.append(o)
            continue
        shape = (
            shapely.Point(o.center).buffer(o.radius)
            if isinstance(o, Circle)
            else shapely.Polygon(o.points)
        )
        if swept.distance(shape) < reach:
            out.append(o)
    return tuple(out)


@functools.partial(jax.jit, static_argnums=(0, 1, 2))
def _trajectory(integrator, system, basis, q0, lam):
    return integrator.trajectory(system, basis, q0, lam)


def _retime_and_check(scene, seed, problem, lam, scalable):
    from .timing import retime, shortest_factors

    t, q, _ = _trajectory(problem.integrator, problem.system, seed.basis, problem.q0, lam)
    t, q = np.asarray(t), np.asarray(q)

    def q_of_t(s):
        return np.stack([np.interp(s, t, q[:, i]) for i in range(q.shape[1])], axis=1)

    alpha = shortest_factors(scene.vehicle, seed.basis, q_of_t, lam, scalable)
    basis, lam_t = retime(seed.basis, lam, alpha, scene.T)
    return basis, lam_t, check(scene, basis, lam_t, seed.steps)
