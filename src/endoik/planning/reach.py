"""Plan a scene whose vehicle carries an arm: drive among obstacles, reach a point with the tool.

The scene's ``system`` is a mobile manipulator (a built-in such as ``unicycle-3link``, or
a manipulator file with an ``[arm]`` table) and its ``goal`` is the task-space point
``k(q(T), x)`` of :class:`~endoik.manipulators.system.MobileManipulator`: the tool's
position (and heading, with a pose task; and any platform outputs).  The plan is made
in three steps, each measured:

1. **Placements.**  The platform poses and joint positions from which the tool is at
   the target: the whole-body kinematics ``k(q, x) = y_d`` solved for ``(x, y, θ, z)`` by
   minimum-norm Gauss–Newton steps from many seeds at once (headings all round the
   target, postures within the limits; ``x = c + h sin z`` keeps every joint within
   them), kept where the footprint clears every obstacle by the search's margin, and
   ordered by their distance from the start (position, heading times the turning
   radius, posture from the rest posture).
2. **The platform's plan** (:func:`~endoik.planning.planner.plan`): the scene's platform
   to the best placement, the next one when that plan does not converge, within the time
   limit.
3. **The joints at T.**  The arm's joints solved for the platform's state at ``T`` as
   re-integrated by the plan's independent check, by the same minimum-norm steps with the
   platform held; the joints move from the rest posture to them at a constant rate
   (the configuration's joint coefficients, :class:`~endoik.manipulators.basis.ManipulatorBasis`).

The plan is ``converged`` when the platform's plan passed its independent check
(footprint, bounds, goal), the tool's independent check holds
(:func:`~endoik.manipulators.check.check_solution`: the platform re-integrated by
DOP853, the tool by pinocchio, the joint limits), and the arm's links, as capsules of
``arm_radius``, keep clear of the scene's ``[[arm_obstacles]]`` (a floor, walls, boxes:
:mod:`~endoik.manipulators.links`) at every sample of that check.  A placement whose
final posture meets them is not planned to; a plan whose links meet them on the way is
``infeasible``, and the next placement is tried.  The scene's ``[[obstacles]]`` are the
footprint's only: the arm is taken to move above them.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from ..common.errors import InputError
from ..manipulators.links import SAMPLES
from ..solving.status import Status


@dataclass(frozen=True, eq=False)
class ReachScene:
    """A scene whose vehicle carries an arm.

    Attributes
    ----------
    scene : Scene
        The platform's scene: vehicle, start, bounds, obstacles, ``T``, ``tol``; its goal
        is the start until a placement is chosen.
    manipulator : MobileManipulator
    target : ndarray (r,)
        The tool's task-space point in the scene's local frame.
    arm_obstacles : tuple of ArmObstacle
        What the arm's links keep clear of (:mod:`~endoik.manipulators.links`).
    arm_radius : float
        The links' radius (capsules).
    """

    scene: object
    manipulator: object
    target: np.ndarray
    arm_obstacles: tuple = ()
    arm_radius: float = 0.05

    @property
    def name(self) -> str:
        return self.scene.name

    @property
    def planner(self) -> tuple:
        return self.scene.planner

    def target_world(self) -> np.ndarray:
        y = np.array(self.target, dtype=float)
        y[:2] += self.scene.origin
        return y


@dataclass(frozen=True)
class Reach:
    """What the plan's arm does, and its check (local frame; :meth:`to_dict` gives world).

    Attributes
    ----------
    joints : ndarray (p,) or None
        The joint positions at ``T``.
    tool : ndarray (r,) or None
        The task-space point at ``T`` from endoik's kinematics, at the checked platform state.
    error : float or None
        ``‖tool − target‖``.
    placement : ndarray (n,) or None
        The platform's goal state that was planned to.
    placements : int
        Placements found; ``tried``: those planned to.
    check : manipulators.check.Check or None
        The tool's independent check.
    arm_check : dict or None
        The links' clearance from the arm's obstacles along the motion.
    """

    reach: ReachScene
    joints: np.ndarray | None = None
    tool: np.ndarray | None = None
    error: float | None = None
    placement: np.ndarray | None = None
    placements: int = 0
    tried: int = 0
    check: object = None
    arm_check: dict | None = None

    def joints_at(self, t, T: float) -> np.ndarray:
        """The joints at times ``t`` (``(N, p)``): from the rest posture to :attr:`joints` at
        a constant rate (the rest posture throughout when there are no joints yet)."""
        rest = self.reach.manipulator.posture
        x = rest if self.joints is None else self.joints
        s = np.clip(np.asarray(t, dtype=float) / max(T, 1e-12), 0.0, 1.0)[:, None]
        return rest + s * (x - rest)

    def arm_motion(self, t, q, T: float) -> np.ndarray:
        """The arm as a polyline in the plane at each sample, ``(N, p + 2, 2)``: its mount,
        its joints and the tool, for platform states ``q (N, n)`` at times ``t``."""
        import jax

        mm = self.reach.manipulator
        points = jax.vmap(mm.arm_points)(np.asarray(q, dtype=float), self.joints_at(t, T))
        return np.asarray(points)[:, :, :2]

    def to_dict(self) -> dict:
        mm, origin = self.reach.manipulator, np.asarray(self.reach.scene.origin)

        def world(y):
            if y is None:
                return None
            y = np.array(y, dtype=float)
            y[:2] += origin
            return y.tolist()

        check = None if self.check is None else self.check.to_dict()
        if check is not None:
            for key in ("end_effector", "tool_position", "platform_final"):
                check[key] = world(check[key])
        return {
            "system": mm.name,
            "platform": mm.platform.name,
            "joint_names": list(mm.arm.joint_names),
            "task_names": list(mm.task_names),
            "target": self.reach.target_world().tolist(),
            "joints": None if self.joints is None else self.joints.tolist(),
            "rest_posture": mm.posture.tolist(),
            "tool": world(self.tool),
            "error": self.error,
            "placement": world(self.placement),
            "placements_found": self.placements,
            "placements_tried": self.tried,
            "check": check,
            "arm_check": self.arm_check,
        }


def is_manipulator(system: str, folder=None):
    """The :class:`~endoik.manipulators.system.MobileManipulator` a scene's ``system``
    names (a built-in mobile manipulator or a file with an ``[arm]`` table), else None."""
    from pathlib import Path

    from ..robots import manipulators, registry
    from ..robots.manipulator_files import load_if_manipulator

    if system in manipulators.NAMES:
        return manipulators.manipulator(system)
    if not system.lower().endswith(".toml"):
        return None
    path = Path(system) if folder is None or Path(system).is_absolute() else Path(folder) / system
    return load_if_manipulator(path, registry.resolve)


def platform_vehicle(mm, footprint: dict):
    """The planner's vehicle of ``mm``'s platform (a unicycle or a kinematic car) with the
    scene's ``[footprint]``; its system is the platform itself."""
    from .vehicles import make_vehicle

    drawing = mm.platform.extras.get("drawing", {})
    kind = drawing.get("kind")
    if kind == "unicycle" and mm.platform.n_states == 3:
        vehicle = make_vehicle("unicycle", {}, footprint)
    elif kind == "car" and mm.platform.n_states == 4:
        vehicle = make_vehicle("car", {"wheelbase": float(drawing["wheelbase"])}, footprint)
    else:
        raise InputError(
            "system",
            "a mobile manipulator on a unicycle or a car, to plan (any platform solves with "
            "endoik solve)",
            repr(mm.name),
        )
    return replace(vehicle, system=mm.platform)


