"""``endoik atlas``: a convergence atlas over a grid of initial states, on Dask, resumable."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import typer

from ..apps.atlas.defaults import DEFAULTS
from .integration import integrator_option

_SWEPT = "Repeat the option, or give a comma list, to sweep it."


# The options that sweep a setting (repeatable; B008 wants them as module constants).
_INVERSE = typer.Option(
    None,
    "--inverse",
    help="extended (eq. 26), pseudo or damped (default: the system's; chained: extended). "
    + _SWEPT,
)
_GAMMA = typer.Option(
    None, "--gamma", help=f"Step length γ of eq. (10) (default {DEFAULTS['gamma']:g}). {_SWEPT}"
)
_EPS = typer.Option(
    None,
    "--eps",
    help=f"ε of the map (19); δ² = ε for damped (default {DEFAULTS['eps']:g}). {_SWEPT}",
)
_LAM0 = typer.Option(
    None,
    "--lam0",
    help="Initial configuration λ0, comma-separated (default: the system's). Repeat to sweep.",
)
_STEP = typer.Option(
    None,
    "--step",
    help=f"fixed (the Euler step γ) or adaptive (step-length control) (default: fixed). {_SWEPT}",
)
_BASIS = typer.Option(
    None,
    "--basis",
    help="Fourier harmonics h1,h2 (or fourier:h1,h2, legendre:d1,d2), optionally @T "
    "(default: the system's Fourier basis). "
    "Repeat to sweep.",
)


def register(app) -> None:
    """Add ``atlas`` to the app."""
    app.command("atlas")(atlas_command)


def atlas_command(
    out: str = typer.Option(..., "--out", help="The zarr store (created, or resumed)."),
    resolution: int = typer.Option(
        DEFAULTS["resolution"], "--resolution", help="N: an N × N grid (odd N has x = 0)."
    ),
    extent: float = typer.Option(
        DEFAULTS["extent"], "--extent", help="L: the grid covers centre ± L on both axes."
    ),
    chunk: int = typer.Option(
        DEFAULTS["chunk"],
        "--chunk",
        help="K: grid points per task (whole rows if K ≥ N; default: a store's own, else "
        "whole rows for about 4 tasks a worker, at most 65536 points).",
    ),
    scheduler: str = typer.Option(
        None, "--scheduler", help="Address of a running Dask scheduler (tcp://host:8786)."
    ),
    workers: int = typer.Option(
        None,
        "--workers",
        help="Worker processes of the embedded cluster (default: the CPU count).",
    ),
    json_out: bool = typer.Option(False, "--json", help="Print the summary as JSON (stdout)."),
    system: str = typer.Option(DEFAULTS["system"], "--system", help="The control system."),
    axes: str = typer.Option(
        None,
        "--axes",
        help="The two state components varied, x,y "
        "(default: q1,q4 for chained forms, else the first two); or two task-space "
        "names (ee_x,ee_y of a mobile manipulator): a grid of targets around --target, "
        "every run from --center.",
    ),
    center: str = typer.Option(
        None,
        "--center",
        help="Full initial state at the grid's centre (default: the target when the output "
        "is the state, else the origin).",
    ),
    target: str = typer.Option(None, "--target", help="Task-space target y_d (default: 0)."),
    inverse: list[str] = _INVERSE,
    gamma: list[str] = _GAMMA,
    eps: list[str] = _EPS,
    lam0: list[str] = _LAM0,
    basis: list[str] = _BASIS,
    step: list[str] = _STEP,
    steps: int = typer.Option(DEFAULTS["steps"], "--steps", help="RK4 steps on 0 ≤ t ≤ T."),
    integrator: str = integrator_option(),
    tol: float = typer.Option(DEFAULTS["tol"], "--tol", help="Stop when ‖e‖₂ < tol."),
    max_iter: int = typer.Option(
        DEFAULTS["max_iter"], "--max-iter", help="Iteration limit of each run."
    ),
    pictures: str = typer.Option(
        None,
        "--pictures",
        help="Directory of the pictures (default: <store>_pictures beside it).",
    ),
    no_pictures: bool = typer.Option(False, "--no-pictures", help="Draw no pictures."),
    progress: bool = typer.Option(
        True, "--progress/--no-progress", help="Progress bar with time left (stderr)."
    ),
):
    """Solve from every point of a grid of initial states; store, summarise and draw it.

    The default is the paper's plane: q0 = (x, 0, 0, y) on a grid over
    [−L, L]² around the target, the extended Jacobian inverse (26)
    (ε = 1e-6), the system's λ0, and γ = 1.  Re-running the same command
    on the same store computes only what is missing.
    """
    start = time.perf_counter()
    from ..apps.atlas import draw_pictures, make_spec, summarize
    from ..common.validate import parse_vector
    from .common import print_json

    settings = _sweep_settings(inverse, gamma, eps, lam0, basis, step)
    axis_names = _axis_names(axes)
    out = Path(out)
    spec = make_spec(
        system=system,
        resolution=resolution,
        extent=extent,
        chunk=_stored_chunk(out) if chunk is None else chunk,
        workers=workers,
        axes=axis_names,
        center=parse_vector(center, "--center"),
        target=parse_vector(target, "--target"),
        steps=steps,
        tol=tol,
        max_iter=max_iter,
        integrator=integrator,
        **settings,
    )
    run = _run(spec, out, scheduler, workers, progress)
    summary = summarize(out)
    files = []
    if not no_pictures:
        files = draw_pictures(out, Path(pictures) if pictures else _pictures_dir(out))
    result = _result(run, summary, out, files, time.perf_counter() - start)
    if json_out:
        print_json(result)
    else:
        _print_summary(result)


def _stored_chunk(out: Path) -> int | None:
    """The task size of the store at ``out`` if it is one (a resumed run keeps its tiles)."""
    from ..apps.atlas.store import read_spec
    from ..common.errors import InputError

    if not out.exists():
        return None
    try:
        return read_spec(out).chunk
    except InputError:  # not a store: AtlasStore.open says so, naming --out
        return None


def _sweep_settings(inverse, gamma, eps, lam0, basis, step) -> dict:
    """The swept values of each setting (the system's default where an option is absent)."""
    from ..common.validate import parse_vector

    return dict(
        inverses=_words(inverse, "--inverse") or (None,),
        gammas=_numbers(gamma, "--gamma") or (DEFAULTS["gamma"],),
        epss=_numbers(eps, "--eps") or (DEFAULTS["eps"],),
        lam0s=tuple(parse_vector(v, "--lam0") for v in lam0 or ()) or (None,),
        bases=tuple(basis or ()) or (None,),
        step_rules=_words(step, "--step") or ("fixed",),
    )


def _axis_names(axes: str | None) -> tuple[str, ...] | None:
    """The two state names of ``--axes``, or ``None`` for the system's default."""
    axis_names = _words([axes], "--axes") if axes else None
    if axis_names is not None and len(axis_names) != 2:
        from ..common.errors import InputError

        raise InputError("--axes", "two state (or task-space) names, x,y", axes)
    return axis_names


def _result(run, summary: dict, out: Path, files, wall_seconds: float) -> dict:
    """The summary of a sweep as printed by ``--json``."""
    return dict(
        points=summary["points"],
        converged_fraction=summary["converged_fraction"],
        chunks_total=run.chunks_total,
        chunks_computed=run.chunks_computed,
        chunks_reused=run.chunks_reused,
        wall_seconds=wall_seconds,
        points_computed=run.points_computed,
        sweep_seconds=run.sweep_seconds,
        startup_seconds=run.startup_seconds,
        steady_seconds=run.steady_seconds,
        points_per_second=run.points_computed / run.sweep_seconds if run.points_computed else None,
        workers=run.workers,
        statuses=summary["statuses"],
        iterations=summary["iterations"],
        settings=summary["settings"],
        store=str(out),
        pictures=[str(f) for f in files],
    )


def _run(spec, out, scheduler, workers, progress):
    import warnings

    from ..apps.atlas import run_atlas
    from ..apps.atlas.store import DamagedTileWarning
    from . import fail

    try:
        from distributed import KilledWorker
    except ImportError:  # pragma: no cover - distributed is a dependency
        KilledWorker = RuntimeError
    shown = warnings.showwarning

    def one_line(message, category, *args, **kwargs):
        if issubclass(category, DamagedTileWarning):
            print(f"endoik: warning: {message}", file=sys.stderr)
        else:
            shown(message, category, *args, **kwargs)

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("always", DamagedTileWarning)
            warnings.showwarning = one_line
            return run_atlas(spec, out, scheduler=scheduler, workers=workers, progress=progress)
    except KilledWorker as exc:
        fail(f"a task failed on every worker it was given to ({exc}); rerun to resume", 1)


def _pictures_dir(out: Path) -> Path:
    out = Path(out)
    return out.with_name(f"{out.stem}_pictures")


def _words(values, name: str) -> tuple[str, ...]:
    return tuple(w.strip() for v in values or () for w in str(v).split(",") if w.strip())


def _numbers(values, name: str) -> tuple[float, ...]:
    from ..common.errors import InputError

    try:
        return tuple(float(w) for w in _words(values, name))
    except ValueError:
        raise InputError(
            name, "numbers (repeat the option or separate with commas)", values
        ) from None


def _print_summary(r: dict) -> None:
    from rich.console import Console

    console = Console()
    it = r["iterations"]
    console.print(
        f"[bold]{r['points']}[/bold] points, converged fraction "
        f"[bold]{r['converged_fraction']:.4f}[/bold]; "
        + ", ".join(f"{k} {v}" for k, v in r["statuses"].items() if v)
    )
    if it["count"]:
        console.print(
            f"iterations of converged runs: mean {it['mean']:.2f}, median {it['median']:g}, "
            f"90% {it['p90']:g}, min {it['min']}, max {it['max']}"
        )
    if len(r["settings"]) > 1:
        for s in r["settings"]:
            console.print(
                f"  setting {s['setting']}: {s['inverse']}, γ={s['gamma']:g}, ε={s['eps']:g}, "
                f"{s['basis']}: converged {s['converged_fraction']:.4f}"
            )
    console.print(
        f"chunks: {r['chunks_total']} total, {r['chunks_computed']} computed, "
        f"{r['chunks_reused']} reused; {r['wall_seconds']:.1f} s"
        + (f" ({r['points_per_second']:.0f} points/s)" if r["points_per_second"] else "")
    )
    console.print(f"store: {r['store']}")
    if r["pictures"]:
        console.print(f"pictures: {Path(r['pictures'][0]).parent}")
