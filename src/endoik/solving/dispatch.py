"""How a call reaches the compiled programs: one run or a batch, the solver's array
leaves passed flat with its static part hashed once, the per-run numbers packed into
one transfer, and large batches split over threads."""

from __future__ import annotations

import functools
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace as _dc_replace

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ..common.compile import batch_chunk, batch_threads, jit, map_in_chunks
from ..common.identity import IdentityCache
from . import fused
from .implicit import is_traced
from .loop import run
from .solution import HISTORIES, Solution
from .status import Status

JOINED = HISTORIES[:4]  # joined stage after stage; the augmenting history only if kept

THREAD_MIN_BATCH = 1024
"""Batches at least this large are split over threads."""


def solve_flat(problem, solver, lam):
    """A flat batch (leading axis only): split over threads on a CPU, as NumPy arrays.

    Every thread solves an equal share (the last padded with copies of the
    last problem), so one compiled program serves them all.
    """
    kernel = fused.kernel_parts(problem, solver)
    if kernel is not None:
        return _unpack({"packed": fused.solve(problem, lam, kernel)}, solver, problem, lam)
    size = lam.shape[0]
    threads = (
        min(batch_threads(), size // (THREAD_MIN_BATCH // 2)) if size >= THREAD_MIN_BATCH else 1
    )
    if threads <= 1:
        return _solve_batch(problem, solver, lam)
    share = -(-size // threads)
    index = np.minimum(np.arange(threads * share), size - 1).reshape(threads, share)
    parts = [
        (_dc_replace(problem, q0=problem.q0[i], target=problem.target[i]), lam[i]) for i in index
    ]
    with ThreadPoolExecutor(threads) as pool:
        outs = list(pool.map(lambda a: _solve_batch(a[0], solver, a[1]), parts))
    return jax.tree_util.tree_map(lambda *xs: np.concatenate(xs)[:size], *outs)


_SCALARS = (
    "status",
    "iterations",
    "function_evaluations",
    "error",
    "measure",
    "min_rcond",
    "min_measure",
    "verified_error",
    "integration_error",
)
"""Per-run numbers returned packed in one array (one transfer instead of nine)."""


_INTEGERS = _SCALARS[:3]  # status, iterations, function_evaluations


def _pack(out: dict, record: bool) -> dict:
    """Inside ``jit``: the per-run numbers in one array, so that one transfer brings them.

    Without ``record`` everything a run returns (the scalars, ``λ``, ``K(λ)``
    and ``q(T)``) goes into ``"packed"``; with it, the scalars are packed and
    the histories and trajectory come as they are.
    """
    out = dict(out)
    scalars = jnp.stack([out.pop(k).astype(jnp.float64) for k in _SCALARS], axis=-1)
    if record:
        out["scalars"] = scalars
        return out
    lead = scalars.shape[:-1]
    parts = [scalars, out["lam"], out["endpoint"], out["states"].reshape(lead + (-1,))]
    return {"packed": jnp.concatenate(parts, axis=-1)}


def _split_packed(flat, problem, lam) -> tuple:
    """``(scalars, {lam, endpoint, states})`` of the rows :func:`_pack` wrote (views)."""
    p, r, n = lam.shape[-1], problem.target.shape[-1], problem.q0.shape[-1]
    a, b, c = len(_SCALARS), len(_SCALARS) + p, len(_SCALARS) + p + r
    states = flat[..., c : c + n].reshape(flat.shape[:-1] + (1, n))
    return flat[..., :a], dict(lam=flat[..., a:b], endpoint=flat[..., b:c], states=states)


@functools.lru_cache(maxsize=64)
def _empty_histories(lead: tuple, p: int) -> tuple:
    arrays = tuple(np.empty(lead + shape) for shape in ((0,), (0,), (0,), (0, p), (0, 0)))
    for x in arrays:
        x.flags.writeable = False  # shared by every solution without histories: read-only
    return arrays


def _no_histories(lead: tuple, p: int) -> dict:
    """The histories of runs that keep none: empty, of the batch shape ``lead``."""
    return dict(zip(HISTORIES, _empty_histories(lead, p), strict=True))


def _unpack(packed: dict, solver, problem, lam) -> dict:
    """NumPy arrays of :func:`_pack`'s output, histories restored (empty without ``record``)."""
    # np.asarray per array: a few µs each, where jax.device_get costs about 20.
    out = {k: np.asarray(v) for k, v in packed.items()}
    if "packed" in out:
        scalars, parts = _split_packed(out.pop("packed"), problem, lam)
        out.update(parts, **_no_histories(scalars.shape[:-1], lam.shape[-1]))
    else:
        scalars = out.pop("scalars")
    counts = scalars[..., : len(_INTEGERS)].astype(np.int64)
    for i, k in enumerate(_SCALARS):
        out[k] = counts[..., i] if i < len(_INTEGERS) else scalars[..., i]
    return out


class _Static:
    """The static part of a solver as a ``jit`` static argument, its hash computed once.

    ``jit`` hashes (and on a hit compares) its static arguments on every call;
    an equinox module hashes by flattening itself, a cost per solve.
    """

    __slots__ = ("tree", "treedef", "_hash")

    def __init__(self, tree, treedef):
        self.tree = tree
        self.treedef = treedef  # of the array leaves, passed as a flat tuple
        self._hash = hash(tree)

    def __hash__(self):
        return self._hash

    def __eq__(self, other):
        return self is other or (isinstance(other, _Static) and bool(self.tree == other.tree))


def _combine(leaves, static):
    return eqx.combine(jax.tree_util.tree_unflatten(static.treedef, leaves), static.tree)


def _run_batch(problem, leaves, static, lam0):
    solver = _combine(leaves, static)
    out = map_in_chunks(lambda p, lam: run(p, solver, lam), (problem, lam0), batch_chunk())
    return _pack(out, solver.record)


def _run_one(problem, leaves, static, lam0):
    solver = _combine(leaves, static)
    return _pack(run(problem, solver, lam0), solver.record)


_jit_one = jit(_run_one, static_argnums=(2,))


_jit_batch = jit(_run_batch, static_argnums=(2,))


_PARTITIONS = IdentityCache()


def solver_parts(solver):
    """``(array leaves, static rest)`` of the solver, kept while it lives (it is immutable).

    The leaves are a flat tuple of device arrays: ``jit`` then dispatches them
    without flattening a module on every call.  ``None`` for a solver holding
    tracers (it is being swept inside ``jit``).
    """
    return _PARTITIONS.get(solver, _partition)


def _partition(solver):
    dynamic, static = eqx.partition(solver, eqx.is_array)
    leaves, treedef = jax.tree_util.tree_flatten(dynamic)
    if is_traced(leaves):
        return None  # a setting swept inside jit: the traced solve
    # On the device once: not a transfer of every setting at every call.
    return tuple(jax.device_put(leaves)), _Static(static, treedef)


def fused_one(problem, solver, lam0):
    """One run on the fused CPU kernel as a :class:`~endoik.solving.solution.Solution`,
    built straight from the kernel's row; ``None`` where the kernel does not apply.

    The same fields as :func:`solve_one` followed by ``Solution.from_raw`` give,
    without the dictionaries between them (a single solve is mostly such Python).  A run
    that ends ``inaccurate`` with refinements allowed is left to :func:`solve_one` (it
    refines the integration; the exact map of the chained kernel never ends so).
    """
    kernel = fused.kernel_parts(problem, solver)
    if kernel is None:
        return None
    scalars, fields = _split_packed(fused.solve(problem, lam0, kernel)[0], problem, lam0)
    counts = scalars[: len(_INTEGERS)].astype(np.int64)
    if counts[0] == Status.INACCURATE and solver.refinements:
        return None
    # 0-d arrays, as _unpack's ``scalars[..., i]`` gives them.
    fields.update({k: scalars[..., i] for i, k in enumerate(_SCALARS) if i >= len(_INTEGERS)})
    fields.update(
        status_code=counts[..., 0],
        iterations=counts[..., 1],
        function_evaluations=counts[..., 2],
        refinements=0,
        **_no_histories((), lam0.shape[-1]),
    )
    return Solution.from_fields(fields, solver, problem)


def solve_one(problem, solver, lam0) -> dict:
    """One compiled run as NumPy arrays; the solver's array leaves are data, the rest static
    (:func:`fused_one` is the fused kernel's single run)."""
    return _unpack(_jit_one(problem, *solver_parts(solver), lam0), solver, problem, lam0)


def _solve_batch(problem, solver, lam0) -> dict:
    return _unpack(_jit_batch(problem, *solver_parts(solver), lam0), solver, problem, lam0)
