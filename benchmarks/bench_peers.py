"""Peer benchmark (``make bench-peers``): endoik against CasADi + IPOPT, sqpmethod and SciPy.

    python benchmarks/bench_peers.py [--repeat 7] [--out benchmarks] [--throughput 10000,100000]

Every solver solves the same discrete problem (``benchmarks/peers``): the
paper's chained form with the band-limited controls (27), RK4 with 100
steps, the eight points A–H, λ0 of the paper and the target 0; solved means
a task-space error below 1e-6.  The solvers:

* peers — CasADi + IPOPT and CasADi ``sqpmethod`` on the NLP
  ``min ‖λ − λ0‖²`` s.t. ``K(λ) = y_d`` (RK4 unrolled in SX, built once with
  ``q0`` as a parameter), SciPy ``least_squares`` on ``K(λ) − y_d`` with its
  Jacobian;
* endoik — the paper's settings (γ = 0.2), γ = 1 (also without the
  per-iteration histories and trajectory, ``record=False``), the adaptive
  step, and batch mode (the eight points as one ``solve``); otherwise with
  the default settings (histories and trajectory recorded).  The exact map
  without histories runs on the fused CPU kernel (``endoik.solving.fused``);
  its rows marked XLA are the same solves with ``fused=False``, the baseline.

The runs alternate between solvers and points, so a load that comes and goes
on a shared machine spreads over all of them.  For each solver the table
gives its build or compile time, how many of the 8 points converged, the
median milliseconds per solve over the converged points, and the ratio to
the fastest peer *of this run*.  Every answer is re-integrated with SciPy's
DOP853 at rtol = atol = 1e-12 (independent of every solver's integrator);
the largest error over the converged points is reported.  That check also
sees RK4(100)'s own discretisation error, about 2e-7 here.

Single solves run pinned to one core (``--pin``, the default on Linux),
peers and endoik alike: on a small multi-core machine XLA's CPU runtime hands
the bodies of its integration loops to a thread pool, and the wake-ups across
cores cost more than the arithmetic of a 100-step RK4 pass.  One more row,
``endoik γ = 1, unpinned``, measures the same solves in a fresh process free to
use every core, to show that cost.

Then the throughput of batches of random initial states at γ = 1 (each in a
fresh process on every core: solves per second and its memory peak); the exact
map's in ``--exact-runs`` processes through the fused kernel and one through XLA.

Writes ``results.json`` and ``peers.png`` into ``--out``.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from bench_core import machine, random_states, timed  # noqa: E402
from peers import CommonProblem, all_peers, reintegrated_error  # noqa: E402
from peers.common import POINTS, initial_state  # noqa: E402
from peers_report import EXACT_BATCH_XLA, EXACT_XLA  # noqa: E402


class EndoikSingle:
    """endoik, one ``solve`` per point (unbatched problem, compiled once for all points)."""

    kind = "endoik"

    def __init__(self, name, solver, integrator=None):
        import endoik as ek
        from endoik.paper.experiment import PAPER_LAM0, paper_problem

        self.name = name
        self.solver = solver
        base = paper_problem("A", integrator=integrator)
        self.base = base.replace(q0=base.q0[0], target=base.target[0])
        self.build_time = None
        # Imported and converted once, as a caller's loop would: not timed with each solve.
        self.solve_fn, self.lam0 = ek.solve, np.asarray(PAPER_LAM0, dtype=float)

    def build(self) -> float:
        t = time.perf_counter()
        self.solve(initial_state("A"))
        first = time.perf_counter() - t
        _, steady = timed(lambda: self.solve(initial_state("A")))
        self.build_time = max(first - steady, 0.0)
        return self.build_time

    def solve(self, q0):
        problem = self.base.replace(q0=np.asarray(q0, dtype=float))
        sol = self.solve_fn(problem, self.solver, self.lam0)
        return sol.lam, bool(sol.success), float(sol.error)


class EndoikBatch:
    """endoik batch mode: the eight points as one batched ``solve`` (time per point)."""

    kind = "endoik"

    def __init__(self, name, solver, integrator=None):
        from endoik.paper.experiment import paper_problem

        self.name = name
        self.solver = solver
        self.problem = paper_problem(integrator=integrator)
        self.build_time = None

    def build(self) -> float:
        _, first = timed(self.solve_all)
        _, steady = timed(self.solve_all)
        self.build_time = max(first - steady, 0.0)
        return self.build_time

    def solve_all(self):
        import endoik as ek
        from endoik.paper.experiment import PAPER_LAM0

        return ek.solve(self.problem, self.solver, PAPER_LAM0)


def endoik_solvers():
    import endoik as ek
    from endoik.paper.experiment import paper_solver

    out = [
        EndoikSingle("endoik γ = 0.2 (paper)", paper_solver(gamma=0.2)),
        EndoikSingle("endoik γ = 1", paper_solver(gamma=1.0)),
        EndoikSingle("endoik γ = 1, no histories", paper_solver(gamma=1.0, record=False)),
    ]
    try:
        from endoik.solving.stepping import AdaptiveStep
    except ImportError:  # the adaptive step is optional
        AdaptiveStep = None
    if AdaptiveStep is not None:
        out.append(EndoikSingle("endoik adaptive step", paper_solver(step=AdaptiveStep())))
    out.append(EndoikBatch("endoik batch of 8, γ = 0.2", paper_solver(gamma=0.2)))
    out.append(EndoikBatch("endoik batch of 8, γ = 1", paper_solver(gamma=1.0)))
    fast = paper_solver(gamma=1.0, record=False)
    out.append(EndoikSingle("endoik exact γ = 1, no hist.", fast, ek.Exact()))
    out.append(EndoikBatch("endoik exact batch 8, γ = 1", fast, ek.Exact()))
    # The same solves through the XLA program: the baseline of the fused kernel.
    xla = paper_solver(gamma=1.0, record=False, fused=False)
    out.append(EndoikSingle(EXACT_XLA, xla, ek.Exact()))
    out.append(EndoikBatch(EXACT_BATCH_XLA, xla, ek.Exact()))
    return out


@contextlib.contextmanager
def quiet_stdout():
    """Silence C-level stdout (qpOASES prints its errors there whatever its print level)."""
    sys.stdout.flush()
    saved = os.dup(1)
    with open(os.devnull, "w") as devnull:
        os.dup2(devnull.fileno(), 1)
        try:
            yield
        finally:
            sys.stdout.flush()
            os.dup2(saved, 1)
            os.close(saved)


def measure(repeat: int) -> list[dict]:
    with quiet_stdout():
        return _measure(repeat)


def _measure(repeat: int) -> list[dict]:
    problem = CommonProblem()
    solvers = all_peers(problem) + endoik_solvers()
    for s in solvers:
        s.build()
    rows = timed_rows(solvers, repeat, problem.tol)
    fastest = min(
        (r["median_ms"] for r in rows if r["kind"] == "peer" and r["converged"]), default=None
    )
    for r in rows:
        r["ratio_to_fastest_peer"] = r["median_ms"] / fastest if fastest else None
    return rows


def timed_rows(solvers, repeat: int, tol: float) -> list[dict]:
    """One table row per built solver: ``repeat`` alternating passes over the eight points."""
    points = list(POINTS)
    times = {s.name: {p: [] for p in points} for s in solvers}
    answers = {s.name: {} for s in solvers}
    for _ in range(repeat):
        for s in solvers:
            if isinstance(s, EndoikBatch):
                sol, dt = timed(s.solve_all)
                for i, p in enumerate(points):
                    times[s.name][p].append(dt / len(points))
                    answers[s.name][p] = (sol.lam[i], bool(sol.success[i]), float(sol.error[i]))
                continue
            for p in points:
                out, dt = timed(lambda s=s, p=p: s.solve(initial_state(p)))
                if not isinstance(out, tuple):  # a peer's PeerResult
                    out = (out.lam, out.success, out.error)
                times[s.name][p].append(dt)
                answers[s.name][p] = out

    rows = []
    for s in solvers:
        per_point = []
        for p in points:
            lam, success, error = answers[s.name][p]
            converged = bool(success) and error < tol
            per_point.append(
                {
                    "point": p,
                    "converged": converged,
                    "error": error,
                    "median_ms": 1e3 * statistics.median(times[s.name][p]),
                    "reintegrated_error": reintegrated_error(initial_state(p), lam),
                    "lam": [float(v) for v in lam],
                }
            )
        conv = [r for r in per_point if r["converged"]]
        pool = conv or per_point
        rows.append(
            {
                "name": s.name,
                "kind": getattr(s, "kind", "peer"),
                "build_s": s.build_time,
                "converged": len(conv),
                "median_ms": statistics.median(r["median_ms"] for r in pool),
                "max_reintegrated_error": max(r["reintegrated_error"] for r in pool),
                "points": per_point,
            }
        )
    return rows


def unpinned_row(repeat: int) -> dict:
    """``endoik γ = 1`` on the eight points in a fresh process free to use every core."""
    cmd = [sys.executable, str(Path(__file__).resolve()), "--unpinned-worker", str(repeat)]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def unpinned_worker(repeat: int) -> None:
    from endoik.paper.experiment import paper_solver

    s = EndoikSingle("endoik γ = 1, unpinned", paper_solver(gamma=1.0))
    s.build()
    row = timed_rows([s], repeat, CommonProblem().tol)[0]
    row["cores"] = len(os.sched_getaffinity(0))
    print(json.dumps(row))


def throughput(
    count: int, threads: int | None = None, integrator: str = "rk4", fused: bool = True
) -> dict:
    """Solve ``count`` random states at γ = 1 in a fresh process; rate and memory peak
    (``fused=False``: the exact map through the XLA program, not the fused kernel)."""
    env = dict(os.environ)
    if threads:
        env["ENDOIK_NUM_THREADS"] = str(threads)
    cmd = [sys.executable, str(Path(__file__).resolve()), "--throughput-worker", str(count)]
    cmd += ["--throughput-integrator", integrator] + ([] if fused else ["--throughput-xla"])
    out = subprocess.run(cmd, capture_output=True, text=True, env=env, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def throughput_worker(count: int, integrator: str = "rk4", fused: bool = True) -> None:
    import resource

    import endoik as ek
    from endoik.common.compile import batch_threads
    from endoik.paper.experiment import PAPER_LAM0, paper_problem, paper_solver
    from endoik.solving.fused import kernel_parts as fused_kernel_parts

    chosen = ek.Exact() if integrator == "exact" else None
    problem = paper_problem("A", integrator=chosen)
    problem = problem.replace(q0=random_states(count), target=np.zeros((count, 4)))
    solver = paper_solver(gamma=1.0, record=False, fused=fused)
    sol, first = timed(lambda: ek.solve(problem, solver, PAPER_LAM0))
    runs = [timed(lambda: ek.solve(problem, solver, PAPER_LAM0))[1] for _ in range(3)]
    median = statistics.median(runs)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # kB on Linux
    report = {
        "states": count,
        "integrator": problem.integrator.name,
        "path": "fused" if fused_kernel_parts(problem, solver) is not None else "xla",
        "threads": batch_threads(),
        "backend": machine()["backend"],
        "first_call_s": first,
        "median_s": median,
        "solves_per_s": count / median,
        "converged": int(np.sum(sol.success)),
        "memory_peak_mb": peak,
    }
    print(json.dumps(report))


def print_table(rows, runs) -> None:
    head = (
        f"{'solver':28s} {'kind':6s} {'build s':>8s} {'conv/8':>6s} {'median ms':>10s} "
        f"{'× fastest peer':>14s} {'max reint. err':>14s}"
    )
    print(head)
    print("-" * len(head))
    for r in rows:
        ratio = "—" if r["ratio_to_fastest_peer"] is None else f"{r['ratio_to_fastest_peer']:.3f}"
        print(
            f"{r['name']:28s} {r['kind']:6s} {r['build_s']:8.2f} {r['converged']:6d} "
            f"{r['median_ms']:10.3f} {ratio:>14s} {r['max_reintegrated_error']:14.2e}"
        )
    if runs:
        print()
        print(
            f"{'throughput, γ = 1':28s} {'threads':>7s} {'solves/s':>10s} {'memory peak MB':>15s}"
        )
        for t in runs:
            label = f"{t['states']} random" + (", exact" if t.get("integrator") == "exact" else "")
            label += ", XLA" if t.get("path") == "xla" and t.get("integrator") == "exact" else ""
            print(
                f"{label:28s} {t['threads']:7d} "
                f"{t['solves_per_s']:10.0f} {t['memory_peak_mb']:15.0f}"
                f"   ({t['converged']}/{t['states']} converged, {t['backend']})"
            )


def plot(rows, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 0.45 * len(rows) + 1.5))
    names = [f"{r['name']} ({r['converged']}/8)" for r in rows]
    colors = ["tab:blue" if r["kind"] == "endoik" else "tab:gray" for r in rows]
    ax.barh(names, [r["median_ms"] for r in rows], color=colors)
    ax.set_xscale("log")
    ax.invert_yaxis()
    ax.set_xlabel("median ms per solve (converged points), log scale")
    ax.set_title("Paper's problem, RK4(100), points A–H: endoik (blue) and peers (grey)")
    for i, r in enumerate(rows):
        if r["ratio_to_fastest_peer"] is not None:
            ax.text(r["median_ms"], i, f" ×{r['ratio_to_fastest_peer']:.2f}", va="center")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeat", type=int, default=31)
    parser.add_argument("--out", default=str(HERE))
    parser.add_argument("--throughput", default="10000,100000", help="batch sizes ('' for none)")
    parser.add_argument(
        "--pin",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="measure single solves pinned to one core (default: on)",
    )
    parser.add_argument(
        "--exact-throughput", default="100000,1000000", help="batch sizes with the exact map"
    )
    parser.add_argument("--throughput-worker", type=int, default=None, help=argparse.SUPPRESS)
    parser.add_argument("--throughput-integrator", default="rk4", help=argparse.SUPPRESS)
    parser.add_argument("--throughput-xla", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument(
        "--exact-runs", type=int, default=3, help="fresh processes per exact batch size"
    )
    parser.add_argument("--unpinned-worker", type=int, default=None, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.throughput_worker:
        throughput_worker(
            args.throughput_worker, args.throughput_integrator, not args.throughput_xla
        )
        return
    if args.unpinned_worker:
        unpinned_worker(args.unpinned_worker)
        return
    # Batches and the unpinned row first, in fresh processes on every core; then pin.
    sizes = [int(s) for s in args.throughput.split(",") if s.strip()]
    runs = []
    for n in sizes:
        if n == min(sizes):
            runs.append(throughput(n, threads=1))
        runs.append(throughput(n))
    for n in [int(s) for s in args.exact_throughput.split(",") if s.strip()]:
        # The fused kernel in several fresh processes (the target asks every one of them),
        # beside one run through the XLA program: the baseline of the same run.
        runs += [throughput(n, integrator="exact") for _ in range(args.exact_runs)]
        runs.append(throughput(n, integrator="exact", fused=False))
    extra = unpinned_row(args.repeat) if args.pin else None
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    # Before JAX starts, so that every thread it creates inherits the affinity.
    from endoik.common.affinity import pin_to_one_core

    core = pin_to_one_core() if args.pin and hasattr(os, "sched_setaffinity") else None
    rows = measure(args.repeat)
    if extra is not None:
        fastest = min(
            r["median_ms"] / r["ratio_to_fastest_peer"] for r in rows if r["ratio_to_fastest_peer"]
        )
        extra["ratio_to_fastest_peer"] = extra["median_ms"] / fastest
        rows.append(extra)
    print(f"single solves pinned to core {core}" if core is not None else "single solves unpinned")
    print_table(rows, runs)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    report = {
        "machine": {**machine(), "cores": cores},
        "problem": "chained form (16), controls (27), RK4(100), points A–H, target 0, tol 1e-6",
        "repeat": args.repeat,
        "single_solves_pinned_to_core": core,
        "solvers": rows,
        "throughput": runs,
    }
    (out / "results.json").write_text(json.dumps(report, indent=2))
    plot(rows, out / "peers.png")
    print(f"\nwrote {out / 'results.json'} and {out / 'peers.png'}")


if __name__ == "__main__":
    main()
