"""``endoik solve`` (one point-to-point problem) and ``endoik systems`` (the built-ins).

``endoik solve --q0 10,0,0,0`` is the paper's point A: for the chained form
every default is the paper's (basis ``(1, 2)``, ``λ0``, ``ε``, ``γ``, the
tolerance).  Exit code 0 when the run converged, 1 when it ended otherwise,
2 for bad input (one line on stderr).
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass

import typer

from ..common.errors import InputError
from ..paper.experiment import PAPER_EPS, PAPER_GAMMA, PAPER_STEPS, PAPER_T, PAPER_TOL
from .integration import integrator_option

_INVERSE_HELP = (
    "Right inverse: extended (closed form F E⁻¹ of eq. 26 for the map 19), pseudo (L²), or "
    "damped (δ² = ε). Default: the system's own (see `endoik systems`)."
)


@dataclass(frozen=True)
class SolveRun:
    """Everything one ``endoik solve`` produced: the report, the solution and what is drawn."""

    report: dict
    solution: object
    problem: object
    motion: object


@dataclass(frozen=True)
class _Settings:
    """The checked numerical settings of one solve (horizon, step, tolerance, ...)."""

    T: float
    gamma: float
    eps: float
    tol: float
    max_iter: int
    steps: int


def run_solve(
    system: str = "chained",
    q0: str | None = None,
    target: str | None = None,
    T: float | None = None,
    basis: str | None = None,
    lam0: str | None = None,
    inverse: str | None = None,
    gamma: float = PAPER_GAMMA,
    eps: float = PAPER_EPS,
    tol: float = PAPER_TOL,
    max_iter: int = 1000,
    steps: int = PAPER_STEPS,
    integrator: str = "rk4",
) -> SolveRun:
    """Check the options (as the command line spells them), solve, and build the report."""
    from ..common.x64 import enable_x64
    from ..robots import registry
    from ..solving.problem import Problem
    from ..solving.solver import JacobianIK, solve
    from .integration import make_integrator

    enable_x64()
    entry = registry.resolve(system, "--system")
    settings = _checked_settings(T, gamma, eps, tol, max_iter, steps)
    integration = make_integrator(integrator, settings.steps, entry.system)
    inverse_name = _inverse_name(entry, inverse)
    harmonics, fourier = _fourier_basis(entry.system, basis, settings)
    q0_user, target_user = _start_and_target(entry, q0, target)
    q0_solver, target_solver = _in_solver_coordinates(entry, q0_user, target_user)
    lam_start = _initial_coefficients(entry.system, fourier, lam0)
    inv = _right_inverse(inverse_name, entry.system, fourier, settings.eps)

    problem = Problem.create(
        entry.system, q0_solver, target_solver, basis=fourier, integrator=integration
    )
    solver = JacobianIK(inv, gamma=settings.gamma, tol=settings.tol, max_iter=settings.max_iter)
    start = time.perf_counter()
    sol = solve(problem, solver, lam_start)
    wall = time.perf_counter() - start

    report = _solve_report(
        entry,
        sol,
        wall,
        settings,
        start=(q0_user, target_user, lam_start),
        basis=(fourier, harmonics),
        inverse=inverse_name,
    )
    drawn = _drawn_motion(entry, sol, report, target_user, target_solver)
    return SolveRun(report, sol, problem, drawn)


def _solve_report(entry, sol, wall, settings: _Settings, *, start, basis, inverse) -> dict:
    """The report of one solve: the solution's own entries, then the inputs and settings.

    ``start`` is ``(q0, target, λ0)`` as the user gave them, ``basis`` ``(fourier, harmonics)``.
    """
    import numpy as np

    q0, target, lam0 = start
    fourier, harmonics = basis
    return {
        "system": entry.name,
        "source": entry.source,
        **sol.to_dict(),
        "wall_seconds": wall,
        "q0": q0.tolist(),
        "target": target.tolist(),
        "lam0": np.asarray(lam0).tolist(),
        "labels": list(fourier.labels),
        "T": settings.T,
        "harmonics": list(harmonics),
        "inverse": inverse,
        "gamma": settings.gamma,
        "eps": settings.eps,
        "tol": settings.tol,
        "max_iter": settings.max_iter,
        "steps": settings.steps,
        "state_names": list(entry.state_names),
        "input_names": list(entry.system.input_names),
    }


def _checked_settings(T, gamma, eps, tol, max_iter, steps) -> _Settings:
    """Check the numerical options, in the order the command line reports them."""
    from ..common.validate import (
        integer_at_least,
        iteration_limit,
        positive,
        regularisation,
        step_length,
        tolerance,
    )

    T = positive(PAPER_T if T is None else T, "--T")
    gamma = step_length(gamma, "--gamma")
    tol = tolerance(tol, "--tol")
    eps = regularisation(eps, "--eps")
    steps = integer_at_least(steps, "--steps", 1)
    max_iter = iteration_limit(max_iter, "--max-iter")
    return _Settings(T=T, gamma=gamma, eps=eps, tol=tol, max_iter=max_iter, steps=steps)


def _inverse_name(entry, inverse: str | None) -> str:
    """The right inverse asked for by ``--inverse``, or the system's own."""
    from ..robots import registry

    inverse_name = entry.default_inverse if inverse is None else inverse.strip().lower()
    if inverse_name not in registry.INVERSES:
        raise InputError("--inverse", f"one of {', '.join(registry.INVERSES)}", repr(inverse))
    return inverse_name


