"""The solver's iteration for one problem: the continuation loop (:mod:`.continuation`)
with the solver's right inverse and step rule, its histories and its outputs (pure JAX;
``vmap``ed for batches)."""

from __future__ import annotations

import jax.numpy as jnp

from ..inverses.right import ExtendedRightInverse
from ..model.kinematics import endpoint_and_jacobian, trajectory, verified_endpoint
from .continuation import Direction, Move, continuation
from .implicit import project_to_leaf
from .solution import HISTORIES
from .status import Status


def run(problem, solver, lam0, *, on_leaf: bool = False):
    """The iteration of ``solver`` (a :class:`~endoik.solving.solver.JacobianIK`) for one
    problem (pure JAX; vmapped for batches).

    With ``on_leaf`` (the traced, differentiable solve of an extended
    inverse) the last iterate is moved onto the leaf ``H(λ) = H(λ0)`` by
    :func:`~endoik.solving.implicit.project_to_leaf` before it is verified.
    """
    inverse = solver.inverse
    aug = inverse.augmenting_map if isinstance(inverse, ExtendedRightInverse) else None
    h_size = aug(lam0).shape[0] if aug is not None and solver.record else 0
    c = _iterate(problem, solver, lam0, aug, h_size)
    if on_leaf:
        c["lam"], c["y"], c["J"] = project_to_leaf(problem, aug, c["lam"], lam0, c["J"])
        c["err"] = jnp.linalg.norm(c["y"] - problem.target)
    return _outputs(problem, solver, c, aug, h_size)


def _iterate(problem, solver, lam0, aug, h_size) -> dict:
    """The continuation loop with the solver's pieces; its final state with the histories."""
    inverse, target, L = solver.inverse, problem.target, solver.history_length
    y0, J0 = endpoint_and_jacobian(problem, lam0)
    nan = jnp.nan
    extra = dict(
        min_measure=jnp.asarray(jnp.inf),
        error_history=jnp.full((L,), nan).at[:1].set(jnp.linalg.norm(y0 - target)),
        measure_history=jnp.full((L,), nan),
        rcond_history=jnp.full((L,), nan),
        lam_history=jnp.full((L, lam0.shape[0]), nan).at[:1].set(lam0[None]),
        augmenting_history=jnp.full((L, h_size), nan),
    )

    def direction(lam, y, J, e):
        res = inverse(problem, lam, J)
        return Direction(res.matrix @ e, res.rcond, res)

    def step(lam, d, e, target):
        move = solver.step_rule(problem, lam, d.direction, e)
        return Move(move.lam, move.evaluations, jnp.inf)

    def monitor(before, after, d, target):
        res, k = d.info, before["k"]
        c = {name: before[name] for name in extra}
        c["min_measure"] = jnp.minimum(c["min_measure"], jnp.abs(res.measure))
        if L:
            _record(c, k, measure_history=res.measure, rcond_history=res.rcond)
            _record(c, k, **({"augmenting_history": aug(before["lam"])} if h_size else {}))
            _record(c, after["k"], error_history=after["err"], lam_history=after["lam"])
        return c

    return continuation(
        lambda lam: endpoint_and_jacobian(problem, lam),
        direction,
        step,
        lam0,
        target[None],
        tol=solver.tol,
        max_iter=solver.max_iter,
        singular_rcond=solver.singular_rcond,
        divergence=solver.divergence,
        start=(y0, J0),
        extra=extra,
        monitor=monitor,
    )


def _record(c: dict, k, **values) -> None:
    """Write ``values`` into row ``k`` of the histories of ``c`` (beyond the end: dropped)."""
    for name, value in values.items():
        c[name] = c[name].at[k].set(value, mode="drop")


def _outputs(problem, solver, c: dict, aug, h_size) -> dict:
    """The run's outputs: the last rows of the histories, the verification, the trajectory."""
    lam, target = c["lam"], problem.target
    final = solver.inverse(problem, lam, c["J"])
    if solver.history_length:
        _record(c, c["k"], measure_history=final.measure, rcond_history=final.rcond)
        _record(c, c["k"], **({"augmenting_history": aug(lam)} if h_size else {}))
    y_check = verified_endpoint(problem, lam)
    verified_error = jnp.linalg.norm(y_check - target)
    integration_error = jnp.linalg.norm(y_check - c["y"])
    bound = continuous_error_bound(problem.integrator, verified_error, integration_error)
    status = jnp.where(
        (c["status"] == Status.CONVERGED) & ~(bound < solver.tol), Status.INACCURATE, c["status"]
    ).astype(jnp.int32)
    out = dict(
        lam=lam,
        status=status,
        iterations=c["k"],
        error=c["err"],
        endpoint=c["y"],
        measure=final.measure,
        min_rcond=jnp.minimum(c["min_rcond"], final.rcond),
        min_measure=jnp.minimum(c["min_measure"], jnp.abs(final.measure)),
        function_evaluations=c["evals"],
        verified_error=verified_error,
        integration_error=integration_error,
        **{name: c[name] for name in HISTORIES},
    )
    if solver.record:
        t, q, u = trajectory(problem, lam)
        out.update(time=t, states=q, inputs=u)
    else:
        qT = problem.integrator.endpoint(problem.system, problem.basis, problem.q0, lam)
        out.update(states=qT[None])
    return out


def continuous_error_bound(integrator, verified_error, integration_error):
    """An estimate of ``‖k(q(T)) − y_d‖`` on the exact, continuous trajectory.

    The refined end point ``K_ref`` still carries an integration error, about
    ``‖K − K_ref‖ / (g − 1)`` where ``g`` is the factor by which refinement
    cuts the error (``2⁴ = 16`` for RK4 with twice the steps): the bound is
    ``verified_error + integration_error / (g − 1)``.  A run is ``converged``
    only when this bound is below ``tol``.
    """
    return verified_error + integration_error / (integrator.refinement_gain - 1.0)
