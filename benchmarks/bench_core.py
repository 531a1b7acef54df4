"""Core benchmark (``make bench``): case A, the eight points as one batch, 10,000 states.

    python benchmarks/bench_core.py [--repeat 15] [--states 10000] [--json PATH]

Prints medians over repeated runs on this machine, compile time apart:

* **case A** at the paper's settings (γ = 0.2, RK4(100), about 70
  iterations): one single solve, and the cost per iteration;
* **the eight points A–H** as one batched ``solve``;
* **a batch of random initial states** in the paper's plane (``q0 = (x, 0,
  0, y)``, uniform in the disk of radius 10) at γ = 1, without histories:
  solves per second;
* **the exact end-point map** (:class:`endoik.Exact`): case A at γ = 1 without
  histories beside the same solve with RK4(100), and a batch of
  ``--exact-states`` random states at γ = 1 (solves per second), with the flop
  count per solve from XLA's cost analysis and the machine's peak.  Both run
  on the fused CPU kernel (``endoik.solving.fused``); the rows marked XLA are
  the same solves through the XLA program (``fused=False``), the baseline.

The runs of each case alternate with the others, so a load that comes and
goes on a shared machine spreads over all of them; compare only numbers from
the same run.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time

import numpy as np


def random_states(count: int, radius: float = 10.0, seed: int = 0) -> np.ndarray:
    """``count`` initial states ``(x, 0, 0, y)`` uniform in the disk of ``radius``."""
    rng = np.random.default_rng(seed)
    angle = rng.uniform(0.0, 2.0 * np.pi, count)
    r = radius * np.sqrt(rng.uniform(0.0, 1.0, count))
    q0 = np.zeros((count, 4))
    q0[:, 0], q0[:, 3] = r * np.cos(angle), r * np.sin(angle)
    return q0


def timed(fn):
    """``(result, seconds)`` of one call."""
    t = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t


def machine() -> dict:
    import platform

    import jax

    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:
        cores = os.cpu_count()
    return {
        "cores": cores,
        "processor": platform.processor() or platform.machine(),
        "python": platform.python_version(),
        "jax": jax.__version__,
        "backend": jax.default_backend(),
        "devices": [str(d) for d in jax.devices()],
    }


def flops_per_solve(problem, solver, iterations: int) -> dict:
    """Flops of one solve of an unbatched problem, from XLA's cost analysis of its parts.

    One end point with Jacobian per iteration, one before the loop and one
    more for the verified end point (an upper bound: XLA may merge it with
    the last), plus one right inverse and step per iteration and one at the
    end.  The while loop itself is not counted.
    """
    import jax
    import jax.numpy as jnp

    from endoik.model.kinematics import endpoint_and_jacobian
    from endoik.paper.experiment import PAPER_LAM0

    lam = jnp.asarray(PAPER_LAM0)
    kj = jax.jit(endpoint_and_jacobian).lower(problem, lam).compile().cost_analysis()
    y, J = endpoint_and_jacobian(problem, lam)
    step = jax.jit(lambda p, x, J, e: solver.inverse(p, x, J).matrix @ e)
    inv = step.lower(problem, lam, J, y).compile().cost_analysis()
    kj, inv = (c[0] if isinstance(c, list | tuple) else c for c in (kj, inv))
    total = (iterations + 2) * kj["flops"] + (iterations + 1) * inv["flops"]
    return {"endpoint_and_jacobian": kj["flops"], "inverse_and_step": inv["flops"], "solve": total}


def peak_flops() -> dict:
    """The CPU's double-precision peak: cores × clock × 32 (AVX-512: two FMA units) or 16."""
    cores = machine()["cores"]
    mhz, flags = None, ""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("cpu MHz") and mhz is None:
                    mhz = float(line.split(":")[1])
                if line.startswith("flags") and not flags:
                    flags = line
    except OSError:
        pass
    per_cycle = 32 if "avx512f" in flags else 16 if "fma" in flags else 8
    peak = cores * (mhz or 0.0) * 1e6 * per_cycle
    return {"cores": cores, "mhz": mhz, "flops_per_cycle": per_cycle, "peak_flops": peak}


