"""From names to endoik objects: systems, bases, inverses, λ0, and a whole sweep's spec.

Systems and inverses come from :mod:`endoik.robots.registry`, by the same names as
``endoik solve``.  The atlas keeps its settings as short strings (``extended``,
``fourier:1,2``) so that a store records exactly what it holds and a worker on
another machine rebuilds the same solver.  Built objects are cached per
process: JAX compiles a solve once per system object, so the same name must
give the same object.
"""

from __future__ import annotations

import itertools
import re
from functools import cache, lru_cache

import numpy as np

from ...common.errors import InputError
from ...common.validate import as_vector, integer_at_least, non_negative, positive
from .defaults import DEFAULTS
from .spec import AtlasSpec, Grid, Settings

STEPS = ("fixed", "adaptive")
"""Step rules: the Euler step γ of eq. (10), or :class:`~endoik.solving.stepping.AdaptiveStep`."""


@cache
def system_entry(name: str):
    """The :class:`~endoik.robots.registry.SystemEntry` of a built-in name or a system file.

    Cached, so that a process builds one system object per name (JAX compiles
    a solve once per system object).
    """
    from ...robots import registry

    return registry.resolve(name, "system")


@cache
def basis_from_spec(text: str):
    """``fourier:1,2`` → ``FourierBasis((1, 2))``; ``legendre:2,4`` → ``LegendreBasis((2, 4))``.

    Plain ``1,2`` means Fourier harmonics (as ``endoik solve --basis``); an
    optional ``@T`` sets the horizon, e.g. ``fourier:1,2@2``.
    """
    from ...model.bases import FourierBasis, LegendreBasis

    text = text.strip()
    if text[:1].isdigit():
        text = f"fourier:{text}"
    match = re.fullmatch(r"(fourier|legendre):([\d,\s]+)(?:@([^@]+))?", text)
    if not match:
        raise InputError("basis", "fourier:h1,h2,... or legendre:d1,d2,... (optionally @T)", text)
    kind, numbers, horizon = match.groups()
    try:
        orders = tuple(int(v) for v in numbers.split(",") if v.strip())
        T = 1.0 if horizon is None else float(horizon)
    except ValueError:
        raise InputError("basis", "integers after the colon and a number after @", text) from None
    return (FourierBasis if kind == "fourier" else LegendreBasis)(orders, T)


def basis_spec(basis) -> str:
    """The string form of a Fourier or Legendre basis (inverse of :func:`basis_from_spec`)."""
    from ...model.bases import FourierBasis

    kind, orders = (
        ("fourier", basis.harmonics)
        if isinstance(basis, FourierBasis)
        else ("legendre", basis.degrees)
    )
    text = f"{kind}:{','.join(str(v) for v in orders)}"
    return text if basis.T == 1.0 else f"{text}@{basis.T:g}"


def make_inverse(name: str, eps: float, basis, n_outputs: int):
    """The right inverse called ``name`` (:data:`endoik.robots.registry.INVERSES`) for ``basis``."""
    from ...robots import registry

    return registry.make_inverse(name, basis, n_outputs, eps)


def make_step(name: str):
    """``None`` (the solver's fixed step γ) or the adaptive step rule."""
    if name not in STEPS:
        raise InputError("step", f"one of {', '.join(STEPS)}", repr(name))
    if name == "fixed":
        return None
    from ...solving.stepping import AdaptiveStep

    return AdaptiveStep()


