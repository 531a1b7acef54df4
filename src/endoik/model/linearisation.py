"""The paper's own route to the Jacobian: the linearisation (5) and eqs. (4), (6), (7).

Along the trajectory of ``λ`` this module computes ``A(t) = ∂(G(q)u)/∂q``,
``B(t) = G(q)`` and ``C(t) = ∂k/∂q`` (eq. 6), the transition matrix
``Φ(T, t)`` of eq. (7), and the Jacobian by the quadrature of eq. (4)::

    J v = C(T) ∫_0^T Φ(T, s) B(s) P(s) v ds.

``Φ(T, t) = Z(T) Z(t)⁻¹`` with ``Z(t) = Φ(t, 0)`` integrated forward by RK4
together with the state (``Z' = A Z``, ``Z(0) = I``), on ``2N`` half-steps so
that composite Simpson quadrature over ``N`` panels uses every node.  Both
are fourth order: this route agrees with the sensitivity pass of
:func:`endoik.model.kinematics.endpoint_and_jacobian` to ``O(h⁴)``, not to round-off.
It exists for analysis and as an independent check.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from ..common.x64 import enable_x64
from .integrators import RK4
from .runge_kutta import CLASSICAL, rk_step


@dataclass(frozen=True)
class Linearisation:
    """``A, B, C, Φ`` of eqs. (5)–(7) on a time grid.

    Attributes
    ----------
    time : (K,)
        Grid ``0 = t_0 < … < t_{K−1} = T`` (``K = 2N + 1``).
    states, inputs : (K, n), (K, m)
        ``q(t)`` and ``u(t)``.
    A, B : (K, n, n), (K, n, m)
        Eq. (6) along the trajectory.
    C : (r, n)
        ``∂k/∂q`` at ``q(T)``.
    transition : (K, n, n)
        ``Φ(T, t_k)`` of eq. (7).
    weights : (K,)
        Composite Simpson weights on the grid.
    basis_matrix : (K, m, p)
        ``P(t_k)``.
    """

    time: np.ndarray
    states: np.ndarray
    inputs: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    transition: np.ndarray
    weights: np.ndarray
    basis_matrix: np.ndarray

    def jacobian(self) -> np.ndarray:
        """The Jacobian by the quadrature of eq. (4), shape ``(r, p)``."""
        integrand = np.einsum("kij,kjm,kmp->kip", self.transition, self.B, self.basis_matrix)
        return self.C @ np.tensordot(self.weights, integrand, axes=1)

    def integrate(self, F: np.ndarray) -> np.ndarray:
        """``∫_0^T Φ(T,t) B(t) F(t) dt`` for ``F`` of shape ``(K, m, j)`` (eqs. 25, 28)."""
        integrand = np.einsum("kij,kjm,kmp->kip", self.transition, self.B, F)
        return np.tensordot(self.weights, integrand, axes=1)


def linearise(problem, lam, panels: int | None = None) -> Linearisation:
    """The linear approximation (5) along the trajectory of ``λ``.

    Parameters
    ----------
    problem : Problem
        One (unbatched) problem.
    lam : (p,)
    panels : int, optional
        Simpson panels ``N`` (default: the problem's RK4 steps, or 200).
    """
    enable_x64()
    integrator = problem.integrator
    if panels is None:
        panels = integrator.steps if isinstance(integrator, RK4) else 200
    out = _linearise(problem, jnp.asarray(lam, dtype=jnp.float64), int(panels))
    return Linearisation(**{k: np.asarray(v) for k, v in out.items()})


def jacobian_by_transition_matrix(problem, lam, panels: int | None = None) -> np.ndarray:
    """``J`` by eq. (4): ``C(T) ∫ Φ(T,s) B(s) P(s) ds``."""
    return linearise(problem, lam, panels).jacobian()


def _linearise_impl(problem, lam, panels):
    system, basis = problem.system, problem.basis
    n = system.n_states
    steps = 2 * panels
    h = basis.T / steps
    t = jnp.arange(steps + 1) * h
    P = basis.matrix(t)
    Pm = basis.matrix(t[:-1] + 0.5 * h)
    U, Um = P @ lam, Pm @ lam

    def rhs(qZ, u):
        q, Z = qZ
        dq, lin = jax.linearize(lambda x: system.velocity(x, u), q)
        return dq, jax.vmap(lin, in_axes=1, out_axes=1)(Z)

    def step(carry, x):
        u0, um, u1 = x
        carry = rk_step(rhs, carry, h, ((u0,), (um,), (um,), (u1,)), CLASSICAL)
        return carry, carry

    q0 = problem.q0
    _, (qs, Zs) = jax.lax.scan(step, (q0, jnp.eye(n)), (U[:-1], Um, U[1:]))
    qs = jnp.concatenate([q0[None], qs])
    Zs = jnp.concatenate([jnp.eye(n)[None], Zs])
    ZT = Zs[-1]
    # Φ(T, t) = Z(T) Z(t)⁻¹, i.e. Φ Z(t) = Z(T): solve Z(t)ᵀ Φᵀ = Z(T)ᵀ.
    Phi = jax.vmap(lambda Z: jnp.linalg.solve(Z.T, ZT.T).T)(Zs)
    A = jax.vmap(system.drift_jacobian)(qs, U)
    B = jax.vmap(system.vector_fields)(qs)
    C = system.output_jacobian(qs[-1])
    w = jnp.ones(steps + 1).at[1:-1:2].set(4.0).at[2:-1:2].set(2.0) * (h / 3.0)
    return dict(
        time=t, states=qs, inputs=U, A=A, B=B, C=C, transition=Phi, weights=w, basis_matrix=P
    )


_linearise = jax.jit(_linearise_impl, static_argnums=(2,))
