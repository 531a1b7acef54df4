"""Many scenes at once: ``endoik plan DIR --out RESULTS`` on a Dask cluster.

Every scene is one task; a worker plans it as ``endoik plan`` would and sends back the
plan's JSON, which the client writes to ``RESULTS/NAME.json`` as the task finishes
(through a temporary file and a rename, so a file there is always whole).  A scene whose
file is already there is not planned again: a run killed part-way and started again
plans only the rest, and every scene's result is written once.  When the last one is
in, the client writes the summary (``summary.csv``, ``summary.md``) and a picture sheet
(``sheet.png``) of every result in the folder.

A scene that cannot be read gets a result too, with ``status`` ``bad_input`` and the
reason; a plan that fails is a result like any other (its ``status`` says how).
"""

from __future__ import annotations

import glob
import json
import os
import time
import uuid
from dataclasses import dataclass
from pathlib import Path

from ..common.errors import InputError

SCENE_SUFFIXES = (".toml", ".csv")
"""The files of a folder that are scenes: scene files and TPCAP cases."""

SUMMARY_COLUMNS = (
    "scene",
    "status",
    "wall_seconds",
    "compile_seconds",
    "front_end_seconds",
    "iterations",
    "path_length",
    "reversals",
    "min_clearance",
    "T",
    "pieces",
)


@dataclass(frozen=True)
class BatchRun:
    """What one run over a set of scenes did.

    Attributes
    ----------
    out : Path
        The results folder.
    scenes : int
        Scenes named.
    planned, reused : int
        Planned by this run, and found finished in ``out``.
    statuses : dict
        Results by status, over every scene named.
    wall_seconds : float
    """

    out: Path
    scenes: int
    planned: int
    reused: int
    statuses: dict
    wall_seconds: float


def scene_paths(specs) -> dict[str, str]:
    """``{name: scene}`` for the command line's scenes: a folder's scene files (sorted), a
    glob's matches, a file or a built-in name.  Two scenes of one name are refused (their
    results would share a file)."""
    out: dict[str, str] = {}
    for spec in specs:
        spec = str(spec)
        path = Path(spec)
        if path.is_dir():
            found = sorted(str(p) for p in path.iterdir() if p.suffix in SCENE_SUFFIXES)
        elif any(c in spec for c in "*?["):
            found = sorted(p for p in glob.glob(spec) if Path(p).suffix in SCENE_SUFFIXES)
        else:
            found = [spec]
        if not found:
            raise InputError("scene", "a folder or a glob with scene files", spec)
        for f in found:
            name = Path(f).stem if Path(f).suffix in SCENE_SUFFIXES else f
            if name in out and out[name] != f:
                raise InputError("scene", "scenes of different names", f"two named {name!r}")
            out[name] = f
    return out


def plan_one(scene: str, overrides: dict, samples: bool = True) -> dict:
    """Plan one scene file with the settings ``overrides`` (over its ``[planner]`` table):
    the plan's JSON, or a ``bad_input`` result naming what is wrong with the file."""
    from ..planning import PlannerSettings, load_scene, plan
    from ..planning.report import plan_dict

    try:
        loaded = load_scene(scene)
        settings = PlannerSettings().with_overrides(dict(loaded.planner), "planner")
        settings = settings.with_overrides(overrides, "--set")
    except InputError as exc:
        return dict(scene=Path(scene).stem, status="bad_input", message=str(exc), source=scene)
    out = plan_dict(plan(loaded, settings), samples)
    out["source"] = scene
    return out


