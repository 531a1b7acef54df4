"""The Jacobian inverse kinematics algorithm: the continuation method, eq. (10).

The flow ``dλ/dθ = −γ J#(λ) (K(λ) − y_d)`` is discretised by one explicit
Euler step per iteration::

    λ_{k+1} = λ_k − γ J#(λ_k) e(λ_k),    e = K(λ) − y_d,

until ``‖e‖₂ < tol``.  A run is ``converged`` only when the end point
re-integrated by the refined integrator is within ``tol`` too (see
:func:`solve`: the integration refines itself when it is not).  Each iteration
costs one fused pass of the state and
sensitivity equations: the end point computed with the Jacobian at ``λ_{k+1}``
is the error used by the next iteration, so nothing is integrated twice.  The
whole loop is one ``lax.while_loop`` inside ``jit``; batches run under ``vmap``.
"""

from __future__ import annotations

import weakref
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace as _dc_replace

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ..common.compile import batch_chunk, batch_threads, jit, map_in_chunks
from ..common.errors import InputError, SolveError
from ..common.validate import integer_at_least, iteration_limit, number_leaf, positive, tolerance
from ..common.x64 import enable_x64
from ..inverses.right import ExtendedRightInverse, RightInverse
from ..model.kinematics import endpoint_and_jacobian, trajectory, verified_endpoint
from .continuation import Direction, Move, continuation
from .implicit import attach_derivative, is_traced, project_to_leaf
from .problem import Problem
from .solution import HISTORIES, Solution
from .status import Status
from .stepping import FixedStep, StepRule


class JacobianIK(eqx.Module):
    """Settings of the continuation method (10).

    An equinox module: ``gamma``, ``tol``, ``singular_rcond``,
    ``divergence`` and the numbers inside ``inverse`` and ``step`` (``ε``,
    ``δ``, …) are array leaves, so a sweep over them reuses one compiled
    program; ``max_iter``, ``record``, ``max_history`` and ``refinements``
    are static (they shape the program).

    Parameters
    ----------
    inverse : RightInverse
        One of :mod:`endoik.inverses.right`, or your own subclass of
        :class:`~endoik.inverses.right.RightInverse` (the algorithm is named after it).
    gamma : float
        The decay rate ``γ > 0`` of eq. (9); the Euler step length.
    tol : float
        Stop when ``‖e‖₂ < tol``.
    max_iter : int
        Iteration limit (status ``max_iterations``).
    singular_rcond : float
        Status ``singular`` when the inverted matrix's reciprocal condition
        estimate falls below this.
    divergence : float
        Status ``diverged`` when ``‖e‖ > divergence · max(‖e_0‖, 1)``.
    record : bool
        Keep per-iteration histories and the final trajectory.
    step : StepRule or None
        How far to move along ``−J# e`` each iteration (:mod:`endoik.solving.stepping`):
        ``None`` (default) is the fixed Euler step ``FixedStep(gamma)``; an
        ``AdaptiveStep()`` searches the length from 1 (``gamma`` is then unused).
    max_history : int
        The histories keep the first ``min(max_iter, max_history) + 1``
        iterates, so that memory does not grow with ``max_iter``
        (:attr:`~endoik.solving.solution.Solution.history_truncated` says when entries
        were dropped).
    refinements : int
        How many times the integration may refine itself (:meth:`RK4.refined`
        doubles the steps) when the discrete problem converged but the end
        point re-integrated by the refined integrator misses ``tol``; the
        iteration then goes on from the λ reached, with the same ``max_iter``
        for each stage.  A run that still misses ends ``inaccurate``.
    """

    inverse: RightInverse
    gamma: float = 0.2
    tol: float = 1e-6
    max_iter: int = eqx.field(static=True, default=1000)
    singular_rcond: float = 1e-13
    divergence: float = 1e6
    record: bool = eqx.field(static=True, default=True)
    step: StepRule | None = None
    max_history: int = eqx.field(static=True, default=4096)
    refinements: int = eqx.field(static=True, default=4)

    def __post_init__(self):
        if not isinstance(self.inverse, RightInverse):
            raise InputError(
                "inverse", "a RightInverse (Pseudoinverse(), ExtendedInverse(H), ...)", self.inverse
            )
        if self.step is not None and not isinstance(self.step, StepRule):
            raise InputError("step", "a step rule such as AdaptiveStep() or None", self.step)
        self.gamma = number_leaf(self.gamma, positive, "gamma")
        self.tol = number_leaf(self.tol, tolerance, "tol")
        self.singular_rcond = number_leaf(self.singular_rcond, positive, "singular_rcond")
        self.divergence = number_leaf(self.divergence, positive, "divergence")
        iteration_limit(self.max_iter, "max_iter")
        integer_at_least(self.max_history, "max_history", 0)
        integer_at_least(self.refinements, "refinements", 0)

    @property
    def history_length(self) -> int:
        """Rows of each history: ``min(max_iter, max_history) + 1``, or 0 without ``record``."""
        return min(self.max_iter, self.max_history) + 1 if self.record else 0

    @property
    def step_rule(self) -> StepRule:
        """The step rule in use: ``step``, or ``FixedStep(gamma)`` when it is ``None``."""
        return FixedStep(self.gamma) if self.step is None else self.step


