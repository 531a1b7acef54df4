"""How the planner's cost grows with the scene: car parks of growing size and sensor scenes.

    python benchmarks/bench_scale.py [--bays 5,10,20,40,80] [--sensor 3] [--ompl-seconds 5]
        [--out benchmarks/scale_results.json]

``make bench-scale`` runs it.  The scenes are made by :mod:`scenes` (car parks of
``--bays`` bays a side; ``--sensor`` parallel slots and as many bays drawn as a sensor's
polylines).  Each is planned twice in this process: the first plan pays the compilation
(``compile_seconds``), the second, of the same scene, is timed again with the programs
compiled (``warm_seconds``).  For each plan it records the status, the planning time
without compilation, the front end's time, the iterations and the time per iteration,
the obstacle pieces, the path and its gear changes, and the steering effort
(``∫ w² dt``, ``∫ a² dt`` and the sign changes of the steering rate ``w``).  OMPL's
Reeds–Shepp planner (AORRTC, ``--ompl-seconds``, simplified) plans the same scene with
the same footprint checks for the path it finds.  The JSON goes to ``--out``; the
figure of time against path length and against obstacle pieces to ``scale.png`` beside
it; ``scale_report.py`` renders the table in the docs.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import scenes  # noqa: E402


def steering_effort(plan) -> dict:
    """``∫ w² dt``, ``∫ a² dt``, the sign changes of ``w`` over the whole plan and the most
    in a part (:mod:`endoik.planning.effort`, values under 1 % of its bound taken as zero)."""
    from endoik.planning.effort import ZERO_TOL, plan_effort, sign_changes

    e = plan_effort(plan)
    if e is None:
        return {}
    c, scene = plan.check, plan.scene
    names = scene.vehicle.system.input_names
    w = np.asarray(c.u)[:, names.index("w")]
    bound = max(abs(b) for b in scene.bounds.get("w", (-1.0, 1.0)))
    return dict(
        steering_effort=e.steering,
        acceleration_effort=e.acceleration,
        steering_sign_changes=sign_changes(w, ZERO_TOL * bound),
        steering_sign_changes_part=e.most_sign_changes,
    )


def measure(table: dict, ompl_seconds: float) -> dict:
    import endoik as ek

    scene = ek.Scene.from_dict(table)
    start = time.perf_counter()
    first = ek.plan(scene)
    cold = time.perf_counter() - start
    start = time.perf_counter()
    plan = ek.plan(scene)
    warm = time.perf_counter() - start
    c = plan.check
    row = dict(
        scene=table["name"],
        pieces=len(scene.obstacles),
        segments=scenes.segments(table),
        status=plan.status.label,
        cold_seconds=cold,
        compile_seconds=first.compile_seconds,
        seconds=plan.wall_seconds - (plan.compile_seconds or 0.0),
        warm_seconds=warm,
        front_end_seconds=(plan.search or {}).get("seconds"),
        iterations=plan.iterations,
        seconds_per_iteration=None,
        path_length=None if c is None else c.path_length,
        reversals=None if c is None else c.reversals,
        T=plan.T,
        **steering_effort(plan),
    )
    refine = row["seconds"] - (row["front_end_seconds"] or 0.0)
    if plan.iterations:
        row["seconds_per_iteration"] = refine / plan.iterations
    row["ompl"] = _ompl(scene, ompl_seconds)
    return row


def _ompl(scene, seconds: float) -> dict | None:
    """OMPL's AORRTC on Reeds–Shepp curves with the front end's collision model
    (``bench_tpcap.ompl_row``), simplified in the time left."""
    if seconds <= 0:
        return None
    try:
        from bench_tpcap import ompl_row
    except ImportError:
        return None
    out = ompl_row(scene, seconds, first=False)
    if out is None:
        return None
    out["exact"] = out.get("status") != "not_reached"
    return out


def draw(rows, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 4))
    for k, (key, label) in enumerate((("path_length", "path (m)"), ("pieces", "obstacle pieces"))):
        ax = fig.add_subplot(1, 2, k + 1)
        for kind, marker in (("car-park", "o"), ("sensor", "s")):
            pts = [
                (r[key], r["seconds"])
                for r in rows
                if r["scene"].startswith(kind) and r[key] is not None
            ]
            if pts:
                x, y = zip(*pts, strict=True)
                ax.plot(x, y, marker, label=kind)
        ax.set_xlabel(label)
        ax.set_ylabel("planning s (compilation excluded)")
        ax.grid(alpha=0.3)
        ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=90)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--bays", default="5,10,20,40,80")
    parser.add_argument("--sensor", type=int, default=3)
    parser.add_argument("--ompl-seconds", type=float, default=5.0)
    parser.add_argument("--out", default=str(HERE / "scale_results.json"))
    parser.add_argument(
        "--boxes", action="store_true", help="polylines as thin boxes (for older readers)"
    )
    args = parser.parse_args()
    tables = [scenes.car_park(int(b)) for b in args.bays.split(",") if b.strip()]
    for seed in range(args.sensor):
        tables += [scenes.sensor_scene("parallel", seed), scenes.sensor_scene("bay", seed)]
    if args.boxes:
        tables = [scenes.as_boxes(t) for t in tables]
    rows = []
    for table in tables:
        rows.append(measure(table, args.ompl_seconds))
        r = rows[-1]
        print(
            f"{r['scene']:20s} {r['status']:12s} {r['seconds']:7.2f} s "
            f"(front end {r['front_end_seconds'] or 0:.2f} s, {r['iterations']} it), "
            f"{r['pieces']} pieces, path {r['path_length'] or 0:.1f} m",
            file=sys.stderr,
            flush=True,
        )
    out = Path(args.out)
    report = dict(
        machine=dict(cores=os.cpu_count(), python=platform.python_version()),
        rows=rows,
    )
    out.write_text(json.dumps(report, indent=2) + "\n")
    draw(rows, out.with_name("scale.png"))
    print(f"wrote {out}", file=sys.stderr)


if __name__ == "__main__":
    main()
