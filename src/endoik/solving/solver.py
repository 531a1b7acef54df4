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

from dataclasses import replace as _dc_replace

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ..common.errors import InputError, SolveError
from ..common.validate import integer_at_least, iteration_limit, number_leaf, positive, tolerance
from ..common.x64 import enable_x64
from ..inverses.right import ExtendedRightInverse, RightInverse
from .dispatch import fused_one, solve_one, solver_parts
from .implicit import attach_derivative, is_traced
from .loop import run
from .problem import Problem
from .refinement import solve_refining
from .solution import Solution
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
    fused : bool
        Solve on the CPU with the fused kernel of :mod:`endoik.solving.fused`
        where it applies (the exact chained map, the closed-form inverse, the
        fixed step and no ``record``): the same iteration outside XLA's
        per-kernel runtime, equal to it to round-off (the speed-up measured
        against ``fused=False`` is in the benchmarks).  ``False`` always runs XLA.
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
    fused: bool = eqx.field(static=True, default=True)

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
        if not isinstance(self.fused, bool):
            raise InputError("fused", "True or False", self.fused)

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
    if is_traced((problem.q0, problem.target, lam0)) or solver_parts(solver) is None:
        if throw:
            raise InputError("throw", "False inside jit/vmap/grad (a traced status)", throw)
        return traced_solve(problem, solver, lam0)
    lam0 = problem.basis.check_lam(lam0)
    single = lam0.ndim == 1 and problem.q0.ndim == 1
    batch = () if single else np.broadcast_shapes(problem.batch_shape, lam0.shape[:-1])
    # A single run on the fused kernel needs no refinement: the exact map is its own.
    sol = None if batch else fused_one(problem, solver, lam0)
    if sol is None:
        raw = (
            _solve_batch(problem, solver, lam0, batch)
            if batch
            else _solve_single(problem, solver, lam0)
        )
        sol = Solution.from_raw(raw, solver, problem)
    if throw and not np.all(sol.success):
        raise SolveError(sol.summary(), sol)
    return sol


def _solve_single(problem, solver, lam0) -> dict:
    """One run through XLA, refined while it ends ``inaccurate``."""
    raw = solve_one(problem, solver, lam0)
    raw["refinements"] = 0
    if int(raw["status"]) == Status.INACCURATE and solver.refinements:
        first = {k: np.asarray(v)[None] for k, v in raw.items()}
        raw = solve_refining(problem, solver, lam0[None], single=True, first=first)
        raw = {k: v[0] for k, v in raw.items()}
    return raw


def _solve_batch(problem, solver, lam0, batch) -> dict:
    """The batch flattened, solved (refined where runs end ``inaccurate``), reshaped."""
    p = problem.basis.size
    flat = int(np.prod(batch))
    q0 = np.broadcast_to(problem.q0, batch + problem.q0.shape[-1:]).reshape(flat, -1)
    target = np.broadcast_to(problem.target, batch + problem.target.shape[-1:])
    lam = np.broadcast_to(lam0, batch + (p,)).reshape(flat, p)
    flat_problem = _dc_replace(problem, q0=q0, target=target.reshape(flat, -1))
    raw = solve_refining(flat_problem, solver, lam, single=False)
    return {k: v.reshape(batch + v.shape[1:]) for k, v in raw.items()}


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
        out = run(stop(p), quiet, stop(lam), on_leaf=on_leaf)
        out["lam"] = attach_derivative(out["lam"], p, solver.inverse, lam)
        return out

    for _ in batch:
        one = jax.vmap(one)
    raw = one(q0, target, lam0)
    raw["refinements"] = jnp.zeros(batch, jnp.int32)
    return Solution.from_raw(raw, solver, problem)
