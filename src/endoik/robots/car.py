"""The kinematic car in physical coordinates ``(x, y, θ, φ)``.

Front-wheel drive, no wheel slips sideways (the car-like robot of De Luca,
Oriolo & Samson)::

    x' = v cos θ cos φ,   y' = v sin θ cos φ,   θ' = (v / l) sin φ,   φ' = w,

with ``(x, y)`` the middle of the rear axle, ``θ`` the heading, ``φ`` the
steering angle, ``l`` the wheelbase; inputs are the speed ``v`` of the front
wheels and the steering rate ``w``.  The vector fields are smooth everywhere
(at ``φ = ±π/2`` the car turns on the spot about its rear axle), so the
solver can work on this model anywhere; only the feedback transformation to
the chained form has a restricted domain.

The solver works on this model directly; :mod:`endoik.robots.chained_car`
maps it to and from the chained form (16).
"""

from __future__ import annotations

import functools

import jax.numpy as jnp

from ..common.validate import positive
from ..model.systems import ControlSystem

CAR_HARMONICS = (1, 2)
"""Default basis: the paper's band-limited controls (27) for ``(v, w)``."""

CAR_LAM0 = (1.0, 0.5, -0.3, 0.05, 0.1, -0.1, 0.05, 0.02)
"""Default ``λ0 = (v0, v1s, v1c, w0, w1s, w1c, w2s, w2c)``.

The car drives forward with a speed ripple and small steering motions: a
regular configuration (``v`` is not identically zero), and one whose speed
ripple is large enough for the solver to reverse the car when it needs to.
"""


def car_vector_fields(q, wheelbase: float = 1.0):
    """``G(q)`` of the kinematic car, shape ``(4, 2)``."""
    c, s = jnp.cos(q[2]), jnp.sin(q[2])
    zero, one = jnp.zeros_like(c), jnp.ones_like(c)
    cp, sp = jnp.cos(q[3]), jnp.sin(q[3])
    drive = jnp.stack([c * cp, s * cp, sp / wheelbase, zero])
    steer = jnp.stack([zero, zero, zero, one])
    return jnp.stack([drive, steer], axis=1)


def car(wheelbase: float = 1.0) -> ControlSystem:
    """The kinematic car ``(x, y, θ, φ)`` with inputs ``(v, w)`` and output ``y = q``.

    One object per wheelbase (cached), so every solve of the same car reuses
    its compiled code.

    Parameters
    ----------
    wheelbase : float
        ``l > 0``, the distance between the axles.
    """
    return _car(positive(wheelbase, "wheelbase"))


@functools.lru_cache(maxsize=32)
def _car(wheelbase: float) -> ControlSystem:

    def G(q):
        return car_vector_fields(q, wheelbase)

    return ControlSystem.from_functions(
        G,
        n_states=4,
        name="car",
        state_names=("x", "y", "theta", "phi"),
        input_names=("v", "w"),
        output_names=("x", "y", "theta", "phi"),
        default_lam0=CAR_LAM0,
        default_harmonics=CAR_HARMONICS,
        description=(
            f"kinematic car (x, y, θ, φ), wheelbase {wheelbase:g}; inputs speed v, steering rate w"
        ),
        extras={"drawing": {"kind": "car", "wheelbase": wheelbase}, "default_inverse": "pseudo"},
    )
