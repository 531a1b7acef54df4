"""Runs that end ``inaccurate`` solved again on a refined integrator, stage by stage,
their histories joined."""

from __future__ import annotations

from dataclasses import replace as _dc_replace

import numpy as np

from .dispatch import JOINED, solve_flat, solve_one
from .status import Status


def solve_refining(problem, solver, lam, *, single: bool, first: dict | None = None) -> dict:
    """Solve a flat batch; re-solve the ``inaccurate`` runs with a refined integrator.

    ``single``: ``problem`` is unbatched and ``lam`` is one row (shape ``(1, p)``);
    the results still carry a leading axis of length 1.  ``first``: the first
    stage's results, if they are known already.

    Each stage continues from the λ the last one reached, on the refined
    integrator (twice the RK4 steps), until every run is decided or
    ``solver.refinements`` stages are spent.  The runs' histories are joined
    stage after stage; ``refinements`` counts the stages each run took.  A
    refined batch trajectory is sampled back onto the first stage's grid (its
    nodes are nodes of every refined grid); a single run keeps the finest.
    """
    raw = _solve_stage(problem, solver, lam, single) if first is None else first
    raw["refinements"] = np.zeros(lam.shape[0], np.int32)
    stage = problem
    for level in range(1, solver.refinements + 1):
        todo = np.flatnonzero(raw["status"] == Status.INACCURATE)
        if todo.size == 0:
            break
        if level == 1:
            raw = {k: np.array(v) for k, v in raw.items()}  # writable copies
        stage = _dc_replace(stage, integrator=stage.integrator.refined())
        part = (
            stage
            if single
            else _dc_replace(stage, q0=problem.q0[todo], target=problem.target[todo])
        )
        more = _solve_stage(part, solver, raw["lam"][todo], single)
        _merge_stage(raw, more, todo, level, single)
    return raw


def _solve_stage(problem, solver, lam, single: bool) -> dict:
    if single:
        return {k: v[None] for k, v in solve_one(problem, solver, lam[0]).items()}
    return solve_flat(problem, solver, lam)


_LATEST = ("lam", "status", "error", "endpoint", "measure", "verified_error", "integration_error")


def _merge_stage(raw: dict, more: dict, todo, level: int, single: bool) -> None:
    """Fold a refinement stage's results for the runs ``todo`` into ``raw`` (in place)."""
    k0 = raw["iterations"][todo]
    for name in _LATEST:
        raw[name][todo] = more[name]
    raw["refinements"][todo] = level
    raw["iterations"][todo] = k0 + more["iterations"]
    raw["function_evaluations"][todo] += more["function_evaluations"]
    raw["min_rcond"][todo] = np.minimum(raw["min_rcond"][todo], more["min_rcond"])
    raw["min_measure"][todo] = np.minimum(raw["min_measure"][todo], more["min_measure"])
    names = JOINED + (("augmenting_history",) if raw["augmenting_history"].shape[-1] else ())
    L = raw["error_history"].shape[1]
    if L:
        # Entry 0 of a stage repeats the λ the last stage ended at: drop it.
        dest = k0[:, None] + np.arange(1, L)[None]
        rows = np.broadcast_to(todo[:, None], dest.shape)
        keep = dest < L
        for name in names:
            raw[name][rows[keep], dest[keep]] = more[name][:, 1:][keep]
    if single:
        for name in ("time", "states", "inputs"):
            if name in more:
                raw[name] = more[name]
    else:
        stride = 2**level if "time" in raw else None
        raw["states"][todo] = more["states"][:, ::stride] if stride else more["states"]
        if "inputs" in raw:
            raw["inputs"][todo] = more["inputs"][:, ::stride]
