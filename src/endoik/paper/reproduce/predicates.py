"""The predicate behind each verdict on the paper's claims: small pure functions.

Each function takes measured values (plain numbers, lists, dicts) and returns a
:class:`Verdict`.  A numeric predicate is one comparison ``measured op
threshold``; its verdict is ``holds`` exactly when the comparison is true.  A
claim that is not one comparison (a set of roots, a list of statuses) states
its predicate in words and returns its measured values as a list or dict.

The thresholds are computed here from what was measured, never copied from the
paper:

- exact (SymPy) identities hold when their residual is exactly 0;
- a floating-point identity (eqs. 14, 15, 26) holds to ``c·n·u·β``, the
  round-off bound of the computation with unit round-off ``u``, inner
  dimension ``n`` and ``β`` the condition number of the products and the
  solve (for example ``‖J‖‖F‖‖E⁻¹‖``);
- two fourth-order integrations agree to the sum of their integration errors,
  estimated by repeating each with twice the steps (Richardson:
  ``err(N) ≈ (16/15)‖x_N − x_2N‖``);
- a matrix is singular when its smallest singular value is below the bound on
  its error (Weyl: ``|σ_i(J) − σ_i(J + Δ)| ≤ ‖Δ‖₂``).
"""

from __future__ import annotations

import math
import operator
from dataclasses import dataclass

import numpy as np

HOLDS = "holds"
FAILS = "does not hold"
UNCHECKABLE = "cannot be checked"
VERDICTS = (HOLDS, FAILS, UNCHECKABLE)

UNIT_ROUNDOFF = float(np.finfo(np.float64).eps) / 2.0
"""``u``: the relative error of one float64 operation."""
RICHARDSON_RK4 = 16.0 / 15.0
"""``err(N) ≈ (16/15)‖x_N − x_2N‖`` for a fourth-order method."""
RICHARDSON_MARGIN = 2.0
"""Factor on a Richardson estimate where it serves as a bound: the estimate is
asymptotic, the factor leaves room for the next-order term."""
ROUNDOFF_SAFETY = 10.0
"""``c`` in ``c·n·u·β``: the worst-case constants of inner products and LU (γ_n ≈ n·u,
backward error of LU ≈ 3n·u·growth) with room for the growth of a 4 × 4 LU."""

OPS = {"<": operator.lt, "<=": operator.le, ">": operator.gt, ">=": operator.ge}


@dataclass(frozen=True)
class Verdict:
    """A verdict and what it was computed from.

    For a numeric predicate ``op`` and ``threshold`` are set and
    ``verdict == "holds"`` exactly when ``measured op threshold``; otherwise
    ``predicate`` says in words what was required of ``measured``.
    """

    verdict: str
    predicate: str
    measured: object = None
    op: str | None = None
    threshold: float | None = None

    @property
    def numeric(self) -> bool:
        return self.op is not None


STATEMENTS = {
    # What each predicate below asserts, in words (written into claims.json).
    "kinematic_singularity": (
        "σ_min(J) ≤ 2·(16/15)‖J_N − J_2N‖₂ + 16u‖J‖₂: the integration error of J "
        "(RK4 with N against 2N steps) plus the rank tolerance of NumPy's matrix_rank (Weyl)"
    ),
    "full_rank": "min σ_min(DH) > max σ_max(DH)·8·2u, the rank tolerance of NumPy's matrix_rank",
    "first_integral": (
        "max relative drift of H along the flow runs that keep the sign of λ10 ≤ the "
        "θ-integration error of the same runs: max |‖e(θ)‖/(‖e0‖e^(−γθ)) − 1| (the flow "
        "gives ‖e0‖e^(−γθ) exactly), or round-off if larger"
    ),
    "invariant_under_steps": (
        f"max relative drift of H along the Euler runs ≤ c·k·u, c = {ROUNDOFF_SAFETY:g}: "
        "round-off accumulated over the k steps of the longest run"
    ),
    "repeatable": (
        "‖λ_end − λ0‖ of the flow (extended inverse) ≤ ‖J̄⁻¹(λ0)‖₂·(tol + ‖H(λ_end) − "
        "H(λ0)‖₂): the end-point tolerance and the θ-integration drift of H, mapped back to "
        "λ by the extended Jacobian J̄ = (J; DH) of (13) (first order)"
    ),
    "start_coordinate_zero": (
        "max |q01| over the starts ≤ r·u·(2 + 6π), the rounding of r cos θ for θ in "
        "[0, 2π), so that λ10 = −q01/T is 0"
    ),
    "below_tolerance": (
        "the largest final error (ours, ours re-integrated with 2N steps, the paper's) < tol"
    ),
    "monotone": "max ‖e_(k+1)‖/‖e_k‖ over the converging runs ≤ 1 (the error never grows)",
}


