"""Plan a motion for a scene: a global search seeds the endogenous refinement.

The pipeline of :func:`plan`, as hybrid A* + OBCA planners do it:

0. **Proof** (:mod:`~endoik.planning.proof`): when the obstacles, widened by the
   disc inside the body, cut the start off from the goal in the whole plane,
   no path exists (``no_path``; the only place this is said).
1. **Front end** (:mod:`~endoik.planning.search`): hybrid A* with
   Reeds–Shepp shots finds a collision-free path of the scene's footprint with
   the gear changes a driver would use.
2. **Seed** (:mod:`~endoik.planning.seeding`): the path becomes an
   endogenous configuration, one block of controls per forward or reverse
   part, at rest at every change of gear; ``λ0`` is fitted to it.
3. **Refinement** (:mod:`~endoik.planning.refine`): the stacked
   Levenberg–Marquardt iteration of the constrained end-point map (Janiak &
   Tchoń's penalty, one residual per violation,
   :mod:`~endoik.planning.methods`) from the seed to the exact goal, with
   every state bound and obstacle, and rest to rest.  It first stays near the
   path (tracking rows with weights :attr:`~endoik.planning.settings.RefineSettings.tracking`),
   then drops it.
4. **Timing** (:mod:`~endoik.planning.timing`): each part is run as fast
   as the speed, steering-rate and acceleration bounds allow (exact for a
   driftless system), or slowed to the scene's ``T``.
5. **Check** (:mod:`~endoik.planning.checker`): an independent
   re-integration and a swept-footprint geometry check decide the status.

When a candidate fails, the next one
(:attr:`~endoik.planning.settings.FrontEndSettings.candidates`) comes from the front end with
other clearance and steering; the settings and the result are
:mod:`~endoik.planning.plans`.  A vehicle the front end does not search
(:attr:`~endoik.planning.vehicles.Vehicle.searchable`: a user's own system that does not
drive every arc) is planned by the local planner (:mod:`~endoik.planning.local`), which
needs ``T``; so is, first, a vehicle with
:attr:`~endoik.planning.vehicles.Vehicle.local_first` (the car with trailers) on a scene
with ``T``, the front end following when that plan fails.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

from ..solving.status import Status
from .collision import search_collider
from .parking import search_with_parking_moves
from .plans import CONVERGED_MESSAGE, Plan, PlannerSettings, PlanningError
from .proof import prove_no_path
from .refine import refine
from .region import arc_curvature, search_box, search_pad, search_settings
from .search import SearchEnd, SearchOutcome, SearchSettings
from .seeding import seed_from_path
from .settings import Candidate

__all__ = ["Plan", "PlannerSettings", "PlanningError", "plan"]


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
    """Plan ``scene`` (a :class:`~endoik.planning.scene.Scene`, or a
    :class:`~endoik.planning.reach.ReachScene` for a vehicle with an arm); a :class:`Plan`.

    ``settings`` (a :class:`~endoik.planning.settings.PlannerSettings`) default to those of
    the scene's ``[planner]`` table; given, they are used as they are.

    ``throw=True`` raises :class:`PlanningError` when the plan is not ``converged``.
    """
    from ..common.errors import InputError
    from .reach import ReachScene, plan_reach
    from .scene import Scene

    if not isinstance(scene, Scene | ReachScene):
        raise InputError(
            "scene", "a Scene (Scene.from_toml, from_dict or from_tpcap)", type(scene).__name__
        )
    if settings is None:
        settings = PlannerSettings().with_overrides(dict(scene.planner), "planner")
    if not isinstance(settings, PlannerSettings):
        raise InputError("settings", "a PlannerSettings", type(settings).__name__)
    compile0 = _CompileClock.install()
    t0 = time.perf_counter()
    if isinstance(scene, ReachScene):  # the platform to a placement, then the arm
        result = plan_reach(scene, settings, plan)
    else:
        result = _plan_scene(scene, settings, t0)
    result = replace(
        result,
        wall_seconds=time.perf_counter() - t0,
        compile_seconds=_CompileClock.total - compile0,
    )
    if throw and not result.success:
        raise PlanningError(result)
    return result


def _plan_scene(scene, settings, t0: float) -> Plan:
    """The proof, then the planner the scene's vehicle and the settings call for."""
    proof = prove_no_path(scene.start, scene.goal, scene.vehicle.bodies[0], scene.obstacles)
    if proof is not None:  # a claim about the world, whichever planner would have run
        return _proven(scene, settings, proof)
    if settings.method == "local" or not scene.vehicle.searchable:
        return _plan_local(scene, settings)
    if scene.vehicle.local_first and scene.T is not None:
        result = _plan_local(scene, settings)
        if not result.success:
            searched = _plan_global(scene, settings, t0 + settings.time_limit)
            result = searched if searched.success else result
        return result
    return _plan_global(scene, settings, t0 + settings.time_limit)


