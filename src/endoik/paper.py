"""The paper's experiment as data: points A–H, λ0, ε, γ and the tolerance (Section V).

The numbers here are the experiment's *inputs*.  The paper's reported
iterations and errors are read by :func:`paper_reported` only to be printed
beside ours; nothing is tuned to them.
"""

from __future__ import annotations

import math

PAPER_HARMONICS = (1, 2)
"""Harmonics per input of the band-limited controls (27)."""
PAPER_T = 1.0
PAPER_LAM0 = (-5.2, -0.08, -0.01, 0.0024, 0.005, -0.007, -0.005, 0.0004)
"""``λ0 = (λ10, λ11, λ12, λ20, λ21, λ22, λ23, λ24)``."""
PAPER_EPS = 1e-6
PAPER_GAMMA = 0.2
PAPER_TOL = 1e-6
PAPER_RADIUS = 10.0
POINTS = "ABCDEFGH"
"""Initial points, counter-clockwise from A at 0° in steps of 45° (C = 90°, G = 270°)."""


def paper_reported() -> dict[str, tuple[int | None, float | None]]:
    """The paper's (iterations, final error) per point, from Figs. 2–7 (None: no convergence).

    Read from the package data file ``paper_reported.json``; printed beside our
    results, never used as an expected value.
    """
    import json
    from importlib.resources import files

    data = json.loads(files("endoik").joinpath("data/paper_reported.json").read_text())
    return {k: (v["iterations"], v["error"]) for k, v in data["points"].items()}


def angle_deg(point: str) -> float:
    return 45.0 * POINTS.index(point)


def initial_state(point: str, radius: float = PAPER_RADIUS) -> tuple[float, float, float, float]:
    """``q0 = (r cos a, 0, 0, r sin a)`` of a point A–H."""
    a = math.radians(angle_deg(point))
    return (radius * math.cos(a), 0.0, 0.0, radius * math.sin(a))


PAPER_STEPS = 100
"""RK4 steps on [0, T]; the paper does not say how it integrated (16)."""


def paper_problem(points: str = POINTS, steps: int = PAPER_STEPS, integrator=None):
    """The batched :class:`~endoik.problem.Problem` of the given points (target 0).

    ``integrator`` defaults to ``RK4(steps)``.
    """
    from .bases import FourierBasis
    from .integrators import RK4
    from .problem import Problem
    from .systems import chained_form

    q0 = [initial_state(p) for p in points]
    basis = FourierBasis(PAPER_HARMONICS, PAPER_T)
    integrator = RK4(steps) if integrator is None else integrator
    return Problem.create(chained_form(), q0, basis=basis, integrator=integrator)


def paper_inverse(eps: float = PAPER_EPS, basis=None):
    """The paper's extended Jacobian inverse: closed form (26) for the map (19)."""
    from .augmenting import CoefficientScaling
    from .bases import FourierBasis
    from .inverses import ClosedFormExtendedInverse

    basis = basis or FourierBasis(PAPER_HARMONICS, PAPER_T)
    return ClosedFormExtendedInverse(CoefficientScaling.paper(basis, 4, eps))


def paper_solver(gamma: float = PAPER_GAMMA, inverse=None, max_iter: int = 1000, **kwargs):
    """The solver at the paper's settings: Euler steps of (10), γ = 0.2, tol = 1e-6."""
    from .solver import JacobianIK

    return JacobianIK(
        inverse or paper_inverse(), gamma=gamma, tol=PAPER_TOL, max_iter=max_iter, **kwargs
    )


def run_experiment(points: str = POINTS, *, steps: int = PAPER_STEPS, solver=None, integrator=None):
    """Run the paper's experiment; one dict per point, ours beside the paper's.

    Each dict has ``point``, ``angle_deg``, ``q0``, ``status``, ``iterations``,
    ``error``, ``verified_error``, ``integration_error``, ``integrator`` (the
    one that decided the status, after any refinement), ``refinements``, ``lam``,
    ``paper_iterations``, ``paper_error``
    and the :class:`~endoik.solution.Solution` under ``solution``.
    """
    from .solver import solve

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