def compare(measured: float, op: str, threshold: float, predicate: str) -> Verdict:
    """``holds`` iff ``measured op threshold``; a non-finite value cannot be checked."""
    if op not in OPS:
        raise ValueError(f"op must be one of {sorted(OPS)}, got {op!r}")
    measured, threshold = float(measured), float(threshold)
    if not (math.isfinite(measured) and math.isfinite(threshold)):
        return Verdict(UNCHECKABLE, predicate + " (a value is not finite)", None)
    ok = OPS[op](measured, threshold)
    return Verdict(HOLDS if ok else FAILS, predicate, measured, op, threshold)


def _all(ok: bool, predicate: str, measured) -> Verdict:
    return Verdict(HOLDS if ok else FAILS, predicate, measured)


def roundoff_bound(n: int, beta: float) -> float:
    """``c·n·u·β``: the round-off bound of a computation of inner dimension ``n`` and condition
    ``β`` (Higham, *Accuracy and Stability of Numerical Algorithms*, §3 and §9)."""
    return ROUNDOFF_SAFETY * n * UNIT_ROUNDOFF * float(beta)


def determinant_error_bound(delta: float, norm: float, n: int) -> float:
    """``|det(E + Δ) − det E| ≤ n ‖Δ‖₂ (‖E‖₂ + ‖Δ‖₂)^(n−1)`` (telescoping over columns and
    Hadamard's inequality)."""
    return n * delta * (norm + delta) ** (n - 1)


# --- the derivation (eqs. 28–31) ------------------------------------------------------------


def printed_entries(equal: dict[str, bool]) -> Verdict:
    """The entries of E printed after eq. (28): each equals the derived entry exactly."""
    return _all(
        all(equal.values()),
        "every printed entry equals the derived one (their difference expands to 0 in SymPy)",
        dict(equal),
    )


def exact_identity(residual: float, what: str) -> Verdict:
    """An identity between closed forms: it holds iff its SymPy residual is exactly 0."""
    return compare(abs(residual), "<=", 0.0, f"|{what}| = 0 exactly (SymPy, no round-off)")


# --- singularities (Sec. VI) ----------------------------------------------------------------


def singularity_count(
    algorithmic, sign_changes, formula_roots, numerical_roots, numerical_error, printed_count: int
) -> Verdict:
    """Besides λ10 = 0 there are ``printed_count`` zeros of det E on the family.

    ``algorithmic`` are the zeros of the derived det E other than λ10 = 0 and
    ``sign_changes[i]`` whether det E changes sign across ``algorithmic[i]``
    (a bracket of relative width 1e-7).  Every zero of the derived det E
    (``formula_roots``, λ10 = 0 included) must be matched by a zero of det(J F)
    from the solver (``numerical_roots``) to within ``numerical_error``, the
    bound on the integration error of that zero.
    """
    f = np.sort(np.asarray(formula_roots, float))
    n = np.sort(np.asarray(numerical_roots, float))
    err = np.asarray(numerical_error, float)
    matched = f.size == n.size == err.size and bool(np.all(np.abs(f - n) <= err))
    ok = len(algorithmic) == printed_count and all(sign_changes) and matched
    return _all(
        ok,
        f"exactly {printed_count} zeros of the derived det E besides λ10 = 0, each a sign "
        "change of det E, and every zero matched by a zero of det(J F) from the solver to "
        "within its integration error (2·(16/15)|λ_N − λ_2N| + 8u|λ|)",
        dict(
            algorithmic=[float(v) for v in algorithmic],
            sign_change=[bool(s) for s in sign_changes],
            formula=f.tolist(),
            numerical=n.tolist(),
            numerical_error=err.tolist(),
        ),
    )


def printed_digits_tolerance(printed: str) -> float:
    """Half a unit in the last printed digit of ``printed`` (``"0.47e-05"`` → 5e-08)."""
    mantissa, _, exponent = printed.lower().partition("e")
    decimals = len(mantissa.partition(".")[2])
    return 0.5 * 10.0 ** (-decimals + (int(exponent) if exponent else 0))


def printed_root(root: float, printed: str) -> Verdict:
    """A printed root agrees with the computed one to the digits printed."""
    return compare(
        abs(root - float(printed)),
        "<=",
        printed_digits_tolerance(printed),
        f"|computed root − {printed}| ≤ half a unit in the last printed digit",
    )


def kinematic_singularity(sigma_min: float, bound: float) -> Verdict:
    """J is singular: its smallest singular value is within the bound on its error."""
    return compare(sigma_min, "<=", bound, STATEMENTS["kinematic_singularity"])


def small_determinant(worst: float, bound: float) -> Verdict:
    """The paper's bound on |det E| over a region (largest value on a grid)."""
    return compare(worst, "<", bound, "max |det E| on the region (grids) < the printed bound")


