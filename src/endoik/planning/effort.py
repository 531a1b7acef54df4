"""What a plan asks of its driver: the steering effort, the acceleration effort and how
often the steering rate changes direction, part by part (between changes of gear).

The first input is the drive speed ``v`` and the others steer (a car's or a trailer's
steering rate ``w``, a unicycle's turning rate ``ω``), the convention of every vehicle
the front end plans.  On samples ``t`` of the inputs ``u``:

* ``steering`` — ``∫ Σ_i u_i² dt`` over the steering inputs (``∫ w² dt`` for a car);
* ``acceleration`` — ``∫ (dv/dt)² dt``;
* ``sign_changes`` — per part (the intervals where ``v`` keeps its sign), the sign changes
  of each steering input beyond ``threshold`` times its bound (smaller values are
  taken as zero, so that noise about zero is not counted).

The integrals are by the trapezoidal rule on the samples (the checked trajectory's, or
the refinement's grid).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

ZERO_TOL = 0.01
"""The fraction of a steering input's bound below which its value counts as zero."""


class Effort(NamedTuple):
    """The effort of one motion.

    Attributes
    ----------
    steering : float
        ``∫ Σ u_i² dt`` over the steering inputs.
    acceleration : float
        ``∫ (dv/dt)² dt``.
    sign_changes : tuple of int
        The steering rate's sign changes in each part (the most over the steering inputs).
    """

    steering: float
    acceleration: float
    sign_changes: tuple[int, ...]

    @property
    def most_sign_changes(self) -> int:
        """The sign changes of the part that has most (0 for a motion without parts)."""
        return max(self.sign_changes, default=0)

    def to_dict(self) -> dict:
        return dict(
            steering=self.steering,
            acceleration=self.acceleration,
            sign_changes=list(self.sign_changes),
        )


def parts(v, eps: float = 1e-9) -> list[slice]:
    """The intervals of samples on which the speed ``v`` keeps its sign (samples where it is
    zero join the part they are in; a motion that never moves is one part)."""
    v = np.asarray(v, dtype=float)
    sign = np.sign(np.where(np.abs(v) > eps, v, 0.0))
    moving = np.flatnonzero(sign)
    if len(moving) == 0:
        return [slice(0, len(v))]
    cuts = moving[1:][sign[moving[1:]] != sign[moving[:-1]]]  # first sample of a new gear
    edges = [0, *cuts.tolist(), len(v)]
    return [slice(a, b) for a, b in zip(edges[:-1], edges[1:], strict=True)]


def sign_changes(x, floor: float) -> int:
    """Sign changes of ``x``, its values within ``floor`` of zero left out."""
    x = np.asarray(x, dtype=float)
    s = np.sign(np.where(np.abs(x) > floor, x, 0.0))
    s = s[s != 0]
    return int(np.sum(s[1:] != s[:-1]))


def effort(t, u, bounds: dict | None = None, names=None, threshold: float = ZERO_TOL) -> Effort:
    """The :class:`Effort` of inputs ``u (N, m)`` sampled at ``t (N,)``.

    ``bounds`` (``name: (low, high)``) with the input ``names`` scale the floor of each
    steering input's sign changes (``threshold`` times its largest bound); an input
    without a bound uses its largest magnitude on the motion.
    """
    t, u = np.asarray(t, dtype=float), np.asarray(u, dtype=float)
    if u.ndim != 2 or len(t) != len(u):
        raise ValueError(f"u must be (N, m) with N = len(t) = {len(t)}; got {u.shape}")
    steer = u[:, 1:]
    steering = float(np.trapezoid(np.sum(steer * steer, axis=1), t)) if len(t) > 1 else 0.0
    a = np.gradient(u[:, 0], t) if len(t) > 1 else np.zeros(len(t))
    acceleration = float(np.trapezoid(a * a, t)) if len(t) > 1 else 0.0
    bounds, names = bounds or {}, list(names or [])
    floors = []
    for i in range(1, u.shape[1]):
        bound = bounds.get(names[i]) if i < len(names) else None
        scale = max(abs(b) for b in bound) if bound else float(np.max(np.abs(u[:, i]), initial=0))
        floors.append(threshold * scale)
    changes = tuple(
        max((sign_changes(u[p, i + 1], f) for i, f in enumerate(floors)), default=0)
        for p in parts(u[:, 0])
    )
    return Effort(steering, acceleration, changes)


def plan_effort(plan) -> Effort | None:
    """The :class:`Effort` of a plan's checked trajectory (``None`` without one)."""
    c = plan.check
    if c is None or c.t is None or len(c.t) == 0:
        return None
    return effort(c.t, c.u, plan.scene.bounds, plan.scene.vehicle.system.input_names)
