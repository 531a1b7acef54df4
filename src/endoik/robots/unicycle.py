"""The unicycle: ``x' = v cos θ``, ``y' = v sin θ``, ``θ' = ω``.

The simplest nonholonomic robot (a differential-drive platform): it cannot move
sideways.  State ``q = (x, y, θ)``, inputs ``u = (v, ω)`` (forward speed and
turning rate), output ``y = q``.
"""

from __future__ import annotations

import functools

import jax.numpy as jnp

from ..model.systems import ControlSystem

UNICYCLE_HARMONICS = (1, 1)
"""Default Fourier basis: ``v`` and ``ω`` each ``λ_i0 + λ_i1 sin ωt + λ_i2 cos ωt``."""

UNICYCLE_LAM0 = (1.0, 0.5, -0.2, 0.2, 0.3, -0.1)
"""Default ``λ0 = (v0, v1s, v1c, ω0, ω1s, ω1c)``: forward with a ripple, turning gently.

Any configuration with ``v`` not identically zero and a non-constant ``ω``
is regular; this one is far from the singular set ``v ≡ 0``.
"""


def unicycle_vector_fields(q):
    """``G(q)`` of the unicycle, shape ``(3, 2)``."""
    c, s = jnp.cos(q[2]), jnp.sin(q[2])
    zero, one = jnp.zeros_like(c), jnp.ones_like(c)
    return jnp.stack([jnp.stack([c, zero]), jnp.stack([s, zero]), jnp.stack([zero, one])])


@functools.lru_cache(maxsize=1)
def unicycle() -> ControlSystem:
    """The unicycle ``(x, y, θ)``, inputs ``(v, ω)``, output ``y = q`` (one cached object)."""
    return ControlSystem.from_functions(
        unicycle_vector_fields,
        n_states=3,
        name="unicycle",
        state_names=("x", "y", "theta"),
        input_names=("v", "omega"),
        output_names=("x", "y", "theta"),
        default_lam0=UNICYCLE_LAM0,
        default_harmonics=UNICYCLE_HARMONICS,
        description="unicycle (x, y, θ), inputs speed v and turning rate ω",
        extras={"drawing": {"kind": "unicycle"}, "default_inverse": "extended"},
    )
