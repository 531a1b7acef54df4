"""Every number of the reproduction, computed once: the experiment, the derivation, the
singularity analysis, the property checks and the iteration-count study.

:func:`compute` returns a :class:`Reproduction`, from which the claims, the
figures, ``results.json`` and ``report.md`` are made; nothing there is
computed again.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np

from ..experiment import (
    PAPER_EPS,
    PAPER_GAMMA,
    PAPER_LAM0,
    PAPER_TOL,
    initial_state,
    paper_reported,
    paper_solver,
    run_experiment,
)
from . import study

NEAR_OFFSETS = (-1.0, -0.1, -0.01, -0.001, 0.001, 0.01, 0.1, 1.0)
"""``q01`` of the initial points ``(q01, 0, 0, ±10)`` near C and G."""
LOOP_VIA = ((0.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 5.0))
"""Closed task-space path from point A: ``K(λ0) → 0 → (0, 0, 0, 5) → K(λ0)``."""


@dataclass
class Reproduction:
    """All results of one reproduction run (plain NumPy and Python values)."""

    steps: int
    rows: list[dict]
    derivation: object
    printed_entries: dict
    symbolic_vs_numerical: dict
    singular_formula: object
    singular_numerical: object
    small_interval: tuple[float, float]
    max_det_region: dict
    family: dict
    pointwise: dict
    study_cases: list
    study_readings: tuple
    near_points: list
    loops: list
    checks: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)

    @property
    def reported(self) -> dict:
        return paper_reported()


@contextmanager
def _timed(timings: dict, name: str, progress: Callable | None):
    """Time a stage into ``timings`` and report its start and end to ``progress``."""
    if progress is not None:
        progress(name, start=True)
    t0 = time.perf_counter()
    yield
    timings[name] = time.perf_counter() - t0
    if progress is not None:
        progress(name, start=False)


STAGES = (
    "solving points A–H",
    "symbolic derivation",
    "singularity analysis",
    "pointwise checks",
    "iteration-count study",
)


def compute(steps: int = 100, *, run_study: bool = True, progress=None) -> Reproduction:
    """Run everything the report needs.

    Parameters
    ----------
    steps : int
        RK4 steps on [0, T] for (16) and its sensitivities.
    run_study : bool
        Run the iteration-count study, the repeatability loops and the
        points near C and G (most of the compile time).
    progress : callable, optional
        ``progress(stage, start=bool)`` at the start and end of each stage.
    """
    from .. import singularities, symbolic  # noqa: F401  (loaded before any stage is timed)

    timings: dict = {}
    with _timed(timings, STAGES[0], progress):
        rows = run_experiment(steps=steps, solver=paper_solver())
    with _timed(timings, STAGES[1], progress):
        derived = _derivation(steps)
    with _timed(timings, STAGES[2], progress):
        singular = _singularity_analysis(steps)
    with _timed(timings, STAGES[3], progress):
        pointwise = _pointwise_checks(steps)
    readings, cases, near, loops = (), [], [], []
    if run_study:
        with _timed(timings, STAGES[4], progress):
            readings, cases, near, loops = _iteration_study(steps)
    return Reproduction(
        steps=steps,
        rows=rows,
        derivation=derived["derivation"],
        printed_entries=derived["printed"],
        symbolic_vs_numerical=derived["sym_vs_num"],
        singular_formula=singular["formula"],
        singular_numerical=singular["numerical"],
        small_interval=singular["interval"],
        max_det_region=singular["max_region"],
        family=singular["family"],
        pointwise=pointwise,
        study_cases=cases,
        study_readings=readings,
        near_points=near,
        loops=loops,
        checks=dict(symbolic_residuals=derived["exact"], roots=singular["roots"]),
        timings=timings,
    )


def _derivation(steps: int) -> dict:
    """The symbolic derivation, its printed entries, and its checks against the solver."""
    from .. import symbolic

    derivation = symbolic.derive()
    return dict(
        derivation=derivation,
        printed=symbolic.printed_entries_check(),
        sym_vs_num=_symbolic_vs_numerical(steps),
        exact=_symbolic_residuals(derivation),
    )


def _singularity_analysis(steps: int) -> dict:
    """The zeros of det E by the formula and from the solver, and det E near and along them."""
    from .. import singularities as sing

    integrator = _rk4(steps)
    formula = sing.algorithmic_singularities(method="formula", integrator=integrator)
    numerical = sing.algorithmic_singularities(method="numerical", integrator=integrator)
    interval = sing.small_determinant_interval(1e-6)
    region = np.linspace(-0.05, 0.05, 2001)
    coarse = np.linspace(-0.05, 0.05, 101)
    max_region = dict(
        formula=float(np.max(np.abs(sing.det_e_formula(region)))),
        numerical=float(np.max(np.abs(sing.det_e_numerical(coarse, integrator=integrator)))),
    )
    family = _family_curves(formula.roots, integrator)
    fine = sing.algorithmic_singularities(method="numerical", integrator=_rk4(2 * steps))
    return dict(
        formula=formula,
        numerical=numerical,
        interval=interval,
        max_region=max_region,
        family=family,
        roots=_root_checks(formula, numerical, fine),
    )


def _iteration_study(steps: int) -> tuple:
    """``(readings, cases, near, loops)``: the paper's points under every reading, the points
    near C and G, and the repeatability loops from A."""
    readings = study.readings(steps)
    paper_runs = [c for r in readings for c in study.paper_cases(r)]
    near_cases = [
        study.Case(readings[0], f"{side} q01={d:g}", (d, 0.0, 0.0, q04))
        for side, q04 in (("C", 10.0), ("G", -10.0))
        for d in NEAR_OFFSETS
    ]
    loop_cases = [
        study.Case(r, "A loop", initial_state("A"), (*LOOP_VIA, LOOP_VIA[0]), home_last=True)
        for r in _loop_readings(steps)
    ]
    results = study.run_cases(paper_runs + near_cases + loop_cases)
    n1, n2 = len(paper_runs), len(paper_runs) + len(near_cases)
    return readings, results[:n1], results[n1:n2], results[n2:]


def _rk4(steps):
    from ...model.integrators import RK4

    return RK4(steps)


def _loop_readings(steps):
    R = study.Reading
    return (
        R("euler", "extended inverse, Euler steps, γ = 0.2 (the paper's algorithm)", steps=steps),
        R("euler-pseudo", "pseudoinverse, Euler steps, γ = 0.2", pseudo=True, steps=steps),
        R("flow", "extended inverse, the flow (RK4 in θ, Δθ = 1)", "rk4", steps=steps),
        R(
            "flow-pseudo",
            "pseudoinverse, the flow (RK4 in θ, Δθ = 1)",
            "rk4",
            pseudo=True,
            steps=steps,
        ),
    )


def _symbolic_vs_numerical(steps: int, count: int = 6, seed: int = 0) -> dict:
    """The derived ``E`` and ``det E`` against ``J F`` from the solver at random configurations."""
    from ...model.bases import FourierBasis
    from ..singularities import e_matrix_numerical
    from ..symbolic import det_e_function, e_matrix_function

    rng = np.random.default_rng(seed)
    lam = rng.normal(size=(count, 8))
    q0 = rng.normal(size=(count, 4))
    E_sym = np.array(
        [e_matrix_function()(lam_k, q, PAPER_EPS, 1.0) for lam_k, q in zip(lam, q0, strict=True)],
        float,
    )
    det_sym = np.array([det_e_function()(*lam_k[:3], 1.0) for lam_k in lam], float)
    E_num = e_matrix_numerical(lam, q0, PAPER_EPS, FourierBasis((1, 2), 1.0), _rk4(steps))
    det_num = np.linalg.det(E_num)
    return dict(
        count=count,
        max_rel_entry=float(np.max(np.abs(E_num - E_sym)) / np.max(np.abs(E_sym))),
        max_rel_det=float(np.max(np.abs(det_num - det_sym) / np.abs(det_sym))),
    )


def _exact_value(expr) -> float:
    """``|expr|`` of a SymPy residual: 0.0 exactly when it simplifies to 0.

    A residual that does not vanish is evaluated at a fixed rational point
    (never 0.0 for a non-zero expression).
    """
    import sympy as sp

    expr = sp.simplify(expr)
    if expr == 0:
        return 0.0
    point = {s: sp.Rational(k + 2, k + 5) for k, s in enumerate(sorted(expr.free_symbols, key=str))}
    value = abs(complex(sp.N(expr.subs(point), 30)))
    return max(float(value), float(np.finfo(float).tiny))


def _symbolic_residuals(d) -> dict:
    """The residuals of eqs. (29), (30), (31) as printed (at T = 1), computed exactly."""
    import sympy as sp

    from ..symbolic import symbols

    T = symbols().T
    rows = d.E[:2, :].subs(T, 1) - sp.Matrix([[1, 0, 0, 0], [0, 1, 0, 0]])
    eq29 = sum(abs(_exact_value(v)) for v in rows) + _exact_value((d.det - d.eq29).subs(T, 1))
    return dict(
        eq29=float(eq29),
        eq30=_exact_value(d.eq30_residual_T1),
        eq31=_exact_value(d.eq31_residual),
    )


def sign_changes(f, roots, rel: float = 1e-7) -> list[bool]:
    """Whether ``f`` changes sign across each root, on a bracket of relative half-width ``rel``."""
    out = []
    for r in np.asarray(roots, float):
        d = max(rel * abs(r), 1e-300)
        left, right = np.asarray(f(np.array([r - d, r + d])), float)
        out.append(bool(left * right < 0))
    return out


def _root_checks(formula, numerical, fine) -> dict:
    """Sign changes of the derived det E across its zeros, and the error of the solver's zeros.

    The error of a zero of det(J F) is ``2·(16/15)|λ_N − λ_2N| + 8u|λ|`` (RK4
    with N and 2N steps, Richardson, and Brent's relative tolerance).
    """
    from ..singularities import det_e_formula
    from .predicates import RICHARDSON_MARGIN, RICHARDSON_RK4, UNIT_ROUNDOFF

    signs = sign_changes(det_e_formula, formula.algorithmic)
    n, n2 = np.sort(numerical.roots), np.sort(fine.roots)
    if n.size == n2.size:
        error = RICHARDSON_MARGIN * RICHARDSON_RK4 * np.abs(n - n2) + 8 * UNIT_ROUNDOFF * np.abs(n)
    else:
        error = np.full(n.shape, np.nan)
    return dict(
        sign_change=signs,
        numerical_fine=n2.tolist(),
        numerical_error=error.tolist(),
    )


def _family_curves(roots, integrator) -> dict:
    """``det E(λ10)`` on the family for Figs. 8 and 9: formula (dense) and ``det(J F)``."""
    from ..singularities import det_e_formula, det_e_numerical

    span = 2.5 * float(np.max(np.abs(roots))) if roots.size else 1e-5
    out = {}
    for name, lo, hi in (("wide", -12.0, 12.0), ("medium", -0.1, 0.1), ("close", -span, span)):
        x = np.linspace(lo, hi, 1201)
        xn = np.linspace(lo, hi, 41)
        out[name] = dict(
            lam10=x,
            formula=det_e_formula(x),
            lam10_numerical=xn,
            numerical=det_e_numerical(xn, integrator=integrator),
        )
    return out


def _pointwise_checks(steps: int) -> dict:
    """Regularity of ``J`` and ``DH`` and the two closed forms of the inverse at a few λ.

    Besides the values themselves each λ gets what their error bounds need:
    norms and condition numbers, and the differences ``‖J_N − J_2N‖₂``,
    ``‖E_N − E_2N‖₂`` between RK4 with ``N`` and ``2N`` steps.
    """
    import jax.numpy as jnp

    from ...inverses.augmenting import CoefficientScaling
    from ...model.bases import FourierBasis
    from ...solving.problem import Problem
    from ..singularities import _chained

    basis = FourierBasis((1, 2), 1.0)
    H = CoefficientScaling.paper(basis, 4, PAPER_EPS)
    problem = Problem.create(_chained(), initial_state("A"), basis=basis, integrator=_rk4(steps))
    finer = Problem.create(_chained(), initial_state("A"), basis=basis, integrator=_rk4(2 * steps))
    lams = _pointwise_configurations()
    checks = _pointwise_measures(problem, finer, H)
    raw = [checks(jnp.asarray(lam_k)) for lam_k in lams]
    paper_route = [
        _paper_route(
            problem,
            lams[i],
            np.asarray(raw[i]["J"]),
            np.asarray(raw[i]["F"]),
            np.asarray(raw[i]["J_fine"]),
            steps,
        )
        for i in (0, *range(3, len(lams)))
    ]
    out = [{k: float(v) for k, v in x.items() if k not in ("J", "F", "J_fine")} for x in raw]
    return dict(
        lam0=out[0],
        u1_zero=out[1],
        lam10_zero_on_family=out[2],
        random=out[3:],
        paper_route={
            k: max(x[k] for x in paper_route)
            for k in ("max_rel_E", "max_rel_J", "error_E", "error_J")
        },
    )


def _pointwise_configurations() -> np.ndarray:
    """The paper's λ0, λ0 with ``u1 = 0``, the family's point at ``λ10 = 0``, five random λ."""
    from ..singularities import h_invariant_family

    lam0 = np.array(PAPER_LAM0)
    u1_zero = lam0.copy()
    u1_zero[:3] = 0.0
    at_zero = h_invariant_family([0.0])[0]
    rng = np.random.default_rng(1)
    random = rng.normal(size=(5, 8))
    return np.vstack([lam0, u1_zero, at_zero, random])


def _pointwise_measures(problem, finer, H):
    """The compiled ``λ -> {name: value}`` of the pointwise checks (``finer``: 2N RK4 steps)."""
    import jax
    import jax.numpy as jnp

    from ...inverses.right import ClosedFormExtendedInverse, ExtendedInverse, Pseudoinverse
    from ...model.kinematics import endpoint_and_jacobian

    def norm(A):
        return jnp.linalg.norm(A, 2)

    @jax.jit
    def checks(lam):
        _, J = endpoint_and_jacobian(problem, lam)
        _, J2 = endpoint_and_jacobian(finer, lam)
        closed = ClosedFormExtendedInverse(H)(problem, lam, J)
        generic = ExtendedInverse(H)(problem, lam, J)
        DH = jax.jacfwd(H)(lam)
        F = H.kernel(lam)
        sv_DH = jnp.linalg.svd(DH, compute_uv=False)
        Jbar = jnp.vstack([J, DH])
        return dict(
            J=J,
            F=F,
            J_fine=J2,
            sigma_J=Pseudoinverse()(problem, lam, J).measure,
            rank_J=jnp.linalg.matrix_rank(J),
            sigma_DH=sv_DH[-1],
            sigma_max_DH=sv_DH[0],
            det_E=closed.measure,
            closed_vs_generic=jnp.max(jnp.abs(closed.matrix - generic.matrix))
            / jnp.max(jnp.abs(generic.matrix)),
            cond_E=jnp.linalg.cond(J @ F),
            cond_Jbar=jnp.linalg.cond(Jbar),
            norm_J=norm(J),
            norm_F=norm(F),
            norm_E=norm(J @ F),
            norm_H=jnp.linalg.norm(H(lam)),
            norm_Jbar_inv=norm(jnp.linalg.pinv(Jbar)),
            dJ=norm(J - J2),
            dE=norm((J - J2) @ F),
        )

    return checks


def _paper_route(problem, lam, J, F, J_fine, steps) -> dict:
    """E by the quadrature of eq. (28) and J by eq. (4) (Φ, B, Simpson) against J F and J.

    ``error_J`` and ``error_E`` bound the integration error of the difference:
    the sum of both routes' Richardson estimates (N against 2N steps or
    panels), each relative to the largest entry, plus the round-off of the
    Simpson sum over ``2N + 1`` nodes.
    """
    from ...model.linearisation import linearise
    from .predicates import RICHARDSON_MARGIN, RICHARDSON_RK4, roundoff_bound

    def rel(a, b, scale):
        return float(np.max(np.abs(a - b)) / np.max(np.abs(scale)))

    lin = linearise(problem, lam)
    fine = linearise(problem, lam, panels=2 * steps)
    E_quad = lin.integrate(lin.basis_matrix @ F)  # F(t) = P(t) F, eq. (23)
    E_quad_fine = fine.integrate(fine.basis_matrix @ F)
    J_quad, J_quad_fine = lin.jacobian(), fine.jacobian()
    E, E_fine = J @ F, J_fine @ F
    k = RICHARDSON_MARGIN * RICHARDSON_RK4
    floor = roundoff_bound(2 * steps + 1, 1.0)
    return dict(
        max_rel_E=rel(E_quad, E, E),
        max_rel_J=rel(J_quad, J, J),
        error_E=k * (rel(E_quad, E_quad_fine, E) + rel(E, E_fine, E)) + floor,
        error_J=k * (rel(J_quad, J_quad_fine, J) + rel(J, J_fine, J)) + floor,
    )


def linear_rate_prediction(e0: float, gamma: float = PAPER_GAMMA, tol: float = PAPER_TOL):
    """Iterations if the error shrank by exactly ``1 − γ`` per Euler step, and the flow's θ.

    ``N = ⌈ln(‖e0‖/tol)/ln(1/(1 − γ))⌉`` and ``θ* = ln(‖e0‖/tol)/γ`` (the flow
    (10) gives ``‖e(θ)‖ = ‖e0‖ e^{−γθ}`` exactly).
    """
    ratio = math.log(e0 / tol)
    return math.ceil(ratio / math.log(1.0 / (1.0 - gamma))), ratio / gamma
