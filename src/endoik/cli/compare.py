"""``endoik compare``: every right inverse, fixed and adaptive step, on the paper's points."""

from __future__ import annotations

import typer

from .integration import integrator_option


def register(app) -> None:
    """Add ``compare`` to the app."""
    app.command("compare")(compare_command)


def compare_command(
    json_out: bool = typer.Option(
        False, "--json", help="Print a JSON array, one row per (method, point)."
    ),
    points: str = typer.Option(
        "ABCDEFGH", "--points", help="Which of the paper's points A–H to solve."
    ),
    methods: str = typer.Option(
        None,
        "--methods",
        help="Comma-separated method names (default: all; see the table's first column).",
    ),
    steps: int = typer.Option(
        200,
        "--steps",
        help="RK4 steps on [0, T]; 200 keeps the integration error of every "
        "solution below the tolerance.",
    ),
    integrator: str = integrator_option(),
    tol: float = typer.Option(1e-6, "--tol", help="Stop when ‖e‖₂ < tol."),
    max_iter: int = typer.Option(1000, "--max-iter", help="Iteration limit of each run."),
    repeats: int = typer.Option(
        3, "--repeats", help="Timed runs per (method, point); the median is reported."
    ),
    plots: str = typer.Option(
        None,
        "--plots",
        help="Directory: also draw adaptive_convergence.png and escape_C.png there.",
    ),
    progress: bool = typer.Option(True, "--progress/--no-progress", help="Progress bar (stderr)."),
):
    """Run every inverse (and the adaptive step) on points A–H; print status, iterations,
    final error and time."""
    from ..apps.comparison import paper_methods, select_methods
    from ..model.named import integrator_named
    from ..paper.experiment import point_problems

    labels = _points(points)
    _check_settings(steps, max_iter, repeats, tol)
    names = [n.strip() for n in methods.split(",") if n.strip()] if methods else None
    chosen = select_methods(paper_methods(), names)
    integration = integrator_named(integrator, steps, argument="--integrator")
    problems = point_problems(labels, steps, integration)
    rows = _run(problems, chosen, tol, max_iter, repeats, progress and not json_out)
    if plots:
        _draw(plots, problems, steps, tol, max_iter)
    _report(rows, steps, tol, plots, json_out)


def _check_settings(steps: int, max_iter: int, repeats: int, tol: float) -> None:
    """Refuse step counts, iteration limits, repeats and tolerances out of range."""
    from ..common.validate import integer_at_least, positive

    integer_at_least(steps, "--steps", 1)
    integer_at_least(max_iter, "--max-iter", 0)
    integer_at_least(repeats, "--repeats", 1)
    positive(tol, "--tol")


def _run(problems, methods, tol: float, max_iter: int, repeats: int, show: bool) -> list[dict]:
    """One row per (method, point), from the paper's λ0, with a progress bar when ``show``."""
    from ..apps.comparison import compare
    from ..paper.experiment import PAPER_LAM0

    return _with_progress(
        show,
        len(methods) * len(problems),
        lambda tick: compare(
            problems,
            methods,
            PAPER_LAM0,
            tol=tol,
            max_iter=max_iter,
            repeats=repeats,
            progress=tick,
        ),
    )


def _report(rows: list[dict], steps: int, tol: float, plots: str | None, json_out: bool) -> None:
    """Print the rows as JSON or as tables, and where the plots are."""
    from .common import print_json

    if json_out:
        print_json(rows)
        return
    print_table(rows, steps, tol)
    if plots:
        from rich.console import Console

        Console().print(f"plots: {plots}/adaptive_convergence.png, {plots}/escape_C.png")


def _draw(folder, problems, steps, tol, max_iter) -> None:
    from pathlib import Path

    from ..apps.comparison import (
        CONVERGENCE_METHODS,
        ESCAPE_METHODS,
        error_histories,
        escape_traces,
        paper_methods,
        select_methods,
    )
    from ..paper.experiment import PAPER_LAM0, point_problems
    from ..plotting.figures import plot_convergence, plot_escape

    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    every = paper_methods()
    labels = "".join(label for label, _ in problems)
    histories = error_histories(
        select_methods(every, CONVERGENCE_METHODS), problems, PAPER_LAM0, tol=tol, max_iter=max_iter
    )
    plot_convergence(histories, labels, out / "adaptive_convergence.png")
    ((_, c_problem),) = point_problems("C", steps)
    traces = escape_traces(
        select_methods(every, ESCAPE_METHODS), c_problem, PAPER_LAM0, tol=tol, max_iter=max_iter
    )
    plot_escape(traces, "C", out / "escape_C.png")


def _points(text: str) -> str:
    from ..common.errors import InputError
    from ..paper.experiment import POINTS

    labels = "".join(ch for ch in str(text).upper() if not ch.isspace() and ch != ",")
    if not labels or any(ch not in POINTS for ch in labels) or len(set(labels)) != len(labels):
        raise InputError("--points", "distinct letters among A–H, e.g. ABCDEFGH", repr(text))
    return labels


def _with_progress(show: bool, total: int, fn):
    from .common import progress_bar

    with progress_bar(show, total, "compare") as advance:
        return fn(advance)


def print_table(rows, steps: int, tol: float) -> None:
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"Right inverses and step rules, chained form, RK4({steps}), tol {tol:g}")
    for col in ("method", "point", "status", "iterations", "f-evals", "error", "verified", "ms"):
        table.add_column(col, justify="right")
    previous = None
    for r in rows:
        if previous is not None and r["method"] != previous:
            table.add_section()
        previous = r["method"]
        mark = "" if r["verified"] or r["status"] != "converged" else " (> tol)"
        table.add_row(
            r["method"],
            r["point"],
            r["status"],
            str(r["iterations"]),
            str(r["function_evaluations"]),
            f"{r['error']:.2e}",
            f"{r['verified_error']:.2e}{mark}",
            f"{1e3 * r['wall_seconds']:.2f}",
        )
    console = Console() if Console().is_terminal else Console(width=120)
    console.print(table)

    summary = Table(title="Per method: points solved (verified), iterations, total time")
    for col in ("method", "solved", "iterations per point", "total ms"):
        summary.add_column(col, justify="right")
    for name in dict.fromkeys(r["method"] for r in rows):
        mine = [r for r in rows if r["method"] == name]
        solved = "".join(r["point"] for r in mine if r["verified"]) or "—"
        its = " ".join(
            f"{r['point']}:{r['iterations'] if r['status'] == 'converged' else '×'}" for r in mine
        )
        total = sum(r["wall_seconds"] for r in mine)
        summary.add_row(name, solved, its, f"{1e3 * total:.1f}")
    console.print(summary)
