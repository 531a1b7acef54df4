"""One task of an atlas: solve a tile of grid points (initial states or targets) as one
vmapped batch.

:func:`solve_tile` is what a Dask worker runs.  It takes the sweep's JSON and a
task index and returns plain NumPy arrays, so it needs nothing but endoik on
the worker: no access to the store, which only the client writes.
"""

from __future__ import annotations

import numpy as np

from .build import solver_parts, to_solver
from .spec import AtlasSpec

QUANTITIES = (
    "status",
    "iterations",
    "function_evaluations",
    "error",
    "verified_error",
    "integration_error",
    "refinements",
    "min_measure",
    "min_rcond",
)
"""Per-point scalars kept in the atlas (and ``lam``, the final configuration)."""


def solve_tile(spec_json: str, setting: int, tile_row: int, tile_col: int) -> dict:
    """Solve every grid point of one tile for one setting.

    The tile is padded to the full tile shape by repeating its last point, so
    that every task of a sweep runs the same compiled batch; the padding is
    dropped from the result.

    Returns
    -------
    dict of arrays
        ``status`` (int8), ``iterations`` and ``function_evaluations`` (int32),
        ``error``, ``verified_error``, ``integration_error``, ``refinements``
        (int8: how often the integration refined itself),
        ``min_measure`` (the smallest ``|det E|``, ``|det J̄|`` or ``σ_min(J)``
        met along the run), ``min_rcond``, each of shape ``(rows, cols)``; and
        ``lam`` of shape ``(rows, cols, p)``.
    """
    from ...solving.problem import Problem
    from ...solving.solver import solve

    spec = AtlasSpec.from_json(spec_json)
    system, basis, integrator, solver, lam0 = solver_parts(spec_json, setting)
    rows, cols = spec.tile_slices(tile_row, tile_col)
    q0, targets = spec.states(rows, cols), spec.targets(rows, cols)
    shape = q0.shape[:2]
    q0, targets = q0.reshape(-1, q0.shape[-1]), targets.reshape(-1, targets.shape[-1])
    batch = spec.tile_shape[0] * spec.tile_shape[1]

    def padded(v, name):
        return to_solver(spec, np.concatenate([v, np.repeat(v[-1:], batch - len(v), axis=0)]), name)

    target = (
        padded(targets, "target")
        if spec.over_targets
        else to_solver(spec, np.asarray(spec.target), "target")
    )
    problem = Problem.create(
        system, padded(q0, "q0"), target=target, basis=basis, integrator=integrator
    )
    sol = solve(problem, solver, lam0)
    n = len(q0)
    out = {
        "status": sol.status_code[:n].astype(np.int8),
        "iterations": sol.iterations[:n].astype(np.int32),
        "function_evaluations": sol.function_evaluations[:n].astype(np.int32),
        "error": sol.error[:n],
        "verified_error": sol.verified_error[:n],
        "integration_error": sol.integration_error[:n],
        "refinements": sol.refinements[:n].astype(np.int8),
        "min_measure": sol.min_measure[:n],
        "min_rcond": sol.min_rcond[:n],
    }
    out = {k: np.asarray(v).reshape(shape) for k, v in out.items()}
    out["lam"] = np.asarray(sol.lam[:n]).reshape(shape + (-1,))
    return out