def plan_reach(reach: ReachScene, settings, plan_platform):
    """Plan ``reach`` (:class:`ReachScene`) with ``settings``; ``plan_platform(scene,
    settings)`` plans the platform's scene.  A :class:`~endoik.planning.plans.Plan` with
    :attr:`~endoik.planning.plans.Plan.reach` set."""
    from .plans import Plan

    t0 = time.perf_counter()
    scene = reach.scene
    found = placements(reach, settings)
    if len(found) == 0:
        message = (
            "no placement of the platform reaches the target with the tool and keeps the "
            "footprint clear of the obstacles"
            + (" and the arm clear of its own" if reach.arm_obstacles else "")
            + " (searched from "
            f"{settings.reach.headings * settings.reach.postures} seeds; not a proof)"
        )
        result = Plan(Status.NOT_REACHED, message, scene, settings.method, None, None, 0, None)
        return replace(result, reach=Reach(reach))
    last = None
    for k, (goal, z) in enumerate(found[: settings.reach.tried]):
        left = settings.time_limit - (time.perf_counter() - t0)
        if left <= 0:
            break
        planned = plan_platform(replace(scene, goal=goal), replace(settings, time_limit=left))
        last = replace(planned, reach=Reach(reach, placement=goal, placements=len(found),
                                            tried=k + 1))  # fmt: skip
        if planned.success:
            last = _finish(reach, last, z, settings.reach)
            if last.success:
                break
    if last is None:  # the time limit spent before the first placement was tried
        result = Plan(Status.TIME_LIMIT, Status.TIME_LIMIT.message, scene, settings.method,
                      None, None, 0, None)  # fmt: skip
        return replace(result, reach=Reach(reach, placements=len(found)))
    return last


