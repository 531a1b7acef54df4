"""Integrators by the names the command line and the settings files use."""

from __future__ import annotations

from ..common.errors import InputError
from ..common.resources import check_steps
from .exact import Exact, check_system
from .integrators import RK4

INTEGRATORS = ("rk4", "exact")
"""The integrators :func:`integrator_named` knows."""


def integrator_named(name: str, steps: int, system=None, argument: str = "integrator"):
    """``RK4(steps)`` or ``Exact()`` by name (:data:`INTEGRATORS`); ``exact`` refuses a
    ``system`` not in chained form.  Errors name ``argument``."""
    key = str(name).strip().lower()
    if key == "rk4":
        return RK4(check_steps(steps, "--steps" if argument.startswith("--") else "steps"))
    if key == "exact":
        if system is not None:
            check_system(system, argument)
        return Exact()
    raise InputError(argument, f"one of {', '.join(INTEGRATORS)}", repr(name))
