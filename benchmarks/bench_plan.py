"""Planning benchmark (``make bench-plan``): the six built-in scenes, perturbed starts, tight slots.

    python benchmarks/bench_plan.py [--starts 20] [--out benchmarks] [--scenes a,b]
        [--methods stacked,penalty] [--peers casadi,ompl] [--ompl-time 20]
        [--slots 1.6,1.5,...] [--no-picture] [--free-time]

For every built-in scene:

* every iteration method (``--methods``) from the nominal start: status,
  iterations and time (compilation excluded: ``compile_seconds`` apart);
* the default method from ``--starts`` perturbed starts (position ±0.25 m,
  heading ±0.05 rad, uniformly, seeded; a start whose footprint would touch an
  obstacle is drawn again): success rate, median time, median path length
  and reversals;

then the parallel-parking slot study: the slot between the two parked cars is
shortened (the goal stays in its middle), with a free final time (a tighter
slot takes more manoeuvres than the scene's 10 s allow); the shortest slot
parked in is reported as a multiple of the car length.

Success is always the independent checker's verdict (``converged``:
re-integrated with DOP853, every bound within 1e-6, no penetration, goal
within the scene's tolerance).  ``--peers`` (default ``casadi,ompl``) adds, from
the nominal start and judged by the same checker:

* ``casadi-ipopt``: CasADi + IPOPT, direct multiple shooting (``benchmarks/plan_peers.py``);
* ``ompl-RRT``: OMPL's kinodynamic RRT on the scene's ODE with a goal region
  shrunk towards the scene's tolerance, ``--ompl-time`` seconds per scene;
* ``ompl-AORRTC+ReedsShepp`` (car scenes only): OMPL's AORRTC on Reeds–Shepp
  curves, turned into the car's controls (``benchmarks/plan_ompl.py``), for
  ``--ompl-time`` seconds; ``ompl-AORRTC+ReedsShepp-first``: the same,
  stopped at its first exact solution (OMPL's time to a plan that ends
  exactly at the goal).

An empty ``--methods`` or ``--peers`` runs none of them.  Writes
``plan_results.json`` and (unless ``--no-picture``) ``plan.png`` into ``--out``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "src"))

from bench_core import machine  # noqa: E402


def perturbed_starts(scene, count: int, seed: int = 0):
    from endoik.common.errors import InputError

    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        q = np.array(scene.start, dtype=float)
        q[:2] += rng.uniform(-0.25, 0.25, 2)
        q[2] += rng.uniform(-0.05, 0.05)
        for i in scene.vehicle.pose_states[3:]:  # the trailers in line with the car
            q[i] = q[2]
        try:
            out.append(scene.with_start(q))
        except InputError:
            continue
    return out


def run_plan(scene, method):
    from endoik.planning import PlannerSettings, plan

    p = plan(scene, PlannerSettings(method=method))
    summary = p.check.summary() if p.check is not None else dict(worst=None)
    return summary | dict(status=p.status.label, iterations=p.iterations,
                          seconds=p.wall_seconds - p.compile_seconds,
                          compile_seconds=p.compile_seconds)  # fmt: skip


def slot_scene(base, ratio):
    """Parallel parking with a slot of ``ratio`` car lengths (the goal in its middle)."""
    from endoik.planning.slots import parallel_slot

    return parallel_slot(ratio, base)


SLOT_RESOLUTIONS = {"scene": {}}
"""The slot study runs with the planner's own settings (no per-scene resolution)."""


def slot_study(ratios, method, changes=None):
    """Park in ever shorter slots; ``changes`` are scene fields replaced (the resolution)."""
    from endoik.planning import load_scene

    base = load_scene("parallel-parking")
    rows = []
    for r in ratios:
        scene = replace(slot_scene(base, r), T=None, **(changes or {}))  # free final time
        row = dict(ratio=r, **run_plan(scene, method))
        rows.append(row)
        print(
            f"slot {r:.3f} L {changes or ''}: {row['status']} ({row['seconds']:.2f} s)", flush=True
        )
    parked = [r["ratio"] for r in rows if r["status"] == "converged"]
    return dict(rows=rows, shortest=min(parked) if parked else None, changes=changes or {})


