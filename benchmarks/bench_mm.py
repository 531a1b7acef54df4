"""Mobile manipulators: endoik against CasADi + IPOPT and a holonomic whole-body IK.

``make bench-mm`` writes ``benchmarks/mm_results.json``.  The problem is the built-in
``unicycle-3link`` (a unicycle carrying a planar 3-link arm): from the platform at rest
at the origin and the fixed ``λ0`` (the platform's default coefficients, the arm's rest
posture), reach a tool position at ``T = 1``.  The targets are reachable by
construction: the tool's position for random configurations (the platform's
coefficients about ``λ0``, the joints uniform within ±2 rad).  Three peers, the same
tolerance (``‖e‖ < 1e-6``):

* **endoik**: the L² × R³ pseudoinverse with ``γ = 1``, on the same RK4 grid;
* **CasADi + IPOPT**: a direct transcription written here, the same controls and RK4
  grid in SX, the tool's constraint, the objective ``‖λ − λ0‖²_M`` (the minimum norm
  in the same metric), the exact Hessian; built once, called per target, warm-started
  at ``λ0``;
* **holonomic DLS**: damped least squares on ``(x, y, θ, joints)`` as if the base could
  move sideways, which is what whole-body IK libraries do; it shows what the
  nonholonomic constraint costs.

A solve counts as a success only when the independent check
(:mod:`endoik.manipulators.check`: DOP853 and pinocchio) finds the tool within the
tolerance, for the peers that drive the platform.  Single solves run pinned to one core
(after the batches, which use both).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
STEPS = 50
TOL = 1e-6


def setup(seed: int, count: int):
    import jax
    import jax.numpy as jnp

    from endoik.model import kinematics
    from endoik.model.integrators import RK4
    from endoik.robots.manipulators import manipulator

    mm = manipulator("unicycle-3link")
    basis = mm.basis()
    lam0 = mm.initial_configuration(basis)
    rng = np.random.default_rng(seed)
    lams = np.tile(lam0, (count, 1))
    lams[:, : basis.platform_size] += rng.normal(scale=0.7, size=(count, basis.platform_size))
    x = rng.uniform(-2.0, 2.0, size=(count, mm.n_joints))
    lams[:, basis.joint_slice] = mm.joint_coordinates(x)
    one = mm.problem(np.zeros(3), [1.0, 1.0], basis, RK4(STEPS))
    targets = np.asarray(jax.vmap(lambda v: kinematics.endpoint(one, v))(jnp.asarray(lams)))
    return mm, basis, lam0, one, targets


def endoik_solver(fused: bool = True):
    """The pseudoinverse with γ = 1, no histories; ``fused=False`` runs XLA's program."""
    import endoik as ek

    return ek.JacobianIK(
        ek.Pseudoinverse(), gamma=1.0, tol=TOL, max_iter=100, record=False, fused=fused
    )


def endoik_batch(mm, basis, lam0, targets, fused: bool = True) -> dict:
    import jax

    import endoik as ek
    from endoik.model.integrators import RK4

    batch = mm.problem(np.zeros(3), targets, basis, RK4(STEPS))
    solver = endoik_solver(fused)
    times = []
    for _ in range(3):
        t = time.perf_counter()
        sols = ek.solve(batch, solver, lam0)
        jax.block_until_ready(sols.lam)
        times.append(time.perf_counter() - t)
    return {
        "targets": len(targets),
        "seconds_first": times[0],
        "seconds": min(times[1:]),
        "seconds_runs": times,
        "solutions": sols,
    }


def checked_success(mm, basis, lams, targets, converged) -> np.ndarray:
    from endoik.manipulators.check import check_solutions

    ok = np.zeros(len(targets), dtype=bool)
    idx = np.flatnonzero(converged)
    if idx.size:
        checks = check_solutions(mm, basis, np.zeros(3), lams[idx], targets[idx], TOL)
        ok[idx] = [c.holds for c in checks]
    return ok


def endoik_single(one, lam0, targets) -> dict:
    """``endoik.solve`` called once per target: the fused CPU loop."""
    import endoik as ek

    solver = endoik_solver()
    ek.solve(one.replace(target=targets[0]), solver, lam0)  # numba's compilation (cached)
    times, _ = timed_each(lambda y: ek.solve(one.replace(target=y), solver, lam0), targets)
    return {"median_ms": 1e3 * statistics.median(times), "solves": len(times)}


