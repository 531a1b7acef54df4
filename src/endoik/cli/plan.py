"""``endoik plan`` (a constrained motion plan for a scene) and ``endoik scenes`` (the built-ins).

Exit code 0 when the plan is ``converged`` (goal reached, every bound held,
no collision, all checked independently), 1 otherwise (the status and a
one-line reason on stderr: ``infeasible`` names the worst constraint,
``no_path`` says that none exists), 2 for bad input (one line on stderr).
"""

from __future__ import annotations

from dataclasses import replace

import typer

_INVERSE_HELP = (
    "How the extended end-point error is driven to zero: stacked (Levenberg–Marquardt on one "
    "residual per violation, the default), penalty (Janiak & Tchoń's extended end point with "
    "its damped right inverse) or local (no front end: the local planner from a "
    "forward-and-back guess, needs T)."
)


_SET = typer.Option(  # repeatable (B008 wants it as a module constant)
    None,
    "--set",
    help="A planner setting by dotted name, NAME=VALUE (repeatable; over the scene's "
    "[planner] table): e.g. seed.nominal_speed=2, search.resolution=0.2, "
    "local.harmonics=3,5.",
)


_SCENES = typer.Argument(  # a list (B008 wants it as a module constant)
    ...,
    help="A scene file (.toml), a TPCAP case (.csv) or a built-in scene name; or, with "
    "--out, several of them, folders of them or globs.",
)


def register(app) -> None:
    """Add ``plan`` and ``scenes`` to the app."""
    app.command("plan")(plan_command)
    app.command("scenes")(scenes_command)


def plan_command(
    scenes: list[str] = _SCENES,
    out: str | None = typer.Option(
        None,
        "--out",
        help="Plan every scene on a Dask cluster into this folder (NAME.json each, "
        "summary.csv, summary.md, sheet.png); a rerun plans only what is missing.",
    ),
    scheduler: str | None = typer.Option(
        None, "--scheduler", help="With --out: a running Dask scheduler (tcp://host:8786)."
    ),
    workers: int | None = typer.Option(
        None, "--workers", help="With --out: worker processes (default: the CPU count)."
    ),
    progress: bool = typer.Option(
        True, "--progress/--no-progress", help="With --out: a progress bar (stderr)."
    ),
    json_out: bool = typer.Option(False, "--json", help="Print one JSON object."),
    plot: str | None = typer.Option(None, "--plot", help="Write a picture to FILE."),
    animate: str | None = typer.Option(None, "--animate", help="Write a GIF to FILE.gif."),
    inverse: str | None = typer.Option(None, "--inverse", help=_INVERSE_HELP),
    max_iter: int | None = typer.Option(
        None, "--max-iter", help="Iteration limit per stage (default 300; over [planner])."
    ),
    time_limit: float | None = typer.Option(
        None,
        "--time-limit",
        help="Seconds for the whole plan: search, refinement, checks (default 60; over [planner]).",
    ),
    set_: list[str] = _SET,
):
    """Plan a motion that reaches the scene's goal within its bounds and clear of obstacles."""
    from ..planning import PlannerSettings, load_scene, plan
    from ..plotting.drawing import check_output_path
    from .common import print_json

    given = _given_options(inverse, max_iter, time_limit)
    overrides = _settings_given(set_ or [])
    if out is not None or len(scenes) > 1:
        cluster = dict(scheduler=scheduler, workers=workers, progress=progress)
        _plan_many(scenes, out, plot, animate, given | overrides, json_out, cluster)
        return
    if scheduler is not None or workers is not None:
        from ..common.errors import InputError

        raise InputError("--scheduler" if scheduler else "--workers", "--out with it")
    scene = scenes[0]
    plot_path = None if plot is None else check_output_path(plot, "--plot")
    gif_path = None if animate is None else check_output_path(animate, "--animate", (".gif",))
    loaded = load_scene(scene)
    # the scene's [planner] table, then the options given, then --set: the later wins
    settings = PlannerSettings().with_overrides(dict(loaded.planner), "planner")
    settings = replace(settings, **given)
    settings = settings.with_overrides(overrides, "--set")
    result = _with_progress(lambda: plan(loaded, settings), loaded.name, json_out)
    report = result.to_dict()
    _draw(result, report, plot_path, gif_path)
    if json_out:
        print_json(report)
    else:
        _print(report)
    if not result.success:
        typer.echo(f"endoik: {report['status']}: {report['message']}", err=True)
    raise typer.Exit(result.exit_code)


def _given_options(inverse, max_iter, time_limit) -> dict:
    """The settings the options ``--inverse``, ``--max-iter`` and ``--time-limit`` give."""
    if max_iter is not None:
        _check_max_iter(max_iter)
    if time_limit is not None:
        _check_time_limit(time_limit)
    given = dict(time_limit=time_limit, method=_method(inverse), max_iter=max_iter)
    return {k: v for k, v in given.items() if v is not None}


