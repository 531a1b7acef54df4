"""``endoik track``: follow a closed task path for several laps; the drift of each inverse.

The default path is a circle of targets in the (q1, q4) plane, centre
``(0, 0, 0, 5)`` and radius 5 (it passes through the paper's target 0), from
the paper's point A.  For each right inverse the command reports
``‖λ − λ_start‖`` in the L² metric after each lap, at the tracking step
``1/steps`` and (unless ``--no-half-step``) at half that step, and writes
``track_drift.png`` and ``track_paths.png``.
"""

from __future__ import annotations

import typer

from .integration import integrator_option

INVERSE_NAMES = ("extended", "exchange", "pseudo", "damped")


def register(app) -> None:
    @app.command("track")
    def track_command(
        json_out: bool = typer.Option(False, "--json", help="Print one JSON object per inverse."),
        point: str = typer.Option("A", "--point", help="Initial state: one of the points A–H."),
        q0: str = typer.Option(None, "--q0", help="Initial state q0 (overrides --point)."),
        centre: str = typer.Option("0,0,0,5", "--centre", help="Centre of the circle of targets."),
        radius: float = typer.Option(5.0, "--radius", help="Radius in the (q1, q4) plane."),
        laps: int = typer.Option(3, "--laps", help="Number of laps."),
        steps: int = typer.Option(100, "--steps", help="Tracking steps per lap."),
        scheme: str = typer.Option("rk4", "--scheme", help="rk4 or euler."),
        gamma: float = typer.Option(10.0, "--gamma", help="Feedback gain γ on the error."),
        inverses: str = typer.Option(
            "extended,pseudo,damped",
            "--inverses",
            help=f"Comma-separated, among {', '.join(INVERSE_NAMES)}.",
        ),
        half_step: bool = typer.Option(
            True, "--half-step/--no-half-step", help="Also track with twice the steps."
        ),
        rk4_steps: int = typer.Option(100, "--rk4-steps", help="RK4 steps on [0, T]."),
        integrator: str = integrator_option(),
        out: str = typer.Option("results/track", "--out", help="Directory of the plots."),
        plots: bool = typer.Option(True, "--plots/--no-plots", help="Write the plots."),
        progress: bool = typer.Option(
            True, "--progress/--no-progress", help="Progress bar (stderr)."
        ),
    ):
        """Track a closed task path for several laps; report each inverse's drift after each
        lap (L² metric)."""
        from pathlib import Path

        from .common import print_json

        settings = _settings(point, q0, centre, radius, laps, steps, scheme, gamma, inverses)
        settings.update(rk4_steps=rk4_steps, integrator=integrator)
        runs = _run(settings, half_step, progress and not json_out)
        report = [_report(name, pair, settings) for name, pair in runs.items()]
        if plots:
            from ..plotting.figures import plot_configuration_paths, plot_drift

            folder = Path(out)
            folder.mkdir(parents=True, exist_ok=True)
            basis = runs_basis(settings)
            plot_drift(runs, folder / "track_drift.png")
            plot_configuration_paths(runs, basis, folder / "track_paths.png")
        if json_out:
            print_json(report)
            return
        print_table(report, settings, None if not plots else out)


def _settings(point, q0, centre, radius, laps, steps, scheme, gamma, inverses) -> dict:
    from ..apps.tracking import SCHEMES, CirclePath
    from ..common.errors import InputError
    from ..common.resources import check_tracking_steps
    from ..common.validate import integer_at_least, non_negative, parse_vector
    from ..paper.experiment import POINTS, initial_state

    if q0 is not None:
        start = parse_vector(q0, "--q0", 4)
        label = "q0"
    else:
        label = str(point).strip().upper()
        if len(label) != 1 or label not in POINTS:
            raise InputError("--point", "one of the letters A–H", repr(point))
        start = initial_state(label)
    path = CirclePath.create(parse_vector(centre, "--centre", 4), radius)
    scheme = str(scheme).strip().lower()
    if scheme not in SCHEMES:
        raise InputError("--scheme", f"one of {', '.join(SCHEMES)}", repr(scheme))
    names = [n.strip().lower() for n in str(inverses).split(",") if n.strip()]
    if not names or any(n not in INVERSE_NAMES for n in names):
        raise InputError("--inverses", f"names among {', '.join(INVERSE_NAMES)}", repr(inverses))
    laps = integer_at_least(laps, "--laps", 1)
    steps = check_tracking_steps(integer_at_least(steps, "--steps", 1), laps, "--steps")
    return dict(
        q0=[float(v) for v in start],
        start_label=label,
        path=path,
        gamma=non_negative(gamma, "--gamma"),
        laps=laps,
        steps=steps,
        scheme=scheme,
        inverses=tuple(dict.fromkeys(names)),
    )