def make_settings(
    entry,
    *,
    inverses=(None,),
    gammas=(DEFAULTS["gamma"],),
    epss=(DEFAULTS["eps"],),
    lam0s=(None,),
    bases=(None,),
    step_rules=("fixed",),
) -> tuple[Settings, ...]:
    """Every combination of the given values, in the order inverse, basis, λ0, ε, γ, step.

    ``None`` stands for the system's default: its inverse
    (:func:`endoik.robots.registry.default_inverse`), its Fourier basis, and its λ0
    carried over to the basis (:func:`endoik.robots.registry.initial_configuration`).
    """
    from ...robots import registry

    system = entry.system
    out = []
    for inverse, basis, lam0, eps, gamma, step in itertools.product(
        inverses, bases, lam0s, epss, gammas, step_rules
    ):
        inverse = inverse or registry.default_inverse(system)
        b = basis_from_spec(basis or ",".join(map(str, registry.default_harmonics(system))))
        if b.n_inputs != system.n_inputs:
            raise InputError("basis", f"{system.n_inputs} input blocks", basis_spec(b))
        eps = non_negative(eps, "eps")
        make_inverse(inverse, eps, b, system.n_outputs)  # checks the name and the basis
        make_step(step)
        if lam0 is None:
            lam = registry.initial_configuration(system, b)
        else:
            lam = as_vector(lam0, "lam0", b.size)
        out.append(
            Settings(
                inverse=inverse,
                gamma=positive(gamma, "gamma"),
                eps=eps,
                lam0=tuple(float(v) for v in lam),
                basis=basis_spec(b),
                step=step,
            )
        )
    return tuple(out)


def make_spec(
    *,
    system: str = DEFAULTS["system"],
    resolution: int = DEFAULTS["resolution"],
    extent: float = DEFAULTS["extent"],
    chunk: int | None = DEFAULTS["chunk"],
    workers: int | None = None,
    axes: tuple[str, str] | None = None,
    center=None,
    target=None,
    steps: int = DEFAULTS["steps"],
    tol: float = DEFAULTS["tol"],
    max_iter: int = DEFAULTS["max_iter"],
    integrator: str = "rk4",
    **settings,
) -> AtlasSpec:
    """Build and check a sweep; ``settings`` are the lists of :func:`make_settings`.

    ``system`` is a built-in name (``endoik systems``) or a system file.  The
    grid varies two state components around ``center``: by default the first
    and the last of a chained form (``q1``, ``q4``: the paper's plane) and the
    first two of any other system (the position ``x``, ``y`` of a robot), and
    ``center`` is the target when the output is the state, else the origin.
    ``chunk=None`` picks the task size from the resolution and the ``workers`` (the CPU
    count if ``None``): :func:`auto_chunk`.
    States and target are in the system's own coordinates (the car's for
    ``car-chained``).
    """
    entry = system_entry(system)
    integrator = _integrator_name(entry, integrator)
    names = tuple(entry.state_names)
    target, center = _target_and_center(entry, target, center)
    grid = Grid(
        axes=tuple(_default_axes(entry) if axes is None else axes),
        resolution=integer_at_least(resolution, "resolution", 1),
        extent=positive(extent, "extent"),
        center=tuple(float(v) for v in center),
    )
    settings = make_settings(entry, **settings)
    if chunk is None:
        chunk = auto_chunk(entry.system, grid.resolution, settings, steps, workers)
    spec = AtlasSpec(
        system=system,
        state_names=names,
        target=tuple(float(v) for v in target),
        grid=grid,
        settings=settings,
        steps=steps,
        tol=tol,
        max_iter=max_iter,
        chunk=chunk,
        integrator=integrator,
        output_names=_target_axes(entry, grid.axes),
    )
    if entry.transform is not None:
        _check_transformable(spec)
    return spec


def _target_axes(entry, axes) -> tuple[str, ...]:
    """The task-space names a grid of targets needs (none for a grid of states, so that
    its stored spec stays as it was)."""
    states = tuple(entry.state_names)
    return () if any(a in states for a in axes) else tuple(entry.output_names)


def _integrator_name(entry, integrator) -> str:
    """The integrator's name in lower case; ``exact`` only for a system it evaluates exactly."""
    integrator = str(integrator).strip().lower()
    if integrator == "exact":
        from ...model.exact import check_system

        check_system(entry.system, "--integrator")
    return integrator


def _target_and_center(entry, target, center) -> tuple[np.ndarray, np.ndarray]:
    """The target (default: the origin) and the grid's centre (default: the target when the
    output is the state, else the origin), checked against the system's sizes."""
    n_states, n_outputs = len(entry.state_names), len(entry.output_names)
    target = np.zeros(n_outputs) if target is None else target
    target = as_vector(target, "target", n_outputs)
    if center is None:
        center = target if len(target) == n_states else np.zeros(n_states)
    return target, as_vector(center, "center", n_states)


