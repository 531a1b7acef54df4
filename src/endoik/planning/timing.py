"""Free final time: the shortest timing of a plan's path within the speed-like bounds.

For a driftless system, running segment ``j`` of a
:class:`~endoik.model.bases.SegmentBasis` plan ``α_j`` times faster
(durations ``Δ_j/α_j``, coefficients ``α_j λ``) drives exactly the same path:
inputs and speeds scale by ``α_j``, accelerations by ``α_j²``, states not at
all (:meth:`Vehicle.time_exponent`).  The controls are zero at every joint,
so segments scale independently.  The largest ``α_j`` that keeps every such
bound of the segment (with :attr:`~endoik.planning.settings.TimingSettings.safety` of
room) gives the shortest timing
of the path; a horizon ``T`` the scene asks for is met by slowing every
segment by one more factor when the shortest is shorter (else the bounds
cannot all hold at that ``T``, and the slower factor is still applied).
"""

from __future__ import annotations

import numpy as np


def scalable_bounds(vehicle, bounds: dict) -> dict:
    """The bounds that time scaling can meet: on inputs, speeds and accelerations, with
    ``low < 0 < high`` (a bound away from zero is no matter of speed)."""
    return {k: v for k, v in bounds.items() if vehicle.time_exponent(k) > 0 and v[0] < 0 < v[1]}


def segment_rates(vehicle, basis, q_of_t, lam, names, samples: int) -> np.ndarray:
    """``(segments, len(names))``: the largest ``|value| / bound`` ratio, each sign apart,
    of each named quantity on each segment (``samples`` intervals each); ``q_of_t(t)``
    gives the states."""
    out = np.zeros((len(basis.durations), len(names)))
    for j, (a, b) in enumerate(zip(basis.edges[:-1], basis.edges[1:], strict=True)):
        t = np.linspace(a, b, samples + 1)
        q = q_of_t(t)
        u = basis.matrix(t) @ lam
        motion = np.asarray(vehicle.motion(q, u, (b - a) / samples))
        s = vehicle.system
        for c, (name, (lo, hi)) in enumerate(names.items()):
            if name in s.input_names:
                x = u[:, s.input_names.index(name)]
            else:
                x = motion[:, vehicle.motion_names.index(name)]
            out[j, c] = max(np.max(x) / hi, np.max(-x) / -lo, 0.0)
    return out


def shortest_factors(vehicle, basis, q_of_t, lam, bounds: dict, settings) -> np.ndarray:
    """The factor ``α_j`` of each segment at which its quantities just meet their bounds,
    with the room and samples of ``settings`` (:class:`~.settings.TimingSettings`)."""
    names = scalable_bounds(vehicle, bounds)
    if not names:
        return np.ones(len(basis.durations))
    rates = segment_rates(vehicle, basis, q_of_t, lam, names, settings.samples_per_segment)
    exps = np.array([vehicle.time_exponent(k) for k in names])
    room = settings.safety
    with np.errstate(divide="ignore"):
        limits = np.where(rates > 0, (room / np.maximum(rates, 1e-300)) ** (1.0 / exps), np.inf)
    alpha = limits.min(axis=1)
    return np.where(np.isfinite(alpha), alpha, 1.0)


def retime(basis, lam, alpha, T=None):
    """``(basis, λ)`` of the plan with segment ``j`` run ``α_j`` times faster, all slowed by one
    more factor to last ``T`` when given."""
    alpha = np.asarray(alpha, dtype=float)
    if T is not None:
        alpha = alpha * (float(np.sum(np.asarray(basis.durations) / alpha)) / T)
    return basis.scaled(alpha), basis.scale_coefficients(lam, alpha)