def run_batch(
    specs,
    out,
    overrides: dict | None = None,
    *,
    client=None,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: bool = True,
    pictures: bool = True,
) -> BatchRun:
    """Plan every scene of ``specs`` missing from the folder ``out``; write the summary.

    Parameters
    ----------
    specs : sequence of str
        Folders, globs, scene files or built-in names (:func:`scene_paths`).
    out : path-like
        The results folder (created if absent).
    overrides : dict
        Planner settings by dotted name, over each scene's ``[planner]`` table.
    client, scheduler, workers :
        The cluster (:func:`~endoik.apps.cluster.connect`).
    progress : bool
        A progress bar on stderr.
    pictures : bool
        Draw ``sheet.png``.
    """
    from ..common.validate import integer_at_least
    from .cluster import connect, progress_bar

    start = time.perf_counter()
    overrides = dict(overrides or {})
    if workers is not None:
        integer_at_least(workers, "workers", 1)
        if scheduler is not None or client is not None:
            raise InputError("workers", "no worker count for an existing cluster", workers)
    _check_overrides(overrides)
    scenes = scene_paths(specs)
    out = Path(out)
    _make_folder(out)
    todo = {n: s for n, s in scenes.items() if _finished(out / f"{n}.json") is None}
    if todo:
        with connect(client, scheduler, workers) as c:
            with progress_bar(progress, len(todo), "plan", "scenes") as advance:
                _sweep(c, todo, out, overrides, advance)
    results = {n: _finished(out / f"{n}.json") for n in scenes}
    write_summary(out, [r for r in results.values() if r is not None], pictures)
    statuses: dict[str, int] = {}
    for r in results.values():
        key = "missing" if r is None else r["status"]
        statuses[key] = statuses.get(key, 0) + 1
    return BatchRun(
        out, len(scenes), len(todo), len(scenes) - len(todo), statuses, time.perf_counter() - start
    )


def _check_overrides(overrides: dict) -> None:
    from ..planning import PlannerSettings

    PlannerSettings().with_overrides(overrides, "--set")  # refused here, not in a worker


def _make_folder(out: Path) -> None:
    if out.exists() and not out.is_dir():
        raise InputError("--out", "a folder for the results", str(out))
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError("--out", "a folder that can be made", f"{out}: {exc}") from None


def _finished(path: Path) -> dict | None:
    """The result in ``path`` if it is a whole one, else ``None``."""
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) and "status" in data else None


def _write(path: Path, data: dict) -> None:
    """``data`` as JSON at ``path``, whole or not at all (a temporary file, then a rename)."""
    from ..common.jsonio import dumps

    tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex[:8]}.tmp")
    tmp.write_text(dumps(data) + "\n")
    os.replace(tmp, path)


def _sweep(client, todo: dict, out: Path, overrides: dict, advance) -> None:
    """Submit the scenes a few per worker at a time; write each result as it arrives."""
    from distributed import as_completed

    threads = sum(client.nthreads().values()) or 1
    window = max(4, 2 * threads)
    queue = list(reversed(list(todo.items())))
    tag = f"endoik-plan-{uuid.uuid4().hex[:12]}"

    def submit():
        name, scene = queue.pop()
        future = client.submit(plan_one, scene, overrides, key=f"{tag}-{name}", pure=False)
        return future, name

    pending = dict(submit() for _ in range(min(window, len(queue))))
    stream = as_completed(list(pending))
    for future in stream:
        name = pending.pop(future)
        _write(out / f"{name}.json", future.result())
        future.release()
        advance(1)
        if queue:
            nxt, n = submit()
            pending[nxt] = n
            stream.add(nxt)


def summary_rows(results) -> list[dict]:
    """One row of :data:`SUMMARY_COLUMNS` per result (``front_end_seconds`` from the front
    end's report), sorted by scene."""
    rows = []
    for r in results:
        row = {k: r.get(k) for k in SUMMARY_COLUMNS}
        row["front_end_seconds"] = (r.get("front_end") or {}).get("seconds")
        rows.append(row)
    return sorted(rows, key=lambda row: str(row["scene"]))


def write_summary(out: Path, results, pictures: bool = True) -> None:
    """``summary.csv``, ``summary.md`` and (with ``pictures``) ``sheet.png`` in ``out``."""
    import csv
    import io

    rows = summary_rows(results)
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=SUMMARY_COLUMNS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    _replace_text(out / "summary.csv", text.getvalue())
    _replace_text(out / "summary.md", _markdown(rows))
    if pictures:
        from ..plotting.sheet import draw_sheet

        draw_sheet(results, out / "sheet.png")


def _replace_text(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def _markdown(rows) -> str:
    """The summary as a Markdown table, with the count of each status above it."""
    counts: dict[str, int] = {}
    for row in rows:
        counts[row["status"]] = counts.get(row["status"], 0) + 1
    head = ", ".join(f"{n} {s}" for s, n in sorted(counts.items()))
    lines = [f"{len(rows)} scenes: {head}", "", "| " + " | ".join(SUMMARY_COLUMNS) + " |"]
    lines.append("|" + "---|" * len(SUMMARY_COLUMNS))
    for row in rows:
        lines.append("| " + " | ".join(_cell(row[k]) for k in SUMMARY_COLUMNS) + " |")
    return "\n".join(lines) + "\n"


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)
