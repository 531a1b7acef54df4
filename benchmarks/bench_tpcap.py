"""TPCAP benchmark (``make bench-tpcap``): parking cases and the built-in scenes, three planners.

    python benchmarks/bench_tpcap.py [--cases DIR] [--out benchmarks] [--ompl-time 10]
        [--only Case1,slalom] [--no-peers] [--no-picture]

Every TPCAP case file in ``--cases`` (default ``../shared/tpcap`` beside the
repository, else ``tests/data/tpcap``) and every built-in scene is planned by

* **endoik** (the front end + the endogenous refinement): a first plan in the
  process (``cold``: compilation included, ``compile_seconds`` of it) and a
  second plan of the same scene (``warm``: the compiled programs reused; the
  time a plan takes without compilation);
* **OMPL** on Reeds–Shepp curves (AORRTC, the turning radius of the front end,
  validity by the front end's collision model with the same margin, the same
  planning region): the time to its first exact solution and its path after
  ``--ompl-time`` seconds (simplified): path length and reversals;
* **CasADi + IPOPT** warm-started from the same front-end path (the seed's
  states on its nodes, its controls zero), direct multiple shooting on the
  horizon endoik's plan found, every bound and obstacle (discs covering the
  body, log-sum-exp polygon distances): the OBCA recipe's warm start.

Every result is judged by the same independent checker.  ``endoik plan`` as a
whole process is timed on one case with a cold and a warm persistent
compilation cache.  Writes ``tpcap_results.json`` and ``tpcap.png`` (and, into the
repository's own ``benchmarks/``, the tables of ``docs/tpcap-results.md``).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(ROOT / "src"))

from bench_core import machine  # noqa: E402


def default_cases() -> Path:
    shared = ROOT.parent / "shared" / "tpcap"
    return shared if shared.is_dir() else ROOT / "tests" / "data" / "tpcap"


def endoik_row(scene) -> tuple[dict, object]:
    from endoik.planning import plan

    cold = plan(scene)
    warm = plan(scene)
    c = warm.check
    row = dict(
        status=warm.status.label,
        message=warm.message,
        cold_seconds=cold.wall_seconds,
        compile_seconds=cold.compile_seconds,
        seconds=warm.wall_seconds,
        warm_compile_seconds=warm.compile_seconds,
        iterations=warm.iterations,
        T=warm.T,
        front_end=warm.search,
    )
    if c is not None:
        from endoik.planning.effort import plan_effort

        e = plan_effort(warm)
        row |= dict(
            steering_effort=e.steering,
            acceleration_effort=e.acceleration,
            steering_sign_changes=e.most_sign_changes,
            path_length=c.path_length,
            reversals=c.reversals,
            error=c.goal_error,
            min_clearance=c.min_clearance,
            worst=c.worst,
        )
    return row, warm


def ompl_row(scene, time_limit: float, first: bool) -> dict | None:
    """OMPL's AORRTC on Reeds–Shepp curves with the front end's collision model."""
    if scene.vehicle.name != "car":
        return None
    import ompl.base as ob
    import ompl.geometric as og
    import ompl.util as ou

    from endoik.planning.collision import Collider
    from endoik.planning.region import search_box, search_pad, search_settings

    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(1)
    S, curvature = search_settings(scene)
    lo, hi = search_box(scene, search_pad(scene, curvature))
    collider = Collider(scene.vehicle.bodies[0], scene.obstacles, S.margin)
    space = ob.ReedsSheppStateSpace(1.0 / curvature)
    b = ob.RealVectorBounds(2)
    for i in range(2):
        b.setLow(i, float(lo[i]))
        b.setHigh(i, float(hi[i]))
    space.setBounds(b)
    ss = og.SimpleSetup(space)
    ss.setStateValidityChecker(
        lambda s: bool(collider.free(np.array([[s.getX(), s.getY(), s.getYaw()]]))[0])
    )
    si = ss.getSpaceInformation()
    si.setStateValidityCheckingResolution(0.5 * S.resolution / space.getMaximumExtent())
    a, g = space.allocState(), space.allocState()
    for st, q in ((a, scene.start), (g, scene.goal)):
        st.setX(float(q[0]))
        st.setY(float(q[1]))
        st.setYaw(float(math.remainder(q[2], 2 * math.pi)))
    ss.setStartAndGoalStates(a, g)
    ss.setPlanner(og.AORRTC(si))
    stop = ob.timedPlannerTerminationCondition(time_limit)
    if first:
        stop = ob.plannerOrTerminationCondition(
            stop, ob.exactSolnPlannerTerminationCondition(ss.getProblemDefinition())
        )
    t0 = time.perf_counter()
    ss.solve(stop)
    exact = ss.haveExactSolutionPath()
    if exact and not first:
        ss.simplifySolution(max(0.1, time_limit - (time.perf_counter() - t0)))
    seconds = time.perf_counter() - t0
    if not exact:
        return dict(status="not_reached", seconds=seconds)
    path = ss.getSolutionPath()
    states = path.getStates()
    length = sum(space.distance(p, q) for p, q in zip(states[:-1], states[1:], strict=True))
    tmp, P = space.allocState(), []
    for p, q in zip(states[:-1], states[1:], strict=True):  # sampled, for the gear changes
        n = max(2, int(space.distance(p, q) / (0.25 * S.resolution)))
        for f in np.linspace(0.0, 1.0, n, endpoint=False):
            space.interpolate(p, q, float(f), tmp)
            P.append((tmp.getX(), tmp.getY(), tmp.getYaw()))
    P.append((states[-1].getX(), states[-1].getY(), states[-1].getYaw()))
    P = np.array(P)
    d = np.diff(P[:, :2], axis=0)
    fwd = np.sign(d[:, 0] * np.cos(P[:-1, 2]) + d[:, 1] * np.sin(P[:-1, 2]))
    fwd = fwd[np.linalg.norm(d, axis=1) > 1e-9]
    return dict(
        status="found",
        seconds=seconds,
        path_length=float(length),
        reversals=int(np.sum(fwd[1:] != fwd[:-1])),
    )


def casadi_row(scene, plan) -> dict | None:
    """CasADi + IPOPT from the same front-end path, on the horizon of endoik's plan (the
    transcription models endoik's own vehicles, not a user's system: ``None`` for one)."""
    from endoik.planning.vehicles import SystemVehicle

    if plan.path is None or plan.T is None or isinstance(scene.vehicle, SystemVehicle):
        return None
    from dataclasses import replace

    from plan_peers import casadi_plan

    from endoik.planning.seeding import seed_from_path
    from endoik.planning.settings import SeedSettings

    seed = seed_from_path(plan.path, scene.vehicle, scene.start, scene.goal, SeedSettings())
    N = 80
    idx = np.linspace(0, len(seed.reference) - 1, N + 1).round().astype(int)
    guess = seed.reference[idx]
    return casadi_plan(replace(scene, T=plan.T, goal=seed.goal), N=N, max_iter=300, guess=guess)


def whole_process(case: Path, other: Path | None = None) -> dict:
    """``endoik plan CASE --json`` as a process: a cold and then a warm compilation cache,
    and then ``other`` (another scene) with the cache that ``CASE`` warmed."""
    exe = Path(sys.executable).parent / "endoik"
    out = {}
    runs = [("cold_cache", case), ("warm_cache", case)]
    if other is not None:
        runs.append(("second_scene_warm_cache", other))
        out["second_scene"] = other.stem
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, ENDOIK_CACHE_DIR=cache)
        for label, path in runs:
            t0 = time.perf_counter()
            p = subprocess.run(
                [str(exe), "plan", str(path), "--json"],
                env=env,
                capture_output=True,
                text=True,
                check=False,
            )
            out[label] = dict(seconds=time.perf_counter() - t0, exit=p.returncode)
            if p.returncode in (0, 1) and p.stdout.strip():
                report = json.loads(p.stdout)
                out[label] |= dict(
                    wall_seconds=report.get("wall_seconds"),
                    compile_seconds=report.get("compile_seconds"),
                )
    return out


def picture(plans: dict, path: Path) -> None:
    from matplotlib.figure import Figure

    from endoik.plotting.plans import _plane

    names = list(plans)
    cols = 4
    rows = math.ceil(len(names) / cols)
    fig = Figure(figsize=(5 * cols, 4.2 * rows), constrained_layout=True)
    for i, name in enumerate(names):
        ax = fig.add_subplot(rows, cols, i + 1)
        p = plans[name]
        if p.check is not None:
            _plane(ax, p, 5)
        if p.path is not None:
            ax.plot(p.path.poses[:, 0], p.path.poses[:, 1], color="0.5", lw=0.8, ls=":")
        length = "" if p.check is None else f", {p.check.path_length:.1f} m"
        ax.set_title(f"{name}: {p.status.label}{length}, {p.wall_seconds:.2f} s", fontsize=9)
    fig.savefig(path, dpi=80)


def summary(rows: dict) -> dict:
    ok = [r for r in rows.values() if r["endoik"]["status"] == "converged"]
    secs = [r["endoik"]["seconds"] for r in rows.values()]
    ratios = []
    for r in rows.values():
        o = r.get("ompl_10s") or {}
        if r["endoik"].get("path_length") and o.get("path_length"):
            ratios.append(r["endoik"]["path_length"] / o["path_length"])
    faster = [
        r["endoik"]["seconds"] < r["casadi"]["seconds"] for r in rows.values() if r.get("casadi")
    ]
    return dict(
        converged=len(ok),
        cases=len(rows),
        median_seconds=statistics.median(secs) if secs else None,
        max_seconds=max(secs) if secs else None,
        median_length_ratio_to_ompl=statistics.median(ratios) if ratios else None,
        max_length_ratio_to_ompl=max(ratios) if ratios else None,
        faster_than_casadi=sum(faster),
        casadi_cases=len(faster),
    )


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default=str(default_cases()))
    ap.add_argument("--out", default=str(HERE))
    ap.add_argument("--ompl-time", type=float, default=10.0)
    ap.add_argument("--only", default="")
    ap.add_argument("--no-peers", action="store_true")
    ap.add_argument("--no-picture", action="store_true")
    args = ap.parse_args(argv)

    from endoik.planning import Scene, builtin_names, load_scene

    cases = sorted(Path(args.cases).glob("*.csv"), key=lambda p: (len(p.stem), p.stem))
    scenes = {p.stem: Scene.from_tpcap(p) for p in cases}
    scenes |= {n: load_scene(n) for n in builtin_names()}
    if args.only:
        keep = set(args.only.split(","))
        scenes = {k: v for k, v in scenes.items() if k in keep}
    rows, plans = {}, {}
    for name, scene in scenes.items():
        row = {}
        row["endoik"], plans[name] = endoik_row(scene)
        print(
            name, "endoik", {k: v for k, v in row["endoik"].items() if k != "message"}, flush=True
        )
        if not args.no_peers:
            row["ompl_first"] = ompl_row(scene, args.ompl_time, first=True)
            row["ompl_10s"] = ompl_row(scene, args.ompl_time, first=False)
            row["casadi"] = casadi_row(scene, plans[name])
            for k in ("ompl_first", "ompl_10s", "casadi"):
                print(name, k, row[k], flush=True)
        rows[name] = row
    results = dict(
        machine=machine(),
        ompl_time=args.ompl_time,
        cases=rows,
        tpcap=summary({k: v for k, v in rows.items() if k.startswith("Case")}),
        builtin=summary({k: v for k, v in rows.items() if not k.startswith("Case")}),
    )
    if cases:
        other = cases[1] if len(cases) > 1 else None
        results["whole_process"] = dict(case=cases[0].stem, **whole_process(cases[0], other))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "tpcap_results.json").write_text(json.dumps(results, indent=2, default=float))
    print(json.dumps({k: results[k] for k in ("tpcap", "builtin")}, indent=2))
    if not args.no_picture:
        picture(plans, out / "tpcap.png")
    if Path(args.out).resolve() == HERE:
        from tpcap_report import main as report

        report([])  # docs/tpcap-results.md from the JSON just written


if __name__ == "__main__":
    t0 = time.perf_counter()
    main()
    print(f"{time.perf_counter() - t0:.0f} s")