def _fourier_basis(system, basis: str | None, settings: _Settings):
    """The harmonics per input and the Fourier basis on ``[0, T]``, checked against the task."""
    from ..common.resources import check_problem
    from ..model.bases import FourierBasis
    from ..robots import registry

    harmonics = _harmonics(basis, system.n_inputs) or registry.default_harmonics(system)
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

    from ..common.validate import coordinates
    from .common import parse_vector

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
    from ..common.validate import coordinates
    from ..robots import registry
    from .common import parse_vector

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


def _drawn_motion(entry, sol, report: dict, target_user, target_solver):
    """The motion to draw: for a transformed system the car's, its end state added to ``report``."""
    import numpy as np

    from ..plotting.drawing import Motion

    if entry.transform is None:
        return Motion.from_solution(sol, entry.system, target=target_solver, title=None)
    motion = entry.transform.car_motion(sol.time, sol.states, sol.inputs)
    report["q_final_chained"] = report["q_final"]
    report["q_final"] = motion.states[-1].tolist()
    report["car_input_names"] = list(entry.transform.car.input_names)
    report["car_error"] = float(np.linalg.norm(motion.states[-1] - target_user))
    car = entry.transform.car
    return Motion(
        time=motion.time,
        states=motion.states,
        inputs=motion.inputs,
        state_names=car.state_names,
        input_names=car.input_names,
        vehicle=dict(car.extras.get("drawing", {})),
        error_history=np.asarray(sol.error_history),
        target=target_user,
        title=f"{entry.name}: {sol.status.label}, {int(sol.iterations)} iterations",
    )


def _harmonics(text, m):
    if text is None:
        return None
    parts = [p.strip() for p in str(text).split(",")]
    try:
        values = tuple(int(p) for p in parts)
    except ValueError:
        raise InputError(
            "--basis", "comma-separated integers >= 0 (harmonics per input)", repr(text)
        ) from None
    if len(values) != m or any(v < 0 for v in values):
        raise InputError(
            "--basis", f"{m} integers >= 0 (harmonics per input, one per input)", repr(text)
        )
    return values


def register(app) -> None:
    """Add ``solve`` and ``systems`` to the app."""
    app.command("solve")(solve_command)
    app.command("systems")(systems_command)


