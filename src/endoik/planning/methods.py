"""Iterations that drive the extended end-point error to zero.

Both are Jacobian methods on the endogenous configuration ``λ`` in the
L² metric ``M`` of the basis (eq. 2).  ``J`` is the Jacobian of the residual
by forward-mode autodiff through the integrator (one pass per coefficient).

* ``"penalty"`` — Janiak & Tchoń's: the extended error
  ``K̃(λ) − (y_d, 0)`` (:meth:`Constraints.extended_error`).
* ``"stacked"`` — the same penalty with one residual row per violation
  (:meth:`Constraints.stacked_error`).

Both step along ``−J#_μ e`` with the core's damped inverse
``J#_μ = M⁻¹Jᵀ(JM⁻¹Jᵀ + μI)⁻¹``
(:class:`~endoik.inverses.right.DampedPseudoinverse` with ``δ = √μ``, Janiak & Tchoń's
regularisation), ``μ`` adapted as in Levenberg–Marquardt.  The stacked Jacobian is tall
(one row per violation at every grid point: more rows than coefficients), so it has no
right inverse and the core's ``rows × rows`` solve would cost more than the step; there
the same matrix is formed as ``(JᵀJ + μM)⁻¹Jᵀ`` (the push-through identity), a
``p × p`` solve.  ``μ`` is state carried from one iteration to the next and changes the
direction, not only its length, which is why it is not a core step rule.

A step is taken only if it lowers ``‖e‖²``; otherwise ``μ`` grows and the
step is tried again.  The loop is one ``lax.while_loop`` under ``jit``.  It
stops when the goal error is below ``tol`` and every violation (with the
margins of :class:`Constraints`) is exactly zero (``reached``), at the
iteration limit, or when ``μ`` exceeds ``1e12`` (``stalled``).
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ..inverses.right import DampedPseudoinverse
from ..solving.status import Status

METHODS = ("stacked", "penalty")

# The loop's codes are the values of the one status vocabulary (``Status``): ``REACHED``
# is ``converged`` of the discrete iteration (goal and constraints within tolerance on the
# grid); only the independent check makes a plan ``converged``.
REACHED = int(Status.CONVERGED)
RUNNING = int(Status.RUNNING)
MAX_ITERATIONS = int(Status.MAX_ITERATIONS)
STALLED = int(Status.STALLED)
NON_FINITE = int(Status.NON_FINITE)

MU_START, MU_MIN, MU_MAX = 1e-3, 1e-12, 1e12
"""The Levenberg–Marquardt damping: its start, its floor and the value that ends a run."""


class Outcome(NamedTuple):
    """How one run ended (arrays with a leading axis for several starts).

    Attributes
    ----------
    lam : the last accepted ``λ``.
    code : a :class:`~endoik.solving.status.Status` value (``REACHED`` is ``converged``).
    iterations : iterations run.
    goal : ``‖K(λ) − y_d‖`` at ``lam``.
    violation : the sum of the constraint violations at ``lam`` (0 when feasible on the grid).
    """

    lam: np.ndarray
    code: np.ndarray
    iterations: np.ndarray
    goal: np.ndarray
    violation: np.ndarray


class _Carry(NamedTuple):
    lam: jax.Array
    cost: jax.Array
    goal: jax.Array
    viol: jax.Array
    mu: jax.Array
    k: jax.Array
    code: jax.Array


def iterate(
    problem,
    constraints,
    lam0,
    method: str,
    tol: float,
    max_iter: int,
    weight=None,
    relax=0.0,
    first: bool = False,
    reference=None,
    track=0.0,
    ftol=0.0,
    near=None,
    smooth=None,
) -> Outcome:
    """Run one method from ``lam0``.

    ``relax`` is the relaxation of :meth:`Constraints.violations`.  With a
    ``reference`` (and its weight ``track``) the residual has the path's rows;
    ``ftol > 0`` ends the loop (``stalled``) at an accepted step that lowers ``‖e‖²`` by
    less than that fraction (a minimum of a fit, not a solution).  ``near`` (a
    :class:`~endoik.planning.geometry.NearPieces`) gives each grid instant its own pieces.
    ``smooth = (s, a, d)`` adds the rows of :meth:`Constraints.effort_rows` (the steering
    and acceleration effort as a least-squares term; with ``ftol`` a fit, as a reference's).
    ``lam0`` may carry a leading batch axis (several starts at once, ``vmap``ed
    steps in one loop); with ``first`` the loop stops as soon as one of them
    reaches, leaving the others ``running``.
    """
    as64 = functools.partial(jnp.asarray, dtype=jnp.float64)
    weight = as64(constraints.weight if weight is None else weight)
    reference = None if reference is None else as64(reference)
    out = _run(
        problem,
        constraints,
        as64(lam0),
        method,
        tol,
        max_iter,
        weight,
        as64(relax),
        reference,
        as64(track),
        as64(ftol),
        bool(first),
        near,
        None if smooth is None else as64(smooth),
    )
    return Outcome(*(np.asarray(x) for x in out))


@functools.partial(jax.jit, static_argnums=(1, 3, 11))
def _run(
    problem,
    constraints,
    lam0,
    method,
    tol,
    max_iter,
    weight,
    relax,
    ref,
    track,
    ftol,
    first,
    near,
    smooth,
):
    residual = _residual(problem, constraints, method, weight, relax, ref, track, near, smooth)
    M = jnp.asarray(problem.basis.gram())
    r = problem.system.n_outputs

    def body(c):
        return _advance(residual, problem, M, r, tol, max_iter, ftol, c)

    if lam0.ndim == 1:
        c = jax.lax.while_loop(lambda c: c.code == RUNNING, body, _start(residual, r, tol, lam0))
    else:
        c = jax.lax.while_loop(
            functools.partial(_batch_running, first),
            functools.partial(_batch_step, body),
            jax.vmap(lambda lam: _start(residual, r, tol, lam))(lam0),
        )
    return c.lam, c.code, c.k, c.goal, c.viol


def _batch_running(first, c):
    running = jnp.any(c.code == RUNNING)
    return running & ~jnp.any(c.code == REACHED) if first else running


def _batch_step(body, c):
    """Every start steps; those that have stopped keep their state."""
    new = jax.vmap(body)(c)
    keep = c.code == RUNNING
    return jax.tree_util.tree_map(
        lambda a, b: jnp.where(keep.reshape(keep.shape + (1,) * (a.ndim - 1)), a, b), new, c
    )


def _residual(
    problem, constraints, method, weight, relax, reference, track, near=None, smooth=None
):
    """``λ ↦ e``: the extended error (``penalty``) or the stacked rows (``stacked``), with
    the effort's rows after them when ``smooth`` is given."""
    if method == "penalty":
        base = lambda lam: constraints.extended_error(problem, lam, weight, relax, near)  # noqa: E731
    else:
        base = lambda lam: constraints.stacked_error(  # noqa: E731
            problem, lam, weight, relax, reference, track, near
        )
    if smooth is None:
        return base
    return lambda lam: jnp.concatenate([base(lam), constraints.effort_rows(problem, lam, smooth)])


def _measure(residual, r, lam):
    """``(‖e‖², goal error, violation sum)`` at ``λ``."""
    e = residual(lam)
    return jnp.sum(e * e), jnp.linalg.norm(e[:r]), jnp.sum(jnp.abs(e[r:]))


def _done(tol, goal, viol):
    return (goal < tol) & (viol < 1e-9)


def _start(residual, r, tol, lam0) -> _Carry:
    cost, goal, viol = _measure(residual, r, lam0)
    code = jnp.where(_done(tol, goal, viol), REACHED, RUNNING)
    return _Carry(lam0, cost, goal, viol, jnp.asarray(MU_START), jnp.asarray(0), code)


def damped_step(problem, lam, J, e, mu, M):
    """``−J#_μ e``: the core's damped inverse with ``δ = √μ`` for a wide ``J``, its
    ``p × p`` form ``−(JᵀJ + μM)⁻¹Jᵀe`` for a tall one (the same matrix)."""
    if J.shape[0] <= J.shape[1]:
        return -DampedPseudoinverse(jnp.sqrt(mu))(problem, lam, J).matrix @ e
    return -jnp.linalg.solve(J.T @ J + mu * M, J.T @ e)


def _advance(residual, problem, M, r, tol, max_iter, ftol, c: _Carry) -> _Carry:
    """One Levenberg–Marquardt iteration: the step is kept only if it lowers ``‖e‖²``."""
    J, e = jax.jacfwd(lambda x: (residual(x),) * 2, has_aux=True)(c.lam)
    lam_new = c.lam + damped_step(problem, c.lam, J, e, c.mu, M)
    cost, goal, viol = _measure(residual, r, lam_new)
    better = jnp.isfinite(cost) & (cost < c.cost) & jnp.all(jnp.isfinite(lam_new))
    flat = better & (c.cost - cost < ftol * c.cost)  # a fit's minimum (ftol > 0)

    def pick(new, old):
        return jnp.where(better, new, old)

    mu = jnp.where(better, jnp.maximum(c.mu / 3.0, MU_MIN), c.mu * 4.0)
    goal, viol, cost = pick(goal, c.goal), pick(viol, c.viol), pick(cost, c.cost)
    k = c.k + 1
    code = jnp.select(
        [_done(tol, goal, viol), ~jnp.isfinite(cost), (mu > MU_MAX) | flat, k >= max_iter],
        [REACHED, NON_FINITE, STALLED, MAX_ITERATIONS],
        RUNNING,
    )
    return _Carry(pick(lam_new, c.lam), cost, goal, viol, mu, k, code)