def singular_where_u1_vanishes(sigma_j, bound_j, det_e, bound_e) -> Verdict:
    """At u1 ≡ 0, J is singular and det E = 0, each within its error bound."""
    ok = sigma_j <= bound_j and abs(det_e) <= bound_e
    return _all(
        ok,
        "σ_min(J) ≤ its error bound (as for λ10 = 0) and |det E| ≤ n‖ΔE‖₂(‖E‖₂ + ‖ΔE‖₂)^(n−1), "
        "the error of det E for the error ΔE of E",
        dict(sigma_min_J=sigma_j, bound_J=bound_j, det_E=det_e, bound_det_E=bound_e),
    )


# --- the experiment (Sec. V, Figs. 2–7) -----------------------------------------------------


def no_convergence(statuses: dict[str, str]) -> Verdict:
    """None of the runs ends ``converged``."""
    return _all(
        all(s != "converged" for s in statuses.values()),
        "no run ends with status converged",
        dict(statuses),
    )


def all_converge(statuses: dict[str, str]) -> Verdict:
    """Every run ends ``converged``."""
    return _all(
        all(s == "converged" for s in statuses.values()),
        "every run ends with status converged",
        dict(statuses),
    )


def start_coordinate_zero(q01: float, bound: float) -> Verdict:
    """λ10 = −q01/T is 0: |q01| is no more than the rounding of ``r cos θ`` at θ = 90°, 270°.

    ``bound`` is ``r·u·(2 + 6π)``: θ = radians(angle) carries a relative error of
    3u, so ``|Δθ| ≤ 6πu`` on [0, 2π), plus one rounding each for cos and the product.
    """
    return compare(abs(q01), "<=", bound, STATEMENTS["start_coordinate_zero"])


def iteration_count(status: str, ours: int, printed: int) -> Verdict:
    """A run converges in the printed number of iterations (integers: exact)."""
    if status != "converged":
        return _all(
            False,
            f"the run converges, in exactly {printed} iterations",
            dict(status=status, iterations=ours),
        )
    return compare(
        abs(ours - printed),
        "<=",
        0,
        f"|our iterations − {printed}| ≤ 0 (counts are integers, printed exactly)",
    )


def below_tolerance(worst: float, tol: float) -> Verdict:
    """Final errors (ours, re-integrated, and the paper's) below the tolerance."""
    return compare(worst, "<", tol, STATEMENTS["below_tolerance"])


def monotone(worst_ratio: float) -> Verdict:
    """'Converges in a very smooth way': the error never grows from one iteration to the next."""
    return compare(worst_ratio, "<=", 1.0, STATEMENTS["monotone"])


def figures() -> Verdict:
    """The figures are absent from the text."""
    return Verdict(UNCHECKABLE, "none: the text of the paper has no figures", None)


# --- properties (eqs. 14, 15, 20, 26, Sec. III, IV, VI) --------------------------------------


def roundoff_identity(residual: float, bound: float, what: str, beta: str, n: int = 8) -> Verdict:
    """A floating-point identity holds to its round-off bound ``c·n·u·β``."""
    return compare(
        residual, "<=", bound, f"{what} ≤ c·n·u·β with β = {beta}, n = {n}, c = {ROUNDOFF_SAFETY:g}"
    )


def routes_agree(difference: dict, bound: dict) -> Verdict:
    """Two fourth-order routes agree to the sum of their integration errors, entry by entry."""
    ok = all(difference[k] <= bound[k] for k in difference)
    return _all(
        ok,
        "for J and for E: the relative difference of the two routes ≤ the sum of their "
        "integration errors (each 2·(16/15)‖x_N − x_2N‖/‖x‖ for N against 2N steps, plus "
        "the round-off of the Simpson sum); the largest difference over the configurations "
        "against the largest bound",
        dict(difference=dict(difference), bound=dict(bound)),
    )


def full_rank(sigma_min: float, bound: float) -> Verdict:
    """A matrix has full rank: its smallest singular value exceeds the rank tolerance."""
    return compare(sigma_min, ">", bound, STATEMENTS["full_rank"])


def first_integral(drift: float, theta_error: float) -> Verdict:
    """H is conserved by the flow to the θ-integration error of the same runs."""
    return compare(drift, "<=", theta_error, STATEMENTS["first_integral"])


def invariant_under_steps(drift: float, bound: float) -> Verdict:
    """H is invariant under the algorithm's own steps: the drift is round-off."""
    return compare(drift, "<=", bound, STATEMENTS["invariant_under_steps"])


def repeatable(gap: float, bound: float) -> Verdict:
    """A closed task-space path returns to λ0 within what the tolerance and H drift allow."""
    return compare(gap, "<=", bound, STATEMENTS["repeatable"])
