"""What a motion does, at a glance: samples, largest values, path length, reversals.

Used by ``endoik solve --json`` (and ``--csv``) so that an unconstrained plan
that no vehicle can drive shows at once: ``max_abs`` of every state and input,
the path length of ``(x, y)`` and how often the speed changes sign.  The
trajectory is re-integrated from ``λ`` by the independent checker's DOP853 at
:func:`~endoik.planning.checker.sample_count` instants, on the system's own vector
fields (any system: the checker's integration takes ``G(q)`` as a function).
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from ..planning.checker import integrate, path_length, reversals, sample_count


def motion_report(system, basis, q0, lam, steps: int, state_names, input_names, transform=None):
    """``trajectory``, ``max_abs``, ``path_length`` and ``reversals`` of the plan ``λ``.

    ``transform`` (a chained-form car) maps the samples to the car's states and inputs.
    """
    t, q, u = integrate(_fields(system), basis, q0, lam, sample_count(steps))
    if transform is not None and np.all(np.isfinite(q)):
        motion = transform.car_motion(t, q, u)
        q, u = motion.states, motion.inputs
    finite = bool(np.all(np.isfinite(q)))
    max_abs = {
        str(n): (float(np.max(np.abs(x))) if finite else None)
        for n, x in list(zip(state_names, q.T, strict=True))
        + list(zip(input_names, u.T, strict=True))
    }
    return {
        "trajectory": {"t": t.tolist(), "q": _rows(q), "u": _rows(u)},
        "max_abs": max_abs,
        "path_length": path_length(q) if finite else None,
        "reversals": reversals(u[:, 0]),
    }


def _fields(system):
    """``G(q)`` of ``system`` as a NumPy array, compiled once, in double precision."""
    import jax

    from ..common.x64 import enable_x64

    enable_x64()
    G = jax.jit(system.vector_fields)
    return lambda q: np.asarray(G(q))


def _rows(a):
    return [[float(v) if np.isfinite(v) else None for v in row] for row in np.asarray(a)]


def write_csv(path, report: dict, state_names, input_names) -> Path:
    """Write ``t``, the states and the inputs of ``report["trajectory"]``, one row per instant."""
    path = Path(path)
    traj = report["trajectory"]
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t", *state_names, *input_names])
        for t, q, u in zip(traj["t"], traj["q"], traj["u"], strict=True):
            w.writerow([repr(t), *map(repr, q), *map(repr, u)])
    return path
