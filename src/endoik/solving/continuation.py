"""The continuation loop of eq. (10): one ``lax.while_loop`` for every iteration of the package.

Each pass of the loop

1. takes the direction ``d = J#(λ_k) e_k`` of the right inverse at the
   current point (``e_k = K(λ_k) − y_d``, with ``K(λ_k)`` and its Jacobian
   carried from the previous pass);
2. moves to ``λ_{k+1}`` by a step rule along it (an Euler step of the flow
   (10), a line search, or a Runge–Kutta step in θ that re-evaluates the
   direction at its stages);
3. evaluates ``K`` and ``J`` at ``λ_{k+1}`` in one fused pass;
4. classifies the pass: ``singular`` (the inverse's reciprocal condition, at
   any stage, below the threshold, or a non-finite direction: the step is
   not taken), ``non_finite``, ``diverged`` (the error above a bound),
   ``converged`` (``‖e‖ < tol`` at the last target), the iteration limit, or
   running.

The targets may be a sequence (waypoints, as in the repeatability study of
the paper): reaching one within ``tol`` moves the loop to the next, and the
iteration at which it did is kept in ``turns``.  What a caller wants to
record along the way (histories, extremes of monitored quantities) it adds
through ``monitor``, on extra entries of the loop's state.  The solver
(:mod:`~endoik.solving.solver`) and the paper's study of readings
(:mod:`~endoik.paper.reproduce.iteration`) both run here.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp

from .status import Status


class Direction(NamedTuple):
    """The right inverse's move at one point."""

    direction: jax.Array  # d = J#(λ) e
    rcond: jax.Array  # reciprocal condition of the matrix inverted
    info: Any  # what the caller's monitor needs (for example the InverseResult)


class Move(NamedTuple):
    """What a step rule did."""

    lam: jax.Array  # λ_{k+1}
    evaluations: jax.Array  # end-point evaluations spent on trial points
    rcond: jax.Array  # smallest reciprocal condition met at its stages (inf: none)


def error_norm(e, order):
    """``‖e‖`` in the loop's norm: ``order`` 1, 2 or ``inf`` (static)."""
    if order == 1:
        return jnp.sum(jnp.abs(e))
    if order == 2:
        return jnp.linalg.norm(e)
    return jnp.max(jnp.abs(e))


def continuation(
    evaluate: Callable,
    direction: Callable,
    step: Callable,
    lam0,
    targets,
    *,
    tol,
    max_iter,
    singular_rcond,
    legs=1,
    divergence=jnp.inf,
    order: int = 2,
    start=None,
    extra: dict | None = None,
    monitor: Callable | None = None,
) -> dict:
    """Run the iteration from ``lam0`` until it stops; the loop's final state.

    Parameters
    ----------
    evaluate : callable
        ``evaluate(λ) -> (K(λ), J(λ))``.
    direction : callable
        ``direction(λ, K, J, e) -> Direction``.
    step : callable
        ``step(λ, Direction, e, target) -> Move``.
    lam0 : (p,)
    targets : (L, r)
        The targets in turn; ``legs ≤ L`` of them are used (data).
    tol, max_iter, singular_rcond, divergence
        Stop below ``tol`` at the last target, after ``max_iter`` iterations,
        below ``singular_rcond``, or above ``divergence · max(‖e_0‖, 1)``.
    order : {1, 2, inf}
        The norm of the stopping test (static).
    start : (K(λ0), J(λ0)), optional
        Already evaluated.
    extra : dict, optional
        Entries the monitor keeps in the loop's state, with their initial values.
    monitor : callable, optional
        ``monitor(before, after, d, target) -> dict`` of updated extra entries,
        given the state before and after a pass.

    Returns
    -------
    dict
        ``k`` (iterations taken), ``status`` (:class:`Status`), ``lam``, ``y``,
        ``J``, ``err``, ``evals``, ``min_rcond``, ``leg``, ``turns`` and the extra entries.
    """
    y0, J0 = evaluate(lam0) if start is None else start
    carry, stop = _start(
        lam0, y0, J0, targets, tol, max_iter, singular_rcond, legs, divergence, order
    )
    carry.update(extra or {})

    body = functools.partial(_pass, evaluate, direction, step, monitor, targets, order, stop)
    return jax.lax.while_loop(lambda c: c["status"] == Status.RUNNING, body, carry)


def _pass(evaluate, direction, step, monitor, targets, order, stop, c: dict) -> dict:
    """One pass of the loop: direction, step, evaluation, classification, monitor."""
    target = targets[c["leg"]]
    e = c["y"] - target
    d = direction(c["lam"], c["y"], c["J"], e)
    move = step(c["lam"], d, e, target)
    y_new, J_new = evaluate(move.lam)
    after = _advance(c, d, move, y_new, J_new, error_norm(y_new - target, order), stop)
    if monitor is not None:
        after.update(monitor(c, after, d, target))
    return after


def _start(lam0, y0, J0, targets, tol, max_iter, singular_rcond, legs, divergence, order):
    """The loop's first state (already stopped when ``λ0`` is done or not finite) and the
    stopping thresholds."""
    err0 = error_norm(y0 - targets[0], order)
    status0 = jnp.select(
        [~jnp.isfinite(err0), (err0 < tol) & (legs == 1), max_iter == 0],
        [Status.NON_FINITE, Status.CONVERGED, Status.MAX_ITERATIONS],
        Status.RUNNING,
    )
    carry = dict(
        k=jnp.asarray(0),
        leg=jnp.asarray(0),
        turns=jnp.full((targets.shape[0],), -1),
        lam=lam0,
        y=y0,
        J=J0,
        err=err0,
        status=status0.astype(jnp.int32),
        evals=jnp.asarray(1),
        min_rcond=jnp.asarray(jnp.inf),
    )
    stop = dict(
        tol=tol,
        max_iter=max_iter,
        singular_rcond=singular_rcond,
        legs=legs,
        bound=divergence * jnp.maximum(err0, 1.0),
    )
    return carry, stop


def _advance(c: dict, d: Direction, move: Move, y_new, J_new, err_new, stop: dict) -> dict:
    """The state after one pass: its status, and the move taken unless it was singular."""
    k = c["k"]
    rcond = jnp.minimum(d.rcond, move.rcond)
    singular = (rcond < stop["singular_rcond"]) | ~jnp.all(jnp.isfinite(d.direction))
    finite = jnp.isfinite(err_new) & jnp.all(jnp.isfinite(move.lam))
    arrived = err_new < stop["tol"]
    turn = arrived & (c["leg"] < stop["legs"] - 1)
    status = jnp.select(
        [singular, ~finite, err_new > stop["bound"], arrived & ~turn, k + 1 >= stop["max_iter"]],
        [Status.SINGULAR, Status.NON_FINITE, Status.DIVERGED, Status.CONVERGED]
        + [Status.MAX_ITERATIONS],
        Status.RUNNING,
    ).astype(jnp.int32)
    accept = ~singular
    k_new = jnp.where(accept, k + 1, k)
    return dict(
        c,
        k=k_new,
        leg=jnp.where(accept & turn, c["leg"] + 1, c["leg"]),
        turns=jnp.where(accept & turn, c["turns"].at[c["leg"]].set(k_new), c["turns"]),
        lam=jnp.where(accept, move.lam, c["lam"]),
        y=jnp.where(accept, y_new, c["y"]),
        J=jnp.where(accept, J_new, c["J"]),
        err=jnp.where(accept, err_new, c["err"]),
        status=status,
        evals=c["evals"] + 1 + move.evaluations,
        min_rcond=jnp.minimum(c["min_rcond"], d.rcond),
    )
