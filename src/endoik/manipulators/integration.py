"""The end point of a mobile manipulator: the platform integrated, the joints exact.

The system on ``(q, x)`` (:mod:`endoik.manipulators.system`) has ``x' = ẋ`` with
constant joint rates ``λ_x / T``, so ``x(T) = x(0) + λ_x`` and ``∂x(T)/∂λ_x = I``
exactly, and the platform never sees the joints.  :class:`ArmIntegrator` uses this
structure: it integrates the platform alone, with its states and sensitivities
(``n × p_u`` instead of ``(n + p) × (p_u + p)``), by the integrator it wraps, and
writes the joints' block in closed form.  Its end point, Jacobian and trajectory equal
those of the wrapped integrator run on the whole system (RK4 integrates a constant
exactly); ``tests/test_manipulators.py`` checks this to round-off.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import final

import jax.numpy as jnp

from ..common.errors import InputError
from ..model.integrators import RK4, Integrator


@final
@dataclass(frozen=True)
class ArmIntegrator(Integrator):
    """``platform`` (RK4 by default, or any integrator) for the platform; the joints exact.

    Parameters
    ----------
    platform : Integrator
    """

    platform: Integrator = RK4()

    def __post_init__(self):
        if not isinstance(self.platform, Integrator) or isinstance(self.platform, ArmIntegrator):
            raise InputError(
                "integrator", "an integrator of the platform (RK4, Adaptive, ...)", self.platform
            )

    @property
    def name(self) -> str:
        return f"{self.platform.name}, joints exact"

    @property
    def refinement_gain(self) -> float:
        return self.platform.refinement_gain

    @property
    def is_exact(self) -> bool:
        return self.platform.is_exact

    @property
    def steps(self):
        return getattr(self.platform, "steps", None)

    def refined(self) -> ArmIntegrator:
        return ArmIntegrator(self.platform.refined())

    def check(self, system) -> None:
        mm = system.extras.get("manipulator")
        if mm is None or mm.system is not system:
            raise InputError(
                "integrator", "ArmIntegrator for a mobile manipulator's system", system.name
            )
        self.platform.check(mm.platform)

    @staticmethod
    def _parts(system, basis):
        mm = system.extras["manipulator"]
        return mm.platform, mm.platform.n_states, basis.platform, basis.platform_size

    def endpoint(self, system, basis, q0, lam):
        platform, n, pbasis, pu = self._parts(system, basis)
        qT = self.platform.endpoint(platform, pbasis, q0[:n], lam[:pu])
        return jnp.concatenate([qT, q0[n:] + lam[pu:]])

    def endpoint_and_sensitivity(self, system, basis, q0, lam):
        platform, n, pbasis, pu = self._parts(system, basis)
        qT, S = self.platform.endpoint_and_sensitivity(platform, pbasis, q0[:n], lam[:pu])
        p = lam.shape[0] - pu
        top = jnp.concatenate([S, jnp.zeros((n, p), S.dtype)], axis=1)
        bottom = jnp.concatenate([jnp.zeros((p, pu), S.dtype), jnp.eye(p, dtype=S.dtype)], axis=1)
        return jnp.concatenate([qT, q0[n:] + lam[pu:]]), jnp.concatenate([top, bottom], axis=0)

    def trajectory(self, system, basis, q0, lam):
        platform, n, pbasis, pu = self._parts(system, basis)
        t, q, u = self.platform.trajectory(platform, pbasis, q0[:n], lam[:pu])
        x = q0[n:] + (t / basis.T)[:, None] * lam[pu:]
        rates = jnp.broadcast_to(lam[pu:] / basis.T, (t.shape[0], lam.shape[0] - pu))
        return t, jnp.concatenate([q, x], axis=1), jnp.concatenate([u, rates], axis=1)
