"""``endoik solve``: one point-to-point problem.

The work is :func:`endoik.apps.solve_task.run_solve`; every option not given
takes the robot's default (basis, ``λ0``, inverse) or the solver's.  Exit code 0
when the run converged, 1 when it ended otherwise, 2 for bad input (one line on
stderr).
"""

from __future__ import annotations

import sys

import typer

from .integration import integrator_option

_INVERSE_HELP = (
    "Right inverse: extended (closed form F E⁻¹ of eq. 26 for the map 19), pseudo (L²), or "
    "damped (δ² = ε). Default: the system's own (see `endoik systems`)."
)


def register(app) -> None:
    """Add ``solve`` to the app."""
    app.command("solve")(solve_command)


def solve_command(
    system: str = typer.Option(
        "chained", "--system", help="A built-in system (see `endoik systems`) or a file."
    ),
    q0: str | None = typer.Option(
        None,
        "--q0",
        help="Initial state, comma-separated (a mobile manipulator's platform: default at the "
        "origin).",
    ),
    target: str | None = typer.Option(
        None, "--target", help="Desired task-space point (default: the origin)."
    ),
    T: float | None = typer.Option(None, "--T", help="Horizon T > 0 (default: the basis's)."),
    basis: str | None = typer.Option(
        None, "--basis", help="Fourier harmonics per input, e.g. 1,2 (default: the system's)."
    ),
    lam0: str | None = typer.Option(
        None, "--lam0", help="Initial coefficients λ0 (default: the system's)."
    ),
    inverse: str | None = typer.Option(None, "--inverse", help=_INVERSE_HELP),
    gamma: float | None = typer.Option(
        None, "--gamma", help="Step length γ of eq. (10), 0 < γ ≤ 2 (default: the solver's)."
    ),
    eps: float | None = typer.Option(
        None, "--eps", help="Regularisation ε of the map (19), 0 ≤ ε ≤ 1e3 (default: the map's)."
    ),
    tol: float | None = typer.Option(
        None, "--tol", help="Stop when ‖e‖ < tol, 1e-15 ≤ tol ≤ 1 (default: the solver's)."
    ),
    max_iter: int | None = typer.Option(
        None, "--max-iter", help="Iteration limit (default: the solver's)."
    ),
    steps: int | None = typer.Option(
        None, "--steps", help="RK4 steps on [0, T], at most 1e6 (default: the integrator's)."
    ),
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
    from ..apps.solve_task import add_motion, run_solve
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
    add_motion(run, csv_out)
    _draw(run, plot_path, gif_path, quiet=json_out)
    if json_out:
        print_json(run.report)
    else:
        print_report(run.report)
    checked = run.report.get("check", {}).get("holds", True)
    raise typer.Exit(0 if run.report["status"] == "converged" and checked else 1)


def _draw(run, plot_path, gif_path, quiet: bool) -> None:
    """Write ``--plot`` and ``--animate``, named in the report, when the motion is finite."""
    import numpy as np

    from ..plotting.drawing import animate_motion, plot_motion

    if plot_path is None and gif_path is None:
        return
    motion = _drawn_motion(run)
    if not np.all(np.isfinite(motion.states)):
        print("endoik: warning: nothing drawn: the trajectory is not finite", file=sys.stderr)
        return
    if plot_path is not None:
        plot_motion(motion, plot_path)
        run.report["plot"] = str(plot_path)
    if gif_path is not None:
        _animate(motion, gif_path, animate_motion, quiet=quiet)
        run.report["animation"] = str(gif_path)


def _drawn_motion(run):
    """The motion to draw: for a system with a transform, the car's."""
    import numpy as np

    from ..plotting.drawing import Motion

    entry, sol = run.entry, run.solution
    target_user, target_solver = run.targets
    mm = entry.system.extras.get("manipulator")
    if mm is not None:
        import dataclasses

        from ..apps.manipulator_solve import arm_motion

        motion = Motion.from_solution(sol, entry.system, title=None)
        traj = run.report.get("trajectory")
        if traj:
            states = np.asarray(traj["q"], dtype=float)
            motion = dataclasses.replace(
                motion,
                time=np.asarray(traj["t"]),
                states=states,
                inputs=np.asarray(traj["u"], dtype=float),
            )
        m = mm.platform.n_inputs  # the platform's controls (the joints move at constant rates)
        return dataclasses.replace(
            motion,
            inputs=motion.inputs[:, :m],
            input_names=motion.input_names[:m],
            arm=arm_motion(mm, motion.states),
            arm_target=target_user[:2],
        )
    if entry.transform is None:
        return Motion.from_solution(sol, entry.system, target=target_solver, title=None)
    motion = entry.transform.car_motion(sol.time, sol.states, sol.inputs)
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
    if "manipulator" in report:
        mm, check = report["manipulator"], report["check"]
        rows[8:8] = [
            ("joints x", vec(mm["joints"])),
            ("tool at T", vec(mm["end_effector"])),
            ("platform q(T)", vec(mm["platform_final"])),
            ("manipulability", f"{mm['manipulability']:.4g} (condition {mm['condition']:.4g})"),
            (
                "check",
                f"{'holds' if check['holds'] else 'fails'}: error {check['error']:.3e}, "
                f"limits {'hold' if check['limits_hold'] else 'broken'} ({check['method']})",
            ),
        ]
    for key in ("plot", "animation"):
        if key in report:
            rows.append((key, report[key]))
    for k, v in rows:
        table.add_row(k, v)
    Console().print(table)
