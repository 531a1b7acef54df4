"""Integrators of the state and sensitivity equations.

The end point map (3) needs ``q(T)``; its Jacobian (4) needs the sensitivity
``S(t) = ∂q(t)/∂λ``, which solves the linearisation (5) driven by the basis::

    S' = A(t) S + B(t) P(t),   S(0) = 0,

with ``A = ∂(G(q)u)/∂q`` and ``B = G(q)`` as in eq. (6).  Both are integrated
together, in one pass, as one fused state ``Z = [q; Sᵀ]`` of shape
``(1 + p, n)``: row 0 is the state and row ``1 + j`` the sensitivity to
``λ_j``.  Its right-hand side is the forward-mode derivative of ``G(q)u`` in
the direction ``(S_j, P_j)``, taken row by row with ``jvp`` (which keeps the
sparsity of ``G``), and ``G(q)u`` is written as a sum over the inputs rather
than a matrix product: on a CPU every stage is then one fused elementwise
kernel instead of a chain of small matrix products (see
``docs/benchmarks.md``).

:class:`RK4` (the default) is a fixed-step classical Runge–Kutta scheme.
Because explicit Runge–Kutta methods commute with differentiation, its ``S(T)``
is the exact derivative of its own discrete end point: the solver works on a
well-defined discrete kinematics whose Jacobian is exact to round-off.
:class:`Adaptive` uses diffrax's embedded Runge–Kutta pairs with step-size
control.  Both expose :meth:`refined`, the integrator used to verify a result.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass
from typing import final

import jax
import jax.numpy as jnp
import numpy as np

from ..common.resources import check_steps
from ..common.validate import integer_at_least, positive
from ..common.x64 import enable_x64
from .runge_kutta import CLASSICAL, rk_step


def _velocity(system, q, u):
    """``G(q) u`` of eq. (1), summed over the inputs (no matrix product)."""
    G = system.vector_fields(q)
    v = G[:, 0] * u[0]
    for i in range(1, G.shape[1]):
        v = v + G[:, i] * u[i]
    return v


def _fused_rhs(system, Z, u, PT):
    """Right-hand side of the fused state ``Z = [q; Sᵀ]`` under the control ``u``.

    Row 0 is ``G(q)u``; row ``1 + j`` is ``A S_j + B P_j``, the derivative of
    ``G(q)u`` in the direction ``(S_j, P_j)`` (eqs. 5, 6).  ``PT`` is ``P(t)ᵀ``,
    shape ``(p, m)``.
    """
    q = Z[0]

    def tangent(s, w):
        return jax.jvp(lambda x, v: _velocity(system, x, v), (q, u), (s, w))

    dq, dS = jax.vmap(tangent, out_axes=(None, 0))(Z[1:], PT)
    return jnp.concatenate([dq[None], dS], axis=0)


def _controls(P, lam):
    """``u = P λ`` on a grid: ``P`` of shape ``(K, m, p)`` gives ``(K, m)``."""
    return jnp.sum(P * lam, axis=-1)


class Integrator(abc.ABC):
    """How the end point map (3) and its sensitivities are evaluated (abstract).

    An integrator is static: it decides what is compiled.  Concrete ones are
    frozen (hashable) dataclasses with

    * ``endpoint(system, basis, q0, lam) -> q(T)``;
    * ``endpoint_and_sensitivity(system, basis, q0, lam) -> (q(T), ∂q(T)/∂λ)``;
    * ``trajectory(system, basis, q0, lam) -> (t, q(t), u(t))``;
    * ``refined()``, the integrator that checks this one's error, and
      ``refinement_gain``, how much it cuts the error (``inf`` for an exact
      map, whose check is itself);
    * ``name``, for reports, and ``check(system)``, which refuses a system
      the integrator cannot evaluate (the exact map needs a chained form).
    """

    refinement_gain: float = 16.0
    is_exact: bool = False

    @property
    @abc.abstractmethod
    def name(self) -> str: ...

    def check(self, system) -> None:  # noqa: B027 (a hook: most integrators take any system)
        """Raise :class:`~endoik.common.errors.InputError` if this cannot evaluate ``system``."""
        return None

    @abc.abstractmethod
    def refined(self) -> Integrator: ...

    @abc.abstractmethod
    def endpoint(self, system, basis, q0, lam): ...

    @abc.abstractmethod
    def endpoint_and_sensitivity(self, system, basis, q0, lam): ...

    @abc.abstractmethod
    def trajectory(self, system, basis, q0, lam): ...


@final
@dataclass(frozen=True)
class RK4(Integrator):
    """Classical fixed-step Runge–Kutta of order 4 with ``steps`` equal steps on [0, T].

    Parameters
    ----------
    steps : int
        Number of steps (default 100).
    unroll : int
        How many steps XLA unrolls in its scan (speed only; 1 is fastest on a CPU).
    """

    steps: int = 100
    unroll: int = 1

    def __post_init__(self):
        enable_x64()
        check_steps(integer_at_least(self.steps, "steps", 1))
        integer_at_least(self.unroll, "unroll", 1)

    @property
    def name(self) -> str:
        return f"RK4({self.steps} steps)"

    refinement_gain = 16.0
    """How much :meth:`refined` cuts the integration error: ``2⁴`` for twice the steps."""

    def refined(self) -> RK4:
        """The same scheme with twice the steps: a check of the integration error."""
        return RK4(steps=2 * self.steps, unroll=self.unroll)

    def _nodes(self, basis):
        """Step ``h``, grid ``t`` (``steps + 1``), ``P`` on the grid and at the midpoints.

        They do not depend on λ: computed with NumPy when the solver is traced
        and embedded in the compiled program as constants, not recomputed in
        every pass (about a sixth of a single solve).
        """
        h = basis.T / self.steps
        t = np.arange(self.steps + 1) * h
        return h, t, basis.matrix(t), basis.matrix(t[:-1] + 0.5 * h)

    def _step(self, rhs, h):
        """One classical RK4 step of ``x' = rhs(x, w)``, ``w`` at the start, middle and end."""

        def step(x, w0, wm, w1):
            return rk_step(rhs, x, h, (w0, wm, wm, w1), CLASSICAL)

        return step

    def _states(self, system, basis, q0, lam, keep: bool):
        h, t, P, Pm = self._nodes(basis)
        U, Um = _controls(P, lam), _controls(Pm, lam)
        step = self._step(lambda q, u: _velocity(system, q, u), h)

        def body(q, x):
            q1 = step(q, *x)
            return q1, (q1 if keep else None)

        xs = ((U[:-1],), (Um,), (U[1:],))
        qT, qs = jax.lax.scan(body, q0, xs, unroll=self.unroll)
        return t, U, qT, qs

    def endpoint(self, system, basis, q0, lam):
        """``q(T)``."""
        return self._states(system, basis, q0, lam, keep=False)[2]

    def trajectory(self, system, basis, q0, lam):
        """``(t, q(t), u(t))`` on the integration grid (``steps + 1`` points)."""
        t, U, _, qs = self._states(system, basis, q0, lam, keep=True)
        return t, jnp.concatenate([q0[None], qs], axis=0), U

    def endpoint_and_sensitivity(self, system, basis, q0, lam):
        """``(q(T), S(T))`` with ``S = ∂q(T)/∂λ`` of shape ``(n, p)``, in one pass."""
        h, _, P, Pm = self._nodes(basis)
        n, p = q0.shape[0], basis.size
        U, Um = _controls(P, lam), _controls(Pm, lam)
        PT, PmT = np.swapaxes(P, 1, 2), np.swapaxes(Pm, 1, 2)
        step = self._step(lambda Z, u, PTk: _fused_rhs(system, Z, u, PTk), h)
        Z0 = jnp.concatenate([q0[None].astype(U.dtype), jnp.zeros((p, n), U.dtype)], axis=0)
        # The controls depend on λ (batched in a vmap); the basis matrices do not.
        xs = ((U[:-1], PT[:-1]), (Um, PmT), (U[1:], PT[1:]))
        ZT, _ = jax.lax.scan(lambda Z, x: (step(Z, *x), None), Z0, xs, unroll=self.unroll)
        return ZT[0], ZT[1:].T


