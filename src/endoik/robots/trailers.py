"""The kinematic car towing ``n`` trailers, each hitched at the middle of the axle ahead.

State ``q = (x, y, θ, φ, θ1, …, θn)``: the car's rear-axle position, heading
and steering angle (as in :mod:`endoik.robots.car`), then the trailers'
headings.  Inputs are the car's speed ``v`` and steering rate ``w``.  With
``d_i`` the length of trailer ``i`` (hitch to axle) and ``θ0 = θ``::

    θ_i' = (v_{i−1} / d_i) sin(θ_{i−1} − θ_i),   v_i = v_{i−1} cos(θ_{i−1} − θ_i),

where ``v0 = v cos φ`` is the speed of the car's rear axle (no axle slips
sideways).  The output is the whole state.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence

import jax.numpy as jnp

from ..common.errors import InputError
from ..common.validate import integer_at_least, positive
from ..model.systems import ControlSystem

MAX_TRAILERS = 20
"""Most trailers :func:`car_trailers` builds.

``G(q)`` is unrolled trailer by trailer, so the compiled program grows with
``n``: a short solve took 3 s at ``n = 10`` and 12 s at ``n = 20`` (two
cores, compilation included); at ``n = 100`` it did not compile in a minute.
"""


def trailers_harmonics(n: int) -> tuple[int, int]:
    """Default Fourier harmonics for ``n`` trailers.

    Enough coefficients in the steering input for the extended inverse's
    coordinating coefficients (the constants and the lowest steering
    coefficients, ``4 + n`` in all).
    """
    return (1, max(2, 1 + math.ceil(n / 2)))


def trailers_lam0(n: int) -> tuple[float, ...]:
    """Default ``λ0``: the car's (forward with a speed ripple), zero-padded for more harmonics."""
    from .car import CAR_LAM0

    h = trailers_harmonics(n)
    steer = list(CAR_LAM0[3:]) + [0.0] * (1 + 2 * h[1] - 5)
    return tuple(CAR_LAM0[:3]) + tuple(steer)


def car_trailers(
    n: int = 1, wheelbase: float = 1.0, lengths: Sequence[float] | float = 1.0
) -> ControlSystem:
    """The car with ``n`` trailers.

    Parameters
    ----------
    n : int
        Number of trailers, ``1 ≤ n ≤ MAX_TRAILERS``.  One object per set of arguments (cached).
    wheelbase : float
        The car's ``l > 0``.
    lengths : float or sequence of float
        ``d_i > 0``, hitch-to-axle length of each trailer.
    """
    n = integer_at_least(n, "n", 1)
    if n > MAX_TRAILERS:
        raise InputError(
            "n",
            f"at most {MAX_TRAILERS} trailers (G(q) is unrolled trailer by trailer and "
            "compilation time grows with n)",
            n,
        )
    wheelbase = positive(wheelbase, "wheelbase")
    if isinstance(lengths, int | float):
        lengths = (float(lengths),) * n
    lengths = tuple(positive(d, "lengths") for d in lengths)
    if len(lengths) != n:
        raise InputError("lengths", f"{n} trailer lengths", len(lengths))
    return _car_trailers(n, wheelbase, lengths)


@functools.lru_cache(maxsize=32)
def _car_trailers(n: int, wheelbase: float, lengths: tuple[float, ...]) -> ControlSystem:
    def G(q):
        th, ph = q[2], q[3]
        zero = jnp.zeros_like(th)
        cp = jnp.cos(ph)
        drive = [jnp.cos(th) * cp, jnp.sin(th) * cp, jnp.sin(ph) / wheelbase, zero]
        speed = cp  # v_i / v
        ahead = th
        for i in range(n):
            theta_i = q[4 + i]
            drive.append(speed * jnp.sin(ahead - theta_i) / lengths[i])
            speed = speed * jnp.cos(ahead - theta_i)
            ahead = theta_i
        steer = jnp.zeros(4 + n).at[3].set(1.0)
        return jnp.stack([jnp.stack(drive), steer], axis=1)

    names = ("x", "y", "theta", "phi") + tuple(f"theta{i + 1}" for i in range(n))
    plural = "trailer" if n == 1 else "trailers"
    return ControlSystem.from_functions(
        G,
        n_states=4 + n,
        name=f"car-trailers-{n}" if n > 1 else "car-trailer",
        state_names=names,
        input_names=("v", "w"),
        output_names=names,
        default_lam0=trailers_lam0(n),
        default_harmonics=trailers_harmonics(n),
        description=f"kinematic car with {n} {plural} (x, y, θ, φ, θ1…); inputs v, w",
        extras={
            "drawing": {"kind": "trailers", "wheelbase": wheelbase, "lengths": lengths},
            "default_inverse": "damped",
        },
    )
