"""endoik as the local planner of OMPL's PRM: the exact car connection, in a maze.

    python examples/ompl_local_planner.py [--runs 5] [--time 2] [--plot maze.png]

OMPL and Shapely come with endoik (``make setup``).

The car ``(x, y, θ, φ)`` is solved in chained coordinates with the exact
end-point map (``car-chained``, ``ek.Exact()``). OMPL's Python bindings accept
a motion validator written in Python, so PRM is given one that connects two
car states with endoik (one solve, γ = 1) and checks the exact motion against
the walls. The state space is OMPL's ``RealVectorStateSpace(4)``; OMPL's own
interpolation between roadmap states is a straight line, so the motion
between two states is endoik's and is recomputed for the final path.

Beside it, the same PRM on OMPL's Reeds–Shepp space (x, y, θ, turning radius
1) with OMPL's discrete motion validator. Both see the same walls, buffered by
the car's radius. The script prints the success rate over ``--runs`` planning
runs of ``--time`` seconds, the time per connection (planning time over
checked connections) and the fraction of connections found valid, and whether
endoik's direct connection from start to goal (the local planner alone) is
free. A connection is valid when the solve converges (‖e‖ < 1e-6 within 30
iterations) and the 101 states of its exact motion are off the walls.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

WALLS = [  # (xmin, ymin, xmax, ymax): a corridor with three staggered walls
    (2.5, -3.0, 3.0, 1.0),
    (5.5, -1.0, 6.0, 3.0),
    (8.5, -3.0, 9.0, 1.0),
]
BOUNDS = [(0.0, 11.5), (-3.0, 3.0), (-1.2, 1.2), (-1.0, 1.0)]  # x, y, θ, φ (|θ|, |φ| < π/2)
START = (0.7, 0.0, 0.0, 0.0)
GOAL = (10.8, 0.0, 0.0, 0.0)
RADIUS = 0.2


def obstacles():
    from shapely.geometry import box
    from shapely.ops import unary_union

    return unary_union([box(*w) for w in WALLS]).buffer(RADIUS)


def free(xy, shape) -> np.ndarray:
    """True where the points ``xy`` (k, 2) are inside the bounds and off the walls."""
    import shapely

    x, y = xy[:, 0], xy[:, 1]
    inside = (x >= BOUNDS[0][0]) & (x <= BOUNDS[0][1]) & (y >= BOUNDS[1][0]) & (y <= BOUNDS[1][1])
    return inside & ~shapely.contains_xy(shape, x, y)


class Steering:
    """The car connection by endoik: solve from ``a`` to ``b`` in chained coordinates."""

    def __init__(self, max_iter: int = 30):
        import endoik as ek
        from endoik.paper.experiment import paper_inverse
        from endoik.robots import CarChainedForm

        self.ek = ek
        self.transform = CarChainedForm(1.0)
        self.basis = ek.FourierBasis((1, 2))
        self.solver = ek.JacobianIK(
            paper_inverse(), gamma=1.0, tol=1e-6, max_iter=max_iter, record=False
        )
        z = self.transform.to_chained(np.zeros(4))
        system, exact = ek.chained_form(), ek.Exact(points=101)
        self.base = ek.Problem.create(system, z, z, basis=self.basis, integrator=exact)
        from endoik.robots.chained_car import from_chained_unchecked, to_chained_unchecked

        # Car states in the bounds have |θ|, |φ| < π/2: the feedback's domain, no check needed.
        # On NumPy arrays the maps and the exact motion stay out of XLA (a few µs each).
        self.to_chained = to_chained_unchecked
        self.car_states = lambda z0, lam: from_chained_unchecked(
            exact.trajectory(system, self.basis, z0, lam)[1]
        )
        self.calls, self.seconds, self.valid = 0, 0.0, 0
        self.motion(np.array(START), np.array(START) + 0.1)  # compile before planning
        self.calls, self.seconds = 0, 0.0

    def motion(self, a, b):
        """The car motion from ``a`` to ``b`` (states ``(k, 4)``), or ``None`` if unsolved."""
        start = time.perf_counter()
        za, zb = self.to_chained(np.stack([a, b]))
        lam0 = np.array([zb[0] - za[0] or 1e-3, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
        problem = self.base.replace(q0=za, target=zb)
        sol = self.ek.solve(problem, self.solver, lam0)
        out = None
        if bool(sol.success):
            out = np.asarray(self.car_states(za, sol.lam))
        self.calls += 1
        self.seconds += time.perf_counter() - start
        return out


def plan_endoik(shape, runs: int, seconds: float):
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    ou.setLogLevel(ou.LogLevel.LOG_WARN)

    steer = Steering()

    space = ob.RealVectorStateSpace(4)
    bounds = ob.RealVectorBounds(4)
    for i, (lo, hi) in enumerate(BOUNDS):
        bounds.setLow(i, lo)
        bounds.setHigh(i, hi)
    space.setBounds(bounds)

    def as_array(s):
        return np.array([s[i] for i in range(4)])

    class EndoikMotion(ob.MotionValidator):
        def checkMotion(self, s1, s2, *rest):
            q = steer.motion(as_array(s1), as_array(s2))
            ok = q is not None and bool(np.all(free(q[:, :2], shape)))
            steer.valid += ok
            return ok

    results = []
    for _ in range(runs):
        ss = og.SimpleSetup(space)
        ss.setStateValidityChecker(lambda s: bool(free(as_array(s)[None, :2], shape)[0]))
        si = ss.getSpaceInformation()
        si.setMotionValidator(EndoikMotion(si))
        ss.setPlanner(og.PRM(si))
        ss.setStartAndGoalStates(_state(space, START), _state(space, GOAL), 1e-6)
        calls0, seconds0, valid0 = steer.calls, steer.seconds, steer.valid
        t = time.perf_counter()
        solved = ss.solve(seconds) and ss.haveExactSolutionPath()
        elapsed = time.perf_counter() - t
        path = [as_array(s) for s in ss.getSolutionPath().getStates()] if solved else None
        results.append(
            dict(
                solved=bool(solved),
                connections=steer.calls - calls0,
                valid_fraction=(steer.valid - valid0) / max(1, steer.calls - calls0),
                us_per_connection=1e6 * elapsed / max(1, steer.calls - calls0),
                us_in_steering=1e6 * (steer.seconds - seconds0) / max(1, steer.calls - calls0),
                path=path,
            )
        )
    return results, steer


def plan_reeds_shepp(shape, runs: int, seconds: float):
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    ou.setLogLevel(ou.LogLevel.LOG_WARN)

    space = ob.ReedsSheppStateSpace(1.0)
    bounds = ob.RealVectorBounds(2)
    for i, (lo, hi) in enumerate(BOUNDS[:2]):
        bounds.setLow(i, lo)
        bounds.setHigh(i, hi)
    space.setBounds(bounds)

    def valid(s):
        return bool(free(np.array([[s.getX(), s.getY()]]), shape)[0])

    results = []
    for _ in range(runs):
        ss = og.SimpleSetup(space)
        ss.setStateValidityChecker(valid)
        si = ss.getSpaceInformation()
        si.setStateValidityCheckingResolution(0.005)
        ss.setPlanner(og.PRM(si))
        start, goal = space.allocState(), space.allocState()
        for st, (x, y, th, _) in ((start, START), (goal, GOAL)):
            st.setX(x)
            st.setY(y)
            st.setYaw(th)
        ss.setStartAndGoalStates(start, goal, 1e-6)
        mv = si.getMotionValidator()
        mv.resetMotionCounter()
        t = time.perf_counter()
        solved = ss.solve(seconds) and ss.haveExactSolutionPath()
        elapsed = time.perf_counter() - t
        checked = mv.getCheckedMotionCount()
        results.append(
            dict(
                solved=bool(solved),
                connections=checked,
                valid_fraction=mv.getValidMotionFraction(),
                us_per_connection=1e6 * elapsed / max(1, checked),  # planning time included
            )
        )
    return results


def _state(space, values):
    s = space.allocState()
    for i, v in enumerate(values):
        s[i] = v
    return s


def summary(name, results):
    solved = sum(r["solved"] for r in results)
    us = statistics.median(r["us_per_connection"] for r in results)
    conns = statistics.median(r["connections"] for r in results)
    valid = statistics.median(r["valid_fraction"] for r in results)
    print(
        f"{name:34s} solved {solved}/{len(results)}   {conns:8.0f} connections per run   "
        f"{us:8.1f} µs per connection   {100 * valid:5.1f}% valid"
    )
    if "us_in_steering" in results[0]:
        inner = statistics.median(r["us_in_steering"] for r in results)
        print(f"{'':34s} of which {inner:.1f} µs in the endoik solve and its motion")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--time", type=float, default=2.0)
    parser.add_argument("--plot", default=None)
    args = parser.parse_args()
    from ompl import util as ou

    ou.RNG.setSeed(1)  # before any sampler exists; the runs differ, the whole is repeatable
    shape = obstacles()

    endoik_runs, steer = plan_endoik(shape, args.runs, args.time)
    direct = steer.motion(np.array(START), np.array(GOAL))
    direct_ok = direct is not None and bool(np.all(free(direct[:, :2], shape)))
    rs_runs = plan_reeds_shepp(shape, args.runs, args.time)
    print(f"scene: {len(WALLS)} staggered walls; start {START}, goal {GOAL}")
    verdict = "free" if direct_ok else "hits a wall"
    print(f"endoik's direct connection (the local planner alone): {verdict}")
    summary("PRM + endoik exact car connection", endoik_runs)
    summary("PRM + OMPL Reeds–Shepp (r = 1)", rs_runs)
    path = next((r["path"] for r in endoik_runs if r["solved"]), None)
    if path is not None:
        motions = [steer.motion(a, b) for a, b in zip(path[:-1], path[1:], strict=True)]
        ok = all(m is not None and np.all(free(m[:, :2], shape)) for m in motions)
        print(
            f"first solved path: {len(path) - 1} endoik connections, re-solved collision-free: {ok}"
        )
        if args.plot:
            _plot(shape, direct, motions, args.plot)


def _plot(shape, direct, motions, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 3.2))
    for w in WALLS:
        ax.add_patch(plt.Rectangle((w[0], w[1]), w[2] - w[0], w[3] - w[1], color="0.4"))
    if direct is not None:
        ax.plot(direct[:, 0], direct[:, 1], "r--", lw=1, label="direct (local planner alone)")
    for i, m in enumerate(motions):
        ax.plot(m[:, 0], m[:, 1], "b-", lw=1.5, label="PRM + endoik" if i == 0 else None)
    ax.plot(*START[:2], "go")
    ax.plot(*GOAL[:2], "ks")
    ax.set_xlim(*BOUNDS[0])
    ax.set_ylim(*BOUNDS[1])
    ax.set_aspect("equal")
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    main()