def endoik_single_xla(one, lam0, targets) -> dict:
    """The same solve as one XLA program, under ``jax.jit`` (its fastest route)."""
    import jax
    import jax.numpy as jnp

    import endoik as ek

    solver = endoik_solver(fused=False)

    @jax.jit
    def solve(y):
        s = ek.solve(one.replace(target=y), solver, lam0)
        return s.lam, s.iterations

    solve(jnp.asarray(targets[0]))[0].block_until_ready()
    times, _ = timed_each(lambda y: solve(jnp.asarray(y))[0].block_until_ready(), targets)
    return {"median_ms": 1e3 * statistics.median(times), "solves": len(times)}


class Ipopt:
    """The direct transcription in CasADi: the same basis, RK4 grid and metric."""

    def __init__(self, mm, basis, lam0):
        import casadi as ca

        t = time.perf_counter()
        p = basis.size
        lam = ca.SX.sym("lam", p)
        yd = ca.SX.sym("yd", 2)
        grid = np.linspace(0.0, basis.T, STEPS + 1)
        mid = 0.5 * (grid[:-1] + grid[1:])
        P, Pm = basis.platform.matrix(grid), basis.platform.matrix(mid)
        h = basis.T / STEPS
        coef = lam[: basis.platform_size]

        def f(q, u):
            return ca.vertcat(u[0] * ca.cos(q[2]), u[0] * ca.sin(q[2]), u[1])

        q = ca.DM.zeros(3)
        for k in range(STEPS):
            u0, um, u1 = (ca.mtimes(ca.DM(A[k]), coef) for A in (P, Pm, P[1:]))
            k1 = f(q, u0)
            k2 = f(q + 0.5 * h * k1, um)
            k3 = f(q + 0.5 * h * k2, um)
            k4 = f(q + h * k3, u1)
            q = q + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
        x = lam[basis.joint_slice]
        lengths, (mx, my, _, _) = (0.5, 0.4, 0.3), mm.mount
        ex = q[0] + ca.cos(q[2]) * mx - ca.sin(q[2]) * my
        ey = q[1] + ca.sin(q[2]) * mx + ca.cos(q[2]) * my
        angle = q[2]
        for i, length in enumerate(lengths):
            angle = angle + x[i]
            ex, ey = ex + length * ca.cos(angle), ey + length * ca.sin(angle)
        # The joints as positions with IPOPT's bounds at the limits, the metric on them W.
        gram = basis.gram()
        h2 = ((mm.arm.upper - mm.arm.lower) / 2.0) ** 2
        j = basis.joint_slice
        gram[j, j] = np.diag(np.diag(gram[j, j]) / h2)  # W h² on z is W on x
        w0 = np.concatenate([lam0[: basis.platform_size], mm.posture])
        M = ca.DM(gram)
        d = lam - ca.DM(w0)
        nlp = {"x": lam, "p": yd, "f": ca.mtimes([d.T, M, d]), "g": ca.vertcat(ex, ey) - yd}
        inf = np.full(basis.platform_size, np.inf)
        self.bounds = (np.concatenate([-inf, mm.arm.lower]), np.concatenate([inf, mm.arm.upper]))
        self.mm, self.basis = mm, basis
        opts = {
            "ipopt.print_level": 0,
            "print_time": 0,
            "ipopt.tol": 1e-10,
            "ipopt.constr_viol_tol": 1e-8,
            "ipopt.sb": "yes",
        }
        self.solver = ca.nlpsol("mm", "ipopt", nlp, opts)
        self.lam0 = w0
        self.build_seconds = time.perf_counter() - t

    def solve(self, y):
        lo, hi = self.bounds
        out = self.solver(x0=self.lam0, p=y, lbg=0.0, ubg=0.0, lbx=lo, ubx=hi)
        stats = self.solver.stats()
        return np.asarray(out["x"]).ravel(), stats["return_status"], stats["iter_count"]

    def configuration(self, w):
        """The solution in endoik's coordinates (the joints' ``z``), for the check."""
        j = self.basis.joint_slice
        x = np.clip(w[j], self.mm.arm.lower, self.mm.arm.upper)
        return np.concatenate([w[: self.basis.platform_size], self.mm.joint_coordinates(x)])


def holonomic_dls(mm, targets, lam0, damping=1e-3):
    """Damped least squares on (x, y, θ, joints): the base as if it were holonomic."""
    import jax
    import jax.numpy as jnp

    x0 = jnp.concatenate([jnp.zeros(3), jnp.asarray(mm.posture)])

    def tool(z):
        return mm.end_effector(z[:3], z[3:])

    def one(y):
        def cond(c):
            z, k = c
            return (jnp.linalg.norm(tool(z) - y) >= TOL) & (k < 100)

        def body(c):
            z, k = c
            e = tool(z) - y
            J = jax.jacfwd(tool)(z)
            step = J.T @ jnp.linalg.solve(J @ J.T + damping**2 * jnp.eye(2), e)
            return z - step, k + 1

        z, k = jax.lax.while_loop(cond, body, (x0, 0))
        return z, k, jnp.linalg.norm(tool(z) - y)

    return jax.jit(one), jax.jit(jax.vmap(one))


