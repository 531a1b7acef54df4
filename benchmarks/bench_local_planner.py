"""endoik as OMPL's local planner beside OMPL's Reeds–Shepp, in the same run
(``make bench-local``).

    python benchmarks/bench_local_planner.py [--runs 5] [--time 2]
        [--out benchmarks/local_planner_results.json]

Runs the maze of ``examples/ompl_local_planner.py``: PRM with endoik's exact car
connection as its motion validator, then PRM on OMPL's Reeds–Shepp space, each for
``--runs`` planning runs of ``--time`` seconds.  A connection's time is the
planning time over the checked connections; the medians over the runs are kept,
with the part of an endoik connection spent in its solve and motion.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import platform
import statistics
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _example():
    path = ROOT / "examples" / "ompl_local_planner.py"
    spec = importlib.util.spec_from_file_location("ompl_local_planner", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _medians(runs: list[dict]) -> dict:
    out = dict(
        solved=sum(bool(r["solved"]) for r in runs),
        runs=len(runs),
        connections_per_run=statistics.median(r["connections"] for r in runs),
        us_per_connection=statistics.median(r["us_per_connection"] for r in runs),
        valid_fraction=statistics.median(r["valid_fraction"] for r in runs),
    )
    if "us_in_steering" in runs[0]:
        out["us_in_solve_and_motion"] = statistics.median(r["us_in_steering"] for r in runs)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--time", type=float, default=2.0)
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "local_planner_results.json"))
    args = ap.parse_args(argv)
    from ompl import util as ou

    example = _example()
    ou.RNG.setSeed(1)
    shape = example.obstacles()
    endoik_runs, _ = example.plan_endoik(shape, args.runs, args.time)
    rs_runs = example.plan_reeds_shepp(shape, args.runs, args.time)
    rows = {
        "PRM + endoik exact car connection": _medians(endoik_runs),
        "PRM + OMPL Reeds–Shepp": _medians(rs_runs),
    }
    ratio = (
        rows["PRM + endoik exact car connection"]["us_per_connection"]
        / rows["PRM + OMPL Reeds–Shepp"]["us_per_connection"]
    )
    results = dict(
        machine=dict(cores=len(os.sched_getaffinity(0)), python=platform.python_version()),
        runs=args.runs,
        seconds_per_run=args.time,
        planners=rows,
        endoik_over_reeds_shepp=ratio,
        target_met=ratio <= 1.0,
    )
    Path(args.out).write_text(json.dumps(results, indent=2) + "\n")
    for name, r in rows.items():
        print(f"{name:36s} {r['us_per_connection']:8.1f} µs per connection, solved {r['solved']}")
    print(f"endoik / Reeds–Shepp per connection: {ratio:.2f} (target ≤ 1)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