def solve_command(
    system: str = typer.Option(
        "chained", "--system", help="A built-in system (see `endoik systems`) or a file."
    ),
    q0: str = typer.Option(..., "--q0", help="Initial state, comma-separated."),
    target: str | None = typer.Option(
        None, "--target", help="Desired task-space point (default: the origin)."
    ),
    T: float | None = typer.Option(None, "--T", help="Horizon T > 0 (default 1)."),
    basis: str | None = typer.Option(
        None, "--basis", help="Fourier harmonics per input, e.g. 1,2 (default: the system's)."
    ),
    lam0: str | None = typer.Option(
        None, "--lam0", help="Initial coefficients λ0 (default: the system's)."
    ),
    inverse: str | None = typer.Option(None, "--inverse", help=_INVERSE_HELP),
    gamma: float = typer.Option(
        PAPER_GAMMA, "--gamma", help="Step length γ of eq. (10), 0 < γ ≤ 2."
    ),
    eps: float = typer.Option(
        PAPER_EPS, "--eps", help="Regularisation ε of the map (19), 0 ≤ ε ≤ 1e3."
    ),
    tol: float = typer.Option(PAPER_TOL, "--tol", help="Stop when ‖e‖ < tol, 1e-15 ≤ tol ≤ 1."),
    max_iter: int = typer.Option(1000, "--max-iter", help="Iteration limit."),
    steps: int = typer.Option(PAPER_STEPS, "--steps", help="RK4 steps on [0, T], at most 1e6."),
    integrator: str = integrator_option(),
    plot: str | None = typer.Option(
        None, "--plot", help="Write the path, controls and error to FILE (.png, .pdf, .svg)."
    ),
    animate: str | None = typer.Option(
        None, "--animate", help="Write an animation of the motion to FILE.gif."
    ),
    json_out: bool = typer.Option(False, "--json", help="Print one JSON object."),
    csv_out: str | None = typer.Option(
        None, "--csv", help="Write t, q and u at >= 1000 instants to FILE (.csv)."
    ),
):
    """Solve one inverse kinematics problem: reach the target at time T from q0."""
    from ..plotting.drawing import check_output_path
    from .common import print_json

    plot_path = None if plot is None else check_output_path(plot, "--plot")
    gif_path = None if animate is None else check_output_path(animate, "--animate", (".gif",))
    run = _with_status(
        not json_out,
        "solving",
        lambda: run_solve(
            system,
            q0,
            target,
            T,
            basis,
            lam0,
            inverse,
            gamma,
            eps,
            tol,
            max_iter,
            steps,
            integrator,
        ),
    )
    _add_motion(run, csv_out, system)
    _draw(run, plot_path, gif_path, quiet=json_out)
    if json_out:
        print_json(run.report)
    else:
        print_report(run.report)
    raise typer.Exit(0 if run.report["status"] == "converged" else 1)


def _draw(run: SolveRun, plot_path, gif_path, quiet: bool) -> None:
    """Write ``--plot`` and ``--animate``, named in the report, when the motion is finite."""
    import numpy as np

    from ..plotting.drawing import animate_motion, plot_motion

    if plot_path is None and gif_path is None:
        return
    if not np.all(np.isfinite(run.motion.states)):
        print("endoik: warning: nothing drawn: the trajectory is not finite", file=sys.stderr)
        return
    if plot_path is not None:
        plot_motion(run.motion, plot_path)
        run.report["plot"] = str(plot_path)
    if gif_path is not None:
        _animate(run.motion, gif_path, animate_motion, quiet=quiet)
        run.report["animation"] = str(gif_path)


def systems_command(
    json_out: bool = typer.Option(False, "--json", help="Print a JSON array."),
):
    """List the built-in systems with their state, input and output dimensions."""
    from .common import print_json

    rows = _system_rows()
    if json_out:
        print_json(rows)
        return
    _print_systems_table(rows)


def _system_rows() -> list[dict]:
    """One row per built-in system: its dimensions, names and defaults."""
    from ..robots import registry

    rows = []
    for name in registry.available():
        entry = registry.get_entry(name)
        sys_ = entry.system
        rows.append(
            dict(
                name=name,
                states=len(entry.state_names),
                inputs=sys_.n_inputs,
                outputs=len(entry.output_names),
                state_names=list(entry.state_names),
                input_names=list(sys_.input_names),
                harmonics=list(registry.default_harmonics(sys_)),
                inverse=entry.default_inverse,
                summary=registry.SUMMARIES.get(name, entry.description),
                description=entry.description,
            )
        )
    return rows