def picture(results, path):
    from matplotlib.figure import Figure

    from endoik.planning import load_scene, plan
    from endoik.plotting.plans import _plane  # noqa: F401

    names = list(results["scenes"])
    fig = Figure(figsize=(15, 9), constrained_layout=True)
    for i, name in enumerate(names):
        ax = fig.add_subplot(2, 3, i + 1)
        p = plan(load_scene(name))
        _plane(ax, p, 5)
        r = results["scenes"][name]["perturbed"]
        ax.set_title(
            f"{name}: {p.status}, {p.wall_seconds:.2f} s; perturbed {r['successes']}/{r['starts']}",
            fontsize=9,
        )
    fig.savefig(path, dpi=90)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--starts", type=int, default=20)
    ap.add_argument("--out", default=str(HERE))
    ap.add_argument("--methods", default="stacked,penalty")
    ap.add_argument("--scenes", default="")
    ap.add_argument("--slots", default="1.6,1.5,1.4,1.35,1.3,1.25,1.2,1.15,1.1")
    ap.add_argument("--peers", default="casadi,ompl", help="casadi, ompl, or empty for none")
    ap.add_argument("--ompl-time", type=float, default=20.0, help="OMPL's seconds per scene")
    ap.add_argument("--no-picture", action="store_true")
    ap.add_argument(
        "--free-time", action="store_true", help="plan every scene without its T (free final time)"
    )
    args = ap.parse_args(argv)

    from endoik.common.x64 import enable_x64
    from endoik.planning import builtin_names, load_scene

    DEFAULT_METHOD = "stacked"

    enable_x64()
    names = args.scenes.split(",") if args.scenes else list(builtin_names())
    methods = [m for m in args.methods.split(",") if m]
    results = dict(machine=machine(), default_method=DEFAULT_METHOD, scenes={})
    peers = []
    chosen = args.peers.split(",")
    if "casadi" in chosen:
        from plan_peers import casadi_plan

        peers.append(("casadi-ipopt", casadi_plan))
    if "ompl" in chosen:
        from plan_ompl import ompl_control_plan, ompl_reeds_shepp_plan

        t = args.ompl_time
        peers.append(("ompl-RRT", lambda s: ompl_control_plan(s, "RRT", t)))
        peers.append(("ompl-AORRTC+ReedsShepp", lambda s: ompl_reeds_shepp_plan(s, "AORRTC", t)))
        peers.append(
            (
                "ompl-AORRTC+ReedsShepp-first",
                lambda s: ompl_reeds_shepp_plan(s, "AORRTC", t, first=True),
            )
        )
    for name in names:
        scene = load_scene(name)
        if args.free_time:
            from dataclasses import replace

            scene = replace(scene, T=None)
        entry = dict(methods={}, perturbed={}, peers={})
        for m in methods:
            entry["methods"][m] = run_plan(scene, m)
            print(name, m, entry["methods"][m], flush=True)
        runs = [run_plan(s, DEFAULT_METHOD) for s in perturbed_starts(scene, args.starts)]
        ok = [r for r in runs if r["status"] == "converged"]
        entry["perturbed"] = dict(
            starts=len(runs),
            successes=len(ok),
            success_rate=len(ok) / max(len(runs), 1),
            median_seconds=statistics.median(r["seconds"] for r in runs) if runs else None,
            median_path_length=statistics.median(r["path_length"] for r in ok) if ok else None,
            median_reversals=statistics.median(r["reversals"] for r in ok) if ok else None,
            failures=[
                r["status"] + (f" ({r['worst']})" if r["worst"] else "")
                for r in runs
                if r not in ok
            ],
        )
        print(name, "perturbed", {k: v for k, v in entry["perturbed"].items()}, flush=True)
        for label, fn in peers:
            row = fn(scene)
            if row is not None:  # None: the peer does not model this vehicle
                entry["peers"][label] = row
                print(name, label, row, flush=True)
        results["scenes"][name] = entry
    if "parallel-parking" in names and args.slots:
        ratios = [float(r) for r in args.slots.split(",")]
        studies = {k: slot_study(ratios, DEFAULT_METHOD, c) for k, c in SLOT_RESOLUTIONS.items()}
        results["slot_study"] = studies["scene"]
        results["slot_study_resolutions"] = studies
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "plan_results.json").write_text(json.dumps(results, indent=2))
    print(f"wrote {out / 'plan_results.json'}")
    if not args.no_picture:
        picture(results, out / "plan.png")
        print(f"wrote {out / 'plan.png'}")


if __name__ == "__main__":
    t0 = time.perf_counter()
    main()
    print(f"{time.perf_counter() - t0:.0f} s")
