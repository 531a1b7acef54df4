"""A plan as plain values: the JSON of ``endoik plan`` (world coordinates)."""

from __future__ import annotations

import numpy as np


def basis_dict(basis) -> dict | None:
    """The plan's basis as data.

    ``segments`` rebuilds ``u(t) = P(t) λ`` from the JSON alone: on segment ``j``
    (``durations[j]`` long, from ``t_j``) input ``i`` is
    ``Σ_k λ_ijk sin(k π (t − t_j)/Δ_j)``, ``k = 1..harmonics[i]``, the coefficients
    input by input, segment by segment.  ``fourier`` is eq. (27) with ``harmonics`` on
    ``[0, T]``; with ``rest`` its coefficients are on a null-space basis of the end
    conditions (not given here).
    """
    from ..model.bases import FourierBasis, SegmentBasis

    if basis is None:
        return None
    if isinstance(basis, SegmentBasis):
        return dict(
            kind="segments", durations=list(basis.durations), harmonics=list(basis.harmonics)
        )
    base = getattr(basis, "base", basis)
    if isinstance(base, FourierBasis):
        return dict(
            kind="fourier", harmonics=list(base.harmonics), T=base.T, rest=base is not basis
        )
    return dict(kind=type(basis).__name__, T=basis.T)


def plan_dict(plan, samples: bool = True) -> dict:
    """The keys of ``endoik plan --json`` (see docs/guides/planning.md)."""
    from .effort import plan_effort

    scene, c = plan.scene, plan.check
    s = scene.vehicle.system
    effort = plan_effort(plan)
    out = {
        "scene": scene.name,
        "system": scene.vehicle.name,
        "status": plan.status.label,
        "message": plan.message,
        "worst_constraint": None if c is None else c.worst,
        "method": plan.method,
        "iterations": plan.iterations,
        "error": None if c is None else c.goal_error,
        "tol": scene.tol,
        "wall_seconds": plan.wall_seconds,
        "compile_seconds": plan.compile_seconds,
        "max_violation": {} if c is None else c.max_violation,
        "min_clearance": None if c is None else c.min_clearance,
        "path_length": None if c is None else c.path_length,
        "reversals": None if c is None else c.reversals,
        "effort": None if effort is None else effort.to_dict(),
        "bounds": {k: list(v) for k, v in scene.bounds.items()},
        "T": plan.T,
        "T_requested": scene.T,
        "rest": scene.rest,
        "basis": basis_dict(plan.basis),
        "lam": None if plan.lam is None else np.asarray(plan.lam).tolist(),
        "seed": None if plan.seed is None else np.asarray(plan.seed).tolist(),
        "front_end": plan.search,
        "state_names": list(s.state_names),
        "input_names": list(s.input_names),
        "origin": list(scene.origin),
        "start": scene.to_world(scene.start).tolist(),
        "goal": scene.to_world(scene.goal).tolist(),
        "pieces": len(scene.obstacles),
        "dropped": list(scene.dropped),
    }
    if plan.reach is not None:
        out["manipulator"] = plan.reach.to_dict()
        out["system"] = out["manipulator"]["system"]
    if samples and c is not None:
        out["trajectory"] = {
            "t": c.t.tolist(),
            "q": scene.to_world(c.q).tolist(),
            "u": c.u.tolist(),
        }
    if samples and plan.path is not None:
        out["front_end_path"] = scene.to_world(plan.path.poses).tolist()
    return out
