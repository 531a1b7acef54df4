"""``endoik solve`` for a mobile manipulator: reach a target with the tool at ``T``.

The configuration is ``(u, x)``: the platform's controls in its Fourier basis
(``--basis`` gives its harmonics) and the arm's joints.  ``--q0`` is the platform's
state (default: at rest at the origin); ``--lam0`` the platform's coefficients and
then the joints (default: the platform's own and the arm's rest posture; the joints in
their coordinates ``z``, :class:`~endoik.manipulators.system.MobileManipulator`).  The
solution is checked independently (:mod:`endoik.manipulators.check`): the report's
``check`` says whether the tool, recomputed by pinocchio from the platform's state
re-integrated by DOP853, is within ``tol`` of the target and the joint limits hold.
"""

from __future__ import annotations

import numpy as np

from ..common.errors import InputError


def run_manipulator_solve(entry, q0, target, settings, harmonics_text, lam0, inverse, integration):
    """Solve and report; ``settings`` are the checked numerical options of ``endoik solve``."""
    from ..common.validate import coordinates, parse_vector
    from ..manipulators.check import check_solution
    from ..manipulators.measures import as_dict, measures
    from ..model.bases import FourierBasis
    from ..robots import registry
    from .solve_report import SolveRun, harmonics_option, solve_report, timed_solve

    mm = entry.system.extras["manipulator"]
    platform = mm.platform
    harmonics = harmonics_option(harmonics_text, platform.n_inputs) or registry.default_harmonics(
        platform
    )
    basis = mm.basis(FourierBasis(harmonics, settings.T))
    names = mm.task_names
    if basis.size < len(names):
        raise InputError("--basis", f"at least {len(names)} coefficients", basis.size)
    q_platform = (
        np.zeros(platform.n_states)
        if q0 is None
        else coordinates(parse_vector(q0, "--q0", platform.n_states), "--q0")
    )
    if target is None:
        raise InputError("--target", f"the tool's target ({', '.join(names)})")
    y_d = coordinates(parse_vector(target, "--target", len(names)), "--target")
    lam_start = (
        mm.initial_configuration(basis)
        if lam0 is None
        else coordinates(parse_vector(lam0, "--lam0", basis.size), "--lam0")
    )
    problem = mm.problem(q_platform, y_d, basis, integration)
    inv = manipulator_inverse(inverse, problem, lam_start, settings.eps)
    sol, wall = timed_solve(problem, inv, settings, lam_start)

    report = solve_report(
        entry,
        sol,
        wall,
        settings,
        start=(q_platform, y_d, lam_start),
        basis=(basis, harmonics),
        inverse=inverse,
    )
    lam = np.asarray(sol.lam)
    joints = mm.joint_positions(basis.split(lam)[1])
    check = check_solution(mm, basis, q_platform, lam, y_d, settings.tol)
    report["manipulator"] = {
        "platform": platform.name,
        "arm": mm.arm.name,
        "task": mm.task,
        "task_names": list(names),
        "joint_names": list(mm.arm.joint_names),
        "joints": joints.tolist(),
        "end_effector": np.asarray(sol.endpoint).tolist(),
        "platform_final": np.asarray(sol.states)[-1, : platform.n_states].tolist(),
        "input_weights": list(basis.input_weights),
        "joint_weights": list(basis.joint_weights),
        **as_dict(measures(problem, lam)),
    }
    report["check"] = check.to_dict()
    return SolveRun(report, sol, problem, entry, (y_d, y_d))


def manipulator_inverse(name: str, problem, lam0, eps: float):
    """``pseudo`` and ``damped`` in the product metric; ``extended``: the closed form (26)
    of :class:`~endoik.manipulators.augmenting.ManipulatorScaling`, with as many joints free
    as the task's dimension leaves beside the platform's inputs (those that complement the
    platform best at ``λ0``, :func:`~endoik.manipulators.augmenting.free_joints_at`), the
    others held."""
    from ..inverses.right import ClosedFormExtendedInverse
    from ..manipulators.augmenting import ManipulatorScaling, free_joints_at
    from ..robots import registry

    basis = problem.basis
    n_outputs = problem.system.n_outputs
    if name == "extended":
        count = max(0, min(basis.n_joints, n_outputs - basis.n_platform_inputs))
        free = free_joints_at(problem, lam0, count)
        return ClosedFormExtendedInverse(ManipulatorScaling.create(basis, n_outputs, free, eps))
    return registry.make_inverse(name, basis, n_outputs, eps, argument="--inverse")


def displayed_joints(mm, report: dict) -> None:
    """The trajectory's joint columns as the arm moves: from its rest posture to ``x`` at a
    constant rate (the solver's joint integrators start at 0)."""
    traj = report.get("trajectory")
    if not traj:
        return
    t = np.asarray(traj["t"], dtype=float)
    q = np.asarray(traj["q"], dtype=float)
    n = mm.platform.n_states
    x = np.asarray(report["manipulator"]["joints"])
    rest = mm.posture
    q[:, n:] = rest + (t / t[-1])[:, None] * (x - rest)
    traj["q"] = q.tolist()


def arm_motion(mm, states):
    """The arm as a polyline in the plane at each sample, ``(N, p + 2, 2)``, from the
    displayed joints (:func:`displayed_joints`)."""
    import jax

    states = np.asarray(states)
    n = mm.platform.n_states
    points = jax.vmap(mm.arm_points)(states[:, :n], states[:, n:])
    return np.asarray(points)[:, :, :2]
