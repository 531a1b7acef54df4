"""What the plans ask of a driver, with and without the planner's two aids for it.

    python benchmarks/bench_driving.py [--cases DIR] [--slots 1.5,1.4,...]
        [--time-limit 30] [--only smoothing|parking] [--out benchmarks/driving_results.json]

``make bench-driving`` runs it.  Two comparisons, each in one process and one run:

* **smoothing** (``refine.smooth``): every built-in scene and every TPCAP case in
  ``--cases`` (default ``../shared/tpcap`` beside the repository, else
  ``tests/data/tpcap``) planned with the smoothing off (the default) and on
  (:data:`SMOOTH`); for each, the status, the planning time (compilation excluded), the path,
  the gear changes, ``∫ w² dt``, ``∫ (dv/dt)² dt`` and the most sign changes of the
  steering rate in a part (:mod:`endoik.planning.effort`);
* **parking moves** (``search.parking_moves``): the slot study (the built-in parallel
  parking with the slot ``--slots`` car lengths long) with the moves off (the default)
  and on (40), the same measures and the front end's time.

Each plan is timed once after a first plan of the same scene (so compilation is out of
both).  The JSON goes to ``--out``; ``driving_report.py`` renders the docs' tables.
``--only`` runs one of the two and replaces only its part of an ``--out`` that exists.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(ROOT / "src"))

from bench_core import machine  # noqa: E402
from bench_tpcap import default_cases  # noqa: E402

SMOOTH = (1e-3, 1e-4, 5e-4)
"""The smoothing's weights when on (``refine.smooth``; off by default)."""


def measure(scene, overrides: dict, time_limit: float) -> dict:
    from endoik.planning import plan
    from endoik.planning.effort import plan_effort
    from endoik.planning.settings import PlannerSettings

    settings = PlannerSettings().with_overrides(overrides | {"time_limit": time_limit})
    plan(scene, settings)  # compilation
    start = time.perf_counter()
    p = plan(scene, settings)
    row = dict(
        status=p.status.label,
        seconds=time.perf_counter() - start - (p.compile_seconds or 0.0),
        front_end_seconds=(p.search or {}).get("seconds"),
        front_end_reversals=(p.search or {}).get("reversals"),
        iterations=p.iterations,
    )
    e = plan_effort(p)
    if p.check is not None and e is not None:
        row |= dict(
            path_length=p.check.path_length,
            reversals=p.check.reversals,
            steering_effort=e.steering,
            acceleration_effort=e.acceleration,
            steering_sign_changes=e.most_sign_changes,
        )
    return row


def smoothing(cases: Path, time_limit: float) -> list[dict]:
    from endoik.planning import load_scene
    from endoik.planning.scene import builtin_names

    names = list(builtin_names()) + [str(p) for p in sorted(cases.glob("*.csv"))]
    rows = []
    for name in names:
        scene = load_scene(name)
        row = dict(scene=Path(name).stem if name.endswith(".csv") else name)
        row["off"] = measure(scene, {}, time_limit)
        row["on"] = measure(scene, {"refine.smooth": list(SMOOTH)}, time_limit)
        rows.append(row)
        print(f"{row['scene']}: {_effort(row['off'])} -> {_effort(row['on'])}", flush=True)
    return rows


def _effort(r: dict) -> str:
    e = r.get("steering_effort")
    return f"{r['status']} ∫w² {e:.3f}" if e is not None else r["status"]


def parking(ratios, time_limit: float) -> list[dict]:
    from bench_plan import slot_scene

    from endoik.planning import load_scene

    base = load_scene("parallel-parking")
    rows = []
    for r in ratios:
        scene = replace(slot_scene(base, r), T=None)
        row = dict(ratio=r)
        row["off"] = measure(scene, {}, time_limit)
        row["on"] = measure(scene, {"search.parking_moves": 40}, time_limit)
        rows.append(row)
        print(f"slot {r}: {row['off']['status']} / {row['on']['status']}", flush=True)
    return rows


def summary(rows: list[dict]) -> dict:
    """Medians over the scenes both settings converged."""
    both = [r for r in rows if r["off"]["status"] == r["on"]["status"] == "converged"]
    if not both:
        return dict(scenes=0)

    def med(key, side):
        return statistics.median(r[side][key] for r in both)

    ratio = [r["on"]["steering_effort"] / r["off"]["steering_effort"] for r in both
             if r["off"]["steering_effort"] > 0]  # fmt: skip
    return dict(
        scenes=len(both),
        median_effort_ratio=statistics.median(ratio) if ratio else None,
        halved=sum(x <= 0.5 for x in ratio),
        longer=sum(r["on"]["path_length"] > 1.01 * r["off"]["path_length"] for r in both),
        median_seconds_off=med("seconds", "off"),
        median_seconds_on=med("seconds", "on"),
        most_sign_changes_off=max(r["off"]["steering_sign_changes"] for r in both),
        most_sign_changes_on=max(r["on"]["steering_sign_changes"] for r in both),
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--cases", default=str(default_cases()))
    parser.add_argument("--slots", default="1.5,1.4,1.3,1.25,1.2,1.15,1.1")
    parser.add_argument("--time-limit", type=float, default=30.0)
    parser.add_argument("--out", default=str(HERE / "driving_results.json"))
    parser.add_argument("--only", choices=("smoothing", "parking"), default=None)
    args = parser.parse_args()
    path = Path(args.out)
    out = json.loads(path.read_text()) if args.only and path.exists() else {}
    out |= dict(machine=machine(), time_limit=args.time_limit)
    if args.only in (None, "smoothing"):
        rows = smoothing(Path(args.cases), args.time_limit)
        out |= dict(smoothing=rows, smoothing_summary=summary(rows))
    if args.only in (None, "parking"):
        ratios = [float(x) for x in args.slots.split(",") if x.strip()]
        out["parking"] = parking(ratios, args.time_limit)
    path.write_text(json.dumps(out, indent=1) + "\n")
    print(json.dumps(out.get("smoothing_summary"), indent=1))


if __name__ == "__main__":
    main()
