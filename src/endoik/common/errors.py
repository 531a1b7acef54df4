"""Typed exceptions raised for bad input and, with ``throw=True``, failed solves."""

from __future__ import annotations


class EndoikError(Exception):
    """Base class of every error endoik raises on purpose."""


class InputError(EndoikError, ValueError):
    """An argument has the wrong value, shape or type.

    The message names the argument and what was expected.
    """

    def __init__(self, argument: str, expected: str, got: object | None = None):
        self.argument = argument
        self.expected = expected
        self.got = got
        message = f"{argument}: expected {expected}"
        if got is not None:
            message += f", got {got}"
        super().__init__(message)


class SystemDefinitionError(InputError):
    """A control system's ``G(q)`` or ``k(q)`` does not have the declared shape."""


class SolveError(EndoikError, RuntimeError):
    """Raised by ``solve(..., throw=True)`` when a run does not converge."""

    def __init__(self, message: str, solution: object):
        self.solution = solution
        super().__init__(message)


def brief(value) -> str:
    """A short, printable picture of a refused value (for the ``got`` of an error)."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) > 10**18:
        return f"an integer of {len(str(abs(value)))} digits"
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."
