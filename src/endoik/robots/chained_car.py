"""The kinematic car's feedback transformation to the chained form (16), and back.

With ``l`` the wheelbase, the change of coordinates (Murray & Sastry)::

    z = T(q) = (x,  tan φ / (l cos³θ),  tan θ,  y)

and the input feedback::

    u1 = v cos θ cos φ,
    u2 = w / (l cos³θ cos²φ) + 3 v sin θ sin²φ / (l² cos⁴θ cos φ),

turn the car ``(x, y, θ, φ)`` with inputs ``(v, w)`` into the chained form
``z1' = u1, z2' = u2, z3' = z2 u1, z4' = z3 u1``.  Its inverse is::

    q = T⁻¹(z) = (z1,  z4,  arctan z3,  arctan(l z2 cos³θ)),
    v = u1 / (cos θ cos φ),
    w = l cos³θ cos²φ u2 − 3 u1 sin θ sin²φ / (l cos²θ).

**Domain.**  ``T`` and the feedback are defined and invertible for
``|θ| < π/2`` and ``|φ| < π/2`` (the car's heading has a positive
x-component; headings are not wrapped).  ``T⁻¹`` maps all of R⁴ into that
region, so every chained-form motion is a car motion, but a car state outside
it has no chained coordinates: :meth:`CarChainedForm.to_chained` raises
:class:`~endoik.common.errors.InputError` there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from ..common.arrays import array_module
from ..common.errors import InputError
from ..common.validate import as_vector, positive
from ..model.systems import ControlSystem
from .car import car, car_vector_fields


def to_chained_unchecked(q, wheelbase: float = 1.0):
    """``z = T(q)`` (no domain check), ``q`` of shape ``(..., 4)``: NumPy in, NumPy out;
    otherwise pure JAX."""
    xp = array_module(q)
    x, y, th, ph = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    c = xp.cos(th)
    return xp.stack([x, xp.tan(ph) / (wheelbase * c**3), xp.tan(th), y], axis=-1)


def from_chained_unchecked(z, wheelbase: float = 1.0):
    """``q = T⁻¹(z)``, defined on all of R⁴: NumPy in, NumPy out; otherwise pure JAX."""
    xp = array_module(z)
    th = xp.arctan(z[..., 2])
    c3 = (1.0 + z[..., 2] ** 2) ** -1.5  # cos³θ
    ph = xp.arctan(wheelbase * z[..., 1] * c3)
    return xp.stack([z[..., 0], z[..., 3], th, ph], axis=-1)


def feedback_matrix(q, wheelbase: float = 1.0):
    """``V(q)`` with ``(v, w) = V(q) (u1, u2)``: chained inputs to car inputs, ``(2, 2)``."""
    th, ph = q[2], q[3]
    c, s = jnp.cos(th), jnp.sin(th)
    sp, cp = jnp.sin(ph), jnp.cos(ph)
    return jnp.array(
        [
            [1.0 / (c * cp), 0.0],
            [-3.0 * s * sp**2 / (wheelbase * c**2), wheelbase * c**3 * cp**2],
        ]
    )


def chained_inputs_unchecked(q, v, wheelbase: float = 1.0):
    """``(u1, u2)`` from the car's ``(v, w)`` at ``q`` (the feedback, forward direction)."""
    th, ph = q[..., 2], q[..., 3]
    c, s = jnp.cos(th), jnp.sin(th)
    sp, cp = jnp.sin(ph), jnp.cos(ph)
    u1 = v[..., 0] * c * cp
    u2 = v[..., 1] / (wheelbase * c**3 * cp**2) + 3.0 * v[..., 0] * s * sp**2 / (
        wheelbase**2 * c**4 * cp
    )
    return jnp.stack([u1, u2], axis=-1)


def car_inputs_unchecked(q, u, wheelbase: float = 1.0):
    """``(v, w)`` from the chained inputs ``(u1, u2)`` at ``q``; ``q, u`` of shape ``(..., ·)``."""
    th, ph = q[..., 2], q[..., 3]
    c, s = jnp.cos(th), jnp.sin(th)
    sp, cp = jnp.sin(ph), jnp.cos(ph)
    v = u[..., 0] / (c * cp)
    w = wheelbase * c**3 * cp**2 * u[..., 1] - 3.0 * u[..., 0] * s * sp**2 / (wheelbase * c**2)
    return jnp.stack([v, w], axis=-1)