def _plan_local(scene, settings) -> Plan:
    from .local import plan_local

    method = "stacked" if settings.method == "local" else settings.method
    out = plan_local(scene, method, settings.max_iter, settings=settings)
    status = out.status
    message = CONVERGED_MESSAGE if status == Status.CONVERGED else status.message
    return Plan(status, message, scene, "local", out.lam, out.basis, out.iterations, out.check)


def _plan_global(scene, settings: PlannerSettings, deadline: float) -> Plan:
    """The front-end candidates in turn, each path refined, until one plan passes."""
    base, curvature = search_settings(scene, settings)
    box = search_box(scene, search_pad(scene, curvature))
    total, last, found, info, failed = 0, None, None, {}, []
    count = int(settings.candidates)
    front = settings.front_end
    share = front.search_share * (deadline - time.perf_counter()) / count  # the last: all
    for c in range(count):
        candidate = _Candidate.of(base, front.candidates[c])
        if candidate.known_to_fail(failed):
            continue
        until = deadline if c == count - 1 else min(deadline, time.perf_counter() + share)
        found, info = candidate.search(scene, box, until)
        if found.path is None:
            failed.append(candidate)
        elif found.path.reversals > candidate.reversals:
            info["outcome"] = f"rejected: {found.path.reversals} reversals"
        else:
            seed = seed_from_path(found.path, scene.vehicle, scene.start, scene.goal, settings.seed)
            result, k = refine(scene, settings, seed, deadline)
            total += k
            last = replace(result, iterations=total, path=found.path, seed=seed.lam, search=info)
            if last.success:
                break
        if time.perf_counter() > deadline:  # a candidate's failure never stops the next
            break
    if last is None:
        return _no_plan(scene, settings, found, info)
    if not last.success and time.perf_counter() > deadline:
        message = f"{Status.TIME_LIMIT.message}; the last plan: {last.message}"
        last = replace(last, status=Status.TIME_LIMIT, message=message)
    return last


@dataclass(frozen=True)
class _Candidate:
    """One front-end candidate: its search settings, steering lock and most reversals."""

    settings: SearchSettings
    lock: float
    reversals: int

    @classmethod
    def of(cls, base: SearchSettings, entry: Candidate) -> _Candidate:
        over = dict(margin=base.margin * entry.margin)
        if entry.steering is not None:
            over["steering"] = tuple(entry.steering)
        return cls(replace(base, **over), entry.lock, entry.reversals)

    def known_to_fail(self, failed) -> bool:
        """Whether a candidate with no less clearance and no more steering found no path."""
        S = self.settings
        return any(
            S.margin >= f.settings.margin
            and self.lock <= f.lock
            and S.steering == f.settings.steering
            for f in failed
        )

    def search(self, scene, box, until: float) -> tuple[SearchOutcome, dict]:
        S = self.settings
        vehicle = scene.vehicle
        collider = search_collider(
            vehicle, scene.obstacles, S.margin, scene.bounds, S.derived_share
        )
        kappa = arc_curvature(scene, self.lock)
        idx = list(vehicle.pose_states)  # (x, y, θ) and the trailers' headings
        found = search_with_parking_moves(
            scene.start[idx], scene.goal[idx], collider, box, kappa, S, until
        )
        return found, _search_info(found, S)


def _proven(scene, settings, proof) -> Plan:
    """The ``no_path`` plan of a scene whose start a :class:`~endoik.planning.proof.Proof`
    cuts off from the goal."""
    search_info = dict(outcome="no_path", expansions=0, seconds=0.0)
    return Plan(
        Status.NO_PATH,
        proof.message,
        scene,
        settings.method,
        None,
        None,
        0,
        None,
        search=search_info,
    )


def _no_plan(scene, settings, found, info) -> Plan:
    """The plan of a front end that gave no path to refine (never ``no_path``: a search
    that finds nothing proves nothing)."""
    end = SearchEnd.EXHAUSTED if found is None else found.end
    status = end.status
    message = (
        status.message
        if status != Status.NOT_REACHED
        else f"the front end found no drivable path ({info.get('outcome', 'none tried')}: "
        f"{end.message})"
    )
    return Plan(status, message, scene, settings.method, None, None, 0, None, search=info)


def _search_info(found: SearchOutcome, S: SearchSettings) -> dict:
    p = found.path
    out = dict(
        outcome=found.end.label,
        expansions=found.expansions,
        seconds=found.seconds,
        margin=S.margin,
        resolution=S.resolution,
    )
    if p is not None:
        out |= dict(path_length=p.length, reversals=p.reversals)
    return out
