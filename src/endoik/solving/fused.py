"""The fused CPU solve: the exact chained map with the closed-form inverse, outside XLA.

For the chained form (16) evaluated by :class:`~endoik.model.exact.Exact`, the
closed-form extended inverse (26) of the coefficient-scaling map (19) and
Euler steps of (10), every piece of an iteration is a short closed formula:
the end point and its Jacobian are a polynomial contracted with a few dozen
quadrature nodes, ``E = J F`` is ``r × r`` and ``F`` is sparse.  Case A of the
paper is a few thousand flops, while XLA's CPU runtime, which runs a program
kernel by kernel, spends far longer launching the kernels of its two
iterations (the benchmarks time both paths).  Here the
whole loop is one compiled function (numba, :mod:`endoik.solving.fused_kernel`)
that releases the GIL, so a batch is split over threads.

It runs the iteration of :func:`endoik.solving.loop.run` without histories:
the same stopping tests in the same order, the same statuses, measures,
evaluation counts and verification.  :func:`endoik.solve` takes this path by
itself where :func:`kernel_parts` applies (``JacobianIK(fused=False)`` turns it
off); any other problem runs in XLA.  The results agree with the XLA program
to round-off, not bit for bit: XLA orders the sums of its matrix products its
own way.  ``tests/test_fused.py`` checks equal statuses, iteration and
evaluation counts and ``λ`` within 1e-9 relative (more where ``E`` was nearly
singular) against the XLA program, and the benchmarks time both paths in the
same run.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor, wait
from dataclasses import dataclass
from threading import Event

import numpy as np

from ..common.identity import IdentityCache

_SCALARS = 9  # the per-run numbers of dispatch._pack, first in each row
CHUNK = 4096
"""Problems per kernel call in a batch: a few milliseconds, so that Ctrl-C is prompt."""


@dataclass(frozen=True)
class Kernel:
    """A fused loop for one kind of problem.

    Attributes
    ----------
    run : callable
        ``run(q0, target, lam, out)`` on rows (C-contiguous float64), releasing the GIL:
        writes the packed row of :func:`endoik.solving.dispatch._pack` of each problem.
    n, r, width : int
        The widths of ``q0`` and ``target``; ``width``, the row after the nine scalars
        (``λ``, ``K(λ)``, the state at ``T``).
    """

    run: Callable
    n: int
    r: int
    width: int


def kernel_parts(problem, solver) -> Kernel | None:
    """The fused :class:`Kernel` for ``problem`` and ``solver``; ``None`` where no fused
    kernel solves them as the XLA program would.

    The kernel here applies to the exact map of a chained form with the identity output,
    the closed-form extended inverse of
    :class:`~endoik.inverses.augmenting.CoefficientScaling`, the fixed Euler
    step and no histories (``record=False``), on the CPU backend.  A system may bring a
    kernel of its own: ``extras["fused"]``, called as ``fused(problem, solver)`` (a
    mobile manipulator's, :mod:`endoik.manipulators.fused`).
    """
    if not solver.fused or solver.record or not _on_cpu():
        return None
    own = problem.system.extras.get("fused")
    if own is not None:
        return own(problem, solver)
    rule = _problem_parts(problem.system, problem.basis, problem.integrator)
    settings = None if rule is None else _solver_parts(solver)
    if settings is None:
        return None
    r, q = settings[0][0], settings[0][2]  # coordinating and quotient coefficients
    if r != problem.system.n_outputs or r + q != problem.basis.size:
        return None  # a map built for another basis or task space: XLA says what is wrong
    flat, dims = rule
    inv, params = settings
    solve_batch = _kernel()
    n = problem.system.n_states

    def run(q0, target, lam, out):
        solve_batch(q0, target, lam, flat, dims, inv, params, out)

    return Kernel(run, n, n, problem.basis.size + 2 * n)


@functools.cache
def _on_cpu() -> bool:
    import jax

    return jax.default_backend() == "cpu"


@functools.lru_cache(maxsize=64)
def _problem_parts(system, basis, integrator):
    """``(rule, dims)`` of the kernel for this problem, or ``None`` if it does not apply."""
    from ..model import systems
    from ..model.exact import CHAINED, Exact, quadrature_rule

    if not (
        isinstance(integrator, Exact)
        and system.structure == CHAINED
        and system.n_inputs == 2
        and system.output is systems.identity_output
    ):
        return None
    rule = quadrature_rule(basis, system.n_states)
    flat = np.concatenate([rule.dphi.T.ravel(), rule.phi1_T, rule.wpsi.T.ravel()])
    p1, p2 = basis.sizes
    return flat, np.array([system.n_states, p1, p2, rule.nodes], dtype=np.int64)


_SOLVERS = IdentityCache()


def _solver_parts(solver):
    """``(inv, params)`` of the kernel for this solver (kept while it lives), or ``None``."""
    return _SOLVERS.get(solver, _build_solver_parts)


def _build_solver_parts(solver):
    from ..inverses.augmenting import CoefficientScaling
    from ..inverses.right import ClosedFormExtendedInverse
    from .stepping import FixedStep

    inverse, step = solver.inverse, solver.step_rule
    H = getattr(inverse, "augmenting_map", None)
    if not (
        type(inverse) is ClosedFormExtendedInverse
        and type(H) is CoefficientScaling
        and type(step) is FixedStep
    ):
        return None
    column = {c: j for j, c in enumerate(H.coordinating)}
    columns = [column[c] for c in H.scale_by]
    # F's entries column by column, rows increasing: (row, quotient index or -1).
    entries = [
        sorted([(c, -1)] + [(row, i) for i, row in enumerate(H.quotient) if columns[i] == j])
        for j, c in enumerate(H.coordinating)
    ]
    pointers = np.cumsum([0] + [len(e) for e in entries])
    flat = [entry for column_entries in entries for entry in column_entries]
    inv = np.array(
        [len(H.coordinating), solver.max_iter, len(H.quotient)]
        + list(H.coordinating)
        + list(H.quotient)
        + columns
        + list(H.scale_by)
        + list(pointers)
        + [row for row, _ in flat]
        + [i for _, i in flat],
        dtype=np.int64,
    )
    numbers = (step.gamma, solver.tol, solver.singular_rcond, solver.divergence, H.eps)
    return inv, np.array([float(v) for v in numbers])


@functools.cache
def _kernel():
    """The compiled batch loop (numba is imported here, on the first fused solve)."""
    from .fused_kernel import SCALARS, solve_batch

    assert SCALARS == _SCALARS
    return solve_batch


def _rows(x, width: int) -> np.ndarray:
    """``x`` as a writable C-contiguous float64 array of rows of ``width`` (no copy if it
    is one).  One array type for every call: numba compiles the kernel once for each
    combination of types it meets (a read-only view, such as a row of a broadcast
    ``q0``, would be another)."""
    flags = x.flags if type(x) is np.ndarray else None
    if flags is None or x.dtype != np.float64 or not (flags.c_contiguous and flags.writeable):
        x = np.array(x, dtype=np.float64, order="C")
    return x.reshape(-1, width)


def solve(problem, lam, kernel: Kernel) -> np.ndarray:
    """Solve the flat batch ``problem`` (rows of ``q0``/``target``) from the rows of ``lam``,
    with the :func:`kernel_parts` ``kernel``.

    Returns the packed rows of :func:`endoik.solving.dispatch._pack` (one row
    for an unbatched problem).  Large batches are split over
    :func:`~endoik.common.compile.batch_threads` threads in chunks of :data:`CHUNK`.
    """
    p = lam.shape[-1]
    q0, target, lam = (
        _rows(x, width)
        for x, width in ((problem.q0, kernel.n), (problem.target, kernel.r), (lam, p))
    )
    if q0.shape[0] != target.shape[0]:  # one target for many starts, or the other way
        size = max(q0.shape[0], target.shape[0])
        q0, target = (_rows(np.broadcast_to(x, (size, x.shape[1])), x.shape[1])
                      for x in (q0, target))  # fmt: skip
    if lam.shape[0] != q0.shape[0]:
        lam = _rows(np.broadcast_to(lam, (q0.shape[0], p)), p)
    out = np.empty((q0.shape[0], _SCALARS + kernel.width))
    if q0.shape[0] <= CHUNK:
        kernel.run(q0, target, lam, out)
        return out
    from ..common.compile import batch_threads

    starts = range(0, q0.shape[0], CHUNK)
    threads = max(1, min(batch_threads(), len(starts)))
    cancel = Event()

    def chunk(start):
        if not cancel.is_set():
            end = start + CHUNK
            kernel.run(q0[start:end], target[start:end], lam[start:end], out[start:end])

    if threads == 1:
        for start in starts:  # Ctrl-C is seen between chunks
            chunk(start)
        return out
    futures = [_pool(threads).submit(chunk, start) for start in starts]
    try:
        for future in futures:
            future.result()
    except BaseException:  # Ctrl-C: the chunks not started are dropped, the running ones end
        cancel.set()
        for future in futures:
            future.cancel()
        wait(futures)
        raise
    return out


@functools.lru_cache(maxsize=4)
def _pool(threads: int) -> ThreadPoolExecutor:
    """The threads of the batches, started on the first large batch and kept."""
    return ThreadPoolExecutor(threads, thread_name_prefix="endoik-fused")