COMPARISON = {
    "unicycle-3link": [1.5, 1.0],
    "car-2link": [1.0, 1.5],
    "unicycle-6dof": [1.0, 0.8, 0.7],
}
"""One target per built-in for the comparison of the algorithms (as the paper compares them)."""


def compare_algorithms(gammas=(0.2, 1.0)) -> list[dict]:
    """Each built-in with each inverse at the paper's step γ = 0.2 and at γ = 1: iterations,
    the independent check, the joints' and the platform's share of the motion, and the
    error history."""
    import endoik as ek
    from endoik.apps.manipulator_solve import manipulator_inverse
    from endoik.manipulators.check import check_solution
    from endoik.model import kinematics
    from endoik.robots.manipulators import manipulator

    rows = []
    for name, target in COMPARISON.items():
        mm = manipulator(name)
        basis = mm.basis()
        q0 = np.zeros(mm.platform.n_states)
        problem = mm.problem(q0, target, basis)
        lam0 = mm.initial_configuration(basis)
        for gamma, inverse in ((g, i) for g in gammas for i in ("pseudo", "extended", "damped")):
            solver = ek.JacobianIK(
                manipulator_inverse(inverse, problem, lam0, 1e-6), gamma=gamma, tol=TOL
            )
            t = time.perf_counter()
            sol = ek.solve(problem, solver, lam0)
            seconds = time.perf_counter() - t
            lam = np.asarray(sol.lam)
            check = check_solution(mm, basis, q0, lam, target, TOL)
            _, q, u = kinematics.trajectory(problem, sol.lam)
            xy = np.asarray(q)[:, :2]
            x = mm.joint_positions(lam[basis.joint_slice])
            rows.append(
                {
                    "system": name,
                    "inverse": inverse,
                    "gamma": gamma,
                    "status": sol.status.label,
                    "iterations": int(sol.iterations),
                    "error": float(sol.error),
                    "check_error": check.error,
                    "check": check.holds,
                    "joint_motion": float(np.linalg.norm(x - mm.posture)),
                    "platform_path": float(np.sum(np.linalg.norm(np.diff(xy, axis=0), axis=1))),
                    "seconds": seconds,
                    "error_history": [float(e) for e in np.asarray(sol.error_history)],
                }
            )
    return rows


