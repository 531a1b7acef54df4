"""Why do our iteration counts differ from the paper's?  Other readings of eq. (10).

The paper counts "iterations" of the flow (10) without saying how it
discretised the flow in θ, how it integrated the chained form (16), or how it
counted.  This module reruns the experiment under a set of readings of the
text — Euler or RK4 steps in θ, the flow itself (small θ steps), other
stopping norms and counting conventions, other integrators of (16), the
coefficients of an orthonormal basis, other placements of ε, and the matrix
``E`` with the entry printed in the paper — always with the paper's γ, λ0, ε
and tolerance.  Every reading is run once, as written; nothing is tuned.

All readings with the same θ scheme run as one
``vmap`` over (reading, point) pairs inside one ``lax.while_loop``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import jax.numpy as jnp
import numpy as np

from ...common.x64 import enable_x64
from ...model.bases import FourierBasis
from ...model.systems import chained_form
from ...solving.problem import Problem
from ...solving.status import Status
from ..experiment import (
    PAPER_EPS,
    PAPER_GAMMA,
    PAPER_HARMONICS,
    PAPER_LAM0,
    PAPER_STEPS,
    PAPER_T,
    PAPER_TOL,
    POINTS,
    initial_state,
)
from . import iteration


@dataclass(frozen=True)
class Reading:
    """One reading of how the paper discretised and counted (10).

    Parameters
    ----------
    name, description : str
    scheme : {"euler", "rk4"}
        One Euler or one classical RK4 step of (10) per θ step.
    dtheta : float
        The θ step.  With ``dtheta < 1`` the count reported is θ itself.
    eps : float
        ``ε`` in the augmenting map and its kernel.
    alpha : float
        ``H = λ_ik (λ_i0² + ε)^(−α)``; eq. (19) is ``α = 1/2``.
    printed_e : bool
        Use ``E`` with entry (3, 1) as printed (equal to entry (4, 1)).
    pseudo : bool
        Use the L² pseudoinverse instead of the extended inverse.
    orthonormal : bool
        Read λ0 as coefficients of the orthonormal basis ``1, √2 sin ωt, …``.
    integrator : {"rk4", "euler"}
        Explicit scheme for (16) (and, by differentiation, its Jacobian).
    steps : int
        Its number of steps on [0, T].
    """

    name: str
    description: str
    scheme: str = "euler"
    dtheta: float = 1.0
    eps: float = PAPER_EPS
    alpha: float = 0.5
    printed_e: bool = False
    pseudo: bool = False
    orthonormal: bool = False
    integrator: str = "rk4"
    steps: int = PAPER_STEPS


def readings(steps: int = PAPER_STEPS) -> tuple[Reading, ...]:
    """The readings the study runs; the first is ours (the library's solver)."""
    R = Reading
    few = max(1, steps // 10)
    return (
        R("euler", "one Euler step of (10) per iteration (ours)", steps=steps),
        R("rk4-theta", "one RK4 step of (10) per iteration, Δθ = 1", "rk4", steps=steps),
        R("flow", "the flow (10) itself: RK4 in θ, Δθ = 0.5; count θ", "rk4", 0.5, steps=steps),
        R("rk4-coarse", f"(16) by RK4 with {few} steps", steps=few),
        R("euler-time", f"(16) by explicit Euler, {steps} steps", integrator="euler", steps=steps),
        R(
            "orthonormal",
            "λ0 as coefficients of 1, √2 sin ωt, √2 cos ωt, …",
            orthonormal=True,
            steps=steps,
        ),
        R("eps-0", "ε = 0 in H and F (eqs. 19, 23)", eps=0.0, steps=steps),
        R("no-sqrt", "H = λ_ik/(λ_i0² + ε), without the square root", alpha=1.0, steps=steps),
        R(
            "printed-E",
            "E with entry (3,1) as printed, ∫(φ0+…)(q3+q2Φ32)dt",
            printed_e=True,
            steps=steps,
        ),
    )


@lru_cache(maxsize=1)
def _system():
    return chained_form()


def _paper_basis():
    return FourierBasis(PAPER_HARMONICS, PAPER_T)


@dataclass(frozen=True)
class Case:
    """One run: a reading, an initial state, waypoints in task space and a starting λ.

    The run reaches each waypoint in turn (``‖e‖₁ < tol``) and stops at the
    last; with ``home_last`` the last waypoint is ``K(lam0)``, the task-space
    point the run started from (a closed path in task space).
    """

    reading: Reading
    label: str
    q0: tuple[float, ...]
    waypoints: tuple[tuple[float, ...], ...] = ((0.0, 0.0, 0.0, 0.0),)
    lam0: tuple[float, ...] = PAPER_LAM0
    home_last: bool = False


@dataclass(frozen=True)
class CaseResult:
    """What one case did.

    ``status``, ``iterations`` and ``error`` refer to the stopping test
    ``‖e‖₂ < tol`` at the last waypoint (the run itself went on to
    ``‖e‖₁ < tol``; see :meth:`first_below`).  ``residuals`` are the largest
    identity (14) and annihilation (15) residuals of the library's inverse
    along the run and ``residual_scales`` the largest of their round-off scales
    ``‖J‖‖F‖‖E⁻¹‖`` and ``‖DH‖‖F‖‖E⁻¹‖``; ``h_drift`` the largest relative
    change of ``H``.
    """

    case: Case
    run_status: str
    steps: int
    lam: tuple[float, ...]
    turns: tuple[int, ...]
    h_drift: float
    residuals: tuple[float, float]
    residual_scales: tuple[float, float]
    errors: np.ndarray  # (steps + 1, r): e_k along the run
    lam10: np.ndarray  # (steps + 1,)

    def first_below(self, norm: str = "2", tol: float = PAPER_TOL) -> int | None:
        """The first step of the last leg at which ``‖e‖ < tol`` in ``norm`` ("2", "inf", "1")."""
        order = {"2": 2, "inf": np.inf, "1": 1}[norm]
        values = np.linalg.norm(self.errors, ord=order, axis=1)
        start = self.turns[-1] + 1 if self.turns else 0
        hit = np.flatnonzero(values[start:] < tol)
        return int(hit[0]) + start if hit.size else None

    @property
    def converged(self) -> bool:
        return self.run_status == "converged"

    @property
    def status(self) -> str:
        return self.run_status

    @property
    def iterations(self) -> float:
        """Steps to ``‖e‖₂ < tol`` for ``Δθ = 1``; θ for smaller steps (the flow's time)."""
        k = self.first_below("2") if self.converged else None
        k = self.steps if k is None else k
        return float(k) * self.case.reading.dtheta

    @property
    def error(self) -> float:
        k = self.first_below("2") if self.converged else None
        k = self.steps if k is None else k
        return float(np.linalg.norm(self.errors[min(k, len(self.errors) - 1)]))


def orthonormal_to_plain(lam) -> tuple[float, ...]:
    """Coefficients of ``1, √2 sin ωt, …`` as coefficients of ``1, sin ωt, …``."""
    basis = _paper_basis()
    return tuple(float(v) for v in np.asarray(lam) / np.sqrt(np.diag(basis.gram()) / basis.T))


def run_cases(cases: list[Case]) -> list[CaseResult]:
    """Run every case; cases sharing a θ scheme run in one batch (one compilation)."""
    enable_x64()
    groups: dict[str, list[int]] = {}
    for i, c in enumerate(cases):
        groups.setdefault(c.reading.scheme, []).append(i)
    out: list[CaseResult | None] = [None] * len(cases)
    basis = _paper_basis()
    for scheme, idx in groups.items():
        chosen = [cases[i] for i in idx]
        n_legs = max(len(c.waypoints) for c in chosen)
        cap = int(np.ceil(iteration.MAX_THETA * n_legs / min(c.reading.dtheta for c in chosen)))
        length = max(c.reading.steps for c in chosen)
        par = _parameters(chosen, n_legs)
        lam0 = [orthonormal_to_plain(c.lam0) if c.reading.orthonormal else c.lam0 for c in chosen]
        q0 = jnp.asarray([c.q0 for c in chosen], dtype=jnp.float64)
        problem = Problem(q0=q0, target=q0, system=_system(), basis=basis)
        raw = iteration.run_batch(
            problem,
            scheme,
            (cap, length),
            jnp.asarray(lam0, dtype=jnp.float64),
            par,
            PAPER_GAMMA,
            PAPER_TOL,
        )
        raw = {k: np.asarray(v) for k, v in raw.items()}
        for j, i in enumerate(idx):
            out[i] = _result(cases[i], raw, j, cap)
    return out  # type: ignore[return-value]


def _parameters(chosen, n_legs) -> dict:
    def column(values, dtype=jnp.float64):
        return jnp.asarray(values, dtype=dtype)

    par = {k: column([getattr(c.reading, k) for c in chosen]) for k in ("dtheta", "eps", "alpha")}
    for k in ("printed_e", "pseudo"):
        par[k] = column([getattr(c.reading, k) for c in chosen], bool)
    par["n_steps"] = column([c.reading.steps for c in chosen], jnp.int32)
    for k in ("rk_c", "rk_a", "rk_b", "rk_divisor"):
        par[k] = column([iteration.tableau(c.reading.integrator)[k] for c in chosen])
    par["home_last"] = column([c.home_last for c in chosen], bool)
    par["legs"] = column([len(c.waypoints) for c in chosen], jnp.int32)
    par["waypoints"] = column(
        [list(c.waypoints) + [c.waypoints[-1]] * (n_legs - len(c.waypoints)) for c in chosen]
    )
    return par


def _result(case, raw, j, cap) -> CaseResult:
    k = int(raw["k"][j])
    legs = len(case.waypoints)
    return CaseResult(
        case=case,
        run_status=Status(int(raw["status"][j])).label,
        steps=k,
        lam=tuple(float(v) for v in raw["lam"][j]),
        turns=tuple(int(t) for t in raw["turns"][j][: legs - 1]),
        h_drift=float(raw["h_drift"][j]),
        residuals=(float(raw["residuals"][j][0]), float(raw["residuals"][j][1])),
        residual_scales=(float(raw["scales"][j][0]), float(raw["scales"][j][1])),
        errors=raw["e_hist"][j, : min(k, cap) + 1],
        lam10=raw["lam10"][j, : min(k, cap) + 1],
    )


def paper_cases(reading: Reading, points: str = POINTS) -> list[Case]:
    """The paper's eight runs under one reading."""
    return [Case(reading, p, initial_state(p)) for p in points]


def table(results: list[CaseResult], reported: dict) -> list[dict]:
    """One row per reading: per-point counts and the mean |ours − paper| over the six points."""
    rows: dict[str, dict] = {}
    for r in results:
        row = rows.setdefault(
            r.case.reading.name,
            dict(name=r.case.reading.name, description=r.case.reading.description, points={}),
        )
        row["points"][r.case.label] = dict(
            status=r.status,
            iterations=r.iterations,
            error=r.error,
            h_drift=r.h_drift,
            first_below={n: r.first_below(n) for n in ("2", "inf", "1")},
        )
    for row in rows.values():
        diffs = [
            abs(p["iterations"] - reported[k][0])
            for k, p in row["points"].items()
            if reported[k][0] is not None and p["status"] == "converged"
        ]
        row["converged_of_six"] = len(diffs)
        row["mean_abs_difference"] = float(np.mean(diffs)) if diffs else None
    return list(rows.values())
