"""Path tracking with the continuation method, and the repeatability of right inverses.

A task path ``y_d(s)``, ``s ∈ [0, 1]``, is followed by the flow

    ``dλ/ds = J#(λ) (dy_d/ds − γ e)``,   ``e = K(λ) − y_d(s)``,

which keeps ``K(λ(s)) = y_d(s)`` (the derivative of ``e`` is ``−γ e`` by the
identity property (14)); the feedback ``−γ e`` pulls the discretisation
error back.  A closed path, ``y_d(1) = y_d(0)``, is run for several laps.

Repeatability: for the extended Jacobian inverse ``DH J# = 0`` (15), so
``dH(λ(s))/ds = 0`` and ``λ(s)`` stays on the leaf ``H = H(λ_start)``.  The
extended kinematics ``(K, H)`` is a local diffeomorphism, so after a lap, with
``K(λ) = y_d(0)`` and ``H(λ) = H(λ_start)``, ``λ`` is back at ``λ_start``: the
drift ``‖λ − λ_start‖_M`` (L² metric (2), ``M`` the Gram matrix of the basis)
is only the discretisation error and shrinks with the tracking step.  The
pseudoinverse has no such first integral: a closed task path generally maps
to an open path of configurations, and the drift does not shrink with the step.

Discretisation.  ``steps`` equal steps ``h = 1/steps`` per lap, with either the
classical Runge–Kutta scheme (``"rk4"``, the default; four fused end-point and
Jacobian passes per step, local error ``O(h⁵)``) or the explicit Euler scheme
(``"euler"``, one pass per step, ``λ_{k+1} = λ_k + h J#(λ_k)(y_d'(s_k) −
γ e_k)``, local error ``O(h²)``).  Each lap is one ``lax.scan`` inside
``jit`` (compiled once, whatever the number of laps); ``dy_d/ds`` comes from
forward-mode autodiff of the path.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial

import jax
import jax.numpy as jnp
import numpy as np

from ..common.errors import SolveError
from ..common.resources import check_tracking_steps
from ..common.validate import as_vector, integer_at_least, non_negative, positive
from ..common.x64 import enable_x64
from ..model.kinematics import endpoint, endpoint_and_jacobian
from ..model.runge_kutta import TABLEAUS, rk_step
from ..solving.status import Status

SCHEMES = ("rk4", "euler")


@dataclass(frozen=True)
class CirclePath:
    """A circle of targets in the plane of two task coordinates, one turn per lap.

    ``y_d(s) = centre + radius (cos(2πs + phase) e_a + sin(2πs + phase) e_b)``
    with ``(a, b) = axes``; the paper's (q1, q4) plane is ``axes = (0, 3)``.
    """

    centre: tuple[float, ...]
    radius: float
    axes: tuple[int, int] = (0, 3)
    phase: float = 0.0

    @classmethod
    def create(cls, centre, radius: float, axes=(0, 3), phase: float = 0.0) -> CirclePath:
        """Check the arguments and build the path."""
        centre = tuple(float(c) for c in as_vector(centre, "centre"))
        radius = positive(radius, "radius")
        a, b = (int(i) for i in axes)
        if a == b or not (0 <= a < len(centre) and 0 <= b < len(centre)):
            from ..common.errors import InputError

            raise InputError("axes", f"two different task coordinates < {len(centre)}", axes)
        return cls(centre, radius, (a, b), float(phase))

    def __call__(self, s):
        """``y_d(s)``, shape ``(r,)``."""
        angle = 2.0 * jnp.pi * s + self.phase
        a, b = self.axes
        y = jnp.asarray(self.centre, dtype=jnp.float64)
        return y.at[a].add(self.radius * jnp.cos(angle)).at[b].add(self.radius * jnp.sin(angle))


@dataclass(frozen=True)
class PathTracker:
    """Settings of the tracking flow ``dλ/ds = J#(λ)(dy_d/ds − γ e)``.

    Parameters
    ----------
    inverse : right inverse
        One of :mod:`endoik.inverses.right`.
    steps : int
        Tracking steps per lap (``h = 1/steps``).
    gamma : float
        Feedback gain ``γ ≥ 0`` on the tracking error (per unit of ``s``).
    scheme : str
        ``"rk4"`` or ``"euler"``.
    singular_rcond : float
        Flag the run as singular if the inverted matrix's reciprocal
        condition estimate falls below this anywhere.
    """

    inverse: object
    steps: int = 200
    gamma: float = 10.0
    scheme: str = "rk4"
    singular_rcond: float = 1e-13

    def __post_init__(self):
        from ..common.errors import InputError

        integer_at_least(self.steps, "steps", 1)
        check_tracking_steps(self.steps)
        non_negative(self.gamma, "gamma")
        positive(self.singular_rcond, "singular_rcond")
        if self.scheme not in SCHEMES:
            raise InputError("scheme", f"one of {', '.join(SCHEMES)}", repr(self.scheme))


@dataclass(frozen=True)
class Tracking:
    """The result of :func:`track` (NumPy arrays).

    Attributes
    ----------
    s : (laps·steps + 1,)
        Path parameter; lap ``k`` ends at ``s = k``.
    lam : (laps·steps + 1, p)
        The configuration along the path; ``lam[0]`` is the start.
    targets : (laps·steps + 1, r)
        ``y_d(s)``.
    error : (laps·steps + 1,)
        Tracking error ``‖K(λ(s)) − y_d(s)‖``.
    drift : (laps,)
        ``‖λ − λ_start‖_M`` after each lap, in the L² metric of the controls.
    augmenting : (laps·steps + 1, p − r) or (.., 0)
        ``H(λ(s))`` for an extended inverse (empty otherwise).
    min_rcond : float
        Smallest reciprocal condition number met along the run.
    success : bool
        Every value finite and no singular matrix met.
    inverse_name : str
    """

    s: np.ndarray
    lam: np.ndarray
    targets: np.ndarray
    error: np.ndarray
    drift: np.ndarray
    augmenting: np.ndarray
    min_rcond: float
    success: bool
    inverse_name: str = ""

    @property
    def lap_ends(self) -> np.ndarray:
        """``λ`` at the start and after each lap, shape ``(laps + 1, p)``."""
        steps = (self.lam.shape[0] - 1) // max(len(self.drift), 1)
        return self.lam[::steps]

    @property
    def max_error(self) -> float:
        return float(np.max(self.error))


def l2_distance(basis, a, b) -> np.ndarray:
    """``‖a − b‖_M = √((a − b)ᵀ M (a − b))`` with ``M`` the Gram matrix (eq. 2)."""
    from ..model import metric

    return np.asarray(metric.norm(basis, np.asarray(a) - np.asarray(b)))


def track(problem, path, tracker: PathTracker, lam_start, laps: int = 1) -> Tracking:
    """Follow the closed ``path`` from ``lam_start`` for ``laps`` laps.

    Parameters
    ----------
    problem : Problem
        Unbatched; its ``target`` is ignored (the path gives the targets).
    path : callable
        ``y_d(s)`` as a JAX function, e.g. a :class:`CirclePath`.
    tracker : PathTracker
    lam_start : array (p,)
        Should satisfy ``K(λ_start) = y_d(0)`` (see :func:`start_on_path`).
    laps : int

    Returns
    -------
    Tracking
    """
    enable_x64()
    laps = integer_at_least(laps, "laps", 1)
    if problem.batch_shape:
        from ..common.errors import InputError

        raise InputError("problem", "an unbatched problem", f"batch {problem.batch_shape}")
    lam_start = problem.basis.check_lam(lam_start, "lam_start")
    check_tracking_steps(tracker.steps, integer_at_least(laps, "laps", 1))
    lam, rconds = [jnp.asarray(lam_start)[None]], []
    for _ in range(laps):  # one compiled scan per lap, whatever the number of laps
        lams, rc = _lap(problem, path, tracker, lam[-1][-1])
        lam.append(lams)
        rconds.append(rc)
    lam = jnp.concatenate(lam, axis=0)
    n = tracker.steps
    s = jnp.arange(lam.shape[0], dtype=jnp.float64) / n
    raw = jax.tree_util.tree_map(np.asarray, _along(problem, path, tracker, lam, s))
    lam = np.asarray(lam)
    drift = l2_distance(problem.basis, lam[n::n], lam_start)
    finite = bool(np.all(np.isfinite(lam)) and np.all(np.isfinite(raw["error"])))
    min_rcond = float(np.min(np.concatenate([np.asarray(r) for r in rconds])))
    return Tracking(
        s=np.asarray(s),
        lam=lam,
        targets=raw["targets"],
        error=raw["error"],
        drift=drift,
        augmenting=raw["augmenting"],
        min_rcond=min_rcond,
        success=finite and min_rcond >= tracker.singular_rcond,
        inverse_name=getattr(tracker.inverse, "name", type(tracker.inverse).__name__),
    )


@partial(jax.jit, static_argnums=(1, 2))
def _lap(problem, path, tracker, lam_start):
    """One lap, ``s`` from 0 to 1 (the path is closed, so every lap is the same)."""
    inverse = tracker.inverse
    h = 1.0 / tracker.steps

    def flow(lam, s):
        y_d, dy_d = jax.jvp(path, (s,), (jnp.ones_like(s),))
        y, J = endpoint_and_jacobian(problem, lam)
        res = inverse(problem, lam, J)
        return res.matrix @ (dy_d - tracker.gamma * (y - y_d)), res.rcond

    tableau = TABLEAUS[tracker.scheme]

    def step(lam, k):
        stage_s = [(k * h + c * h,) for c in tableau.c]
        lam_new, rc = rk_step(flow, lam, h, stage_s, tableau, has_aux=True)
        return lam_new, (lam_new, rc)

    _, (lams, rconds) = jax.lax.scan(step, lam_start, jnp.arange(tracker.steps, dtype=jnp.float64))
    return lams, rconds


@partial(jax.jit, static_argnums=(1, 2))
def _along(problem, path, tracker, lam, s):
    """Targets, tracking errors and ``H`` at every configuration of the run."""
    aug = getattr(tracker.inverse, "augmenting_map", None)
    targets = jax.vmap(path)(s)
    ys = jax.vmap(lambda x: endpoint(problem, x))(lam)
    augmenting = jax.vmap(aug)(lam) if aug is not None else jnp.zeros((lam.shape[0], 0))
    return dict(
        targets=targets, error=jnp.linalg.norm(ys - targets, axis=-1), augmenting=augmenting
    )


def start_on_path(problem, path, lam0, inverse=None, tol: float = 1e-10):
    """A configuration with ``K(λ) = y_d(0)``, solved from ``lam0``.

    Uses the given inverse (default: the system's own,
    :func:`~endoik.robots.registry.default_inverse`) with the adaptive step;
    raises :class:`~endoik.common.errors.SolveError` if it fails.  The start
    lies on the path for the problem's own discrete kinematics ``K_N``, the
    one the tracker follows, so the integration is not refined: a run whose
    only fault is ``inaccurate`` (``K_N`` within ``tol``, the refined end
    point not) is accepted.
    """
    from ..robots.registry import default_inverse, make_inverse
    from ..solving.solver import JacobianIK, solve
    from ..solving.stepping import AdaptiveStep

    enable_x64()
    target = np.asarray(path(0.0))
    start = problem.replace(target=target)
    if inverse is None:
        system = problem.system
        inverse = make_inverse(default_inverse(system), problem.basis, system.n_outputs)
    solver = JacobianIK(
        inverse,
        tol=tol,
        max_iter=200,
        record=False,
        step=AdaptiveStep(),
        refinements=0,
    )
    sol = solve(start, solver, lam0)
    if sol.status not in (Status.CONVERGED, Status.INACCURATE):
        raise SolveError(sol.summary(), sol)
    return sol.lam