def _plan_many(scenes, out, plot, animate, overrides, json_out, cluster):
    """``endoik plan SCENES… --out RESULTS``: every scene on the cluster (exit 0 when every
    one is ``converged``, 1 otherwise)."""
    from ..apps.batch import run_batch
    from ..common.errors import InputError
    from .common import print_json

    if out is None:
        raise InputError("--out", "a results folder when several scenes are given")
    for name, value in (("--plot", plot), ("--animate", animate)):
        if value is not None:
            raise InputError(name, "one scene (with --out, sheet.png shows them all)")
    run = run_batch(scenes, out, overrides, **cluster)
    report = dict(
        out=str(run.out),
        scenes=run.scenes,
        planned=run.planned,
        reused=run.reused,
        statuses=run.statuses,
        wall_seconds=run.wall_seconds,
    )
    if json_out:
        print_json(report)
    else:
        counts = ", ".join(f"{n} {s}" for s, n in sorted(run.statuses.items()))
        typer.echo(
            f"{run.scenes} scenes ({run.planned} planned, {run.reused} found done): {counts}; "
            f"{run.wall_seconds:.1f} s; results in {run.out}"
        )
    raise typer.Exit(0 if run.statuses.get("converged", 0) == run.scenes else 1)


def _settings_given(items: list[str]) -> dict:
    """``NAME=VALUE`` pairs as settings: numbers, ``true``/``false``, comma-separated lists."""
    from ..common.errors import InputError

    out = {}
    for item in items:
        name, sep, text = item.partition("=")
        if not sep or not name.strip():
            raise InputError("--set", "NAME=VALUE (a planner setting by dotted name)", item)
        out[name.strip()] = _value(text.strip())
    return out


def _value(text: str):
    if text.lower() in ("true", "false"):
        return text.lower() == "true"
    parts = [p.strip() for p in text.split(",")]
    try:
        numbers = [float(p) if any(c in p for c in ".eE") else int(p) for p in parts]
    except ValueError:
        return text
    return numbers if len(parts) > 1 or text.endswith(",") else numbers[0]


def _with_progress(work, name: str, quiet: bool):
    """Run ``work()`` with a spinner and the elapsed time on stderr (when it is a terminal)."""
    import sys

    if quiet or not sys.stderr.isatty():
        return work()
    from rich.console import Console

    with Console(stderr=True).status(f"planning {name} (search, refinement, check)…"):
        return work()


def _check_time_limit(time_limit: float) -> None:
    import math

    from ..common.errors import InputError

    if not math.isfinite(time_limit) or not 0.1 <= time_limit <= 86_400:
        raise InputError("--time-limit", "seconds within [0.1, 86400]", time_limit)


def _method(inverse: str | None) -> str | None:
    """The planning method named by ``--inverse`` (``None``: the default)."""
    from ..common.errors import InputError
    from ..planning.methods import METHODS

    method = None if inverse is None else inverse.strip().lower()
    if method is not None and method not in METHODS + ("local",):
        raise InputError("--inverse", f"one of {', '.join(METHODS + ('local',))}", repr(inverse))
    return method


def _check_max_iter(max_iter: int) -> None:
    """Refuse an iteration limit below 1."""
    from ..common.errors import InputError

    if max_iter < 1:
        raise InputError("--max-iter", "an integer >= 1", max_iter)


def _draw(result, report: dict, plot_path, gif_path) -> None:
    """Write the picture and the animation asked for, and name them in the report."""
    if plot_path is not None:
        from ..plotting.plans import plot_plan

        plot_plan(result, plot_path)
        report["plot"] = str(plot_path)
    if gif_path is not None:
        from ..plotting.plans import animate_plan

        animate_plan(result, gif_path)
        report["animation"] = str(gif_path)


def scenes_command(
    name: str | None = typer.Argument(
        None, help="Print this built-in scene's TOML file (a template for your own)."
    ),
    json_out: bool = typer.Option(False, "--json", help="Print a JSON array."),
):
    """List the built-in scenes, or print one as a template: ``endoik scenes NAME > my.toml``."""
    from ..planning import builtin_names, load_scene
    from .common import print_json

    if name is not None:
        from ..planning.scene import builtin_text

        typer.echo(builtin_text(name), nl=False)
        return
    rows = []
    for name in builtin_names():
        s = load_scene(name)
        rows.append(dict(name=name, system=s.vehicle.name, T=s.T, description=s.description))
    if json_out:
        print_json(rows)
        return
    width = max(len(r["system"]) for r in rows)
    for r in rows:
        T = "free" if r["T"] is None else f"{r['T']:g}"
        typer.echo(f"{r['name']:<18} {r['system']:<{width}} T={T:<5} {r['description']}")


def _print(report: dict) -> None:
    lines = [
        f"scene        {report['scene']} ({report['system']})",
        f"status       {report['status']}"
        + (f" (worst: {report['worst_constraint']})" if report["worst_constraint"] else ""),
        f"iterations   {report['iterations']} ({report['method']})",
    ]
    fe = report.get("front_end") or {}
    if fe:
        found = fe.get("path_length")
        lines.append(
            f"front end    {fe['outcome']}, {fe['expansions']} expansions, {fe['seconds']:.2f} s"
            + (f", {found:.2f} m" if found is not None else "")
        )
    if report["error"] is not None:
        lines += [
            f"goal error   {report['error']:.3e} (tol {report['tol']:g}, re-integrated)",
            f"clearance    {report['min_clearance']:.4f} m",
            f"path         {report['path_length']:.2f} m, {report['reversals']} reversals, "
            f"T = {report['T']:.2f} s",
            "violations   " + ", ".join(f"{k} {v:.2e}" for k, v in report["max_violation"].items()),
        ]
    lines.append(
        f"wall time    {report['wall_seconds']:.2f} s ({report['compile_seconds']:.2f} s compiling)"
    )
    for key in ("plot", "animation"):
        if key in report:
            lines.append(f"{key:<12} {report[key]}")
    typer.echo("\n".join(lines))