def solve(problem: Problem, solver: JacobianIK, lam0, *, throw: bool = False) -> Solution:
    """Solve the inverse kinematics problem from the configuration ``lam0``.

    Parameters
    ----------
    problem : Problem
        May be batched: leading axes of ``q0``/``target`` (and of ``lam0``)
        are broadcast and solved at once with ``vmap``.
    solver : JacobianIK
    lam0 : array (..., p)
        Initial configuration ``λ0``.
    throw : bool
        Raise :class:`~endoik.common.errors.SolveError` if any run does not converge.
        Off by default, so that one failure does not lose a batch.

    Returns
    -------
    Solution
        NumPy arrays; batched fields carry the batch axes first.  Called
        inside ``jax.jit``, ``vmap`` or ``grad`` (any of ``problem``,
        ``solver`` or ``lam0`` holds a tracer), it returns JAX arrays and
        is differentiable for extended inverses: see :func:`traced_solve`.
    """
    enable_x64()
    if not isinstance(problem, Problem):
        raise InputError("problem", "a Problem (Problem.create)", type(problem).__name__)
    if not isinstance(solver, JacobianIK):
        raise InputError("solver", "a JacobianIK solver", type(solver).__name__)
    if is_traced((problem.q0, problem.target, lam0)) or _parts(solver) is None:
        if throw:
            raise InputError("throw", "False inside jit/vmap/grad (a traced status)", throw)
        return traced_solve(problem, solver, lam0)
    lam0 = problem.basis.check_lam(lam0)
    batch = np.broadcast_shapes(problem.batch_shape, lam0.shape[:-1])
    if not batch:
        raw = _solve_one(problem, solver, lam0)
        raw["refinements"] = 0
        if raw["status"] == Status.INACCURATE and solver.refinements:
            first = {k: np.asarray(v)[None] for k, v in raw.items()}
            raw = _solve_refining(problem, solver, lam0[None], single=True, first=first)
            raw = {k: v[0] for k, v in raw.items()}
    else:
        p = problem.basis.size
        flat = int(np.prod(batch))
        q0 = np.broadcast_to(problem.q0, batch + problem.q0.shape[-1:]).reshape(flat, -1)
        target = np.broadcast_to(problem.target, batch + problem.target.shape[-1:])
        lam = np.broadcast_to(lam0, batch + (p,)).reshape(flat, p)
        flat_problem = _dc_replace(problem, q0=q0, target=target.reshape(flat, -1))
        raw = _solve_refining(flat_problem, solver, lam, single=False)
        raw = {k: v.reshape(batch + v.shape[1:]) for k, v in raw.items()}
    sol = Solution.from_raw(raw, solver, problem)
    if throw and not np.all(sol.success):
        raise SolveError(sol.summary(), sol)
    return sol


def traced_solve(problem, solver, lam0) -> Solution:
    """:func:`solve` inside ``jit``/``vmap``/``grad``: JAX arrays, one stage.

    Leading batch axes of ``q0``, ``target`` and ``lam0`` are mapped with
    ``vmap``.  With an extended inverse the last iterate is moved onto the
    leaf ``H(λ) = H(λ0)`` and ``sol.lam`` carries the implicit-function
    derivative (:mod:`endoik.solving.implicit`); the iterations themselves are not
    differentiated.  The integration is not refined (that needs a new grid,
    a new program): a run whose refined check fails ends ``inaccurate``.
    """
    lam0 = jnp.asarray(lam0)
    batch = jnp.broadcast_shapes(problem.batch_shape, lam0.shape[:-1])
    q0 = jnp.broadcast_to(problem.q0, batch + problem.q0.shape[-1:])
    target = jnp.broadcast_to(problem.target, batch + problem.target.shape[-1:])
    lam0 = jnp.broadcast_to(lam0, batch + lam0.shape[-1:])
    stop = jax.lax.stop_gradient
    dynamic, static = eqx.partition(solver, eqx.is_array)
    quiet = eqx.combine(stop(dynamic), static)
    on_leaf = isinstance(solver.inverse, ExtendedRightInverse)

    def one(q, y, lam):
        p = _dc_replace(problem, q0=q, target=y)
        out = _run(stop(p), quiet, stop(lam), on_leaf=on_leaf)
        out["lam"] = attach_derivative(out["lam"], p, solver.inverse, lam)
        return out

    for _ in batch:
        one = jax.vmap(one)
    raw = one(q0, target, lam0)
    raw["refinements"] = jnp.zeros(batch, jnp.int32)
    return Solution.from_raw(raw, solver, problem)


