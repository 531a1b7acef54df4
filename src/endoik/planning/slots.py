"""Parallel-parking slots of any length: the built-in ``parallel-parking`` with its car ahead
moved, the family of scenes that the parking benchmarks and tests plan."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .geometry import box


def parallel_slot(ratio: float, base=None):
    """The built-in parallel parking with a slot ``ratio`` car lengths long.

    The parked car ahead is moved to end the slot, the goal is in the slot's middle and
    the start ``0.8`` beyond its end; the final time is left free.  ``base`` is the
    scene to change (default: the built-in ``parallel-parking``); it is planned in its
    start's frame, so the new poses are written in that frame too.
    """
    from ..common.errors import InputError
    from .scene import load_scene

    ratio = float(ratio)
    if not np.isfinite(ratio) or ratio <= 1.0:
        raise InputError("ratio", "a slot longer than the car (ratio > 1)", ratio)
    base = load_scene("parallel-parking") if base is None else base
    car = base.vehicle.bodies[0]
    L = car.length
    slot = ratio * L
    o = np.asarray(base.origin)
    behind, ahead, *rest = base.obstacles
    front = box(np.array([slot + 0.5 * L, 1.1]) - o, (L, car.width), 0.0, ahead.name)
    goal, start = base.to_world(base.goal), base.to_world(base.start)
    goal[0] = 0.5 * slot - (0.5 * L - car.rear_overhang)
    start[0] = slot + 0.8
    goal[:2] -= o
    start[:2] -= o
    return replace(base, obstacles=(behind, front, *rest), goal=goal, start=start, T=None)
