"""The built-in scenes planned into a folder: one JSON and one picture per scene.

``make demo`` writes them into ``results/plans/``; the documentation build
makes its scene table and pictures from the same files, so that a change to the
planner that moves a number shows up there::

    python -m endoik.apps.gallery results/plans
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

SUMMARY = "summary.json"
"""The file, beside the pictures, that holds one row per scene."""

COLUMNS = ("status", "iterations", "T", "path_length", "reversals", "min_clearance")
"""The keys of a row, besides ``scene``, ``wall_seconds`` and ``picture``."""


def plan_builtins(out, progress=None) -> list[dict]:
    """Plan every built-in scene; write ``<scene>.json``, ``<scene>.png`` and ``summary.json``.

    Parameters
    ----------
    out : str or Path
        The folder (created if missing).
    progress : callable, optional
        Called with the scene's name before each plan.

    Returns
    -------
    list of dict
        One row per scene: its name, the keys of :data:`COLUMNS`, ``wall_seconds``
        and the picture's file name.
    """
    from ..common.jsonio import dumps
    from ..common.output import check_writable, write_text
    from ..planning import builtin_names, load_scene, plan
    from ..planning.report import plan_dict
    from ..plotting.plans import plot_plan

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    check_writable(out / SUMMARY, "out")
    rows = []
    for name in builtin_names():
        if progress is not None:
            progress(name)
        result = plan(load_scene(name))
        report = plan_dict(result)
        plot_plan(result, out / f"{name}.png")
        write_text(out / f"{name}.json", dumps(report) + "\n")
        row = {"scene": name} | {k: report.get(k) for k in COLUMNS}
        rows.append(row | {"wall_seconds": report["wall_seconds"], "picture": f"{name}.png"})
    write_text(out / SUMMARY, dumps(rows) + "\n")
    return rows


def cell(value, digits: int = 2) -> str:
    """One cell of a results table: a float to ``digits`` decimals, a missing value "–"."""
    if value is None:
        return "–"
    return f"{value:.{digits}f}" if isinstance(value, float) else str(value)


def render(rows: list[dict], pictures: str | None = "") -> str:
    """The Markdown table of the rows of :func:`plan_builtins`, then the pictures (their
    folder as the prefix ``pictures``; ``None``: the table alone)."""
    lines = [
        "| scene | status | iterations | T s | path m | reversals | clearance m | s |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| `{r['scene']}` | {r['status']} | {cell(r['iterations'])} | {cell(r['T'], 1)} "
            f"| {cell(r['path_length'], 1)} | {cell(r['reversals'])} "
            f"| {cell(r['min_clearance'], 3)} | {cell(r['wall_seconds'])} |"
        )
    if pictures is not None:
        lines.append("")
        for r in rows:
            lines += [f"![{r['scene']}]({pictures}{r['picture']})", ""]
    return "\n".join(lines)


def read_rows(folder) -> list[dict]:
    """The rows that :func:`plan_builtins` wrote into ``folder``."""
    return json.loads((Path(folder) / SUMMARY).read_text())


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    out = argv[0] if argv else "results/plans"
    rows = plan_builtins(out, progress=lambda name: print(f"planning {name} ...", flush=True))
    print(render(rows, pictures=None))
    return 0 if all(r["status"] == "converged" for r in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