def _finish(reach: ReachScene, planned, z, options):
    """The converged platform plan ``planned`` with the joints at ``T`` and both of the
    arm's checks: the tool's, and the links' clearance along the motion."""
    from ..manipulators.links import arm_points, clearance
    from .plans import CONVERGED_MESSAGE

    joints, tool, error, check = _joints_at_T(reach, planned, z, options.newton_steps)
    info = replace(planned.reach, joints=joints, tool=tool, error=error, check=check)
    c = planned.check
    points = arm_points(reach.manipulator, c.q, info.joints_at(c.t, planned.T))
    gap, worst = clearance(points, reach.arm_radius, reach.arm_obstacles)
    k = int(np.argmin(gap))
    clear = bool(gap[k] >= 0.0)
    info = replace(
        info,
        arm_check=dict(
            min_clearance=float(gap[k]) if reach.arm_obstacles else None,
            worst=reach.arm_obstacles[int(worst[k])].name if reach.arm_obstacles else None,
            at=float(c.t[k]),
            radius=reach.arm_radius,
            obstacles=len(reach.arm_obstacles),
            holds=clear,
            method="link capsules at the check's samples: half-spaces exact, boxes a lower "
            f"bound from {SAMPLES} points a link; joints by NumPy from their placements",
        ),
    )
    if not check.holds:
        message = (
            f"the platform's plan converged, but the tool's check does not hold: error "
            f"{check.error:.2e} (tol {check.tol:g}), joint limits "
            f"{'hold' if check.limits_hold else 'broken'}"
        )
        return replace(planned, status=Status.NOT_REACHED, message=message, reach=info)
    if not clear:
        message = (
            f"the arm's links meet {info.arm_check['worst']!r} at t = {c.t[k]:.3g} s "
            f"(clearance {gap[k]:.3g} m with radius {reach.arm_radius:g})"
        )
        return replace(planned, status=Status.INFEASIBLE, message=message, reach=info)
    message = (
        f"{CONVERGED_MESSAGE}; the tool reaches the target (re-integrated by DOP853, "
        f"by pinocchio: error {check.error:.2e} < tol {check.tol:g}) with every joint "
        "within its limits"
        + (", and the arm's links keep clear of its obstacles" if reach.arm_obstacles else "")
    )
    return replace(planned, message=message, reach=info)


# -- the kinematics solves ------------------------------------------------------------


def placements(reach: ReachScene, settings) -> list:
    """``[(platform goal state, joint coordinates z), ...]``: the placements that solve the
    kinematics with the footprint clear, best first (step 1 of
    :mod:`~endoik.planning.reach`); ``settings`` (a
    :class:`~endoik.planning.settings.PlannerSettings`) give the front end's margin."""
    from .collision import search_collider
    from .region import arc_curvature

    mm, scene = reach.manipulator, reach.scene
    i, j, k = mm.pose_indices
    n, p = mm.platform.n_states, mm.n_joints
    options = settings.reach
    seeds = _seeds(mm, scene.start[k], options.headings, options.postures)
    free = np.ones(n + p, dtype=bool)
    solved, error = _solve(mm, reach.target, seeds, free, n, options.newton_steps)
    pose = solved[:, [i, j, k]]
    margin = scene.margin + 2.0 * settings.front_end.margin_extra
    collider = search_collider(scene.vehicle, scene.obstacles, margin, scene.bounds)
    ok = (error < options.solved) & collider.free(pose)
    if reach.arm_obstacles and ok.any():  # the arm at its final posture clear of its own
        from ..manipulators.links import arm_points, clearance

        idx = np.flatnonzero(ok)
        x_end = np.asarray(mm.joint_positions(solved[idx, n:]))
        gap, _ = clearance(arm_points(mm, solved[idx, :n], x_end), reach.arm_radius,
                           reach.arm_obstacles)  # fmt: skip
        ok[idx[gap < 0.0]] = False
    if not ok.any():
        return []
    pose, z = pose[ok], solved[ok, n:]
    radius = 1.0 / max(arc_curvature(scene, 1.0), 1e-6)
    turn = np.abs(np.angle(np.exp(1j * (pose[:, 2] - scene.start[k]))))
    x = np.asarray(mm.joint_positions(z))
    cost = (
        np.linalg.norm(pose[:, :2] - scene.start[[i, j]], axis=1)
        + radius * turn
        + 0.5 * np.linalg.norm(x - mm.posture, axis=1)
    )
    out = []
    for m in np.argsort(cost):
        if any(_close(pose[m], g[[i, j, k]]) for g, _ in out):
            continue
        goal = np.zeros(n)
        goal[[i, j, k]] = pose[m]
        out.append((goal, z[m]))
    return out