def _solve_refining(problem, solver, lam, *, single: bool, first: dict | None = None) -> dict:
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
        return {k: v[None] for k, v in _solve_one(problem, solver, lam[0]).items()}
    return _solve_flat(problem, solver, lam)


_JOINED = HISTORIES[:4]  # joined stage after stage; the augmenting history only if kept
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
    names = _JOINED + (("augmenting_history",) if raw["augmenting_history"].shape[-1] else ())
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


THREAD_MIN_BATCH = 1024
"""Batches at least this large are split over threads."""


def _solve_flat(problem, solver, lam):
    """A flat batch (leading axis only): split over threads on a CPU, as NumPy arrays.

    Every thread solves an equal share (the last padded with copies of the
    last problem), so one compiled program serves them all.
    """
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
_INTEGERS = ("status", "iterations", "function_evaluations")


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


def _unpack(packed: dict, solver, problem, lam) -> dict:
    """NumPy arrays of :func:`_pack`'s output, histories restored (empty without ``record``)."""
    # np.asarray per array: a few µs each, where jax.device_get costs about 20.
    out = {k: np.asarray(v) for k, v in packed.items()}
    if "packed" in out:
        flat = out.pop("packed")
        lead = flat.shape[:-1]
        p, r, n = lam.shape[-1], problem.target.shape[-1], problem.q0.shape[-1]
        ends = np.cumsum([len(_SCALARS), p, r, n])
        scalars, out["lam"], out["endpoint"], states, _ = np.split(flat, ends, axis=-1)
        out["states"] = states.reshape(lead + (1, n))
        empty = np.empty(lead + (0,))
        out.update({k: empty for k in _JOINED[:3]})
        out["lam_history"] = np.empty(lead + (0, p))
        out["augmenting_history"] = np.empty(lead + (0, 0))
    else:
        scalars = out.pop("scalars")
    for i, k in enumerate(_SCALARS):
        out[k] = scalars[..., i].astype(np.int64) if k in _INTEGERS else scalars[..., i]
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
    out = map_in_chunks(lambda p, lam: _run(p, solver, lam), (problem, lam0), batch_chunk())
    return _pack(out, solver.record)


def _run_one(problem, leaves, static, lam0):
    solver = _combine(leaves, static)
    return _pack(_run(problem, solver, lam0), solver.record)


_jit_one = jit(_run_one, static_argnums=(2,))
_jit_batch = jit(_run_batch, static_argnums=(2,))

_PARTITIONS: dict = {}


def _parts(solver):
    """``(array leaves, static rest)`` of the solver, kept while it lives (it is immutable).

    The leaves are a flat tuple of device arrays: ``jit`` then dispatches them
    without flattening a module on every call.  ``None`` for a solver holding
    tracers (it is being swept inside ``jit``).
    """
    hit = _PARTITIONS.get(id(solver))
    if hit is not None and hit[0]() is solver:
        return hit[1]
    if len(_PARTITIONS) > 256:
        _PARTITIONS.clear()
    dynamic, static = eqx.partition(solver, eqx.is_array)
    leaves, treedef = jax.tree_util.tree_flatten(dynamic)
    if is_traced(leaves):
        return None  # a setting swept inside jit: the traced solve, nothing cached
    # On the device once: not a transfer of every setting at every call.
    parts = (tuple(jax.device_put(leaves)), _Static(static, treedef))
    _PARTITIONS[id(solver)] = (weakref.ref(solver), parts)
    return parts


def _solve_one(problem, solver, lam0) -> dict:
    """One compiled run as NumPy arrays; the solver's array leaves are data, the rest static."""
    return _unpack(_jit_one(problem, *_parts(solver), lam0), solver, problem, lam0)


def _solve_batch(problem, solver, lam0) -> dict:
    return _unpack(_jit_batch(problem, *_parts(solver), lam0), solver, problem, lam0)


def _run(problem, solver: JacobianIK, lam0, *, on_leaf: bool = False):
    """The iteration for one problem (pure JAX; vmapped for batches).

    With ``on_leaf`` (the traced, differentiable solve of an extended
    inverse) the last iterate is moved onto the leaf ``H(λ) = H(λ0)`` by
    :func:`~endoik.solving.implicit.project_to_leaf` before it is verified.
    """
    inverse = solver.inverse
    aug = inverse.augmenting_map if isinstance(inverse, ExtendedRightInverse) else None
    h_size = aug(lam0).shape[0] if aug is not None and solver.record else 0
    c = _iterate(problem, solver, lam0, aug, h_size)
    if on_leaf:
        c["lam"], c["y"], c["J"] = project_to_leaf(problem, aug, c["lam"], lam0, c["J"])
        c["err"] = jnp.linalg.norm(c["y"] - problem.target)
    return _outputs(problem, solver, c, aug, h_size)


