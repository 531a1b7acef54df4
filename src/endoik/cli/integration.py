"""The ``--integrator`` option shared by the commands: ``rk4`` or ``exact``."""

from __future__ import annotations

import typer

from ..common.errors import InputError

INTEGRATORS = ("rk4", "exact")
HELP = (
    "How K(λ) is evaluated: rk4 (RK4 with --steps steps) or exact (the exact end-point map "
    "of the chained form, no integration error; chained systems only)."
)


def integrator_option():
    """The ``--integrator`` option (default ``rk4``)."""
    return typer.Option("rk4", "--integrator", help=HELP)


def make_integrator(name: str, steps: int, system=None, argument: str = "--integrator"):
    """``RK4(steps)`` or ``Exact()``; ``exact`` refuses a ``system`` not in chained form."""
    from ..model.exact import Exact, check_system
    from ..model.integrators import RK4

    key = str(name).strip().lower()
    if key == "rk4":
        from ..common.resources import check_steps

        return RK4(check_steps(steps, "--steps"))
    if key == "exact":
        if system is not None:
            check_system(system, argument)
        return Exact()
    raise InputError(argument, f"one of {', '.join(INTEGRATORS)}", repr(name))
