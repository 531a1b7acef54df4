"""Step rules of the continuation method: how far to go along ``−J#(λ) e``.

Every iteration of :func:`~endoik.solving.solver.solve` moves along the direction
``d = J#(λ_k) e(λ_k)`` given by the right inverse; a step rule only chooses the
length ``α`` of the move ``λ_{k+1} = λ_k − α d``.  Because the direction is not
changed, every property the right inverse gives to ``d`` is kept: for an
extended Jacobian inverse ``DH(λ) d = 0`` (the annihilation property (15)), so
the augmenting map ``H`` stays conserved to first order in ``α`` whatever rule
is used.

* :class:`FixedStep` — ``α = γ``: the explicit Euler step of eq. (10), the
  paper's discretisation (``γ = 0.2``).
* :class:`AdaptiveStep` — a backtracking line search on ``e`` that starts
  from ``α = 1`` (the Newton step of ``K(λ) = y_d`` along ``d``) and accepts a
  length where the error follows the straight-line decay of eq. (9), with a
  trust-region cap on the step length as a safeguard near singular
  configurations, where ``‖d‖`` blows up.

A step rule is a :class:`StepRule`, an immutable equinox module (its
numbers are array leaves: a sweep over them compiles once) called as
``rule(problem, lam, direction, error) -> StepResult`` (``error`` is the
vector ``e(λ)``).  It may evaluate
the kinematics at trial points (counted in ``StepResult.evaluations``); the
solver then evaluates the end point and the Jacobian at the accepted point in
one fused pass, as with the fixed step.
"""

from __future__ import annotations

import abc
from typing import ClassVar, NamedTuple, final

import equinox as eqx
import jax
import jax.numpy as jnp

from ..common.validate import integer_at_least, number_leaf, positive
from ..model import metric
from ..model.kinematics import endpoint


class StepResult(NamedTuple):
    lam: jax.Array  # the accepted configuration λ_k − α d
    length: jax.Array  # the step length α
    evaluations: jax.Array  # end-point evaluations spent on trial points


class StepRule(eqx.Module):
    """How far to move along ``−J# e`` in one iteration (abstract).

    Subclasses implement ``__call__(problem, lam, direction, error) -> StepResult``.
    """

    name: ClassVar[str] = "custom"

    @abc.abstractmethod
    def __call__(self, problem, lam, direction, error) -> StepResult:
        """The accepted configuration, the step length and the trial evaluations spent."""


@final
class FixedStep(StepRule):
    """The explicit Euler step of eq. (10): ``λ_{k+1} = λ_k − γ J#(λ_k) e(λ_k)``.

    Parameters
    ----------
    gamma : float
        The decay rate ``γ > 0`` of eq. (9), used as the step length.
    """

    gamma: float = 0.2
    name: ClassVar[str] = "fixed"

    def __post_init__(self):
        self.gamma = number_leaf(self.gamma, positive, "gamma")

    def __call__(self, problem, lam, direction, error) -> StepResult:
        return StepResult(lam - self.gamma * direction, jnp.asarray(self.gamma), jnp.asarray(0))

    def __str__(self) -> str:
        return f"fixed γ={self.gamma:g}"


@final
class AdaptiveStep(StepRule):
    """Step-length control along the right inverse's direction, starting from ``α = 1``.

    Eq. (9) asks the error to shrink along a straight line, ``de/dθ = −e``;
    along ``λ(α) = λ − α d`` with ``d = J# e`` the identity property (14)
    gives ``de/dα = −J d = −e`` at ``α = 0``, so the linear model of the
    error after a step of length ``α`` is ``(1 − α) e`` and ``α = 1`` is the
    Newton step.  The rule tries ``α = min(initial, cap / ‖d‖_M)`` and
    multiplies it by ``shrink`` until the realised error agrees with the model,

        ``‖e(λ − α d) − (1 − α) e(λ)‖ ≤ η α ‖e(λ)‖``,   ``η = agreement``,

    at most ``max_backtracks`` times; the last trial is taken if none passes.
    The test implies the sufficient decrease ``‖e(λ − α d)‖ ≤ (1 − (1 − η) α) ‖e‖``
    (Armijo's condition with ``c = 1 − η``), and it also rejects long steps
    that reduce ``‖e‖`` by turning the error vector, the steps that leave the
    continuous flow (10) where it bends.  Near the solution it takes ``α = 1``
    and converges quadratically.

    The safeguard near singular configurations: ``‖d‖`` grows like
    ``1/σ_min`` there, so the first trial's length in the L² metric (2) is
    capped, ``‖α d‖_M ≤ cap = max_length · max(‖λ‖_M, 1)``, and trials with
    non-finite end points are rejected.

    Parameters
    ----------
    initial : float
        First trial step length (1: the Newton step).
    shrink : float
        Factor in (0, 1) applied to ``α`` after each failed trial.
    agreement : float
        ``η`` in (0, 1): the relative disagreement with the linear model
        that is accepted (smaller is more cautious).
    max_backtracks : int
        Trials after the first.
    max_length : float
        Trust-region radius of the first trial, relative to ``max(‖λ‖_M, 1)``.
    """

    initial: float = 1.0
    shrink: float = 0.5
    agreement: float = 0.5
    max_backtracks: int = eqx.field(static=True, default=20)
    max_length: float = 10.0
    name: ClassVar[str] = "adaptive"

    def __post_init__(self):
        self.initial = number_leaf(self.initial, positive, "initial")
        self.max_length = number_leaf(self.max_length, positive, "max_length")
        integer_at_least(self.max_backtracks, "max_backtracks", 0)
        self.shrink = number_leaf(self.shrink, _open_unit, "shrink")
        self.agreement = number_leaf(self.agreement, _open_unit, "agreement")

    def __call__(self, problem, lam, direction, error) -> StepResult:
        norm_e = jnp.linalg.norm(error)
        d_len = metric.norm(problem.basis, direction)
        cap = self.max_length * jnp.maximum(metric.norm(problem.basis, lam), 1.0)
        alpha0 = jnp.minimum(self.initial, cap / jnp.maximum(d_len, jnp.finfo(lam.dtype).tiny))

        def trial(alpha):
            return endpoint(problem, lam - alpha * direction) - problem.target

        def passes(alpha, e_new):
            # The realised error against the straight-line model (1 − α) e of eq. (9).
            gap = jnp.linalg.norm(e_new - (1.0 - alpha) * error)
            return jnp.all(jnp.isfinite(e_new)) & (gap <= self.agreement * alpha * norm_e)

        def cond(c):
            alpha, e_new, n = c
            return ~passes(alpha, e_new) & (n <= self.max_backtracks)

        def body(c):
            alpha, _, n = c
            alpha = self.shrink * alpha
            return alpha, trial(alpha), n + 1

        alpha, _, n = jax.lax.while_loop(cond, body, (alpha0, trial(alpha0), jnp.asarray(1)))
        return StepResult(lam - alpha * direction, alpha, n)

    def __str__(self) -> str:
        return "adaptive (backtracking from α=1)"


def _open_unit(value, name: str) -> float:
    from ..common.errors import InputError

    if not 0.0 < float(value) < 1.0:
        raise InputError(name, "a number in (0, 1)", value)
    return float(value)
