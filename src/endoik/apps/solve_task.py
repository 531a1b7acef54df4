"""One point-to-point solve from options as the command line spells them: ``endoik solve``.

:func:`run_solve` checks the options (errors name the command line's flags), builds
the problem, solves it and returns the report with the motion to draw.  Every
option it is not given takes the library's own default (:func:`library_defaults`):
a robot's basis, ``λ0`` and inverse come from the robot, the rest from the solver,
the integrator and the basis; the paper's settings are the paper's commands'.
"""

from __future__ import annotations

from ..common.errors import InputError
from .solve_report import Settings, SolveRun, harmonics_option, solve_report, timed_solve


def run_solve(
    system: str = "chained",
    q0: str | None = None,
    target: str | None = None,
    T: float | None = None,
    basis: str | None = None,
    lam0: str | None = None,
    inverse: str | None = None,
    gamma: float | None = None,
    eps: float | None = None,
    tol: float | None = None,
    max_iter: int | None = None,
    steps: int | None = None,
    integrator: str = "rk4",
) -> SolveRun:
    """Check the options (as the command line spells them), solve, and build the report.

    An option left ``None`` takes the library's own default (:func:`library_defaults`).
    """
    from ..common.x64 import enable_x64
    from ..model.named import integrator_named
    from ..robots import registry
    from ..solving.problem import Problem

    enable_x64()
    entry = registry.resolve(system, "--system")
    settings = _checked_settings(T, gamma, eps, tol, max_iter, steps)
    integration = integrator_named(integrator, settings.steps, entry.system, "--integrator")
    inverse_name = _inverse_name(entry, inverse)
    if "manipulator" in entry.system.extras:
        from .manipulator_solve import run_manipulator_solve

        return run_manipulator_solve(
            entry, q0, target, settings, basis, lam0, inverse_name, integration
        )
    harmonics, fourier = _fourier_basis(entry.system, basis, settings)
    q0_user, target_user = _start_and_target(entry, q0, target)
    q0_solver, target_solver = _in_solver_coordinates(entry, q0_user, target_user)
    lam_start = _initial_coefficients(entry.system, fourier, lam0)
    inv = _right_inverse(inverse_name, entry.system, fourier, settings.eps)

    problem = Problem.create(
        entry.system, q0_solver, target_solver, basis=fourier, integrator=integration
    )
    sol, wall = timed_solve(problem, inv, settings, lam_start)

    report = solve_report(
        entry,
        sol,
        wall,
        settings,
        start=(q0_user, target_user, lam_start),
        basis=(fourier, harmonics),
        inverse=inverse_name,
    )
    _car_report(entry, sol, report, target_user)
    return SolveRun(report, sol, problem, entry, (target_user, target_solver))


def library_defaults() -> dict:
    """The defaults of ``endoik solve``, each from its one home: ``gamma``, ``tol`` and
    ``max_iter`` from :class:`~endoik.solving.solver.JacobianIK`, ``steps`` from
    :class:`~endoik.model.integrators.RK4`, ``T`` from
    :class:`~endoik.model.bases.FourierBasis` and ``eps`` from
    :data:`~endoik.inverses.augmenting.DEFAULT_EPS`."""
    import dataclasses
    import inspect

    from ..inverses.augmenting import DEFAULT_EPS
    from ..model.bases import FourierBasis
    from ..model.integrators import RK4
    from ..solving.solver import JacobianIK

    solver = {f.name: f.default for f in dataclasses.fields(JacobianIK)}
    return dict(
        T=inspect.signature(FourierBasis).parameters["T"].default,
        gamma=solver["gamma"],
        eps=DEFAULT_EPS,
        tol=solver["tol"],
        max_iter=solver["max_iter"],
        steps={f.name: f.default for f in dataclasses.fields(RK4)}["steps"],
    )


def _checked_settings(T, gamma, eps, tol, max_iter, steps) -> Settings:
    """Check the numerical options, in the order the command line reports them."""
    from ..common.validate import (
        integer_at_least,
        iteration_limit,
        positive,
        regularisation,
        step_length,
        tolerance,
    )

    given = dict(T=T, gamma=gamma, eps=eps, tol=tol, max_iter=max_iter, steps=steps)
    if any(v is None for v in given.values()):
        defaults = library_defaults()
        given = {k: defaults[k] if v is None else v for k, v in given.items()}
    T, gamma, eps, tol = given["T"], given["gamma"], given["eps"], given["tol"]
    max_iter, steps = given["max_iter"], given["steps"]
    T = positive(T, "--T")
    gamma = step_length(gamma, "--gamma")
    tol = tolerance(tol, "--tol")
    eps = regularisation(eps, "--eps")
    steps = integer_at_least(steps, "--steps", 1)
    max_iter = iteration_limit(max_iter, "--max-iter")
    return Settings(T=T, gamma=gamma, eps=eps, tol=tol, max_iter=max_iter, steps=steps)


