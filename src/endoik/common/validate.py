"""Checks of user input that raise :class:`~endoik.common.errors.InputError`.

**Ranges that make sense.**  The library constructors and the command line
refuse magnitudes outside them, naming the range:

- states and task-space points (``q0``, ``target``) and coefficients ``λ0``:
  finite, ``|x| <= MAX_COORDINATE = 1e6``.  Beyond it the float64 spacing
  (``1e6 · 2.2e-16 ≈ 2e-10``) comes within a few orders of the default
  tolerance, and the trigonometric vector fields of a car lose their
  meaning; rescale the units instead.
- ``tol``: an absolute distance in the task space, ``TOL_RANGE = [1e-15, 1]``.
  Below ``1e-15`` round-off of an end point of order one decides the outcome;
  above 1 a "converged" would say nothing about problems on the scale of the
  built-in systems (``tol = 1e308`` converged in 0 iterations).
- ``eps``: the regularisation ``ε`` of the map (19) (``δ² = ε`` of the damped
  inverse), ``EPS_RANGE = [0, 1e3]`` (``> 0`` for the damped inverse).  It
  is meant as a small regulariser of ``λ_i0² + ε`` (the paper's is 1e-6);
  beyond 1e3 it outweighs the squared constants of every built-in problem,
  and the damped step shrinks towards nothing.
- ``gamma``: the step length of eq. (10), ``GAMMA_RANGE = (0, 2]``.  To first
  order a step scales the error by ``1 − γ``, which does not shrink beyond 2.
- ``max_iter``: at most ``MAX_ITERATIONS = 1e9``: a billion iterations of
  the paper's problem take hours, and the compiled loop's counter is an integer.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .errors import InputError, brief
from .resources import MAX_COEFFICIENTS

MAX_COORDINATE = 1e6
"""Largest magnitude of a state, task-space coordinate or coefficient."""

TOL_RANGE = (1e-15, 1.0)
"""Closed range of the tolerance ``tol`` on ``‖e‖``."""

EPS_RANGE = (0.0, 1e3)
"""Closed range of the regularisation ``ε`` of the map (19)."""

GAMMA_RANGE = (0.0, 2.0)
"""Range ``(low, high]`` of the step length ``γ`` of eq. (10)."""

MAX_HARMONICS = (MAX_COEFFICIENTS - 1) // 2
"""Most harmonics (or polynomial degree) of one input of a basis: those whose ``1 + 2h``
coefficients fit within :data:`~endoik.common.resources.MAX_COEFFICIENTS`."""

MAX_ITERATIONS = 1_000_000_000
"""Largest iteration limit: beyond any solve that ends in reasonable time, within the
integer counter of the compiled loop (a limit beyond int64 failed with a traceback)."""


def as_vector(
    value: object,
    name: str,
    length: int | None = None,
    *,
    batch: bool = False,
    bound: float | None = None,
):
    """Return ``value`` as a finite float64 array of the expected length.

    With ``batch=True`` leading batch axes are allowed: the last axis must
    have ``length`` entries.  With ``bound`` every entry must satisfy
    ``|x| <= bound``.
    """
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(name, "a vector of numbers", repr(value)) from None
    if arr.ndim == 0 or (arr.ndim > 1 and not batch):
        raise InputError(name, "a one-dimensional vector", f"an array of shape {arr.shape}")
    if length is not None and arr.shape[-1] != length:
        raise InputError(name, f"{length} entries", f"{arr.shape[-1]}")
    # One reduction in the common case: a NaN or inf fails ``top <= bound`` too.
    top = np.abs(arr).max() if bound is not None and arr.size else None
    if (top is None or not top <= bound) and not np.isfinite(arr).all():
        raise InputError(name, "finite numbers (no NaN or inf)", _short(arr))
    if top is not None and top > bound:
        raise InputError(
            name, f"entries with |x| <= {bound:g} (rescale the units beyond it)", _short(arr)
        )
    return arr


def coordinates(value: object, name: str, length: int | None = None, *, batch: bool = False):
    """A state, task-space point or coefficient vector: finite, ``|x| <= MAX_COORDINATE``."""
    return as_vector(value, name, length, batch=batch, bound=MAX_COORDINATE)


def tolerance(value: float, name: str = "tol") -> float:
    """The stopping tolerance on ``‖e‖``, within :data:`TOL_RANGE`."""
    value = _number(value, name)
    low, high = TOL_RANGE
    if not low <= value <= high:
        raise InputError(
            name,
            f"a tolerance in [{low:g}, {high:g}] (an absolute task-space distance: below "
            f"{low:g} round-off decides, above {high:g} 'converged' means nothing)",
            value,
        )
    return value


def regularisation(value: float, name: str = "eps", *, strict: bool = False) -> float:
    """The regularisation ``ε`` of the map (19) within :data:`EPS_RANGE` (``> 0`` if strict)."""
    value = _number(value, name)
    low, high = EPS_RANGE
    if not (low < value if strict else low <= value) or value > high:
        bracket = "(" if strict else "["
        raise InputError(
            name,
            f"a number in {bracket}{low:g}, {high:g}] (a small regulariser of λ_i0² + ε "
            "in (19), δ² of the damped inverse; the paper's is 1e-6)",
            value,
        )
    return value


def step_length(value: float, name: str = "gamma") -> float:
    """The step length ``γ`` of eq. (10) within :data:`GAMMA_RANGE`."""
    value = _number(value, name)
    low, high = GAMMA_RANGE
    if not low < value <= high:
        raise InputError(
            name,
            f"a step length in ({low:g}, {high:g}] (a step scales the error by 1 − γ "
            "to first order)",
            value,
        )
    return value


def positive(value: float, name: str) -> float:
    value = _number(value, name)
    if not value > 0:
        raise InputError(name, "a number > 0", value)
    return value


def non_negative(value: float, name: str) -> float:
    value = _number(value, name)
    if not value >= 0:
        raise InputError(name, "a number >= 0", value)
    return value


def integer_at_least(value: int, name: str, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise InputError(name, f"an integer >= {low}", repr(value))
    if value < low:
        raise InputError(name, f"an integer >= {low}", value)
    return int(value)


def integer_in(value: int, name: str, low: int, high: int) -> int:
    """An integer (not a bool, not a float) within ``[low, high]``."""
    if (
        isinstance(value, bool)
        or not isinstance(value, int | np.integer)
        or not low <= value <= high
    ):
        raise InputError(name, f"an integer within [{low}, {high}]", brief(value))
    return int(value)


def int_tuple(
    value: Sequence[int], name: str, low: int = 0, high: int = MAX_HARMONICS
) -> tuple[int, ...]:
    """A non-empty sequence of integers within ``[low, high]`` (``1.5`` is refused, not
    truncated)."""
    expected = f"a non-empty sequence of integers within [{low}, {high}]"
    try:
        items = tuple(value)
    except TypeError:
        raise InputError(name, expected, brief(value)) from None
    if not items or len(items) > 1_000:
        raise InputError(name, expected, brief(value))
    for v in items:
        integer_in(v, name, low, high)
    return tuple(int(v) for v in items)


def finite_number(value, name: str) -> float:
    """A finite real number given as such (an int or a float, not a bool or a string);
    an integer beyond float64 is refused, not an ``OverflowError``."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise InputError(name, "a finite number", brief(value))
    try:
        out = float(value)
    except OverflowError:
        raise InputError(name, "a finite number", "an integer beyond float64") from None
    if not math.isfinite(out):
        raise InputError(name, "a finite number", out)
    return out


