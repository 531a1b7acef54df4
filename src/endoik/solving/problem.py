"""The inverse kinematics problem: reach ``y_d`` at time ``T`` from ``q0``."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import jax
import numpy as np

from ..common.errors import InputError
from ..common.resources import check_problem
from ..common.validate import coordinates
from ..common.x64 import enable_x64
from ..model.bases import Basis, FourierBasis
from ..model.integrators import RK4, Integrator
from ..model.systems import ControlSystem
from .implicit import is_traced


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class Problem:
    """Find ``λ`` with ``K(λ) = k(q(T)) = target``, starting from ``q0``.

    ``q0`` and ``target`` are data (they may carry leading batch axes); the
    system, the basis and the integrator are static and decide what is
    compiled.  Build one with :meth:`create`, which checks every argument.

    Attributes
    ----------
    q0 : array (..., n)
        Initial state.
    target : array (..., r)
        Desired task-space point ``y_d``.
    system : ControlSystem
    basis : Basis
        Truncated basis of the controls; it carries the horizon ``T``.
    integrator : Integrator
        ``RK4`` (default), ``Adaptive``, or any :class:`~endoik.model.integrators.Integrator`.
    """

    q0: jax.Array
    target: jax.Array
    system: ControlSystem = field(metadata=dict(static=True))
    basis: Basis = field(metadata=dict(static=True))
    integrator: Integrator = field(metadata=dict(static=True), default=RK4())

    @classmethod
    def create(
        cls,
        system: ControlSystem,
        q0,
        target=None,
        basis: Basis | None = None,
        integrator: Integrator | None = None,
    ) -> Problem:
        """Check the arguments and build a problem.

        ``target`` defaults to the origin of the task space; ``basis`` to the
        system's default Fourier basis on ``T = 1``; ``integrator`` to ``RK4()``.
        Leading batch axes of ``q0`` and ``target`` are broadcast together.

        Coordinates beyond ``1e6`` in magnitude, and sizes beyond the caps or
        the estimated memory of :mod:`endoik.common.resources`, raise
        :class:`~endoik.common.errors.InputError` before anything is allocated.
        """
        enable_x64()
        if not isinstance(system, ControlSystem):
            raise InputError("system", "a ControlSystem", type(system).__name__)
        if basis is None:
            basis = FourierBasis(system.default_harmonics or (1,) * system.n_inputs)
        if not isinstance(basis, Basis):
            raise InputError("basis", "a Basis", type(basis).__name__)
        if basis.n_inputs != system.n_inputs:
            raise InputError("basis", f"{system.n_inputs} input blocks", basis.n_inputs)
        if basis.size < system.n_outputs:
            raise InputError(
                "basis",
                f"at least {system.n_outputs} coefficients to reach the "
                f"{system.n_outputs}-dimensional task space",
                f"{basis.size}",
            )
        q0 = coordinates(q0, "q0", system.n_states, batch=True)
        target = np.zeros(system.n_outputs) if target is None else target
        target = coordinates(target, "target", system.n_outputs, batch=True)
        batch = _batch_shape(q0, target)
        q0 = np.broadcast_to(q0, batch + q0.shape[-1:])
        target = np.broadcast_to(target, batch + target.shape[-1:])
        if integrator is None:
            integrator = RK4()
        if not isinstance(integrator, Integrator):
            raise InputError(
                "integrator", "an Integrator (RK4, Adaptive, ...)", type(integrator).__name__
            )
        check_problem(
            system.n_states,
            system.n_inputs,
            basis.size,
            getattr(integrator, "steps", None),  # RK4 and the integrators that wrap one
            int(np.prod(batch, dtype=np.int64)),
        )
        integrator.check(system)
        return cls(q0=q0, target=target, system=system, basis=basis, integrator=integrator)

    @property
    def batch_shape(self) -> tuple[int, ...]:
        return tuple(np.shape(self.q0)[:-1])

    @property
    def n_coefficients(self) -> int:
        return self.basis.size

    def replace(self, **changes) -> Problem:
        """The problem with some fields changed, checked like :meth:`create` (fields that
        hold tracers, inside ``jit`` or ``vmap``, are taken as they are)."""
        names = ("q0", "target", "system", "basis", "integrator")
        for key in changes:
            if key not in names:
                raise InputError(key, f"a field of Problem ({', '.join(names)})", repr(key))
        if is_traced((self.q0, self.target, *changes.values())):
            return replace(self, **changes)
        if set(changes) - {"q0", "target"}:  # a new system, basis or integrator: all again
            return Problem.create(**({k: getattr(self, k) for k in names} | changes))
        n, m = self.system.n_states, self.system.n_outputs
        q0 = coordinates(changes.get("q0", self.q0), "q0", n, batch=True)
        target = coordinates(changes.get("target", self.target), "target", m, batch=True)
        _batch_shape(q0, target)
        return replace(self, **{k: v for k, v in (("q0", q0), ("target", target)) if k in changes})


def _batch_shape(q0, target) -> tuple[int, ...]:
    """The batch shape ``q0`` and ``target`` broadcast to, or an error naming ``target``."""
    if q0.shape[:-1] == target.shape[:-1]:
        return q0.shape[:-1]
    try:
        return np.broadcast_shapes(q0.shape[:-1], target.shape[:-1])
    except ValueError:
        raise InputError(
            "target",
            f"batch axes that broadcast with those of q0 {q0.shape[:-1]}",
            target.shape[:-1],
        ) from None
