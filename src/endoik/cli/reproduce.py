"""``endoik reproduce --out DIR``: the paper's figures, table, singularity analysis and claims."""

from __future__ import annotations

from pathlib import Path

import typer

_OUT = typer.Option(
    ..., "--out", help="Folder for fig*.png, results.json, claims.json and report.md."
)


def register(app) -> None:
    @app.command("reproduce")
    def reproduce(
        out: Path = _OUT,
        steps: int = typer.Option(100, "--steps", help="RK4 steps on [0, T]."),
        study: bool = typer.Option(
            True, "--study/--no-study", help="Run the iteration-count study (most of the time)."
        ),
    ):
        """Reproduce the paper (figures 1–9, the results table, the singularity analysis and
        every claim checked) into OUT: report.md, results.json, claims.json."""
        from rich.console import Console

        from ..common.validate import integer_at_least
        from ..paper.reproduce import STAGES
        from ..paper.reproduce import reproduce as run
        from .common import progress_bar

        integer_at_least(steps, "--steps", 4)
        console = Console(stderr=True)
        stages = [s for s in STAGES if study or s != "iteration-count study"]
        with progress_bar(True, len(stages), "starting", transient=False) as advance:

            def progress(stage: str, start: bool) -> None:
                advance(stage, steps=0) if start else advance()

            data = run(out, steps=steps, run_study=study, progress=progress)
            advance("done", steps=0)
        _summary(console, data, out)


def _summary(console, data, out) -> None:
    from rich.table import Table

    table = Table(title="Extended Jacobian inverse, points A–H (ours beside the paper's)")
    for col in ("point", "status", "iterations", "error", "paper iterations", "paper error"):
        table.add_column(col, justify="right")
    for p in data["points"]:
        table.add_row(
            p["point"],
            p["status"],
            str(p["iterations"]),
            f"{p['error']:.4g}",
            "—" if p["paper_iterations"] is None else str(p["paper_iterations"]),
            "—" if p["paper_error"] is None else f"{p['paper_error']:g}",
        )
    console.print(table)
    verdicts = [c["verdict"] for c in data["claims"]]
    roots = ", ".join(f"{v:.4g}" for v in data["singularities"]["lambda10"])
    console.print(f"zeros of det E along the H-invariant family: λ10 = {roots}")
    console.print(
        f"claims: {verdicts.count('holds')} hold, {verdicts.count('does not hold')} do not, "
        f"{verdicts.count('cannot be checked')} cannot be checked"
    )
    console.print(f"wrote {len(data['files'])} files to {out} in {data['elapsed_s']:.1f} s")
