"""The paper's experiment: the problem at points A–H, the paper's solver, the run (Section V).

Its numbers live in :mod:`endoik.paper.constants` (re-exported here).
"""

from __future__ import annotations

from .constants import (
    PAPER_EPS,
    PAPER_GAMMA,
    PAPER_HARMONICS,
    PAPER_LAM0,
    PAPER_RADIUS,
    PAPER_STEPS,
    PAPER_T,
    PAPER_TOL,
    POINTS,
    angle_deg,
    initial_state,
    paper_reported,
)

__all__ = [
    "PAPER_HARMONICS",
    "PAPER_T",
    "PAPER_LAM0",
    "PAPER_EPS",
    "PAPER_GAMMA",
    "PAPER_TOL",
    "PAPER_RADIUS",
    "POINTS",
    "PAPER_STEPS",
    "paper_reported",
    "angle_deg",
    "initial_state",
    "paper_problem",
    "paper_inverse",
    "paper_solver",
    "run_experiment",
]


def point_problems(points: str, steps: int = PAPER_STEPS, integrator=None):
    """The paper's points as unbatched problems ``[(label, Problem), ...]`` (RK4(steps) default)."""
    batch = paper_problem(points, steps, integrator)
    return [
        (p, batch.replace(q0=batch.q0[i], target=batch.target[i])) for i, p in enumerate(points)
    ]


def paper_problem(points: str = POINTS, steps: int = PAPER_STEPS, integrator=None):
    """The batched :class:`~endoik.solving.problem.Problem` of the given points (target 0).

    ``integrator`` defaults to ``RK4(steps)``.
    """
    from ..model.bases import FourierBasis
    from ..model.integrators import RK4
    from ..model.systems import chained_form
    from ..solving.problem import Problem

    q0 = [initial_state(p) for p in points]
    basis = FourierBasis(PAPER_HARMONICS, PAPER_T)
    integrator = RK4(steps) if integrator is None else integrator
    return Problem.create(chained_form(), q0, basis=basis, integrator=integrator)


def paper_inverse(eps: float = PAPER_EPS, basis=None):
    """The paper's extended Jacobian inverse: closed form (26) for the map (19)."""
    from ..inverses.augmenting import CoefficientScaling
    from ..inverses.right import ClosedFormExtendedInverse
    from ..model.bases import FourierBasis

    basis = basis or FourierBasis(PAPER_HARMONICS, PAPER_T)
    return ClosedFormExtendedInverse(CoefficientScaling.paper(basis, 4, eps))


def paper_solver(gamma: float = PAPER_GAMMA, inverse=None, max_iter: int = 1000, **kwargs):
    """The solver at the paper's settings: Euler steps of (10), γ = 0.2, tol = 1e-6."""
    from ..solving.solver import JacobianIK

    return JacobianIK(
        inverse or paper_inverse(), gamma=gamma, tol=PAPER_TOL, max_iter=max_iter, **kwargs
    )


ROW_KEYS = (
    "point",
    "angle_deg",
    "q0",
    "status",
    "iterations",
    "error",
    "verified_error",
    "integration_error",
    "integrator",
    "refinements",
    "lam",
    "paper_iterations",
    "paper_error",
)
"""The keys of a row of :func:`run_experiment` that go into JSON (all but ``solution``)."""


def run_experiment(points: str = POINTS, *, steps: int = PAPER_STEPS, solver=None, integrator=None):
    """Run the paper's experiment; one dict per point, ours beside the paper's.

    Each dict has ``point``, ``angle_deg``, ``q0``, ``status``, ``iterations``,
    ``error``, ``verified_error``, ``integration_error``, ``integrator`` (the
    one that decided the status, after any refinement), ``refinements``, ``lam``,
    ``paper_iterations``, ``paper_error``
    and the :class:`~endoik.solving.solution.Solution` under ``solution``.
    """
    from ..solving.solver import solve

    problem = paper_problem(points, steps, integrator)
    sol = solve(problem, solver or paper_solver(), PAPER_LAM0)
    reported = paper_reported()
    rows = []
    for i, point in enumerate(points):
        s = sol[i]
        rows.append(
            dict(
                point=point,
                angle_deg=angle_deg(point),
                q0=list(initial_state(point)),
                status=s.status.label,
                iterations=int(s.iterations),
                error=float(s.error),
                verified_error=float(s.verified_error),
                integration_error=float(s.integration_error),
                integrator=s.integrator_used.name,
                refinements=int(s.refinements),
                lam=[float(v) for v in s.lam],
                paper_iterations=reported[point][0],
                paper_error=reported[point][1],
                solution=s,
            )
        )
    return rows
