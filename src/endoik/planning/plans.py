"""The planner's settings and its result: :class:`PlannerSettings`, :class:`Plan`."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..common.errors import EndoikError
from ..solving.status import Status
from .checker import Check
from .search import SearchSettings


@dataclass(frozen=True)
class PlannerSettings:
    """Everything the planner may be told; ``None`` fields are derived from the scene.

    Attributes
    ----------
    time_limit : float
        Seconds for the whole plan (search, refinement, checks).
    method : str
        ``"stacked"`` (the default) or ``"penalty"``; ``"local"``
        skips the front end (the local planner, which needs ``T``).
    max_iter : int
        Iterations per refinement stage.
    candidates : int
        Front-end paths tried in turn (:data:`~endoik.planning.region.CANDIDATES`).
    weight : float or None
        Penalty weight of the violations (default 10, or the scene's ``weight``).
    search : SearchSettings or None
        The front end's settings (default :meth:`SearchSettings.for_scene`).
    """

    time_limit: float = 60.0
    method: str = "stacked"
    max_iter: int = 300
    candidates: int = 4
    weight: float | None = None
    search: SearchSettings | None = None

    def __post_init__(self):
        from ..common.errors import InputError
        from .methods import METHODS
        from .region import CANDIDATES

        if self.method not in METHODS + ("local",):
            raise InputError(
                "method", f"one of {', '.join(METHODS + ('local',))}", repr(self.method)
            )
        for name, lo, hi in (
            ("time_limit", 0.1, 86_400.0),
            ("max_iter", 1, 100_000),
            ("candidates", 1, len(CANDIDATES)),
        ):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not lo <= v <= hi:
                raise InputError(name, f"a number within [{lo:g}, {hi:g}]", repr(v))
        if self.weight is not None and not 1e-6 <= self.weight <= 1e6:
            raise InputError("weight", "a number within [1e-6, 1e6]", self.weight)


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


class PlanningError(EndoikError, RuntimeError):
    """Raised by ``plan(..., throw=True)`` when the plan is not converged; ``.plan`` holds it."""

    def __init__(self, result: Plan):
        super().__init__(f"{result.status.label}: {result.message}")
        self.plan = result
