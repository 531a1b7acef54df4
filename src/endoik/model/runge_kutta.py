"""Explicit Runge–Kutta steps: the one stepper of the package.

Every fixed-step integration in endoik takes its steps here: the state and
sensitivity equations (:class:`~endoik.model.integrators.RK4`), the transition
matrix of the linearisation (:mod:`~endoik.model.linearisation`), the tracking
flow in the path parameter (:mod:`~endoik.apps.tracking`) and the readings of
the paper study (:mod:`~endoik.paper.reproduce.iteration`), in time and in θ.

A :class:`Tableau` holds the Butcher coefficients ``c``, ``a`` (strictly lower)
and the weights ``b`` scaled by a common ``divisor``, so that the classical
scheme is evaluated exactly as it is usually written::

    x₁ = x + (h / 6) (k₁ + 2 k₂ + 2 k₃ + k₄),   kᵢ = f(x + h Σⱼ aᵢⱼ kⱼ, wᵢ).

The coefficients are Python numbers (a static scheme: zero entries are
skipped, unit weights not multiplied) or arrays (a scheme that is *data* of a
compiled program, so that several schemes run in one ``vmap``).  States may be
any PyTree of arrays.
"""

from __future__ import annotations

from dataclasses import dataclass
from numbers import Number

import jax
import jax.numpy as jnp
import numpy as np


@dataclass(frozen=True)
class Tableau:
    """An explicit Runge–Kutta scheme (its Butcher tableau).

    Static (Python numbers) or data (arrays, from :meth:`from_arrays`).

    Attributes
    ----------
    name : str
    c : sequence
        Stage times as fractions of the step.
    a : sequence of sequences
        Row ``i`` holds ``a_i0 … a_i,i−1`` (or a square array, strictly lower).
    b : sequence
        The weights times ``divisor``.
    divisor : float
    """

    name: str
    c: tuple
    a: tuple
    b: tuple
    divisor: float = 1.0

    @property
    def stages(self) -> int:
        return len(self.b)

    def as_arrays(self, stages: int) -> dict:
        """``c, a, b, divisor`` as arrays padded to ``stages`` (zero weights): data of a program."""
        c = np.zeros(stages)
        a = np.zeros((stages, stages))
        b = np.zeros(stages)
        c[: self.stages] = self.c
        b[: self.stages] = self.b
        for i, row in enumerate(self.a):
            a[i, : len(row)] = row
        return dict(c=c, a=a, b=b, divisor=np.asarray(float(self.divisor)))

    @classmethod
    def from_arrays(cls, arrays: dict, name: str = "data") -> Tableau:
        """The scheme of :meth:`as_arrays` (possibly traced arrays)."""
        return cls(name, arrays["c"], arrays["a"], arrays["b"], arrays["divisor"])


CLASSICAL = Tableau("rk4", (0.0, 0.5, 0.5, 1.0), ((), (0.5,), (0.0, 0.5), (0.0, 0.0, 1.0)),
              (1.0, 2.0, 2.0, 1.0), 6.0)  # fmt: skip
"""The classical Runge–Kutta scheme of order 4."""

EULER = Tableau("euler", (0.0,), ((),), (1.0,), 1.0)
"""The explicit Euler scheme (order 1)."""

TABLEAUS = {t.name: t for t in (CLASSICAL, EULER)}


def _is_zero(coefficient) -> bool:
    return isinstance(coefficient, Number) and coefficient == 0


def _is_one(coefficient) -> bool:
    return isinstance(coefficient, Number) and coefficient == 1


def _axpy(x, terms):
    """``x + Σ s k`` over ``terms = [(s, k), …]`` (PyTrees ``x`` and ``k``)."""
    for s, k in terms:
        x = jax.tree_util.tree_map(lambda xi, ki, s=s: xi + s * ki, x, k)
    return x


def _weighted(tableau: Tableau, ks):
    """``Σ bᵢ kᵢ`` (unit weights not multiplied, zero weights skipped)."""
    total = None
    for b, k in zip(tableau.b, ks, strict=True):
        if _is_zero(b):
            continue
        term = k if _is_one(b) else jax.tree_util.tree_map(lambda ki, b=b: b * ki, k)
        total = term if total is None else jax.tree_util.tree_map(jnp.add, total, term)
    return total


def rk_step(rhs, x, h, inputs=None, tableau: Tableau = CLASSICAL, *, has_aux: bool = False):
    """One step of ``x' = rhs(x, *wᵢ)`` by ``tableau``.

    Parameters
    ----------
    rhs : callable
        ``rhs(x, *w) -> dx`` (or ``(dx, aux)`` with ``has_aux``).
    x : PyTree
    h : float or array
        The step.
    inputs : sequence of tuples, optional
        The extra arguments ``wᵢ`` of each stage (for example the controls at
        the stage times ``t + cᵢ h``); none by default.
    tableau : Tableau
        The scheme (default: classical RK4).
    has_aux : bool
        Return the auxiliary output of the first stage too.

    Returns
    -------
    x₁, or ``(x₁, aux)``.
    """
    inputs = inputs if inputs is not None else [()] * tableau.stages
    ks, aux = [], None
    for i in range(tableau.stages):
        terms = [((tableau.a[i][j] * h), ks[j]) for j in range(i) if not _is_zero(tableau.a[i][j])]
        out = rhs(_axpy(x, terms), *inputs[i])
        if has_aux:
            out, stage_aux = out
            aux = stage_aux if i == 0 else aux
        ks.append(out)
    x1 = _axpy(x, [((h / tableau.divisor), _weighted(tableau, ks))])
    return (x1, aux) if has_aux else x1


def rk_step_rolled(rhs, x, h, k1, tableau: Tableau = CLASSICAL):
    """One step whose stages after the first run in one ``lax.scan`` (one compiled ``rhs``).

    For an expensive autonomous ``rhs(x) -> (dx, aux)`` and a scheme in which
    every stage uses only the previous one (``aᵢⱼ = 0`` for ``j < i − 1``,
    as classical RK4).  ``k1`` is the first stage, computed by the caller.

    Returns
    -------
    ``(x₁, aux)`` with the auxiliary outputs of the later stages stacked.
    """
    for i in range(tableau.stages):
        if any(not _is_zero(tableau.a[i][j]) for j in range(i - 1)):
            raise ValueError(f"{tableau.name}: a stage uses more than the previous one")
    sub = jnp.array([tableau.a[i][i - 1] for i in range(1, tableau.stages)])

    def stage(k_prev, a):
        k, aux = rhs(_axpy(x, [((a * h), k_prev)]))
        return k, (k, aux)

    _, (ks, aux) = jax.lax.scan(stage, k1, sub)
    later = [jax.tree_util.tree_map(lambda s, i=i: s[i], ks) for i in range(tableau.stages - 1)]
    x1 = _axpy(x, [((h / tableau.divisor), _weighted(tableau, [k1, *later]))])
    return x1, aux
