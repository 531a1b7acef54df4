"""Plan a motion for a scene: build the extended problem, iterate, check independently.

:func:`plan` returns a :class:`Plan`.  Its ``status`` is the independent
checker's verdict when the iteration reached the goal with no violation on
its own grid (``converged`` or ``infeasible``), otherwise how the iteration
ended (``max_iterations``, ``stalled``, ``non_finite``).  These labels are
the planning vocabulary; they are not :class:`endoik.solving.status.Status` codes.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .checker import Check, check
from .constraints import Constraints
from .methods import LABELS, METHODS, REACHED, iterate

DEFAULT_METHOD = "stacked"
"""The default iteration (chosen by measurement, see docs/planning.md)."""

PLAN_STATUSES = (
    "converged",
    "infeasible",
    "not_reached",
    "max_iterations",
    "stalled",
    "non_finite",
)
"""Every status a plan can end with."""


@dataclass(frozen=True)
class Plan:
    """A plan and what was measured about it."""

    status: str
    scene: object
    method: str
    lam: np.ndarray
    iterations: int
    wall_seconds: float
    check: Check
    basis: object
    planner_goal_error: float
    planner_violation: float

    @property
    def success(self) -> bool:
        return self.status == "converged"

    @property
    def exit_code(self) -> int:
        return 0 if self.success else 1

    def to_dict(self, samples: bool = True) -> dict:
        c = self.check
        out = {
            "scene": self.scene.name,
            "system": self.scene.vehicle.name,
            "status": self.status,
            "worst_constraint": c.worst,
            "method": self.method,
            "iterations": self.iterations,
            "error": c.goal_error,
            "tol": self.scene.tol,
            "wall_seconds": self.wall_seconds,
            "max_violation": c.max_violation,
            "min_clearance": c.min_clearance,
            "path_length": c.path_length,
            "reversals": c.reversals,
            "bounds": {k: list(v) for k, v in self.scene.bounds.items()},
            "T": self.scene.T,
            "rest": self.scene.rest,
            "harmonics": list(self.scene.harmonics),
            "steps": self.scene.steps,
            "lam": self.lam.tolist(),
            "state_names": list(self.scene.vehicle.system.state_names),
            "input_names": list(self.scene.vehicle.system.input_names),
            "start": self.scene.start.tolist(),
            "goal": self.scene.goal.tolist(),
        }
        if samples:
            out["trajectory"] = {"t": c.t.tolist(), "q": c.q.tolist(), "u": c.u.tolist()}
        return out


def make_basis(scene):
    """The scene's Fourier basis on ``[0, T]``, restricted to rest-to-rest when asked."""
    from ...model.bases import FourierBasis
    from .rest import RestBasis

    base = FourierBasis(scene.harmonics, scene.T)
    return RestBasis(base) if scene.rest else base


def make_problem(scene, basis):
    from ...model.integrators import RK4
    from ...solving.problem import Problem

    return Problem.create(
        scene.vehicle.system, scene.start, scene.goal, basis=basis, integrator=RK4(scene.steps)
    )


def initial_guess(scene, basis) -> np.ndarray:
    """A small forward-and-back speed and no steering: a regular configuration."""
    if scene.lam0 is not None:
        lam = np.asarray(scene.lam0, dtype=float)
        if lam.shape != (basis.size,):
            from ...common.errors import InputError

            raise InputError("lam0", f"{basis.size} coefficients", lam.size)
        return lam
    lam = np.zeros(basis.size)
    lam[basis.offset(0)] = 0.1
    lam[basis.offset(1)] = 0.01
    return lam


def constraints_of(scene, weight: float = 10.0) -> Constraints:
    bounds = tuple((k, tuple(v)) for k, v in scene.bounds.items())
    return Constraints(scene.vehicle, scene.obstacles, bounds, margin=scene.margin, weight=weight)


RELAXATION = (2.0, 1.0, 0.5, 0.3, 0.2, 0.12, 0.06, 0.03, 0.0)
"""The continuation schedule of the relaxation ``ρ`` (:class:`Constraints`): each stage
starts from the last one's plan; ``ρ = 0`` is the scene itself."""


def plan(scene, method: str | None = None, max_iter: int = 300, continuation: bool = True) -> Plan:
    """Plan ``scene`` with ``method`` (one of :data:`~endoik.apps.planning.methods.METHODS`).

    A first run works on the scene itself.  If it does not reach the goal, and
    ``continuation`` is on, the constraints are relaxed (bounds widened,
    obstacles shrunk) and tightened stage by stage along :data:`RELAXATION`,
    each stage at most ``max_iter`` iterations; without it one run on the
    scene itself.  ``iterations`` counts every stage.
    """
    from ...common.errors import InputError
    from ...common.validate import integer_at_least

    method = DEFAULT_METHOD if method is None else method
    if method not in METHODS:
        raise InputError("method", f"one of {', '.join(METHODS)}", repr(method))
    max_iter = integer_at_least(max_iter, "max_iter", 1)
    basis = make_basis(scene)
    problem = make_problem(scene, basis)
    cons = constraints_of(scene)
    lam0 = initial_guess(scene, basis)
    start = time.perf_counter()
    tol = 0.1 * scene.tol
    lam, code, k, goal, viol = iterate(problem, cons, lam0, method, tol, max_iter)
    total = int(k)
    if continuation and int(code) != REACHED:
        lam = lam0
        for relax in RELAXATION:
            lam, code, k, goal, viol = iterate(
                problem, cons, lam, method, tol, max_iter, relax=relax
            )
            total += int(k)
    wall = time.perf_counter() - start
    result = check(scene, basis, lam, scene.steps)
    code = int(code)
    if code == REACHED:
        status = result.verdict
    else:
        status = LABELS[code]
        if result.verdict == "converged":  # the checker found it feasible after all
            status = "converged"
    return Plan(
        status, scene, method, np.asarray(lam), total, wall, result, basis, float(goal), float(viol)
    )
