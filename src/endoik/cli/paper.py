"""``endoik paper``: the paper's eight-point experiment (Section V)."""

from __future__ import annotations

import typer

from .integration import integrator_option


def register(app) -> None:
    @app.command("paper")
    def paper(
        json_out: bool = typer.Option(
            False, "--json", help="Print a JSON array, one object per point."
        ),
        steps: int = typer.Option(100, "--steps", help="RK4 steps on [0, T]."),
        gamma: float = typer.Option(0.2, "--gamma", help="Step length γ of eq. (10)."),
        integrator: str = integrator_option(),
    ):
        """Run points A–H at the paper's settings; print ours beside the paper's."""
        from ..common.validate import integer_at_least, positive
        from ..model.named import integrator_named
        from ..paper.experiment import ROW_KEYS, paper_solver, run_experiment
        from .common import print_json

        integer_at_least(steps, "--steps", 1)
        positive(gamma, "--gamma")
        rows = run_experiment(
            steps=steps,
            solver=paper_solver(gamma=gamma),
            integrator=integrator_named(integrator, steps, argument="--integrator"),
        )
        if json_out:
            print_json([{k: r[k] for k in ROW_KEYS} for r in rows])
            return
        print_table(rows)


def print_table(rows) -> None:
    from rich.console import Console
    from rich.table import Table

    table = Table(title="Extended Jacobian inverse, chained form, points A–H (target 0)")
    for col in (
        "point",
        "angle",
        "status",
        "iterations",
        "error",
        "verified error",
        "paper iterations",
        "paper error",
    ):
        table.add_column(col, justify="right")
    for r in rows:
        table.add_row(
            r["point"],
            f"{r['angle_deg']:.0f}°",
            r["status"],
            str(r["iterations"]),
            f"{r['error']:.5e}",
            f"{r['verified_error']:.5e}",
            "—" if r["paper_iterations"] is None else str(r["paper_iterations"]),
            "—" if r["paper_error"] is None else f"{r['paper_error']:.5e}",
        )
    import sys

    Console(width=None if sys.stdout.isatty() else 140).print(table)