def _iterate(problem, solver, lam0, aug, h_size) -> dict:
    """The continuation loop with the solver's pieces; its final state with the histories."""
    inverse, target, L = solver.inverse, problem.target, solver.history_length
    y0, J0 = endpoint_and_jacobian(problem, lam0)
    nan = jnp.nan
    extra = dict(
        min_measure=jnp.asarray(jnp.inf),
        error_history=jnp.full((L,), nan).at[:1].set(jnp.linalg.norm(y0 - target)),
        measure_history=jnp.full((L,), nan),
        rcond_history=jnp.full((L,), nan),
        lam_history=jnp.full((L, lam0.shape[0]), nan).at[:1].set(lam0[None]),
        augmenting_history=jnp.full((L, h_size), nan),
    )

    def direction(lam, y, J, e):
        res = inverse(problem, lam, J)
        return Direction(res.matrix @ e, res.rcond, res)

    def step(lam, d, e, target):
        move = solver.step_rule(problem, lam, d.direction, e)
        return Move(move.lam, move.evaluations, jnp.inf)

    def monitor(before, after, d, target):
        res, k = d.info, before["k"]
        c = {name: before[name] for name in extra}
        c["min_measure"] = jnp.minimum(c["min_measure"], jnp.abs(res.measure))
        if L:
            _record(c, k, measure_history=res.measure, rcond_history=res.rcond)
            _record(c, k, **({"augmenting_history": aug(before["lam"])} if h_size else {}))
            _record(c, after["k"], error_history=after["err"], lam_history=after["lam"])
        return c

    return continuation(
        lambda lam: endpoint_and_jacobian(problem, lam),
        direction,
        step,
        lam0,
        target[None],
        tol=solver.tol,
        max_iter=solver.max_iter,
        singular_rcond=solver.singular_rcond,
        divergence=solver.divergence,
        start=(y0, J0),
        extra=extra,
        monitor=monitor,
    )


def _record(c: dict, k, **values) -> None:
    """Write ``values`` into row ``k`` of the histories of ``c`` (beyond the end: dropped)."""
    for name, value in values.items():
        c[name] = c[name].at[k].set(value, mode="drop")


def _outputs(problem, solver, c: dict, aug, h_size) -> dict:
    """The run's outputs: the last rows of the histories, the verification, the trajectory."""
    lam, target = c["lam"], problem.target
    final = solver.inverse(problem, lam, c["J"])
    if solver.history_length:
        _record(c, c["k"], measure_history=final.measure, rcond_history=final.rcond)
        _record(c, c["k"], **({"augmenting_history": aug(lam)} if h_size else {}))
    y_check = verified_endpoint(problem, lam)
    verified_error = jnp.linalg.norm(y_check - target)
    integration_error = jnp.linalg.norm(y_check - c["y"])
    bound = continuous_error_bound(problem.integrator, verified_error, integration_error)
    status = jnp.where(
        (c["status"] == Status.CONVERGED) & ~(bound < solver.tol), Status.INACCURATE, c["status"]
    ).astype(jnp.int32)
    out = dict(
        lam=lam,
        status=status,
        iterations=c["k"],
        error=c["err"],
        endpoint=c["y"],
        measure=final.measure,
        min_rcond=jnp.minimum(c["min_rcond"], final.rcond),
        min_measure=jnp.minimum(c["min_measure"], jnp.abs(final.measure)),
        function_evaluations=c["evals"],
        verified_error=verified_error,
        integration_error=integration_error,
        **{name: c[name] for name in HISTORIES},
    )
    if solver.record:
        t, q, u = trajectory(problem, lam)
        out.update(time=t, states=q, inputs=u)
    else:
        qT = problem.integrator.endpoint(problem.system, problem.basis, problem.q0, lam)
        out.update(states=qT[None])
    return out


def continuous_error_bound(integrator, verified_error, integration_error):
    """An estimate of ``‖k(q(T)) − y_d‖`` on the exact, continuous trajectory.

    The refined end point ``K_ref`` still carries an integration error, about
    ``‖K − K_ref‖ / (g − 1)`` where ``g`` is the factor by which refinement
    cuts the error (``2⁴ = 16`` for RK4 with twice the steps): the bound is
    ``verified_error + integration_error / (g − 1)``.  A run is ``converged``
    only when this bound is below ``tol``.
    """
    return verified_error + integration_error / (integrator.refinement_gain - 1.0)