def runs_basis(settings):
    from ..model.bases import FourierBasis
    from ..paper.experiment import PAPER_HARMONICS, PAPER_T

    return FourierBasis(PAPER_HARMONICS, PAPER_T)


def _run(settings, half_step: bool, show: bool) -> dict:
    from ..apps.comparison import paper_methods
    from ..apps.tracking import PathTracker, start_on_path, track
    from ..common.validate import integer_at_least
    from ..model.named import integrator_named
    from ..paper.experiment import PAPER_LAM0, paper_inverse
    from ..robots import registry
    from ..solving.problem import Problem

    basis = runs_basis(settings)
    steps_rk4 = integer_at_least(settings["rk4_steps"], "--rk4-steps", 1)
    integration = integrator_named(
        settings.get("integrator", "rk4"), steps_rk4, argument="--integrator"
    )
    problem = Problem.create(
        registry.get_system("chained"), settings["q0"], basis=basis, integrator=integration
    )
    path = settings["path"]
    inverses = {m.name: m.inverse for m in paper_methods() if m.step is None}
    lam_start = start_on_path(problem, path, PAPER_LAM0, paper_inverse(basis=basis))
    step_counts = [settings["steps"]] + ([2 * settings["steps"]] if half_step else [])
    jobs = [(name, n) for name in settings["inverses"] for n in step_counts]
    runs = {name: [] for name in settings["inverses"]}

    def work(tick):
        for name, n in jobs:
            tracker = PathTracker(
                inverses[name], steps=n, gamma=settings["gamma"], scheme=settings["scheme"]
            )
            runs[name].append(track(problem, path, tracker, lam_start, settings["laps"]))
            if tick:
                tick(f"{name}, {n} steps per lap")

    from .common import progress_bar

    with progress_bar(show, len(jobs), "tracking") as advance:
        work(advance)
    return runs


def _report(name, pair, settings) -> dict:
    import numpy as np

    first = pair[0]
    row = dict(
        inverse=name,
        drift=[float(v) for v in first.drift],
        steps=settings["steps"],
        scheme=settings["scheme"],
        laps=settings["laps"],
        max_tracking_error=float(first.max_error),
        min_rcond=float(first.min_rcond),
        success=bool(first.success),
    )
    if first.augmenting.shape[1]:
        ends = first.augmenting[:: settings["steps"]]
        row["augmenting_drift"] = [float(v) for v in np.linalg.norm(ends[1:] - ends[0], axis=1)]
    if len(pair) > 1:
        row["drift_half_step"] = [float(v) for v in pair[1].drift]
    return row


def print_table(report, settings, out) -> None:
    from rich.console import Console
    from rich.table import Table

    path = settings["path"]
    title = (
        f"Drift ‖λ − λ_start‖ (L²) after each lap: circle centre {path.centre}, radius "
        f"{path.radius:g} in (q1, q4), from {settings['start_label']}, {settings['scheme']}"
    )
    table = Table(title=title)
    table.add_column("inverse")
    table.add_column("steps/lap", justify="right")
    for k in range(settings["laps"]):
        table.add_column(f"lap {k + 1}", justify="right")
    table.add_column("max ‖e‖", justify="right")

    def fmt(values):
        return ["—" if v is None else f"{v:.3e}" for v in values]

    for r in report:
        table.add_row(
            r["inverse"], str(r["steps"]), *fmt(r["drift"]), f"{r['max_tracking_error']:.1e}"
        )
        if "drift_half_step" in r:
            table.add_row("", str(2 * r["steps"]), *fmt(r["drift_half_step"]), "")
    console = Console() if Console().is_terminal else Console(width=120)
    console.print(table)
    if out:
        console.print(f"plots: {out}/track_drift.png, {out}/track_paths.png")
