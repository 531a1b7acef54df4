"""Iterations that drive the extended end-point error to zero.

All three are Jacobian methods on the endogenous configuration ``λ`` in the
L² metric ``M`` of the basis (eq. 2).  ``J`` is the Jacobian of the residual
by forward-mode autodiff through the integrator (one pass per coefficient).

* ``"penalty"`` — Janiak & Tchoń's: the extended error
  ``K̃(λ) − (y_d, 0)`` (:meth:`Constraints.extended_error`) with the damped
  right inverse ``M⁻¹J̃ᵀ(J̃M⁻¹J̃ᵀ + μI)⁻¹`` of the extended Jacobian (their
  regularisation), ``μ`` adapted as in Levenberg–Marquardt.
* ``"stacked"`` — the same penalty with one residual row per violation
  (:meth:`Constraints.stacked_error`), Levenberg–Marquardt steps
  ``−(JᵀJ + μM)⁻¹Jᵀe``.
* ``"priority"`` — the goal first, with the L² right inverse of the goal
  Jacobian ``J_g``; the violations are reduced inside the kernel of ``J_g``:
  ``Δ = −J_g# e_g − N (J_c N)# r_c``, ``N = I − J_g# J_g`` (damped).

A step is taken only if it lowers ``‖e‖²``; otherwise ``μ`` grows and the
step is tried again.  The loop is one ``lax.while_loop`` under ``jit``.  It
stops when the goal error is below ``tol`` and every violation (with the
margins of :class:`Constraints`) is exactly zero (``reached``), at the
iteration limit, or when ``μ`` exceeds ``1e12`` (``stalled``).
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np

from ...solving.status import Status

METHODS = ("stacked", "penalty", "priority")

# The loop's codes are the values of the one status vocabulary (``Status``): ``REACHED``
# is ``converged`` of the discrete iteration (goal and constraints within tolerance on the
# grid); only the independent check makes a plan ``converged``.
REACHED = int(Status.CONVERGED)
RUNNING = int(Status.RUNNING)
MAX_ITERATIONS = int(Status.MAX_ITERATIONS)
STALLED = int(Status.STALLED)
NON_FINITE = int(Status.NON_FINITE)


def iterate(
    problem,
    constraints,
    lam0,
    method: str,
    tol: float,
    max_iter: int,
    weight=None,
    relax=0.0,
    shrink=0.0,
    first: bool = False,
    reference=None,
    track=0.0,
    ftol=0.0,
):
    """Run one method from ``lam0``: ``(λ, code, iterations, goal error, violation sum)``.

    ``relax`` and ``shrink`` are the relaxations of :meth:`Constraints.violations`.
    With a ``reference`` (and its weight ``track``) the residual has the path's rows;
    ``ftol > 0`` ends the loop (``stalled``) at an accepted step that lowers ``‖e‖²`` by
    less than that fraction (a minimum of a fit, not a solution).
    ``lam0`` may carry a leading batch axis (several starts at once, ``vmap``ed
    steps in one loop); with ``first`` the loop stops as soon as one of them
    reaches, leaving the others ``running``.
    """
    weight = jnp.asarray(constraints.weight if weight is None else weight, dtype=jnp.float64)
    relax = jnp.asarray(relax, dtype=jnp.float64)
    shrink = jnp.asarray(shrink, dtype=jnp.float64)
    lam0 = jnp.asarray(lam0, dtype=jnp.float64)
    if reference is not None:
        ref = jnp.asarray(reference, dtype=jnp.float64)
        out = _iterate_tracking(
            problem,
            constraints,
            lam0,
            method,
            tol,
            max_iter,
            weight,
            relax,
            ref,
            jnp.asarray(track, dtype=jnp.float64),
            jnp.asarray(ftol, dtype=jnp.float64),
        )
        return jax.tree_util.tree_map(np.asarray, out)
    if lam0.ndim == 2:
        out = _iterate_batch(
            problem, constraints, lam0, method, tol, max_iter, weight, relax, shrink, bool(first)
        )
    else:
        out = _iterate(problem, constraints, lam0, method, tol, max_iter, weight, relax, shrink)
    return jax.tree_util.tree_map(np.asarray, out)


@functools.partial(jax.jit, static_argnums=(1, 3, 9))
def _iterate_batch(problem, constraints, lam0, method, tol, max_iter, weight, relax, shrink, first):
    init, body = _loop(problem, constraints, method, tol, max_iter, weight, relax, shrink)

    def cond(c):
        running = jnp.any(c["code"] == RUNNING)
        return running & ~jnp.any(c["code"] == REACHED) if first else running

    def step(c):  # every start steps; those that have stopped keep their state
        new = jax.vmap(body)(c)
        keep = c["code"] == RUNNING
        return jax.tree_util.tree_map(
            lambda a, b: jnp.where(keep.reshape(keep.shape + (1,) * (a.ndim - 1)), a, b), new, c
        )

    c = jax.lax.while_loop(cond, step, jax.vmap(init)(lam0))
    return c["lam"], c["code"], c["k"], c["goal"], c["viol"]


@functools.partial(jax.jit, static_argnums=(1, 3))
def _iterate(problem, constraints, lam0, method, tol, max_iter, weight, relax, shrink):
    init, body = _loop(problem, constraints, method, tol, max_iter, weight, relax, shrink)
    c = jax.lax.while_loop(lambda c: c["code"] == RUNNING, body, init(lam0))
    return c["lam"], c["code"], c["k"], c["goal"], c["viol"]


@functools.partial(jax.jit, static_argnums=(1, 3))
def _iterate_tracking(
    problem, constraints, lam0, method, tol, max_iter, weight, relax, ref, track, ftol
):
    init, body = _loop(
        problem, constraints, method, tol, max_iter, weight, relax, 0.0, (ref, track), ftol
    )
    c = jax.lax.while_loop(lambda c: c["code"] == RUNNING, body, init(lam0))
    return c["lam"], c["code"], c["k"], c["goal"], c["viol"]


def _loop(
    problem, constraints, method, tol, max_iter, weight, relax, shrink, tracking=None, ftol=0.0
):
    """The loop's ``init(λ0) → carry`` and ``body(carry) → carry`` for one start.

    ``tracking = (reference, weight)`` adds the reference rows of
    :meth:`Constraints.stacked_error` (the stacked method only).
    """
    r = problem.system.n_outputs
    M = jnp.asarray(problem.basis.gram())
    p = M.shape[0]
    ref, track = (None, 0.0) if tracking is None else tracking
    residual = (
        (lambda lam: constraints.extended_error(problem, lam, weight, relax, shrink))
        if method == "penalty"
        else (
            lambda lam: constraints.stacked_error(problem, lam, weight, relax, shrink, ref, track)
        )
    )

    def lin(lam):
        J, e = jax.jacfwd(lambda x: (residual(x),) * 2, has_aux=True)(lam)
        return e, J

    def state(lam):
        e = residual(lam)
        return e, jnp.sum(e * e), jnp.linalg.norm(e[:r]), jnp.sum(jnp.abs(e[r:]))

    def step(e, J, mu):
        if method == "stacked":
            return -jnp.linalg.solve(J.T @ J + mu * M, J.T @ e)
        Minv = jnp.linalg.inv(M)
        if method == "penalty":
            W = J @ Minv @ J.T
            return -Minv @ J.T @ jnp.linalg.solve(W + mu * jnp.eye(W.shape[0]), e)
        Jg, Jc, eg, ec = J[:r], J[r:], e[:r], e[r:]
        W = Jg @ Minv @ Jg.T
        Jg_inv = Minv @ Jg.T @ jnp.linalg.inv(W + 1e-12 * jnp.eye(r))
        N = jnp.eye(p) - Jg_inv @ Jg
        JcN = Jc @ N
        dc = -jnp.linalg.solve(JcN.T @ JcN + mu * M, JcN.T @ ec)
        dg = -Jg_inv @ eg
        return dg + N @ dc

    def done(goal, viol):
        return (goal < tol) & (viol < 1e-9)

    def init(lam0):
        e0, c0, g0, v0 = state(lam0)
        return dict(
            lam=lam0,
            cost=c0,
            goal=g0,
            viol=v0,
            mu=jnp.asarray(1e-3),
            k=jnp.asarray(0),
            code=jnp.where(done(g0, v0), REACHED, RUNNING),
        )

    def body(c):
        c = dict(c)
        e, J = lin(c["lam"])
        d = step(e, J, c["mu"])
        lam_new = c["lam"] + d
        _, cost, goal, viol = state(lam_new)
        better = jnp.isfinite(cost) & (cost < c["cost"]) & jnp.all(jnp.isfinite(lam_new))
        if method == "priority":  # the goal may rise a little while the violations fall
            better = jnp.isfinite(cost) & (cost < c["cost"] + 1e-12)
        flat = better & (c["cost"] - cost < ftol * c["cost"])  # a fit's minimum (ftol > 0)
        c["lam"] = jnp.where(better, lam_new, c["lam"])
        c["cost"] = jnp.where(better, cost, c["cost"])
        c["goal"] = jnp.where(better, goal, c["goal"])
        c["viol"] = jnp.where(better, viol, c["viol"])
        c["mu"] = jnp.where(better, jnp.maximum(c["mu"] / 3.0, 1e-12), c["mu"] * 4.0)
        c["k"] = c["k"] + 1
        c["code"] = jnp.select(
            [
                done(c["goal"], c["viol"]),
                ~jnp.isfinite(c["cost"]),
                (c["mu"] > 1e12) | flat,
                c["k"] >= max_iter,
            ],
            [REACHED, NON_FINITE, STALLED, MAX_ITERATIONS],
            RUNNING,
        )
        return c

    return init, body
