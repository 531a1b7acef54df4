"""The ``--integrator`` option shared by the commands: ``rk4`` or ``exact``."""

from __future__ import annotations

import typer

HELP = (
    "How K(λ) is evaluated: rk4 (RK4 with --steps steps) or exact (the exact end-point map "
    "of the chained form, no integration error; chained systems only)."
)


def integrator_option():
    """The ``--integrator`` option (default ``rk4``)."""
    return typer.Option("rk4", "--integrator", help=HELP)