def run(repeat: int = 15, states: int = 10_000, exact_states: int = 100_000) -> dict:
    import endoik as ek
    from endoik.paper.experiment import PAPER_LAM0, paper_problem, paper_solver

    batch8 = paper_problem()
    single_a = batch8.replace(q0=batch8.q0[0], target=batch8.target[0])
    paper = paper_solver()
    fast = paper_solver(gamma=1.0, record=False)
    xla = paper_solver(gamma=1.0, record=False, fused=False)  # the fused kernel's baseline
    many = batch8.replace(q0=random_states(states), target=np.zeros((states, 4)))
    exact_a = single_a.replace(integrator=ek.Exact())
    exact_many = batch8.replace(
        q0=random_states(exact_states), target=np.zeros((exact_states, 4)), integrator=ek.Exact()
    )

    cases = {
        "case A, γ = 0.2": lambda: ek.solve(single_a, paper, PAPER_LAM0),
        "case A, γ = 1, no histories": lambda: ek.solve(single_a, fast, PAPER_LAM0),
        "case A exact, γ = 1, no hist.": lambda: ek.solve(exact_a, fast, PAPER_LAM0),
        "case A exact, γ = 1, no hist., XLA": lambda: ek.solve(exact_a, xla, PAPER_LAM0),
        "points A–H, one batch, γ = 0.2": lambda: ek.solve(batch8, paper, PAPER_LAM0),
        f"{states} random states, γ = 1": lambda: ek.solve(many, fast, PAPER_LAM0),
        f"{exact_states} random, exact, γ = 1": lambda: ek.solve(exact_many, fast, PAPER_LAM0),
        f"{exact_states} random, exact, γ = 1, XLA": lambda: ek.solve(exact_many, xla, PAPER_LAM0),
    }
    first, times, sols = {}, {k: [] for k in cases}, {}
    for name, fn in cases.items():
        sols[name], first[name] = timed(fn)
    # The big batches take seconds: fewer repeats of them, interleaved with the others.
    big = {name for name in cases if "random" in name}
    for r in range(repeat):
        for name, fn in cases.items():
            if name in big and r % max(1, repeat // 3):
                continue
            sols[name], dt = timed(fn)
            times[name].append(dt)

    rows = []
    for name in cases:
        median = statistics.median(times[name])
        sol = sols[name]
        iterations = np.atleast_1d(sol.iterations)
        size = iterations.size
        rows.append(
            {
                "case": name,
                "problems": int(size),
                "converged": int(np.sum(sol.success)),
                "iterations": int(iterations[0]) if size == 1 else None,
                "first_call_s": first[name],
                "compile_s": max(first[name] - median, 0.0),
                "median_ms": 1e3 * median,
                "ms_per_solve": 1e3 * median / size,
                "us_per_iteration": (1e6 * median / int(iterations[0])) if size == 1 else None,
                "solves_per_s": size / median,
                "repeats": len(times[name]),
            }
        )
    iterations = int(sols["case A exact, γ = 1, no hist."].iterations)
    flops = flops_per_solve(exact_a, fast, iterations)
    peak = peak_flops()
    rate = next(
        r["solves_per_s"]
        for r in rows
        if "exact" in r["case"] and r["problems"] > 1 and "XLA" not in r["case"]
    )
    exact = {
        "iterations_case_a": iterations,
        "flops": flops,
        **peak,
        "batch_flops_per_s": rate * flops["solve"],
        "fraction_of_peak": rate * flops["solve"] / peak["peak_flops"] if peak["mhz"] else None,
    }
    return {"machine": machine(), "cases": rows, "exact": exact}


def print_report(report: dict) -> None:
    m = report["machine"]
    print(f"endoik core benchmark — {m['cores']} cores, {m['backend']}, jax {m['jax']}")
    head = f"{'case':34s} {'compile s':>9s} {'median ms':>10s} {'ms/solve':>9s} {'solves/s':>9s}"
    print(head)
    print("-" * len(head))
    for r in report["cases"]:
        print(
            f"{r['case']:34s} {r['compile_s']:9.2f} {r['median_ms']:10.2f} "
            f"{r['ms_per_solve']:9.3f} {r['solves_per_s']:9.0f}"
        )
        extra = []
        if r["iterations"] is not None:
            extra.append(f"{r['iterations']} iterations, {r['us_per_iteration']:.0f} µs each")
        extra.append(f"{r['converged']}/{r['problems']} converged, {r['repeats']} repeats")
        print(f"{'':34s} {'; '.join(extra)}")
    e = report.get("exact")
    if e:
        f = e["flops"]
        print(
            f"exact map: {f['endpoint_and_jacobian']:.0f} flops per K and J, "
            f"{f['inverse_and_step']:.0f} per inverse and step, {f['solve']:.0f} per solve "
            f"of case A ({e['iterations_case_a']} iterations); the batch runs at "
            f"{e['batch_flops_per_s'] / 1e9:.2f} GFLOP/s"
            + (
                f", {100 * e['fraction_of_peak']:.1f}% of the peak {e['peak_flops'] / 1e9:.0f} "
                f"GFLOP/s ({e['cores']} cores × {e['mhz']:.0f} MHz × {e['flops_per_cycle']})"
                if e["fraction_of_peak"] is not None
                else ""
            )
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeat", type=int, default=15)
    parser.add_argument("--states", type=int, default=10_000)
    parser.add_argument("--exact-states", type=int, default=100_000)
    parser.add_argument("--json", default=None, help="also write the report here")
    args = parser.parse_args()
    report = run(args.repeat, args.states, args.exact_states)
    print_report(report)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(report, f, indent=2)


if __name__ == "__main__":
    main()
