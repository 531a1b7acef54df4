"""What every ``endoik solve`` builds: the run, its checked settings and its report."""

from __future__ import annotations

from dataclasses import dataclass

from ..common.errors import InputError


@dataclass(frozen=True)
class SolveRun:
    """Everything one ``endoik solve`` produced: the report, the solution and its problem."""

    report: dict
    solution: object
    problem: object
    entry: object
    targets: tuple
    """``(target as the user wrote it, target in the solver's coordinates)``."""


@dataclass(frozen=True)
class Settings:
    """The checked numerical settings of one solve (horizon, step, tolerance, ...)."""

    T: float
    gamma: float
    eps: float
    tol: float
    max_iter: int
    steps: int


def timed_solve(problem, inverse, settings: Settings, lam0):
    """Solve with the continuation method (10) at the run's settings; ``(solution, wall
    seconds)``, compilation included."""
    import time

    from ..solving.solver import JacobianIK, solve

    solver = JacobianIK(inverse, gamma=settings.gamma, tol=settings.tol, max_iter=settings.max_iter)
    start = time.perf_counter()
    sol = solve(problem, solver, lam0)
    return sol, time.perf_counter() - start


def solve_report(entry, sol, wall, settings: Settings, *, start, basis, inverse) -> dict:
    """The report of one solve: the solution's own entries, then the inputs and settings.

    ``start`` is ``(q0, target, λ0)`` as the user gave them, ``basis`` ``(fourier, harmonics)``.
    """
    import numpy as np

    q0, target, lam0 = start
    fourier, harmonics = basis
    return {
        "system": entry.name,
        "source": entry.source,
        **sol.to_dict(),
        "wall_seconds": wall,
        "q0": q0.tolist(),
        "target": target.tolist(),
        "lam0": np.asarray(lam0).tolist(),
        "labels": list(fourier.labels),
        "T": settings.T,
        "harmonics": list(harmonics),
        "inverse": inverse,
        "gamma": settings.gamma,
        "eps": settings.eps,
        "tol": settings.tol,
        "max_iter": settings.max_iter,
        "steps": settings.steps,
        "state_names": list(entry.state_names),
        "input_names": list(entry.system.input_names),
    }


def harmonics_option(text, m):
    if text is None:
        return None
    parts = [p.strip() for p in str(text).split(",")]
    try:
        values = tuple(int(p) for p in parts)
    except ValueError:
        raise InputError(
            "--basis", "comma-separated integers >= 0 (harmonics per input)", repr(text)
        ) from None
    if len(values) != m or any(v < 0 for v in values):
        raise InputError(
            "--basis", f"{m} integers >= 0 (harmonics per input, one per input)", repr(text)
        )
    return values
