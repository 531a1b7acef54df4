"""The status of a solve: a code that survives ``vmap``, with a readable message."""

from __future__ import annotations

import enum


class Status(enum.IntEnum):
    """How a Jacobian inverse kinematics run ended."""

    CONVERGED = 0
    MAX_ITERATIONS = 1
    SINGULAR = 2
    DIVERGED = 3
    NON_FINITE = 4
    RUNNING = 5  # internal: never returned
    INACCURATE = 6
    INFEASIBLE = 7
    NOT_REACHED = 8
    STALLED = 9
    NO_PATH = 10
    TIME_LIMIT = 11

    def __str__(self) -> str:
        return self.label

    @property
    def label(self) -> str:
        """``'converged'``, ``'max_iterations'``, … (the JSON vocabulary)."""
        return self.name.lower()

    @property
    def message(self) -> str:
        return _MESSAGES[self]


_MESSAGES = {
    Status.CONVERGED: "converged: the task-space error fell below the tolerance, also with the "
    "end point re-integrated by the refined integrator",
    Status.MAX_ITERATIONS: "stopped at the iteration limit before the error fell below "
    "the tolerance",
    Status.SINGULAR: "the matrix to invert became singular (a singular or algorithmically "
    "singular configuration): its reciprocal condition number fell below the limit",
    Status.DIVERGED: "diverged: the task-space error grew beyond the divergence limit",
    Status.NON_FINITE: "a non-finite value (NaN or inf) appeared in the configuration or error",
    Status.RUNNING: "running",
    Status.INACCURATE: "the discrete problem converged, but the end point re-integrated by the "
    "refined integrator misses the target by more than the tolerance: the integration is too "
    "coarse for this configuration, even after refining it",
    Status.INFEASIBLE: "the plan reaches the goal, but the independent check finds a bound "
    "broken or a collision (the worst constraint is named)",
    Status.NOT_REACHED: "the independent re-integration of the plan misses the goal by more "
    "than the tolerance",
    Status.STALLED: "the iteration stopped making progress (its damping grew past its limit) "
    "before reaching the goal within the constraints",
    Status.NO_PATH: "no path exists: the start and the goal are not connected even in a "
    "relaxation that contains the whole free space (a proof)",
    Status.TIME_LIMIT: "the time limit ran out before a plan passed the independent check",
}