def _print_systems_table(rows: list[dict]) -> None:
    """The built-in systems as a table on stdout."""
    from rich import box
    from rich.console import Console
    from rich.table import Table

    table = Table(
        title="Built-in systems (chained-N and car-trailers-N take any N)",
        box=box.SIMPLE_HEAD,
        padding=(0, 1),
        caption="n states, m inputs, r outputs (task-space dimension)",
    )
    table.add_column("name", no_wrap=True)
    for col in ("n", "m", "r"):
        table.add_column(col, justify="right")
    for col in ("basis", "inverse", "system"):
        table.add_column(col)
    for r in rows:
        table.add_row(
            r["name"],
            str(r["states"]),
            str(r["inputs"]),
            str(r["outputs"]),
            ",".join(map(str, r["harmonics"])),
            r["inverse"],
            r["summary"],
        )
    Console().print(table)


def _add_motion(run, csv_out, system) -> None:
    """Add ``trajectory``, ``max_abs``, ``path_length`` and ``reversals``; write ``--csv``."""
    from ..apps.planning.metrics import motion_report, write_csv
    from ..robots import registry

    entry = registry.resolve(system, "--system")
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
            entry.transform,
        )
    )
    if csv_out is not None:
        write_csv(csv_out, run.report, run.report["state_names"], input_names)
        run.report["csv"] = str(csv_out)


def _with_status(show: bool, text: str, fn):
    """Run ``fn`` with a spinner on an interactive stderr."""
    from rich.console import Console

    console = Console(stderr=True)
    if not (show and console.is_terminal):
        return fn()
    with console.status(f"{text}…"):
        return fn()


def _animate(motion, path, animate_motion, quiet: bool):
    from .common import progress_bar

    with progress_bar(not quiet and "tty", None, "rendering animation") as advance:
        animate_motion(motion, path, progress=lambda i, n: advance(total=n))


def _verified_by(report: dict) -> str:
    if report.get("integrator") == "exact":
        return "exact end-point map, exact to round-off"
    return f"the refined check of {report['integrator']}"


def print_report(report: dict) -> None:
    """A short human-readable summary of a solve."""
    from rich.console import Console
    from rich.table import Table

    def vec(values):
        return "(" + ", ".join(f"{v:.6g}" for v in values) + ")"

    table = Table(title=f"endoik solve: {report['system']}", show_header=False)
    table.add_column("key", style="bold")
    table.add_column("value")
    rows = [
        ("status", report["status"]),
        ("message", report["message"]),
        ("iterations", str(report["iterations"])),
        ("error ‖e‖", f"{report['error']:.4e}"),
        (
            "verified error",
            f"{report['verified_error']:.4e} ({_verified_by(report)}; integration error "
            f"{report['integration_error']:.2e})",
        ),
        ("q0", vec(report["q0"])),
        ("target", vec(report["target"])),
        ("q(T)", vec(report["q_final"])),
        ("λ", vec(report["lam"])),
        ("inverse", f"{report['inverse']} ({report['measure_name']} = {report['measure']:.4g})"),
        (
            "settings",
            f"T={report['T']:g}, basis={report['harmonics']}, γ={report['gamma']:g}, "
            f"ε={report['eps']:g}, tol={report['tol']:g}, steps={report['steps']}",
        ),
        ("wall time", f"{report['wall_seconds']:.3f} s (compilation included)"),
    ]
    if "car_error" in report:
        rows.insert(8, ("car error", f"{report['car_error']:.4e} (q(T) mapped back to the car)"))
    for key in ("plot", "animation"):
        if key in report:
            rows.append((key, report[key]))
    for k, v in rows:
        table.add_row(k, v)
    Console().print(table)
