"""The result of a solve, in the vocabulary of python-control's result objects."""

from __future__ import annotations

from dataclasses import MISSING, dataclass, fields

import jax
import numpy as np

from .status import Status


@dataclass(frozen=True)
class Solution:  # a PyTree: registered below
    """What a Jacobian inverse kinematics run returns (NumPy arrays; JAX arrays under ``jit``).

    For a batch every array carries the batch axes first; index the solution
    (``sol[i]``) to get one run.  In a batch, histories are padded with NaN
    past ``iterations``; a single run's histories are trimmed.

    Attributes
    ----------
    lam : (p,)
        The final configuration λ (the paper's order, see the basis labels).
    status_code : int
        A :class:`~endoik.solving.status.Status` value; see :attr:`status`.
    iterations : int
        Accepted steps of the iteration: Euler steps of eq. (10) for the
        fixed step rule, line-searched steps for the adaptive one; all stages
        of a refinement together.
    error : float
        Final ``‖K(λ) − y_d‖₂`` with the solve's integrator.
    endpoint : (r,)
        ``K(λ)``.
    verified_error : float
        The same error with the end point recomputed by the refined integrator
        (twice the RK4 steps, or tighter adaptive tolerances).
    integration_error : float
        ``‖K(λ) − K_refined(λ)‖``, an estimate of the integration error.
        ``converged`` requires ``verified_error + integration_error / (g − 1)
        < tol`` (:func:`~endoik.solving.loop.continuous_error_bound`), not only
        ``error < tol``.
    refinements : int
        How many times the integration refined itself for this run (0: the
        problem's own integrator sufficed); :attr:`integrator_used` names the
        integrator of the final stage.
    measure, measure_name :
        The inverse's singularity measure at the end (``det E``, ``det J̄`` or
        ``σ_min(J)``) and its name.
    min_rcond : float
        Smallest reciprocal condition number met along the run.
    min_measure : float
        Smallest ``|measure|`` met along the run (every iterate and the end),
        also when the histories are not recorded.
    function_evaluations : int
        Integrations of the state equation spent by the solve: one fused pass
        (end point and Jacobian) per iteration and at the start, plus the
        trial end points of an adaptive step rule (``iterations + 1`` for the
        fixed step, one more if a step was rejected as singular).  The final
        verification and trajectory are not counted.
    error_history, measure_history, rcond_history : (iterations + 1,)
    lam_history : (iterations + 1, p)
    augmenting_history : (iterations + 1, p − r)
        ``H(λ_k)`` for extended inverses (empty otherwise).  Every history
        keeps at most the first ``max_history + 1`` iterates of the solver
        (:attr:`history_truncated`).  After a refinement the stages follow one
        another; the error then jumps where the finer integrator takes over.
    time, states, inputs :
        ``t``, ``q(t)`` and ``u(t)`` of the final configuration on the
        integration grid (of a batch: the grid of the problem's integrator).
    """

    lam: np.ndarray
    status_code: np.ndarray
    iterations: np.ndarray
    error: np.ndarray
    endpoint: np.ndarray
    verified_error: np.ndarray
    integration_error: np.ndarray
    measure: np.ndarray
    min_rcond: np.ndarray
    min_measure: np.ndarray
    error_history: np.ndarray
    measure_history: np.ndarray
    rcond_history: np.ndarray
    lam_history: np.ndarray
    augmenting_history: np.ndarray
    states: np.ndarray
    time: np.ndarray | None = None
    inputs: np.ndarray | None = None
    function_evaluations: np.ndarray | None = None
    refinements: np.ndarray | None = None
    measure_name: str = ""
    labels: tuple[str, ...] = ()
    integrator: object = None

    @classmethod
    def from_raw(cls, raw: dict, solver, problem) -> Solution:
        raw = dict(raw)
        raw["status_code"] = raw.pop("status")
        traced = isinstance(raw["status_code"], jax.core.Tracer)
        if np.ndim(raw["status_code"]) == 0 and not traced:
            raw.update(_trimmed_histories(raw, int(raw["iterations"]) + 1))
        return cls.from_fields(raw, solver, problem)

    @classmethod
    def from_fields(cls, fields_: dict, solver, problem) -> Solution:
        """The solution with these data fields (the names of the attributes) of a run of
        ``solver`` on ``problem``; the defaults for the fields not given."""
        fields_.update(
            measure_name=solver.inverse.measure_name,
            labels=problem.basis.labels,
            integrator=problem.integrator,
        )
        unknown, missing = fields_.keys() - _FIELDS.keys(), _REQUIRED - fields_.keys()
        if unknown or missing:
            raise TypeError(
                f"Solution: unknown fields {sorted(unknown)}, missing {sorted(missing)}"
            )
        # The frozen dataclass's __init__ sets its 23 fields one by one (a few µs per
        # solve): filled in at once instead, the defaults first.
        sol = object.__new__(cls)
        sol.__dict__.update(_DEFAULTS, **fields_)
        return sol

    def _trimmed(self) -> Solution:
        n = int(self.iterations) + 1
        return _replace(self, **_trimmed_histories({h: getattr(self, h) for h in HISTORIES}, n))

    # -- python-control vocabulary -------------------------------------------------
    @property
    def success(self):
        """``True`` where the run converged."""
        return self.status_code == _CONVERGED

    @property
    def status(self):
        """The :class:`Status` (an array of them for a batch)."""
        if np.ndim(self.status_code) == 0:
            return Status(int(self.status_code))
        return np.vectorize(Status, otypes=[object])(self.status_code)

    @property
    def message(self) -> str:
        if np.ndim(self.status_code) == 0:
            return self.status.message
        return self.summary()

    @property
    def history_truncated(self):
        """``True`` where the histories hold fewer entries than ``iterations + 1``."""
        return self.error_history.shape[-1] < np.asarray(self.iterations) + 1

    @property
    def integrator_used(self):
        """The integrator of the final stage of a single run (after its refinements)."""
        if self.batch_shape:
            raise TypeError("integrator_used is for a single run; index the batch first")
        integrator = self.integrator
        for _ in range(int(self.refinements or 0)):
            integrator = integrator.refined()
        return integrator

    @property
    def q_final(self):
        """``q(T)`` of the final configuration."""
        return self.states[..., -1, :]

    @property
    def batch_shape(self) -> tuple[int, ...]:
        return tuple(np.shape(self.status_code))

    def __len__(self):
        if not self.batch_shape:
            raise TypeError("a single solution has no length")
        return self.batch_shape[0]

    def __getitem__(self, index) -> Solution:
        if not self.batch_shape:
            raise TypeError("a single solution cannot be indexed")
        changes = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, np.ndarray):
                changes[f.name] = value[index]
        sol = _replace(self, **changes)
        return sol._trimmed() if sol.status_code.ndim == 0 else sol

    def summary(self) -> str:
        codes = np.atleast_1d(self.status_code).ravel()
        counts = {Status(int(c)).label: int(np.sum(codes == c)) for c in np.unique(codes)}
        text = ", ".join(f"{v} {k}" for k, v in counts.items())
        return f"{codes.size} run(s): {text}"

    def to_dict(self) -> dict:
        """A JSON-ready summary of one run."""
        if self.batch_shape:
            raise TypeError("to_dict() is for a single run; index the batch first")
        return dict(
            status=self.status.label,
            message=self.message,
            iterations=int(self.iterations),
            function_evaluations=(
                None if self.function_evaluations is None else int(self.function_evaluations)
            ),
            error=float(self.error),
            verified_error=float(self.verified_error),
            integration_error=float(self.integration_error),
            integrator=None if self.integrator is None else self.integrator_used.name,
            refinements=0 if self.refinements is None else int(self.refinements),
            lam=[float(v) for v in self.lam],
            q_final=[float(v) for v in self.q_final],
            measure_name=self.measure_name,
            measure=float(self.measure),
        )

    def __repr__(self) -> str:
        if self.batch_shape:
            return f"Solution(batch={self.batch_shape}, {self.summary()})"
        return (
            f"Solution(status={self.status.label}, iterations={int(self.iterations)}, "
            f"error={float(self.error):.3e}, verified_error={float(self.verified_error):.3e})"
        )


_META = ("measure_name", "labels", "integrator")
"""Fields of a :class:`Solution` that are static in its PyTree (the rest are arrays)."""

HISTORIES = (
    "error_history",
    "measure_history",
    "rcond_history",
    "lam_history",
    "augmenting_history",
)


def _trimmed_histories(fields_: dict, n: int) -> dict:
    """The recorded histories among ``fields_`` cut to their first ``n`` entries."""
    return {h: fields_[h][:n] for h in HISTORIES if fields_[h].shape[0]}


def _replace(sol, **changes):
    from dataclasses import replace

    return replace(sol, **changes)


_CONVERGED = int(Status.CONVERGED)  # a plain int: NumPy compares it without the enum's __eq__
_FIELDS = {f.name: f for f in fields(Solution)}
_DEFAULTS = {f.name: f.default for f in fields(Solution) if f.default is not MISSING}
_REQUIRED = _FIELDS.keys() - _DEFAULTS.keys()


jax.tree_util.register_dataclass(
    Solution,
    data_fields=[f.name for f in fields(Solution) if f.name not in _META],
    meta_fields=list(_META),
)
