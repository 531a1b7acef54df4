"""The kinematics ``K(λ) = k(q(T))`` (eq. 3) and its Jacobian (eq. 4).

All functions take one unbatched :class:`~endoik.solving.problem.Problem` and a
coefficient vector ``λ`` and are pure JAX: ``jit``, ``vmap`` and ``grad``
compose with them.
"""

from __future__ import annotations

from dataclasses import replace as _dc_replace

import jax


def endpoint(problem, lam):
    """The kinematics ``K(λ) = k(q(T))`` of eq. (3), shape ``(r,)``."""
    qT = problem.integrator.endpoint(problem.system, problem.basis, problem.q0, lam)
    return problem.system.output(qT)


def endpoint_and_jacobian(problem, lam):
    """``(K(λ), J(λ))`` in one pass of the state and sensitivity equations.

    ``J = C(T) S(T)`` with ``S = ∂q(T)/∂λ``, which is eq. (4) written in
    coefficient coordinates: ``J v = C(T) ∫ Φ(T,s) B(s) P(s) v ds``.
    Shape ``(r,)`` and ``(r, p)``.
    """
    system = problem.system
    qT, S = problem.integrator.endpoint_and_sensitivity(system, problem.basis, problem.q0, lam)
    # C(T) S column by column as a jvp of k: no matrix product (for k(q) = q it is S itself).
    y, J = jax.vmap(lambda s: jax.jvp(system.output, (qT,), (s,)), in_axes=1, out_axes=(None, 1))(S)
    return y, J


def jacobian(problem, lam):
    """The Jacobian ``J(λ)`` of eq. (4) in coefficient coordinates, shape ``(r, p)``."""
    return endpoint_and_jacobian(problem, lam)[1]


def trajectory(problem, lam):
    """``(t, q(t), u(t))`` of the configuration ``λ`` on the integrator's grid."""
    return problem.integrator.trajectory(problem.system, problem.basis, problem.q0, lam)


def verified_endpoint(problem, lam):
    """``K(λ)`` recomputed with the integrator's :meth:`refined` version.

    Twice the steps for RK4, tolerances 100 times tighter for the adaptive
    integrator, the same map for the exact one.
    """
    refined = _dc_replace(problem, integrator=problem.integrator.refined())
    return endpoint(refined, lam)
