"""The local planner: a Fourier basis on a fixed horizon from a forward-and-back guess.

This was endoik's planner before the global front end
(:mod:`~endoik.planning.planner`); it plans the vehicles the front end does
not search (a user's system that does not drive every arc), goes first for a
vehicle with :attr:`~endoik.planning.vehicles.Vehicle.local_first` on a scene
with ``T`` (the car with trailers), and serves ``method="local"``.  It needs a
horizon ``T``.  :func:`plan_local` returns a :class:`LocalPlan`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..solving.status import Status
from .checker import check
from .constraints import Constraints
from .methods import REACHED, Outcome, iterate


def _settings(settings):
    from .settings import PlannerSettings

    return PlannerSettings() if settings is None else settings


def make_basis(scene, settings=None):
    """The scene's Fourier basis on ``[0, T]``, restricted to rest-to-rest when asked, with
    the harmonics of ``settings.local`` (else the vehicle's)."""
    from ..common.errors import InputError
    from ..model.bases import FourierBasis, RestBasis

    harmonics = _settings(settings).local.harmonics or scene.vehicle.default_harmonics
    m = scene.vehicle.system.n_inputs
    if len(harmonics) != m or not all(float(h).is_integer() and 0 <= h <= 50 for h in harmonics):
        raise InputError("planner.local.harmonics", f"{m} integers within 0..50", harmonics)
    base = FourierBasis(tuple(int(h) for h in harmonics), scene.T)
    return RestBasis(base) if scene.rest else base


def make_problem(scene, basis, steps=None, goal=None, settings=None):
    """The scene's problem on ``basis`` with ``steps`` RK4 steps (else ``settings.local``'s)."""
    from ..model.integrators import RK4
    from ..solving.problem import Problem

    steps = steps or _settings(settings).local.steps
    goal = scene.goal if goal is None else goal
    return Problem.create(
        scene.vehicle.system, scene.start, goal, basis=basis, integrator=RK4(int(steps))
    )


def initial_guess(scene, basis, settings=None) -> np.ndarray:
    """``settings.local.lam0``, else a small forward-and-back speed and no steering: a
    regular configuration."""
    lam0 = _settings(settings).local.lam0
    if lam0 is not None:
        lam = np.asarray(lam0, dtype=float)
        if lam.shape != (basis.size,):
            from ..common.errors import InputError

            raise InputError("planner.local.lam0", f"{basis.size} coefficients", lam.size)
        return lam
    lam = np.zeros(basis.size)
    lam[basis.offset(0)] = 0.1
    lam[basis.offset(1)] = 0.01
    return lam


def initial_guesses(scene, basis, count: int, settings=None) -> np.ndarray:
    """``count`` initial guesses ``(count, p)``: :func:`initial_guess` first, then copies of it
    with random coefficients (normal, ``settings.local.guess_spread``, seeded) added
    to every input but the first (the steering of a car)."""
    local = _settings(settings).local
    lam = initial_guess(scene, basis, settings)
    out = np.tile(lam, (count, 1))
    o = basis.offset(1) if len(basis.sizes) > 1 else 0
    rng = np.random.default_rng(local.guess_seed)
    out[1:, o:] += local.guess_spread * rng.standard_normal((count - 1, basis.size - o))
    return out


def constraints_of(scene, settings=None, names=None, weight=None) -> Constraints:
    """The scene's constraints (only the bounds in ``names``, when given) with the weight
    of ``settings`` (or ``weight``); a margin the scene sets is kept with
    ``settings.refine.margin_guard`` to spare."""
    S = _settings(settings)
    bounds = tuple((k, tuple(v)) for k, v in scene.bounds.items() if names is None or k in names)
    margin = scene.margin + (S.refine.margin_guard if "margin" in scene.given else 0.0)
    return Constraints(
        scene.vehicle,
        scene.obstacles,
        bounds,
        margin=margin,
        weight=S.weight if weight is None else weight,
        contacts=S.refine.contacts,
    )


def _attempts(weight: float):
    """The continuation attempts in turn: ``(initial guess, weight)``.

    The first is the default guess with the scene's weight; if its plan fails
    the check, the second random guess, then the default guess with a weight
    ten times smaller (or larger, when the scene's is at most 1).
    """
    other = weight / 10.0 if weight > 1.0 else weight * 10.0
    return ((0, weight), (1, weight), (0, other))


class LocalPlan(NamedTuple):
    """What :func:`plan_local` found: the status, the plan and its check.

    ``iterations`` counts every iteration of every loop; ``goal`` and
    ``violation`` are those of the last run (:class:`~.methods.Outcome`).
    """

    status: Status
    lam: np.ndarray
    basis: object
    check: object
    iterations: int
    goal: float
    violation: float


class _Local(NamedTuple):
    """One local planning task: the scene with its problem, constraints and loop settings."""

    scene: object
    basis: object
    problem: object
    constraints: Constraints
    method: str
    tol: float
    max_iter: int
    steps: int
    settings: object

    def run(self, lam, weight=None, relax=0.0, **options) -> Outcome:
        return iterate(
            self.problem,
            self.constraints,
            lam,
            self.method,
            self.tol,
            self.max_iter,
            weight,
            relax,
            **options,
        )

    def verdict(self, lam):
        return check(self.scene, self.basis, lam, self.steps)


def plan_local(
    scene,
    method: str = "stacked",
    max_iter: int = 300,
    continuation: bool = True,
    settings=None,
) -> LocalPlan:
    """Plan ``scene`` with ``method`` (one of :data:`~endoik.planning.methods.METHODS`).

    A first run works on the scene itself, from ``settings.local.starts`` initial
    guesses at once (:func:`initial_guesses`, one batched loop that stops when
    one of them reaches the goal).  If none gives a plan that passes the
    check, and ``continuation`` is on, the constraints are relaxed (bounds
    widened, obstacle margins reduced) and tightened stage by stage along
    ``settings.local.relaxation``, each stage at most ``max_iter`` iterations; if that
    plan fails the check, the continuation is tried again from another
    guess and with another weight (:func:`_attempts`); the first plan that
    passes is kept.  A plan the checker finds ``infeasible`` (a corner cut
    between grid points) is refined once with more clearance (``settings.refine.repair``).
    """
    from ..common.errors import InputError

    if scene.T is None:
        raise InputError("T", f"a horizon for the local planner of {scene.vehicle.name}")
    settings = _settings(settings)
    steps = settings.local.steps
    starts = settings.local.starts
    basis = make_basis(scene, settings)
    task = _Local(
        scene,
        basis,
        make_problem(scene, basis, settings=settings),
        constraints_of(scene, settings),
        method,
        0.1 * scene.tol,
        max_iter,
        steps,
        settings,
    )
    guesses = initial_guesses(scene, basis, max(starts, 2), settings)
    runs, total = _first_runs(task, guesses[:starts])
    result, out = None, runs[0]
    for out in runs:
        if int(out.code) != REACHED and continuation:
            break  # not checked: the continuation follows
        result, out, k = _checked(task, out, task.constraints.weight)
        total += k
        if result.status == Status.CONVERGED:
            break
    if continuation and (result is None or result.status != Status.CONVERGED):
        result, out, k = _continued(task, guesses)
        total += k
    if result is None:
        result = task.verdict(out.lam)
    code = int(out.code)
    # a grid-feasible plan takes the checker's verdict; any other keeps the loop's status
    status = result.status if code == REACHED or result.status == Status.CONVERGED else Status(code)
    return LocalPlan(
        status, np.asarray(out.lam), basis, result, total, float(out.goal), float(out.violation)
    )


def _first_runs(task: _Local, guesses) -> tuple[list[Outcome], int]:
    """The runs on the scene itself: the one guess, or the batch in the order to check."""
    if len(guesses) == 1:
        out = task.run(guesses[0])
        return [out], int(out.iterations)
    batch = task.run(guesses, first=True)
    order = [j for j in range(len(guesses)) if batch.code[j] == REACHED] or [0]
    runs = [Outcome(*(x[j] for x in batch)) for j in order]
    return runs, int(np.max(batch.iterations))


def _checked(task: _Local, out: Outcome, weight) -> tuple[object, Outcome, int]:
    """The check of one plan, refined once (``settings.refine.repair``) if it is infeasible."""
    result = task.verdict(out.lam)
    if int(out.code) == REACHED and result.status == Status.INFEASIBLE:
        refined = task.run(out.lam, weight, relax=task.settings.refine.repair)
        again = task.verdict(refined.lam)
        if again.status == Status.CONVERGED:
            return again, refined, int(refined.iterations)
        return result, out, int(refined.iterations)
    return result, out, 0


def _continued(task: _Local, guesses) -> tuple[object, Outcome, int]:
    """The relaxation continuation of :func:`_attempts` in turn, until a plan passes."""
    total = 0
    for guess, weight in _attempts(task.constraints.weight):
        lam = guesses[guess]
        for relax in task.settings.local.relaxation:
            out = task.run(lam, weight, relax=relax)
            lam = out.lam
            total += int(out.iterations)
        result, out, k = _checked(task, out, weight)
        total += k
        if result.status == Status.CONVERGED:
            break
    return result, out, total
