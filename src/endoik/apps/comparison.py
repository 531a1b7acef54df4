"""Every right inverse, with the fixed and the adaptive step, on a set of problems.

A :class:`Method` is a right inverse with a step rule.  :func:`chained_methods`
lists the ones available for the chained form; :func:`compare` runs
each on each problem and returns one row per (method, problem), with the
status, iterations, final and verified errors, and the wall time of the solve
(compilation excluded, median of repeated runs).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..common.x64 import enable_x64


@dataclass(frozen=True)
class Method:
    """A right inverse and a step rule, under one name.

    Attributes
    ----------
    name : str
        E.g. ``"extended"`` or ``"pseudo+adaptive"``.
    inverse : right inverse
    step : step rule or None
        ``None``: the fixed Euler step with ``gamma``.
    gamma : float
    description : str
    """

    name: str
    inverse: object
    step: object = None
    gamma: float = 0.2
    description: str = ""

    def solver(self, tol: float, max_iter: int, record: bool = False):
        from ..solving.solver import JacobianIK

        return JacobianIK(
            self.inverse,
            gamma=self.gamma,
            tol=tol,
            max_iter=max_iter,
            record=record,
            step=self.step,
        )


def paper_methods():
    """:func:`chained_methods` as the paper's commands run them: the paper's basis, ``ε`` and
    ``γ`` (``endoik compare``, ``endoik track``)."""
    from ..model.bases import FourierBasis
    from ..paper.experiment import PAPER_EPS, PAPER_GAMMA, PAPER_HARMONICS, PAPER_T

    return chained_methods(FourierBasis(PAPER_HARMONICS, PAPER_T), eps=PAPER_EPS, gamma=PAPER_GAMMA)


def chained_methods(basis, *, eps: float, gamma: float):
    """The inverses available for the chained form on ``basis``, each with the fixed step
    ``γ`` and with the adaptive step (the paper's commands pass the paper's ``ε`` and ``γ``).

    ``extended`` (the paper's map (19), closed form (26)), ``exchange`` (the
    amplitude-exchange map of :mod:`endoik.inverses.maps`), ``selection`` (the same
    with ``β = 0``: a linear coordinate selection), ``pseudo`` (L²) and
    ``damped`` (``δ = √ε``); ``NAME+adaptive`` uses :class:`AdaptiveStep`.
    """
    from ..inverses.augmenting import CoefficientScaling
    from ..inverses.maps import escape_map
    from ..inverses.right import ClosedFormExtendedInverse, DampedPseudoinverse, Pseudoinverse
    from ..solving.stepping import AdaptiveStep

    inverses = (
        (
            "extended",
            ClosedFormExtendedInverse(CoefficientScaling.paper(basis, 4, eps)),
            "extended inverse, paper's map (19)",
        ),
        (
            "exchange",
            ClosedFormExtendedInverse(escape_map(basis)),
            "extended inverse, amplitude-exchange map",
        ),
        (
            "selection",
            ClosedFormExtendedInverse(escape_map(basis, beta=0.0)),
            "extended inverse, coordinate selection (exchange with β = 0)",
        ),
        ("pseudo", Pseudoinverse(), "L² pseudoinverse"),
        ("damped", DampedPseudoinverse(float(np.sqrt(eps))), "damped pseudoinverse, δ = √ε"),
    )
    methods = []
    for name, inverse, text in inverses:
        methods.append(Method(name, inverse, None, gamma, f"{text}, fixed γ = {gamma:g}"))
        methods.append(
            Method(f"{name}+adaptive", inverse, AdaptiveStep(), gamma, f"{text}, adaptive")
        )
    return tuple(methods)


def select_methods(methods: Sequence[Method], names: Sequence[str] | None) -> tuple[Method, ...]:
    """The methods called ``names`` (all when ``None``), in the order given."""
    if not names:
        return tuple(methods)
    by_name = {m.name: m for m in methods}
    unknown = [n for n in names if n not in by_name]
    if unknown:
        from ..common.errors import InputError

        raise InputError("methods", f"names among {', '.join(by_name)}", ", ".join(unknown))
    return tuple(by_name[n] for n in names)


def compare(
    problems: Sequence[tuple[str, object]],
    methods: Sequence[Method],
    lam0,
    *,
    tol: float = 1e-6,
    max_iter: int = 1000,
    repeats: int = 3,
    progress: Callable[[str], None] | None = None,
) -> list[dict]:
    """Run every method on every problem.

    Parameters
    ----------
    problems : sequence of (label, Problem)
        Unbatched problems, e.g. the paper's points.
    methods : sequence of Method
    lam0 : array (p,)
    tol, max_iter :
        Solver settings shared by all methods.
    repeats : int
        Timed runs per (method, problem); the median is reported.  Each method
        is compiled once, before timing.
    progress : callable, optional
        Called with a short text after each (method, problem).

    Returns
    -------
    list of dict
        One row per (method, problem): ``method``, ``point``, ``status``,
        ``iterations``, ``error``, ``verified_error``, ``verified`` (the
        verified error is below ``tol``), ``function_evaluations``,
        ``min_rcond``, ``wall_seconds`` and ``lam``.
    """
    from ..solving.solver import solve

    enable_x64()
    rows = []
    for method in methods:
        solver = method.solver(tol, max_iter)
        solve(problems[0][1], solver, lam0)  # compile once, untimed
        for label, problem in problems:
            sol, seconds = _timed_solve(problem, solver, lam0, repeats)
            rows.append(_row(method, label, sol, seconds, tol))
            if progress is not None:
                progress(f"{method.name} {label}")
    return rows


def _timed_solve(problem, solver, lam0, repeats: int):
    """The last of ``repeats`` solves (at least one), and the median of their wall times."""
    from ..solving.solver import solve

    times = []
    for _ in range(max(int(repeats), 1)):
        start = time.perf_counter()
        sol = solve(problem, solver, lam0)
        times.append(time.perf_counter() - start)
    return sol, float(np.median(times))


def _row(method: Method, label: str, sol, seconds: float, tol: float) -> dict:
    """One row of :func:`compare`: how the method's solve of one problem ended."""
    verified = float(sol.verified_error)
    return dict(
        method=method.name,
        point=label,
        status=sol.status.label,
        iterations=int(sol.iterations),
        error=float(sol.error),
        verified_error=verified,
        verified=bool(sol.success and verified < tol),
        function_evaluations=int(sol.function_evaluations),
        min_rcond=float(sol.min_rcond),
        wall_seconds=seconds,
        lam=[float(v) for v in sol.lam],
    )


