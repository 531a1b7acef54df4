"""A front-end path as an endogenous configuration: the basis, the seed ``λ0`` and a reference.

The path's forward and reverse parts become the segments of a
:class:`~endoik.model.bases.SegmentBasis` (controls at rest at every change of
gear).  Segment ``j`` of length ``s_j`` is driven in a nominal duration
``Δ_j`` along the sine speed profile ``v = ±(π s_j / 2Δ_j) sin(π τ)``,
``τ = (t − t_j)/Δ_j``, whose arc length ``s_j (1 − cos π τ)/2`` gives the
reference pose at every instant of the integration grid.  That profile is
exactly the first function of the segment's speed block, so the seed's speed
is one coefficient per segment; the steering input's coefficients are fitted by
least squares to the reference of the state it drives (the steering angle
``φ = atan(L κ)`` of a car, the heading of a unicycle), through the running
integrals of its basis functions.  The number of segments follows from the
path's gear changes and the number of steering harmonics from its changes of
curvature, never from the scene.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model.bases import SegmentBasis


@dataclass(frozen=True)
class Seed:
    """What the refinement starts from.

    Attributes
    ----------
    basis : SegmentBasis
    lam : ndarray
        ``λ0``.
    steps : int
        RK4 steps on ``[0, T]``.
    reference : ndarray (steps + 1, n)
        The path's state at each grid instant (the seed's target while it is fitted).
    goal : ndarray
        The goal with its heading unwrapped to the path's end (``θ ± 2πk``).
    """

    basis: SegmentBasis
    lam: np.ndarray
    steps: int
    reference: np.ndarray
    goal: np.ndarray


def harmonics_for(path, vehicle) -> tuple[int, ...]:
    """Speed and steering harmonics per segment from the path's curvature changes."""
    changes = []
    for seg in path.segments():
        k = path.curvatures[seg][:-1] if seg.stop - seg.start > 1 else path.curvatures[seg]
        changes.append(int(np.sum(np.abs(np.diff(k)) > 1e-6)))
    steer = int(np.clip(3 + 2 * max(changes, default=0), 4, 10))
    return vehicle.seed_harmonics(3, steer)


def seed_from_path(path, vehicle, start, goal, settings) -> Seed:
    """The :class:`Seed` of a front-end path for ``vehicle`` from ``start`` (full state), with
    the timing of ``settings`` (:class:`~endoik.planning.settings.SeedSettings`)."""
    segs = path.segments()
    lengths = [
        float(np.sum(np.linalg.norm(np.diff(path.poses[s, :2], axis=0), axis=1))) for s in segs
    ]
    harmonics = harmonics_for(path, vehicle)
    durations, steps = nominal_timing(lengths, max(harmonics), settings)
    basis = SegmentBasis(durations, harmonics)
    t = np.linspace(0.0, basis.T, steps + 1)
    ref = _reference(path, segs, lengths, basis, t, vehicle, start)
    k = vehicle.steering_state
    if k is None:
        lam = _fit_inputs(vehicle, basis, t, ref)
    else:
        lam = np.zeros(basis.size)
        for j, seg in enumerate(segs):
            speed = path.directions[seg.start] * math.pi * lengths[j] / (2 * durations[j])
            lam[basis.segment_index(0, j).start] = speed
        lam[basis.offset(1) :] = _fit_integral(basis, t, ref[:, k] - start[k])
    goal = np.array(goal, dtype=float)
    turns = 2 * math.pi * round((path.poses[-1, 2] - goal[2]) / (2 * math.pi))
    goal[list(vehicle.pose_states[2:])] += turns  # every heading the path carries
    return Seed(basis, lam, steps, ref, goal)


def nominal_timing(lengths, harmonic: int, settings) -> tuple[list[float], int]:
    """Segment durations at the nominal speed and the RK4 steps, with every joint on the grid
    (each duration a whole number of steps: the controls' kinks fall on grid points, where
    RK4 keeps its order), and ``settings.steps_per_half_wave`` steps per half-wave of the
    fastest function (``harmonic``) of the shortest segment."""
    S = settings
    durations = [max(S.min_duration, math.pi * L / (2.0 * S.nominal_speed)) for L in lengths]
    h = min(S.spacing / S.nominal_speed, min(durations) / (S.steps_per_half_wave * harmonic))
    counts = [max(4, math.ceil(d / h)) for d in durations]
    while sum(counts) > S.steps[1]:
        h *= 1.25
        counts = [max(4, math.ceil(d / h)) for d in durations]
    if sum(counts) < S.steps[0]:
        f = S.steps[0] / sum(counts)
        h /= f
        counts = [math.ceil(c * f) for c in counts]
    return [c * h for c in counts], int(sum(counts))


def _reference(path, segs, lengths, basis, t, vehicle, start) -> np.ndarray:
    """The path's state at the instants ``t`` of the nominal timing."""
    ref = np.tile(np.asarray(start, dtype=float), (len(t), 1))
    edges = basis.edges
    for j, seg in enumerate(segs):
        P = path.poses[seg]
        s_nodes = np.concatenate(
            [[0.0], np.cumsum(np.linalg.norm(np.diff(P[:, :2], axis=0), axis=1))]
        )
        kappa = path.curvatures[seg.start : seg.stop - 1]
        inside = (t >= edges[j]) & (t <= edges[j + 1])
        tau = (t[inside] - edges[j]) / basis.durations[j]
        s = lengths[j] * 0.5 * (1.0 - np.cos(math.pi * tau))
        for c, col in enumerate(vehicle.pose_states):  # (x, y, θ) and the trailers' headings
            ref[inside, col] = np.interp(s, s_nodes, P[:, c])
        if len(kappa):
            mids = 0.5 * (s_nodes[:-1] + s_nodes[1:])
            steering = vehicle.steering_of(np.interp(s, mids, kappa))
            if steering is not None:  # a vehicle that steers: its angle along the arcs
                ref[inside, vehicle.steering_state] = steering
    return ref


def _fit_inputs(vehicle, basis, t, ref, ridge: float = 1e-9) -> np.ndarray:
    """Coefficients whose controls fit, in least squares on ``t``, the inputs that drive the
    reference: ``u(t) = G(q_ref)⁺ q_ref'(t)`` (the rates by central differences)."""
    import jax

    rates = np.gradient(ref, t, axis=0)
    G = np.asarray(jax.vmap(vehicle.system.vector_fields)(ref), dtype=float)  # (N, n, m)
    u = np.einsum("nij,nj->ni", np.linalg.pinv(G), rates)  # (N, m)
    return _ridge_fit(basis.matrix(t).reshape(-1, basis.size), u.ravel(), ridge)


def _fit_integral(basis, t, target, ridge: float = 1e-6) -> np.ndarray:
    """Coefficients of the second input whose running integral fits ``target`` on ``t``."""
    P = basis.matrix(t)[:, 1, basis.offset(1) :]  # (N, p1)
    h = np.diff(t)[:, None]
    integral = np.concatenate(
        [np.zeros((1, P.shape[1])), np.cumsum(0.5 * h * (P[1:] + P[:-1]), axis=0)]
    )
    return _ridge_fit(integral, target, ridge)


def _ridge_fit(X, y, ridge: float) -> np.ndarray:
    """``argmin ‖X c − y‖² + ρ ‖c‖²`` with ``ρ = ridge · tr(XᵀX)/p`` (scale-free damping)."""
    A = X.T @ X
    A += ridge * np.trace(A) / A.shape[0] * np.eye(A.shape[0])
    return np.linalg.solve(A, X.T @ y)
