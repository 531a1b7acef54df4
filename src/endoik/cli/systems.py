"""``endoik systems``: the built-in systems with their dimensions and defaults."""

from __future__ import annotations

import typer


def register(app) -> None:
    """Add ``systems`` to the app."""
    app.command("systems")(systems_command)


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
        mm = sys_.extras.get("manipulator")
        platform = sys_ if mm is None else mm.platform  # a manipulator: its platform's inputs
        rows.append(
            dict(
                name=name,
                states=len(entry.state_names),
                inputs=platform.n_inputs,
                outputs=len(entry.output_names),
                joints=0 if mm is None else mm.n_joints,
                state_names=list(entry.state_names),
                input_names=list(platform.input_names),
                harmonics=list(registry.default_harmonics(platform)),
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
        caption="n states, m inputs, p arm joints, r outputs (task-space dimension)",
    )
    table.add_column("name", no_wrap=True)
    for col in ("n", "m", "p", "r"):
        table.add_column(col, justify="right")
    for col in ("basis", "inverse", "system"):
        table.add_column(col)
    for r in rows:
        table.add_row(
            r["name"],
            str(r["states"]),
            str(r["inputs"]),
            str(r["joints"]),
            str(r["outputs"]),
            ",".join(map(str, r["harmonics"])),
            r["inverse"],
            r["summary"],
        )
    Console().print(table)
