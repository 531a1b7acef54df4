"""The refinement of a front-end seed: the constrained iteration to the exact goal, the
timing, the independent check and the repairs of a plan that cuts a corner."""

from __future__ import annotations

import functools
import time
from dataclasses import replace
from typing import NamedTuple

import jax
import numpy as np

from ..solving.status import Status
from .checker import check
from .methods import MAX_ITERATIONS, REACHED
from .plans import CONVERGED_MESSAGE, Plan
from .seeding import Seed


class _Task(NamedTuple):
    """The refinement of one seed: the scene, its problem and constraints, and the clock."""

    scene: object
    settings: object
    seed: Seed
    problem: object
    constraints: object
    scalable: dict
    near: tuple
    tol: float
    deadline: float
    """When the iterations stop: the plan's deadline less ``refine.check_reserve`` of its
    time limit (kept for the last retiming and check)."""
    pace: list
    """``[seconds]`` of the last iteration run (0 before the first), carried from stage
    to stage so that no stage's first chunk outruns the time left."""

    def late(self) -> bool:
        return time.perf_counter() > self.deadline


class _Timed(NamedTuple):
    """A plan retimed onto its final basis, and its independent check."""

    basis: object
    lam: np.ndarray
    check: object


def refine(scene, settings, seed: Seed, deadline: float) -> tuple[Plan, int]:
    """Refine ``seed`` to the exact goal within the constraints, retime it, check it.

    Returns the plan and the iterations run.  The stages of ``settings.refine.tracking``
    take the
    seed to the goal; a plan the check finds ``infeasible`` is run on the scene's
    ``T`` (:func:`_at_horizon`), then repaired (:func:`_repaired`).
    """
    task = _task(scene, settings, seed, deadline)
    lam, code, total = _to_goal(task)
    rough = lam
    if code == REACHED:
        lam, k = _smoothed(task, lam)
        total += k
    if code != REACHED:
        status = Status(code)
        result = check(scene, seed.basis, lam, seed.steps)
        plan = Plan(status, status.message, scene, settings.method, lam, seed.basis, total, result)
        return plan, total
    timed = _retime_and_check(task, lam)
    if timed.check.status != Status.CONVERGED and lam is not rough:  # the smoothing's loss
        lam, timed = rough, _retime_and_check(task, rough)
    if timed.check.status == Status.INFEASIBLE and scene.T is not None and not task.late():
        other, k = _at_horizon(task, lam)
        total += k
        timed = timed if other is None else other
    timed, k = _repaired(task, lam, timed)
    total += k
    status = timed.check.status
    if status == Status.CONVERGED:
        message = CONVERGED_MESSAGE
    elif timed.check.worst is None:
        message = status.message
    else:
        message = f"{status.message}: {timed.check.worst}"
    plan = Plan(status, message, scene, settings.method, timed.lam, timed.basis, total, timed.check)
    return plan, total


def _task(scene, settings, seed: Seed, deadline: float) -> _Task:
    """The constraints the refinement keeps: the bounds that timing cannot meet (the others
    are met by :mod:`~.timing`) and the obstacles near the seed's path."""
    from .local import constraints_of, make_problem
    from .timing import scalable_bounds

    scalable = scalable_bounds(scene.vehicle, scene.bounds)
    keep = [k for k in scene.bounds if k not in scalable]
    near = nearby_obstacles(scene, seed.reference, settings.refine.near)
    cons = replace(constraints_of(scene, settings, names=keep), obstacles=near)
    problem = make_problem(scene, seed.basis, seed.steps, seed.goal, settings)
    stop = deadline - settings.refine.check_reserve * settings.time_limit
    return _Task(scene, settings, seed, problem, cons, scalable, near, 0.1 * scene.tol, stop, [0.0])


def _stage(task: _Task, lam, problem=None, constraints=None, limit=None, **options) -> tuple:
    """One refinement stage, ``settings.refine.chunk`` iterations at a time while the time
    lasts (fewer when the time left holds fewer, at the pace of the chunk before; the
    refinement's very first chunk is one iteration, to learn that pace), at most
    ``limit`` (``settings.max_iter``) in all: ``(λ, code, iterations)``."""
    from .methods import iterate

    problem = task.problem if problem is None else problem
    constraints = task.constraints if constraints is None else constraints
    limit = task.settings.max_iter if limit is None else limit
    method, done = task.settings.method, 0
    chunk = task.settings.refine.chunk
    while True:
        near = _near_pieces(task, problem, constraints, lam)
        n = min(chunk, limit - done)
        if task.pace[0] > 0:  # no more than the time left holds (one at least)
            left = task.deadline - time.perf_counter()
            n = max(1, min(n, int(left / task.pace[0])))
        else:
            n = 1
        began = time.perf_counter()
        out = iterate(problem, constraints, lam, method, task.tol, n, near=near, **options)
        if int(out.iterations):
            task.pace[0] = (time.perf_counter() - began) / int(out.iterations)
        lam, code, done = out.lam, int(out.code), done + int(out.iterations)
        # reached with the pieces seen at the chunk's start: looked at once more with those
        # near where the plan now runs (a start that is already done takes no iteration)
        unconfirmed = code == REACHED and near is not None and int(out.iterations) > 0
        if (code != MAX_ITERATIONS and not unconfirmed) or done >= limit or task.late():
            return lam, code, done