def figure(rows, path) -> None:
    """The error histories of the comparison, and the 3-link arm's plan drawn."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12, 3.6), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, len(COMPARISON))
    for ax, name in zip(axes, COMPARISON, strict=True):
        for r in rows:
            if r["system"] == name and r["gamma"] == rows[0]["gamma"]:
                e = np.asarray(r["error_history"], dtype=float)
                ax.semilogy(
                    np.arange(e.size), e, ".-", ms=3, label=f"{r['inverse']} ({r['iterations']})"
                )
        ax.set_title(name)
        ax.set_xlabel("iteration")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_ylabel(f"‖e‖ (γ = {rows[0]['gamma']:g})")
    fig.savefig(path, dpi=100)


def timed_each(fn, targets):
    times, outs = [], []
    for y in targets:
        t = time.perf_counter()
        outs.append(fn(y))
        times.append(time.perf_counter() - t)
    return times, outs


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=1000, help="random reachable targets")
    parser.add_argument("--batch", type=int, default=10_000, help="targets of the batch")
    parser.add_argument("--single", type=int, default=200, help="single solves timed")
    parser.add_argument("--out", default=str(HERE / "mm_results.json"))
    args = parser.parse_args(argv)

    import jax

    from endoik.common.x64 import enable_x64

    enable_x64()
    mm, basis, lam0, one, targets = setup(0, max(args.targets, args.batch))
    success_targets = targets[: args.targets]
    rows = {}

    # Batches first, on both cores.
    big = endoik_batch(mm, basis, lam0, targets[: args.batch])
    big_xla = endoik_batch(mm, basis, lam0, targets[: args.batch], fused=False)
    small = endoik_batch(mm, basis, lam0, success_targets)
    sols = small.pop("solutions")
    xla = big_xla.pop("solutions")
    fast = big.pop("solutions")
    same = bool(
        np.array_equal(np.asarray(fast.status_code), np.asarray(xla.status_code))
        and np.array_equal(np.asarray(fast.iterations), np.asarray(xla.iterations))
    )
    converged = np.asarray(sols.status) == 0
    ok = checked_success(mm, basis, np.asarray(sols.lam), success_targets, converged)
    iters = np.asarray(sols.iterations)
    rows["endoik"] = {
        "converged": int(converged.sum()),
        "checked": int(ok.sum()),
        "success_rate": float(ok.mean()),
        "iterations_median": float(np.median(iters)),
        "iterations_max": int(iters.max()),
        "batch": big,
        "batch_xla": big_xla,
        "fused_equals_xla": same,
    }
    dls_one, dls_batch = holonomic_dls(mm, success_targets, lam0)
    jax.block_until_ready(dls_batch(success_targets))
    t = time.perf_counter()
    z, k, err = jax.block_until_ready(dls_batch(targets[: args.batch]))
    dls_batch_seconds = time.perf_counter() - t
    z, k, err = dls_batch(success_targets)
    joints = np.asarray(z)[:, 3:]
    within = np.all((joints >= mm.arm.lower) & (joints <= mm.arm.upper), axis=1)
    reached = np.asarray(err) < TOL
    rows["holonomic_dls"] = {
        "converged": int(reached.sum()),
        "checked": int((reached & within).sum()),
        "success_rate": float(np.mean(reached & within)),
        "iterations_median": float(np.median(np.asarray(k))),
        "iterations_max": int(np.max(np.asarray(k))),
        "batch": {"targets": args.batch, "seconds": dls_batch_seconds},
        "note": "the base moved as if holonomic (its end poses are not checked against the "
        "platform's kinematics); a success reaches the tool with the joints within limits",
    }

    # Single solves, pinned to one core.
    from endoik.common.affinity import pin_to_one_core

    core = pin_to_one_core()
    from endoik.common.errors import InputError  # noqa: F401 (pinning refused: said below)

    single = success_targets[: args.single]
    rows["endoik"]["single"] = endoik_single(one, lam0, single)
    rows["endoik"]["single_xla"] = endoik_single_xla(one, lam0, single)
    dls_one(single[0])[0].block_until_ready()
    times, _ = timed_each(lambda y: jax.block_until_ready(dls_one(y)), single)
    rows["holonomic_dls"]["single"] = {
        "median_ms": 1e3 * statistics.median(times),
        "solves": len(times),
    }
    try:
        ipopt = Ipopt(mm, basis, lam0)
    except Exception as exc:  # CasADi missing or IPOPT unavailable: said in the results
        rows["casadi_ipopt"] = {"error": str(exc)}
    else:
        times, outs = timed_each(ipopt.solve, success_targets)
        lams = np.stack([ipopt.configuration(o[0]) for o in outs])
        good = np.array([o[1] == "Solve_Succeeded" for o in outs])
        ok_ipopt = checked_success(mm, basis, lams, success_targets, good)
        rows["casadi_ipopt"] = {
            "converged": int(good.sum()),
            "checked": int(ok_ipopt.sum()),
            "success_rate": float(ok_ipopt.mean()),
            "iterations_median": float(np.median([o[2] for o in outs])),
            "iterations_max": int(max(o[2] for o in outs)),
            "single": {"median_ms": 1e3 * statistics.median(times), "solves": len(times)},
            "build_seconds": ipopt.build_seconds,
        }
    comparison = compare_algorithms()
    figure(comparison, HERE / "mm.png")
    e, c = rows["endoik"], rows.get("casadi_ipopt", {})
    results = {
        "machine": {
            "cpus": os.cpu_count(),
            "pinned_core": core,
            "python": sys.version.split()[0],
            "platform": platform.platform(),
        },
        "problem": {
            "system": "unicycle-3link",
            "T": basis.T,
            "rk4_steps": STEPS,
            "tol": TOL,
            "coefficients": basis.size,
            "targets": args.targets,
            "batch": args.batch,
        },
        "peers": rows,
        "comparison": comparison,
        "ratios": {
            "ipopt_over_endoik_single": (
                c["single"]["median_ms"] / e["single"]["median_ms"] if "single" in c else None
            ),
            "ipopt_over_endoik_single_xla": (
                c["single"]["median_ms"] / e["single_xla"]["median_ms"] if "single" in c else None
            ),
            "xla_over_fused_batch": e["batch_xla"]["seconds"] / e["batch"]["seconds"],
        },
        "targets_met": {
            "success_99_percent": e["success_rate"] >= 0.99,
            "single_20x_faster_than_ipopt": bool(c.get("single"))
            and c["single"]["median_ms"] >= 20 * e["single"]["median_ms"],
            "batch_10000_under_2s": args.batch >= 10_000 and e["batch"]["seconds"] <= 2.0,
        },
    }
    Path(args.out).write_text(json.dumps(results, indent=2) + "\n")
    print(json.dumps({k: results[k] for k in ("ratios", "targets_met")}, indent=2))


if __name__ == "__main__":
    main()