def _close(a, b) -> bool:
    """Whether two poses are within half a metre and 0.6 rad of each other."""
    turn = abs(np.angle(np.exp(1j * (a[2] - b[2]))))
    return bool(np.hypot(*(a[:2] - b[:2])) < 0.5 and turn < 0.6)


def _seeds(mm, heading, headings: int, postures: int) -> np.ndarray:
    """``(S, n + p)`` seeds: headings round the circle × postures (the rest one first)."""
    n, p = mm.platform.n_states, mm.n_joints
    k = mm.pose_indices[2]
    rng = np.random.default_rng(0)
    rest = mm.joint_coordinates(mm.posture)
    _, _, bounded = mm._ranges
    postures = [rest] + [
        np.where(bounded, rng.uniform(-1.2, 1.2, p), rest + rng.normal(0.0, 0.5, p))
        for _ in range(postures - 1)
    ]
    out = []
    for theta in heading + 2 * np.pi * np.arange(headings) / headings:
        for z in postures:
            s = np.zeros(n + p)
            s[k] = theta
            s[n:] = z
            out.append(s)
    return np.asarray(out)


def _solve(mm, target, seeds, free, n, steps: int) -> tuple[np.ndarray, np.ndarray]:
    """Minimum-norm Gauss–Newton on ``k(q, x(z)) = target`` over the ``free`` coordinates
    of ``(q, z)``, from each seed; the first step puts the tool's position on the target's
    by moving the platform alone (when it is free).  ``(solved, error)``."""
    import jax
    import jax.numpy as jnp

    target = jnp.asarray(target, dtype=float)
    mask = jnp.asarray(free, dtype=float)
    i, j, _ = mm.pose_indices

    def residual(w):
        return mm.end_effector(w[:n], mm.joint_positions(w[n:])) - target

    def step(_, w):
        r = residual(w)
        J = jax.jacfwd(residual)(w) * mask
        JJ = J @ J.T + 1e-12 * jnp.eye(len(r))
        return w - J.T @ jnp.linalg.solve(JJ, r)

    def one(w):
        r = residual(w)
        shift = jnp.zeros_like(w).at[i].set(-r[0]).at[j].set(-r[1])
        w = w + shift * mask
        w = jax.lax.fori_loop(0, steps, step, w)
        return w, jnp.linalg.norm(residual(w))

    solved, error = jax.jit(jax.vmap(one))(jnp.asarray(seeds, dtype=float))
    return np.asarray(solved), np.asarray(error)


def _joints_at_T(reach: ReachScene, planned, z0, steps: int):
    """The joints at ``T`` for the platform's checked final state, and the tool's check."""
    from ..manipulators.basis import ManipulatorBasis
    from ..manipulators.check import check_solution

    mm, scene = reach.manipulator, reach.scene
    n, p = mm.platform.n_states, mm.n_joints
    qT = np.asarray(planned.check.q[-1], dtype=float)
    free = np.concatenate([np.zeros(n, dtype=bool), np.ones(p, dtype=bool)])
    solved, error = _solve(mm, reach.target, np.concatenate([qT, z0])[None], free, n, steps)
    z = solved[0, n:]
    x = np.asarray(mm.joint_positions(z))
    tool = np.asarray(mm.end_effector(qT, x))
    basis = ManipulatorBasis(planned.basis, p)
    lam = np.concatenate([np.asarray(planned.lam, dtype=float), z])
    check = check_solution(mm, basis, scene.start, lam, reach.target, scene.tol)
    return x, tool, float(error[0]), check