def _near_pieces(task: _Task, problem, constraints, lam):
    """Each grid instant's pieces (:func:`~endoik.planning.geometry.near_pieces`) along the
    trajectory of ``λ``: those whose box is within ``settings.refine.reach`` of the box of
    the footprint there; ``None`` (every piece at every instant) when the broad phase is
    off or would not leave any out."""
    from .constraints import packed_of
    from .geometry import MIN_BUCKET, near_pieces

    packed = packed_of(constraints.obstacles)
    P, C = len(packed.verts), len(packed.circles)
    if not task.settings.refine.broad_phase or max(P, C) <= MIN_BUCKET:
        return None  # so few that every instant sees them all at no more cost
    _, q, _ = _trajectory(problem.integrator, problem.system, problem.basis, problem.q0, lam)
    lo, hi = footprint_boxes(task.scene.vehicle, np.asarray(q))
    near = near_pieces(packed, lo, hi, task.settings.refine.reach)
    if near.verts.shape[1] >= P and near.circles.shape[1] >= C:
        return None
    return near


def footprint_boxes(vehicle, q):
    """``(lo, hi)``, each ``(N, 2)``: the bounding box of every body of ``vehicle`` at the
    states ``q (N, n)`` (a rectangle's corners, a disc's centre ± its radius)."""
    from .geometry import Rectangle

    poses = np.asarray(vehicle.poses(q.T))  # (bodies, 3, N)
    lo, hi = np.full((len(q), 2), np.inf), np.full((len(q), 2), -np.inf)
    for body, (x, y, th) in zip(vehicle.bodies, poses, strict=True):
        local = body.corners_local() if isinstance(body, Rectangle) else np.asarray(body.centers)
        pad = 0.0 if isinstance(body, Rectangle) else body.radius
        c, s = np.cos(th)[:, None], np.sin(th)[:, None]
        px = x[:, None] + c * local[:, 0] - s * local[:, 1]
        py = y[:, None] + s * local[:, 0] + c * local[:, 1]
        pts = np.stack([px, py], -1)  # (N, corners, 2)
        lo, hi = np.minimum(lo, pts.min(1) - pad), np.maximum(hi, pts.max(1) + pad)
    return lo, hi


def _to_goal(task: _Task) -> tuple:
    """The stages of ``settings.refine.tracking``: near the seed's path, then free."""
    lam, total, code = task.seed.lam, 0, None
    R = task.settings.refine
    for track in R.tracking:
        lam, code, k = _stage(
            task,
            lam,
            reference=task.seed.reference,
            track=track,
            ftol=R.fit_tol if track else 0.0,
        )
        total += k
        if code == REACHED or task.late():
            break
    return lam, code, total


def _smoothed(task: _Task, lam) -> tuple[np.ndarray, int]:
    """``λ`` with less effort, or ``λ`` itself: once the goal and the constraints are met,
    the effort of :mod:`~.effort` (``settings.refine.smooth``) is lowered as a
    least-squares term beside them (at most ``settings.refine.smooth_iterations``), then
    the goal is reached again exactly, both with the repair's tighter constraints
    (``settings.refine.repair``: a smoothed plan leans on its constraints, and would
    otherwise cut corners between the grid's instants).  The new ``λ`` is kept only if it
    reaches, its steering effort once retimed (:func:`_timed_effort`) is lower and its
    path no longer by more than ``settings.refine.smooth_length``."""
    R = task.settings.refine
    if not any(R.smooth) or task.late():
        return lam, 0
    limit, relax = R.smooth_iterations, R.repair  # kept as far inside as a repair keeps
    smooth, k1 = _stage(task, lam, smooth=R.smooth, ftol=R.fit_tol, limit=limit, relax=relax)[::2]
    smooth, code, k2 = _stage(task, smooth, relax=relax)
    if code != REACHED:
        return lam, k1 + k2
    (s0, l0), (s1, l1) = _timed_effort(task, lam), _timed_effort(task, smooth)
    keep = s1 < s0 and l1 <= (1.0 + R.smooth_length) * l0
    return (smooth if keep else lam), k1 + k2