def _inverse_name(entry, inverse: str | None) -> str:
    """The right inverse asked for by ``--inverse``, or the system's own."""
    from ..robots import registry

    inverse_name = entry.default_inverse if inverse is None else inverse.strip().lower()
    if inverse_name not in registry.INVERSES:
        raise InputError("--inverse", f"one of {', '.join(registry.INVERSES)}", repr(inverse))
    return inverse_name


def _fourier_basis(system, basis: str | None, settings: Settings):
    """The harmonics per input and the Fourier basis on ``[0, T]``, checked against the task."""
    from ..common.resources import check_problem
    from ..model.bases import FourierBasis
    from ..robots import registry

    harmonics = harmonics_option(basis, system.n_inputs) or registry.default_harmonics(system)
    check_problem(  # before the basis is built
        system.n_states,
        system.n_inputs,
        sum(1 + 2 * h for h in harmonics),
        settings.steps,
        names={"system": "--system", "basis": "--basis", "steps": "--steps"},
    )
    fourier = FourierBasis(harmonics, settings.T)
    r = system.n_outputs
    if fourier.size < r:
        raise InputError(
            "--basis",
            f"at least {r} coefficients to reach the {r}-dimensional task space "
            f"(harmonics h give the sum of 1 + 2h coefficients)",
            f"{fourier.size} from harmonics {','.join(map(str, harmonics))}",
        )
    return harmonics, fourier


def _start_and_target(entry, q0: str | None, target: str | None):
    """The initial state and the task-space target, in the coordinates the user wrote."""
    import numpy as np

    from ..common.validate import coordinates, parse_vector

    if q0 is None:
        raise InputError("--q0", f"the initial state ({', '.join(entry.state_names)})")
    q0_user = coordinates(parse_vector(q0, "--q0", len(entry.state_names)), "--q0")
    n_target = len(entry.output_names)
    target_user = (
        np.zeros(n_target)
        if target is None
        else coordinates(parse_vector(target, "--target", None), "--target")
    )
    if target_user.shape[-1] != n_target:
        raise InputError(
            "--target", f"{n_target} entries ({', '.join(entry.output_names)})", target_user.size
        )
    return q0_user, target_user


def _in_solver_coordinates(entry, q0_user, target_user):
    """The initial state and target mapped to the chained form when the system has a transform."""
    if entry.transform is None:
        return q0_user, target_user
    return (
        entry.transform.to_chained(q0_user, "--q0"),
        entry.transform.to_chained(target_user, "--target"),
    )


def _initial_coefficients(system, fourier, lam0: str | None):
    """The initial coefficients ``λ0``: from ``--lam0``, or the system's own."""
    from ..common.validate import coordinates, parse_vector
    from ..robots import registry

    if lam0 is None:
        return registry.initial_configuration(system, fourier)
    return coordinates(parse_vector(lam0, "--lam0", fourier.size), "--lam0")


def _right_inverse(inverse_name: str, system, fourier, eps: float):
    """The right inverse ``J#`` named by ``inverse_name``, refused where it does not apply."""
    from ..robots import registry

    r = system.n_outputs
    if inverse_name == "damped" and not eps > 0:
        raise InputError("--eps", "a number > 0 for the damped inverse (δ² = ε)", eps)
    if inverse_name == "extended" and r < system.n_inputs:
        raise InputError(
            "--inverse",
            f"pseudo or damped for a system with fewer outputs ({r}) than inputs "
            f"({system.n_inputs}): the map (19) needs every input's constant coefficient among "
            "the coordinating ones",
            "extended",
        )
    return registry.make_inverse(inverse_name, fourier, r, eps, argument="--inverse")


def _car_report(entry, sol, report: dict, target_user) -> None:
    """For a system with a transform, the car's end state and error added to ``report``."""
    import numpy as np

    if entry.transform is None:
        return
    motion = entry.transform.car_motion(sol.time, sol.states, sol.inputs)
    report["q_final_chained"] = report["q_final"]
    report["q_final"] = motion.states[-1].tolist()
    report["car_input_names"] = list(entry.transform.car.input_names)
    report["car_error"] = float(np.linalg.norm(motion.states[-1] - target_user))


def add_motion(run: SolveRun, csv_out=None) -> None:
    """Add ``trajectory``, ``max_abs``, ``path_length`` and ``reversals``; write ``--csv``."""
    from .motion import motion_report, write_csv

    p = run.problem
    input_names = run.report.get("car_input_names", run.report["input_names"])
    run.report.update(
        motion_report(
            p.system,
            p.basis,
            p.q0,
            run.solution.lam,
            run.report["steps"],
            run.report["state_names"],
            input_names,
            run.entry.transform,
        )
    )
    mm = p.system.extras.get("manipulator")
    if mm is not None:
        from .manipulator_solve import displayed_joints

        displayed_joints(mm, run.report)
    if csv_out is not None:
        write_csv(csv_out, run.report, run.report["state_names"], input_names)
        run.report["csv"] = str(csv_out)
