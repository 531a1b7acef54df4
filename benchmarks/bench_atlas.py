"""Atlas throughput against plain batched solves, and the scale of a 4096 × 4096 atlas.

    python benchmarks/bench_atlas.py [--resolution 129] [--gamma 1] [--workers W] [--repeat 3]
    python benchmarks/bench_atlas.py --full [--full-runs 3] [--out benchmarks/atlas_results.json]

With ``--full`` (``make bench-atlas-full``) it runs the whole 4096 × 4096 atlas
of the exact map instead, as a user would: ``endoik atlas --integrator exact
--resolution 4096 --no-pictures`` in a fresh process, ``--full-runs``
times, each into a fresh store; it writes the wall times and the sweep's own
summary (start-up, steady rate) to ``--out``, which the documentation renders.

Measures, in one run and on the same grid of the paper's plane:

* ``solve`` — one ``endoik.solve`` of the whole grid as one batch in this
  process (compiled first; median of the repeats);
* ``atlas`` — ``run_atlas`` on an embedded LocalCluster of W workers into a
  fresh store (median of the repeats; the on-disk compilation cache warm):
  the whole sweep, its start-up (cluster, workers, first tile) and the steady
  rate after it;
* ``cpu`` — CPU seconds per point inside the atlas tasks and inside the plain
  solve: unlike wall times these do not depend on how much of the machine
  other work leaves us;
* ``writer`` — the rate at which the client writes finished tiles to the
  store (it alone writes, so this bounds how many workers it can keep up with).

and prints the estimate for a 4096 × 4096 atlas from the CPU cost per point,
one core per worker.  Times are medians on a noisy machine; compare only
numbers from the same run.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path


def _timed_tile(spec_json, setting, tile_row, tile_col):
    """A task, and the CPU seconds it took in its worker."""
    from endoik.apps.atlas.compute import solve_tile

    start = time.process_time()
    solve_tile(spec_json, setting, tile_row, tile_col)
    return time.process_time() - start


def _task_cpu(spec, workers: int) -> float:
    """Total CPU seconds of all the tasks of ``spec`` (workers warmed up first)."""
    import logging

    from distributed import Client, LocalCluster

    from endoik.apps.atlas.plugin import CompilationCache

    spec_json = spec.to_json()
    with (
        LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            dashboard_address=None,
            scheduler_kwargs={"dashboard_address": ":0"},
            silence_logs=logging.ERROR,
        ) as cluster,
        Client(cluster) as client,
    ):
        client.register_plugin(CompilationCache())
        client.run(_timed_tile, spec_json, 0, 0, 0)
        futures = [client.submit(_timed_tile, spec_json, *t, pure=False) for t in spec.tasks()]
        return sum(f.result() for f in futures)


FULL = ("--resolution", "4096", "--integrator", "exact", "--no-pictures")
"""The command line of the full atlas (after ``endoik atlas --out STORE``): the default
task size."""


def full_atlas(runs: int, out: Path) -> None:
    """The 4096 × 4096 exact atlas, measured ``runs`` times in fresh processes."""
    import platform
    import shutil
    import subprocess

    endoik = shutil.which("endoik") or str(Path(sys.executable).with_name("endoik"))
    measured = []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(runs):
            store = Path(tmp) / f"atlas{i}.zarr"
            cmd = [endoik, "atlas", "--out", str(store), *FULL, "--no-progress", "--json"]
            start = time.perf_counter()
            done = subprocess.run(cmd, capture_output=True, text=True, check=True)
            wall = time.perf_counter() - start
            summary = json.loads(done.stdout)
            size = sum(f.stat().st_size for f in store.rglob("*") if f.is_file())
            measured.append(
                {
                    "process_seconds": wall,
                    "store_bytes": size,
                    **{k: summary[k] for k in SUMMARY_KEYS},
                }
            )
            shutil.rmtree(store, ignore_errors=True)
            print(f"run {i + 1}: {wall:.1f} s", file=sys.stderr)
    report = {
        "machine": {"cores": os.cpu_count(), "python": platform.python_version()},
        "command": "endoik atlas --out STORE " + " ".join(FULL),
        "runs": measured,
        "median_process_seconds": statistics.median(r["process_seconds"] for r in measured),
        "target_seconds": 60.0,
    }
    report["target_met"] = all(r["process_seconds"] < report["target_seconds"] for r in measured)
    out.write_text(json.dumps(report, indent=2) + "\n")
    print(f"wrote {out}", file=sys.stderr)


SUMMARY_KEYS = (
    "points",
    "converged_fraction",
    "workers",
    "wall_seconds",
    "sweep_seconds",
    "startup_seconds",
    "steady_seconds",
    "points_per_second",
    "chunks_total",
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--full", action="store_true", help="the whole 4096² exact atlas")
    parser.add_argument("--full-runs", type=int, default=3)
    parser.add_argument("--out", default=str(Path(__file__).with_name("atlas_results.json")))
    parser.add_argument("--resolution", type=int, default=129)
    parser.add_argument("--gamma", type=float, default=1.0)
    parser.add_argument("--chunk", type=int, default=1024)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    if args.full:
        full_atlas(args.full_runs, Path(args.out))
        return

    from endoik.apps.atlas import AtlasStore, make_spec, run_atlas
    from endoik.apps.atlas.build import solver_parts, to_solver
    from endoik.apps.atlas.compute import solve_tile
    from endoik.common.cache import setup_compilation_cache
    from endoik.solving.problem import Problem
    from endoik.solving.solver import solve

    setup_compilation_cache()
    spec = make_spec(resolution=args.resolution, chunk=args.chunk, gammas=(args.gamma,))
    n = spec.grid.resolution
    points = n * n

    # Plain batched solve of the same points in this process.
    system, basis, integrator, solver, lam0 = solver_parts(spec.to_json(), 0)
    q0 = to_solver(spec, spec.states(slice(0, n), slice(0, n)).reshape(points, -1))
    problem = Problem.create(system, q0, target=spec.target, basis=basis, integrator=integrator)
    start = time.perf_counter()
    solve(problem, solver, lam0)
    solve_compile = time.perf_counter() - start
    solve_times, solve_cpu = [], []
    for _ in range(args.repeat):
        start, cpu = time.perf_counter(), time.process_time()
        solve(problem, solver, lam0)
        solve_times.append(time.perf_counter() - start)
        solve_cpu.append(time.process_time() - cpu)
    task_cpu = statistics.median(_task_cpu(spec, args.workers) for _ in range(args.repeat))

    # The atlas on an embedded cluster, fresh store each time.
    runs = []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.repeat):
            run = run_atlas(spec, Path(tmp) / f"a{i}.zarr", workers=args.workers, progress=False)
            first_tile = spec.tile_shape[0] * spec.tile_shape[1]
            runs.append(
                dict(
                    sweep=run.sweep_seconds,
                    startup=run.startup_seconds,
                    steady=(points - first_tile) / max(run.steady_seconds, 1e-9),
                )
            )
        # The client's write rate: one real tile result written to every tile.
        result = solve_tile(spec.to_json(), 0, 0, 0)
        store = AtlasStore.open(Path(tmp) / "writer.zarr", spec)
        tasks = spec.tasks()
        start = time.perf_counter()
        for task in tasks:
            rows, cols = spec.tile_slices(task[1], task[2])
            shape = (rows.stop - rows.start, cols.stop - cols.start)
            store.write(task, {k: v[: shape[0], : shape[1]] for k, v in result.items()})
        writer = points / (time.perf_counter() - start)

    solve_rate = points / statistics.median(solve_times)
    sweep = statistics.median(r["sweep"] for r in runs)
    startup = statistics.median(r["startup"] for r in runs)
    steady = statistics.median(r["steady"] for r in runs)
    cpu_per_point = task_cpu / points
    per_worker = 1.0 / cpu_per_point  # points/s of a worker that has a core to itself
    big = 4096**2
    out = dict(
        grid=f"{n} x {n}",
        gamma=args.gamma,
        points=points,
        workers=args.workers,
        cpus=os.cpu_count(),
        solve_compile_seconds=solve_compile,
        solve_seconds=statistics.median(solve_times),
        solve_points_per_second=solve_rate,
        atlas_sweep_seconds=sweep,
        atlas_startup_seconds=startup,
        atlas_points_per_second=points / sweep,
        atlas_steady_points_per_second=steady,
        atlas_steady_over_solve=steady / solve_rate,
        solve_cpu_microseconds_per_point=1e6 * statistics.median(solve_cpu) / points,
        atlas_task_cpu_microseconds_per_point=1e6 * cpu_per_point,
        writer_points_per_second=writer,
        estimate_4096_measured_rate_hours=(big / steady + startup) / 3600,
        estimate_4096_per_worker_points_per_second=per_worker,
        estimate_4096_hours_by_workers={
            str(w): (big / min(w * per_worker, writer) + startup) / 3600
            for w in (args.workers, 8, 32, 128, 512)
        },
        writer_limit_workers=writer / per_worker,
    )
    json.dump(out, sys.stdout, indent=2)
    sys.stdout.write("\n")
    print(
        f"solve: {solve_rate:.0f} points/s in one process; atlas on {args.workers} workers: "
        f"{points / sweep:.0f} points/s overall, {steady:.0f} steady "
        f"({steady / solve_rate:.2f} x solve), start-up {startup:.1f} s; "
        f"CPU per point {1e6 * cpu_per_point:.0f} µs in tasks, "
        f"{1e6 * statistics.median(solve_cpu) / points:.0f} µs in solve; "
        f"writer {writer:.0f} points/s",
        file=sys.stderr,
    )


if __name__ == "__main__":
    main()