def check_chained_domain(q, name: str = "q0") -> None:
    """Raise :class:`~endoik.common.errors.InputError` unless ``|θ| < π/2`` and ``|φ| < π/2``."""
    q = np.asarray(q, dtype=float)
    for index, symbol in ((2, "θ"), (3, "φ")):
        value = q[..., index]
        bad = ~(np.abs(value) < math.pi / 2)
        if np.any(bad):
            raise InputError(
                name,
                f"a car state with |θ| < π/2 and |φ| < π/2 (the domain of the feedback "
                f"transformation to the chained form; entry {index + 1} is {symbol})",
                f"{symbol} = {float(value[bad].ravel()[0]):g}",
            )


@dataclass(frozen=True)
class CarMotion:
    """A motion of the car: ``time``, ``states`` (x, y, θ, φ)(t) and ``inputs`` (v, w)(t)."""

    time: np.ndarray
    states: np.ndarray
    inputs: np.ndarray


@dataclass(frozen=True)
class CarChainedForm:
    """The feedback transformation between the car and the chained form (16).

    Parameters
    ----------
    wheelbase : float
        ``l > 0`` of the car.
    """

    wheelbase: float = 1.0

    def __post_init__(self):
        positive(self.wheelbase, "wheelbase")

    @property
    def car(self) -> ControlSystem:
        """The physical car model this transformation belongs to."""
        return car(self.wheelbase)

    def to_chained(self, q, name: str = "q"):
        """``z = T(q)``; refuses car states outside the domain (``|θ|, |φ| < π/2``)."""
        q = as_vector(q, name, 4, batch=True)
        check_chained_domain(q, name)
        return np.asarray(to_chained_unchecked(jnp.asarray(q), self.wheelbase))

    def from_chained(self, z, name: str = "z"):
        """``q = T⁻¹(z)``, defined for every ``z``."""
        z = as_vector(z, name, 4, batch=True)
        return np.asarray(from_chained_unchecked(jnp.asarray(z), self.wheelbase))

    def chained_inputs(self, q, v, name: str = "q"):
        """The chained-form inputs ``(u1, u2)`` of car inputs ``(v, w)`` at ``q``."""
        q = as_vector(q, name, 4, batch=True)
        check_chained_domain(q, name)
        v = as_vector(v, "v", 2, batch=True)
        return np.asarray(chained_inputs_unchecked(jnp.asarray(q), jnp.asarray(v), self.wheelbase))

    def car_inputs(self, q, u, name: str = "q"):
        """The car inputs ``(v, w)`` of chained-form inputs ``(u1, u2)`` at ``q``."""
        q = as_vector(q, name, 4, batch=True)
        check_chained_domain(q, name)
        u = as_vector(u, "u", 2, batch=True)
        return np.asarray(car_inputs_unchecked(jnp.asarray(q), jnp.asarray(u), self.wheelbase))

    def car_motion(self, time, chained_states, chained_inputs) -> CarMotion:
        """Map a chained-form motion ``(t, z(t), u(t))`` to the car motion it describes."""
        z = jnp.asarray(chained_states)
        q = from_chained_unchecked(z, self.wheelbase)
        v = car_inputs_unchecked(q, jnp.asarray(chained_inputs), self.wheelbase)
        return CarMotion(np.asarray(time), np.asarray(q), np.asarray(v))

    def closed_loop(self) -> ControlSystem:
        """The car driven through the feedback: ``q' = G_car(q) V(q) u``.

        Its inputs are the chained-form inputs ``u``; started at ``q0`` with the
        controls ``u(t)`` it follows ``T⁻¹(z(t))``, where ``z`` is the
        chained-form trajectory from ``T(q0)``.  Integrating it checks that a
        chained-form solution is a car motion.
        """
        wheelbase = self.wheelbase

        def G(q):
            return car_vector_fields(q, wheelbase) @ feedback_matrix(q, wheelbase)

        return ControlSystem.from_functions(
            G,
            n_states=4,
            name="car-closed-loop",
            state_names=("x", "y", "theta", "phi"),
            input_names=("u1", "u2"),
            description="kinematic car under the chained-form feedback",
            extras={"drawing": {"kind": "car", "wheelbase": wheelbase}},
        )

    def jacobian(self, q):
        """``∂T/∂q`` at one state (for checks of the transformation)."""
        return jax.jacfwd(lambda x: to_chained_unchecked(x, self.wheelbase))(jnp.asarray(q))
