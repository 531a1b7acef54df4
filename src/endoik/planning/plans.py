"""The planner's result, :class:`Plan` (its settings are :mod:`~endoik.planning.settings`)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..common.errors import EndoikError
from ..solving.status import Status
from .checker import Check
from .settings import PlannerSettings

CONVERGED_MESSAGE = (  # the message of every converged plan
    "converged: the independent check re-integrated the plan; it reaches the goal within the "
    "tolerance, holds every bound, and its footprint meets no obstacle (and keeps the scene's "
    "margin, where the scene sets one), at the samples and between them"
)
"""A converged plan's message: what the independent check confirmed."""


@dataclass(frozen=True)
class Plan:
    """A plan and what was measured about it (the scene's local frame; :meth:`to_dict` gives
    world coordinates).

    Attributes
    ----------
    status : Status
        ``converged`` only when the independent check passed.
    message : str
    lam, basis
        The plan's coefficients and basis (``basis.T`` is the horizon used).
    check : Check or None
        The independent check (None when no plan was made).
    path : SearchPath or None
        The front end's path.
    seed : ndarray or None
        ``λ0`` fitted to the path.
    reach : Reach or None
        For a vehicle with an arm (:mod:`~endoik.planning.reach`): the placement planned
        to, the joints at ``T`` and the tool's check.
    """

    status: Status
    message: str
    scene: object
    method: str
    lam: np.ndarray | None
    basis: object
    iterations: int
    check: Check | None
    path: object = None
    seed: np.ndarray | None = None
    search: dict = field(default_factory=dict)
    wall_seconds: float = 0.0
    compile_seconds: float = 0.0
    reach: object = None

    @property
    def success(self) -> bool:
        return self.status == Status.CONVERGED

    @property
    def exit_code(self) -> int:
        return 0 if self.success else 1

    @property
    def T(self) -> float | None:
        return None if self.basis is None else float(self.basis.T)

    def to_dict(self, samples: bool = True) -> dict:
        from .report import plan_dict

        return plan_dict(self, samples)


__all__ = ["CONVERGED_MESSAGE", "Plan", "PlannerSettings", "PlanningError"]


class PlanningError(EndoikError, RuntimeError):
    """Raised by ``plan(..., throw=True)`` when the plan is not converged; ``.plan`` holds it."""

    def __init__(self, result: Plan):
        super().__init__(f"{result.status.label}: {result.message}")
        self.plan = result