def _default_axes(entry) -> tuple[str, str]:
    """``q1``, ``q4`` (first and last state) of a chained form, else the first two states."""
    names = tuple(entry.state_names)
    chained = entry.transform is None and entry.system.name.startswith("chained")
    return (names[0], names[-1]) if chained else names[:2]


def _check_transformable(spec: AtlasSpec) -> None:
    """Every grid state and the target must map to the solver's coordinates."""
    n = spec.grid.resolution
    corner = slice(0, n, max(1, n - 1))
    to_solver(spec, spec.states(corner, corner).reshape(-1, len(spec.state_names)), "center")
    to_solver(spec, spec.targets(corner, corner).reshape(-1, len(spec.target)), "target")


def to_solver(spec: AtlasSpec, states, name: str = "q0") -> np.ndarray:
    """States (or a target) in the coordinates the solver integrates (the same but for
    ``car-chained``, whose car states map to the chained form)."""
    entry = system_entry(spec.system)
    states = np.asarray(states, dtype=float)
    return states if entry.transform is None else entry.transform.to_chained(states, name)


@lru_cache(maxsize=32)
def solver_parts(spec_json: str, setting: int):
    """``(system, basis, integrator, solver, lam0)`` of one setting, built once per process."""
    from ...model.exact import Exact
    from ...model.integrators import RK4
    from ...solving.solver import JacobianIK

    spec = AtlasSpec.from_json(spec_json)
    s = spec.settings[setting]
    system = system_entry(spec.system).system
    basis = basis_from_spec(s.basis)
    inverse = make_inverse(s.inverse, s.eps, basis, system.n_outputs)
    solver = JacobianIK(
        inverse,
        gamma=s.gamma,
        tol=spec.tol,
        max_iter=spec.max_iter,
        record=False,
        step=make_step(s.step),
    )
    integrator = Exact() if spec.integrator == "exact" else RK4(spec.steps)
    return system, basis, integrator, solver, np.asarray(s.lam0)


def auto_chunk(system, resolution: int, settings, steps: int, workers: int | None) -> int:
    """Grid points per task when ``--chunk`` is not given.

    Whole grid rows, as many as give each worker about ``TASKS_PER_WORKER`` tasks (one row
    at least), at most ``MAX_CHUNK`` points and no more than the machine's memory holds
    for the largest basis (halved until :func:`~endoik.common.resources.check_problem`
    passes; part of a row when even one row is too much).  A large task is one large
    ``vmap``ped batch: the per-task costs (a launch, a write, a round trip to the
    scheduler) are paid fewer times.
    """
    import os

    from ...common.resources import check_problem
    from .defaults import MAX_CHUNK, TASKS_PER_WORKER

    n = resolution
    workers = workers or os.cpu_count() or 1
    rows = max(1, min(n * n // (TASKS_PER_WORKER * workers) // n, MAX_CHUNK // n, n))
    chunk = rows * n
    p = max(basis_from_spec(s.basis).size for s in settings)
    while chunk > 1:
        try:
            check_problem(system.n_states, system.n_inputs, p, steps, batch=chunk)
            break
        except InputError:
            chunk = chunk // 2 // n * n if chunk // 2 >= n else chunk // 2
    return int(chunk)


def check_sizes(spec: AtlasSpec) -> None:
    """Refuse a sweep whose tiles cannot be solved on this machine, before anything is written."""
    from ...common.resources import check_problem

    system = system_entry(spec.system).system
    tr, tc = spec.tile_shape
    for s in spec.settings:
        basis = basis_from_spec(s.basis)
        check_problem(
            system.n_states,
            system.n_inputs,
            basis.size,
            spec.steps,
            batch=tr * tc,
            names={"system": "--system", "basis": "--basis", "steps": "--steps"},
        )


def measure_name(spec: AtlasSpec, setting: int) -> str:
    """The singularity measure of a setting's inverse (``det E`` or ``σ_min(J)``)."""
    return solver_parts(spec.to_json(), setting)[3].inverse.measure_name
