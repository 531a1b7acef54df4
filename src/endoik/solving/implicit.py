"""A solve that composes with JAX: ``jit``, ``vmap`` and derivatives of the solution.

With an extended Jacobian inverse (eq. 13) the continuation flow (10) stays
on the leaf ``H(λ) = H(λ0)`` of the augmenting map, so the solution is the
point ``λ*`` with::

    R(λ*; q0, y_d, λ0) = (K(λ*; q0) − y_d,  H(λ*) − H(λ0)) = 0.

Its Jacobian ``∂R/∂λ = J̄ = [J; DH]`` is the extended Jacobian, invertible
away from singularities, and the implicit function theorem gives the
derivative of the solution with respect to the data::

    dλ* = −J̄⁻¹ (∂R/∂(q0, y_d, λ0, ε, …)) d(q0, y_d, λ0, ε, …),

e.g. ``∂λ*/∂y_d = J̄⁻¹ [I; 0] = J#``: the extended inverse itself.  That is
what :func:`attach_derivative` gives ``sol.lam`` in the traced
:func:`~endoik.solving.solver.solve` (a ``custom_jvp``, so
forward and reverse mode both work), without differentiating through the
iterations.

The Euler iteration drifts off the leaf by ``O(γ²)`` per step (the paper's
runs drift by a few per cent), so under tracing the last iterate is first
moved back onto it by Newton's method on the square system ``R = 0``
(:func:`project_to_leaf`): the traced solution is the point the theorem is
about, and its derivative is exact.  The eager :func:`~endoik.solving.solver.solve`
returns the iterate itself, as the paper's algorithm does.

For the L² pseudoinverse the end point of the flow depends on the path (no
augmenting map pins it down); asking for its derivative raises
:class:`NoDerivativeError`.
"""

from __future__ import annotations

from functools import partial

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ..common.errors import EndoikError
from ..inverses.right import ExtendedRightInverse
from ..model.kinematics import endpoint, endpoint_and_jacobian, jacobian

LEAF_NEWTON_STEPS = 12
"""At most this many Newton steps move the last iterate onto the leaf."""


class NoDerivativeError(EndoikError):
    """The solution of this solve is not a function of the data (no augmenting map)."""


def is_traced(tree) -> bool:
    """Whether any leaf of ``tree`` is a JAX tracer (we are inside jit, vmap or grad)."""
    if type(tree) is tuple and all(type(x) is np.ndarray for x in tree):
        return False  # the common case of a solve, without flattening anything
    return any(isinstance(x, jax.core.Tracer) for x in jax.tree_util.tree_leaves(tree))


def _residual(problem, augmenting_map, lam, lam0):
    """``R(λ) = (K(λ) − y_d, H(λ) − H(λ0))``."""
    return jnp.concatenate(
        [endpoint(problem, lam) - problem.target, augmenting_map(lam) - augmenting_map(lam0)]
    )


def _extended(J, augmenting_map, lam):
    """The extended Jacobian ``J̄ = [J; DH]`` of eq. (13), ``DH`` by forward-mode autodiff."""
    return jnp.concatenate([J, jax.jacfwd(augmenting_map)(lam)], axis=0)


def project_to_leaf(problem, augmenting_map, lam, lam0, J):
    """Newton's method on ``R(λ) = 0`` from ``λ``: the point of the leaf ``H = H(λ0)``.

    Stops when a step no longer reduces ``‖R‖`` or after
    :data:`LEAF_NEWTON_STEPS` steps.  Returns ``(λ, K(λ), J(λ))``.
    """
    h0 = augmenting_map(lam0)

    def residual(y, lam):
        return jnp.concatenate([y - problem.target, augmenting_map(lam) - h0])

    def body(c):
        k, lam, y, J, norm, _ = c
        Jbar = _extended(J, augmenting_map, lam)
        lam_new = lam - jnp.linalg.solve(Jbar, residual(y, lam))
        y_new, J_new = endpoint_and_jacobian(problem, lam_new)
        norm_new = jnp.linalg.norm(residual(y_new, lam_new))
        better = jnp.isfinite(norm_new) & (norm_new < norm)
        pick = partial(jnp.where, better)
        return (
            k + 1,
            pick(lam_new, lam),
            pick(y_new, y),
            pick(J_new, J),
            pick(norm_new, norm),
            better,
        )

    y = endpoint(problem, lam)
    start = (0, lam, y, J, jnp.linalg.norm(residual(y, lam)), True)
    _, lam, y, J, _, _ = jax.lax.while_loop(
        lambda c: (c[0] < LEAF_NEWTON_STEPS) & c[5], body, start
    )
    return lam, y, J


@partial(jax.custom_jvp, nondiff_argnums=(0,))
def _on_leaf(static, lam_star, data):
    """``λ*`` itself, with the implicit-function derivative as its JVP."""
    return lam_star


@_on_leaf.defjvp
def _on_leaf_jvp(static, primals, tangents):
    lam_star, data = primals
    _, d_data = tangents
    # λ* as a function of the data again (not a constant), so that the tangent
    # below is itself differentiable: second derivatives are implicit too.
    lam = _on_leaf(static, lam_star, data)

    def R(d):
        problem, augmenting_map, lam0 = eqx.combine(d, static)
        return _residual(problem, augmenting_map, lam, lam0)

    _, dR = jax.jvp(R, (data,), (d_data,))
    problem, augmenting_map, _ = eqx.combine(data, static)
    Jbar = _extended(jacobian(problem, lam), augmenting_map, lam)
    return lam, -jnp.linalg.solve(Jbar, dR)


@jax.custom_jvp
def _no_derivative(lam_star, data):
    """``λ*`` itself; its JVP (asked for when ``data`` has a tangent) raises."""
    return lam_star


@_no_derivative.defjvp
def _no_derivative_jvp(primals, tangents):
    raise NoDerivativeError(
        "the solution of a solve with a right inverse that keeps no augmenting map constant "
        "(such as the L² pseudoinverse) depends on the path of the iteration, not only on "
        "the data: it has no derivative; use an extended inverse (ExtendedInverse(H))"
    )


def attach_derivative(lam_star, problem, inverse, lam0):
    """``λ*`` with its derivative: the implicit function's for an extended inverse.

    For an inverse without an augmenting map, differentiating raises
    :class:`NoDerivativeError`.  ``λ*`` must lie on the leaf (see
    :func:`project_to_leaf`).
    """
    if not isinstance(inverse, ExtendedRightInverse):
        return _no_derivative(lam_star, eqx.filter((problem, inverse, lam0), eqx.is_array))
    data, static = eqx.partition((problem, inverse.augmenting_map, lam0), eqx.is_array)
    return _on_leaf(static, lam_star, data)