@final
@dataclass(frozen=True)
class Adaptive(Integrator):
    """Adaptive embedded Runge–Kutta integration with diffrax.

    Parameters
    ----------
    rtol, atol : float
        Tolerances of the PID step-size controller.
    method : str
        ``"tsit5"`` (default), ``"dopri5"`` or ``"dopri8"``.
    max_steps : int
        Step budget of one integration.
    """

    rtol: float = 1e-10
    atol: float = 1e-12
    method: str = "tsit5"
    max_steps: int = 16384

    def __post_init__(self):
        enable_x64()
        positive(self.rtol, "rtol")
        positive(self.atol, "atol")
        if self.method not in ("tsit5", "dopri5", "dopri8"):
            from ..common.errors import InputError

            raise InputError("method", "one of tsit5, dopri5, dopri8", repr(self.method))

    @property
    def name(self) -> str:
        return f"Adaptive({self.method}, rtol={self.rtol:g})"

    refinement_gain = 100.0
    """How much :meth:`refined` cuts the integration error (tolerances 100 times tighter)."""

    def refined(self) -> Adaptive:
        """Tolerances 100 times tighter with ``dopri8``: a check of the integration error."""
        return Adaptive(self.rtol / 100.0, self.atol / 100.0, "dopri8", self.max_steps)

    def _solve(self, rhs, y0, T, saveat=None):
        import diffrax

        solver = {"tsit5": diffrax.Tsit5, "dopri5": diffrax.Dopri5, "dopri8": diffrax.Dopri8}[
            self.method
        ]()
        sol = diffrax.diffeqsolve(
            diffrax.ODETerm(lambda t, y, args: rhs(t, y)),
            solver,
            t0=0.0,
            t1=T,
            dt0=T / 64.0,
            y0=y0,
            saveat=saveat or diffrax.SaveAt(t1=True),
            stepsize_controller=diffrax.PIDController(rtol=self.rtol, atol=self.atol),
            max_steps=self.max_steps,
            throw=False,
        )
        return sol

    def endpoint(self, system, basis, q0, lam):
        sol = self._solve(
            lambda t, q: _velocity(system, q, _controls(basis.matrix(t), lam)), q0, basis.T
        )
        return sol.ys[-1]

    def trajectory(self, system, basis, q0, lam, points: int = 201):
        import diffrax

        t = jnp.linspace(0.0, basis.T, points)
        sol = self._solve(
            lambda s, q: _velocity(system, q, _controls(basis.matrix(s), lam)),
            q0,
            basis.T,
            diffrax.SaveAt(ts=t),
        )
        return t, sol.ys, basis.matrix(t) @ lam

    def endpoint_and_sensitivity(self, system, basis, q0, lam):
        n, p = q0.shape[0], basis.size

        def rhs(t, Z):
            P = basis.matrix(t)
            return _fused_rhs(system, Z, _controls(P, lam), P.T)

        Z0 = jnp.concatenate([q0[None], jnp.zeros((p, n))], axis=0)
        ZT = self._solve(rhs, Z0, basis.T).ys[-1]
        return ZT[0], ZT[1:].T