def _timed_effort(task: _Task, lam) -> tuple[float, float]:
    """``(∫ Σ u_i² dt, path)`` of ``λ`` run as fast as its bounds allow: the steering
    effort of the plan it would be and the length of its first body's path on the grid."""
    problem = task.problem
    t, q, _ = _trajectory(problem.integrator, problem.system, problem.basis, problem.q0, lam)
    step = np.diff(np.asarray(q)[:, :2], axis=0)
    basis, lam_t = _retimed(task, lam, np.asarray(t), np.asarray(q))
    from .effort import effort

    s = np.linspace(0.0, basis.T, 4 * task.seed.steps + 1)
    u = np.asarray(basis.matrix(s)) @ np.asarray(lam_t)
    return effort(s, u).steering, float(np.sum(np.hypot(step[:, 0], step[:, 1])))


def _repaired(task: _Task, lam, timed: _Timed) -> tuple[_Timed, int]:
    """An ``infeasible`` plan refined again: first with the states held between grid
    points too (a steering angle at its bound in a tight slot may swing past it between
    two of them), then with ``settings.refine.repair`` more clearance;
    the first that passes is kept."""
    total = 0
    fine = replace(task.constraints, between_points=True)
    for repair, relax in ((fine, 0.0), (task.constraints, task.settings.refine.repair)):
        if timed.check.status != Status.INFEASIBLE or task.late():
            break
        lam2, code, k = _stage(task, lam, constraints=repair, relax=relax)
        total += k
        if code == REACHED:
            other = _retime_and_check(task, lam2)
            if other.check.status == Status.CONVERGED:
                timed = other
    return timed, total


def _at_horizon(task: _Task, lam) -> tuple[_Timed | None, int]:
    """The plan run uniformly on the scene's ``T`` (the joints stay on the grid) and refined
    there with every bound, speeds and accelerations included; ``None`` when the
    refinement does not reach.  The obstacles are those the refinement keeps."""
    from .local import constraints_of, make_problem

    scene, seed = task.scene, task.seed
    alpha = np.full(len(seed.basis.durations), seed.basis.T / scene.T)
    basis = seed.basis.scaled(alpha)
    lam = seed.basis.scale_coefficients(lam, alpha)
    problem = make_problem(scene, basis, seed.steps, seed.goal, task.settings)
    cons = replace(constraints_of(scene, task.settings), obstacles=task.near)
    lam, code, k = _stage(task, lam, problem=problem, constraints=cons)
    if code != REACHED:
        return None, k
    return _Timed(basis, lam, check(scene, basis, lam, seed.steps)), k


def nearby_obstacles(scene, reference, near: float) -> tuple:
    """The obstacles the refinement needs: those within ``near`` metres (or half the body's
    length if more) of the footprints along ``reference`` (the check sees them all)."""
    import shapely

    from .geometry import Circle, HalfPlane
    from .vehicles import body_polygons

    step = max(1, len(reference) // 200)
    shapes = [
        p if not isinstance(p, tuple) else shapely.Point(p[0]).buffer(p[1])
        for q in reference[::step]
        for p in body_polygons(scene.vehicle, q)
    ]
    swept = shapely.union_all(shapes)
    body = scene.vehicle.bodies[0]
    reach = max(near, 0.5 * getattr(body, "length", 0.0))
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


def _retimed(task: _Task, lam, t, q) -> tuple:
    """``(basis, λ)`` of the plan run as fast as its bounds allow (or slowed to ``T``), from
    its trajectory ``t, q`` on the seed's basis."""
    from .timing import retime, shortest_factors

    def q_of_t(s):
        return np.stack([np.interp(s, t, q[:, i]) for i in range(q.shape[1])], axis=1)

    scene, seed = task.scene, task.seed
    alpha = shortest_factors(
        scene.vehicle, seed.basis, q_of_t, lam, task.scalable, task.settings.timing
    )
    return retime(seed.basis, lam, alpha, scene.T)


def _retime_and_check(task: _Task, lam) -> _Timed:
    """The plan run as fast as its bounds allow (or slowed to ``T``), and checked."""
    seed, problem = task.seed, task.problem
    t, q, _ = _trajectory(problem.integrator, problem.system, seed.basis, problem.q0, lam)
    basis, lam_t = _retimed(task, lam, np.asarray(t), np.asarray(q))
    return _Timed(basis, lam_t, check(task.scene, basis, lam_t, seed.steps))