CONVERGENCE_METHODS = ("extended", "extended+adaptive", "pseudo+adaptive")
"""Methods drawn in the convergence figure of ``endoik compare --plots``."""
ESCAPE_METHODS = ("extended", "exchange", "pseudo", "exchange+adaptive")
"""Methods whose runs from C are analysed in the escape figure."""


def error_histories(methods, problems, lam0, *, tol=1e-6, max_iter=1000) -> dict:
    """``{method: {label: ‖e_k‖ history}}`` for the given unbatched problems."""
    from ..solving.solver import solve

    out = {}
    for method in methods:
        solver = method.solver(tol, max_iter, record=True)
        out[method.name] = {
            label: np.asarray(solve(p, solver, lam0).error_history) for label, p in problems
        }
    return out


def escape_traces(methods, problem, lam0, *, tol=1e-6, max_iter=1000) -> dict:
    """Along each method's run on ``problem``: the error, the conditioning, λ10 and ‖ũ1‖.

    ``σ_min(J|ker DH)`` is given for extended inverses (their own ``H``); see
    :mod:`endoik.apps.conditioning`.  ``ũ1`` is ``u1``'s non-constant part, its
    coefficients after ``λ10`` in the first input's block.
    """
    from ..solving.solver import solve
    from .conditioning import conditioning_along

    first = problem.basis.sizes[0]
    traces = {}
    for method in methods:
        sol = solve(problem, method.solver(tol, max_iter, record=True), lam0)
        H = getattr(method.inverse, "augmenting_map", None)
        cond = conditioning_along(problem, sol.lam_history, H)
        traces[method.name] = dict(
            error=np.asarray(sol.error_history),
            lam10=sol.lam_history[:, 0],
            amplitude=np.linalg.norm(sol.lam_history[:, 1:first], axis=1),
            status=sol.status.label,
            iterations=int(sol.iterations),
            **cond,
        )
    return traces