def iteration_limit(value: int, name: str = "max_iter") -> int:
    """An iteration limit in ``[0, MAX_ITERATIONS]``."""
    value = integer_at_least(value, name, 0)
    if value > MAX_ITERATIONS:
        raise InputError(name, f"an integer in [0, {MAX_ITERATIONS}]", value)
    return value


def _number(value: float, name: str) -> float:
    try:
        value = float(value)
    except (TypeError, ValueError, OverflowError):
        raise InputError(name, "a number", repr(value)) from None
    if not math.isfinite(value):
        raise InputError(name, "a finite number", value)
    return value


def _short(arr: np.ndarray) -> str:
    text = np.array2string(arr, precision=4, threshold=8)
    return text.replace("\n", " ")


def number_leaf(value, check, name: str):
    """A numeric setting as an array leaf of a PyTree (``np.float64``).

    A concrete number is checked with ``check(value, name)`` and stored as
    ``np.float64``, so that a new value is new data, not a new compilation.
    A JAX array or tracer (a setting swept inside ``jit`` or ``vmap``) is
    kept as it is: its range cannot be checked while tracing.
    """
    import jax

    if isinstance(value, jax.Array) or isinstance(value, jax.core.Tracer):
        return value
    return np.float64(check(value, name))


def parse_vector(text: str | None, name: str, length: int | None = None):
    """Parse ``"a,b,c"`` into a finite float vector, or raise InputError naming ``name``."""
    if text is None:
        return None
    parts = [p.strip() for p in str(text).split(",")]
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise InputError(name, "comma-separated numbers", repr(text)) from None
    return as_vector(values, name, length)
