"""The verdicts on the paper's claims are computed: each predicate flips on a counter-example,
and every numeric entry of claims.json is ``measured op threshold``."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from endoik.paper.reproduce import predicates as pred
from endoik.paper.reproduce.predicates import FAILS, HOLDS, OPS, UNCHECKABLE, VERDICTS

U = pred.UNIT_ROUNDOFF


# --- the comparison itself -------------------------------------------------------------------


@settings(derandomize=True, max_examples=200, database=None)
@given(
    st.floats(-1e3, 1e3, allow_nan=False),
    st.sampled_from(sorted(OPS)),
    st.floats(-1e3, 1e3, allow_nan=False),
)
def test_compare_holds_exactly_when_the_comparison_is_true(measured, op, threshold):
    v = pred.compare(measured, op, threshold, "p")
    assert v.verdict == (HOLDS if OPS[op](measured, threshold) else FAILS)
    assert (v.measured, v.op, v.threshold) == (measured, op, threshold)


def test_compare_of_a_non_finite_value_cannot_be_checked():
    assert pred.compare(math.nan, "<", 1.0, "p").verdict == UNCHECKABLE
    assert pred.compare(1.0, "<", math.inf, "p").verdict == UNCHECKABLE


def test_compare_refuses_an_unknown_operator():
    with pytest.raises(ValueError, match="op"):
        pred.compare(1.0, "==", 1.0, "p")


# --- the derivation ---------------------------------------------------------------------------


def test_printed_entries_flip_on_the_3_1_entry():
    from endoik.paper.symbolic import printed_entries_check

    equal = {k: ok for k, ok in printed_entries_check().items() if "(corrected)" not in k}
    # E as printed after (28): its (3,1) entry is not the derived one.
    assert [k for k, ok in equal.items() if not ok] == [
        next(k for k in equal if k.startswith("(3,1)"))
    ]
    assert pred.printed_entries(equal).verdict == FAILS
    assert pred.printed_entries({k: True for k in equal}).verdict == HOLDS


def test_exact_identity_fails_on_any_residual():
    assert pred.exact_identity(0.0, "r").verdict == HOLDS
    assert pred.exact_identity(1e-300, "r").verdict == FAILS
    assert pred.exact_identity(-1e-300, "r").verdict == FAILS


def test_symbolic_residual_is_exactly_zero_only_for_zero():
    import sympy as sp

    from endoik.paper.reproduce.compute import _exact_value

    x, y = sp.symbols("x y", real=True)
    assert _exact_value((x + y) ** 2 - x**2 - 2 * x * y - y**2) == 0.0
    assert _exact_value(x - x * (1 + sp.Rational(1, 10**30))) > 0.0


# --- singularities ----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def formula_roots():
    from endoik.paper.singularities import default_grid, det_e_formula, find_roots

    return find_roots(det_e_formula, default_grid())


def _count(formula_roots, algorithmic, numerical_shift=0.0):
    from endoik.paper.reproduce.compute import sign_changes
    from endoik.paper.singularities import det_e_formula

    numerical = formula_roots + numerical_shift
    error = np.full(formula_roots.shape, 1e-12)
    return pred.singularity_count(
        algorithmic,
        sign_changes(det_e_formula, algorithmic),
        formula_roots,
        numerical,
        error,
        2,
    )


def test_singularity_count_flips_on_a_perturbed_root(formula_roots):
    algorithmic = formula_roots[formula_roots != 0.0]
    assert algorithmic.size == 2
    assert _count(formula_roots, algorithmic).verdict == HOLDS
    # A root moved by 1 %: det E keeps its sign across it.
    assert _count(formula_roots, algorithmic * np.array([1.01, 1.0])).verdict == FAILS
    # The solver's zeros farther from the formula's than their error bound.
    assert _count(formula_roots, algorithmic, numerical_shift=1e-10).verdict == FAILS
    # One root fewer than printed.
    assert _count(formula_roots, algorithmic[:1]).verdict == FAILS


def test_printed_digits_tolerance():
    assert pred.printed_digits_tolerance("0.47e-05") == pytest.approx(5e-8, rel=1e-12)
    assert pred.printed_digits_tolerance("-0.061e-05") == pytest.approx(5e-9, rel=1e-12)
    assert pred.printed_digits_tolerance("1.5") == pytest.approx(0.05, rel=1e-12)


def test_printed_root_flips(formula_roots):
    positive = float(formula_roots.max())
    printed = f"{positive / 1e-5:.2f}e-05"
    assert pred.printed_root(positive, printed).verdict == HOLDS
    assert pred.printed_root(positive * 1.05, printed).verdict == FAILS


def test_kinematic_singularity_flips():
    assert pred.kinematic_singularity(0.0, 1e-10).verdict == HOLDS
    assert pred.kinematic_singularity(4e-10, 1e-10).verdict == FAILS


def test_small_determinant_flips():
    assert pred.small_determinant(5e-7, 1e-6).verdict == HOLDS
    assert pred.small_determinant(1e-6, 1e-6).verdict == FAILS


def test_u1_zero_singularity_flips():
    assert pred.singular_where_u1_vanishes(0.0, 1e-10, 0.0, 1e-10).verdict == HOLDS
    assert pred.singular_where_u1_vanishes(0.0, 1e-10, 1e-3, 1e-10).verdict == FAILS
    assert pred.singular_where_u1_vanishes(1e-3, 1e-10, 0.0, 1e-10).verdict == FAILS


def test_determinant_error_bound_covers_a_perturbation():
    rng = np.random.default_rng(3)
    for _ in range(20):
        E = rng.normal(size=(4, 4))
        D = 1e-6 * rng.normal(size=(4, 4))
        bound = pred.determinant_error_bound(np.linalg.norm(D, 2), np.linalg.norm(E, 2), 4)
        assert abs(np.linalg.det(E + D) - np.linalg.det(E)) <= bound


# --- the experiment ---------------------------------------------------------------------------


def test_no_convergence_and_all_converge_flip():
    assert pred.no_convergence({"C": "singular", "G": "singular"}).verdict == HOLDS
    assert pred.no_convergence({"C": "converged", "G": "singular"}).verdict == FAILS
    assert pred.all_converge({"D": "converged", "E": "converged"}).verdict == HOLDS
    assert pred.all_converge({"D": "converged", "E": "max_iterations"}).verdict == FAILS


def test_start_coordinate_zero_flips():
    from endoik.paper.experiment import initial_state

    bound = 10.0 * U * (2 + 6 * math.pi)
    for p in "CG":
        assert pred.start_coordinate_zero(initial_state(p)[0], bound).verdict == HOLDS
    assert pred.start_coordinate_zero(1e-3, bound).verdict == FAILS


def test_iteration_count_flips():
    assert pred.iteration_count("converged", 71, 71).verdict == HOLDS
    assert pred.iteration_count("converged", 70, 71).verdict == FAILS
    v = pred.iteration_count("singular", 71, 71)
    assert v.verdict == FAILS and not v.numeric


def test_below_tolerance_and_monotone_flip():
    assert pred.below_tolerance(9.9e-7, 1e-6).verdict == HOLDS
    assert pred.below_tolerance(1e-6, 1e-6).verdict == FAILS
    assert pred.monotone(0.8).verdict == HOLDS
    assert pred.monotone(1.0 + 1e-12).verdict == FAILS


def test_figures_cannot_be_checked():
    assert pred.figures().verdict == UNCHECKABLE


# --- properties -------------------------------------------------------------------------------


def test_identity_residual_of_1e_3_fails():
    bound = pred.roundoff_bound(8, 1e3)
    assert pred.roundoff_identity(5e-15, bound, "r", "β").verdict == HOLDS
    assert pred.roundoff_identity(1e-3, bound, "r", "β").verdict == FAILS


def test_roundoff_bound_covers_an_lu_solve():
    """The bound of (14), c·n·u·‖J‖‖F‖‖E⁻¹‖, against J·(F E⁻¹) − I on random problems."""
    rng = np.random.default_rng(5)
    for _ in range(50):
        J = rng.normal(size=(4, 8))
        F = rng.normal(size=(8, 4))
        X = F @ np.linalg.solve(J @ F, np.eye(4))
        beta = np.linalg.norm(J) * np.linalg.norm(F) * np.linalg.norm(np.linalg.inv(J @ F))
        residual = np.max(np.abs(J @ X - np.eye(4)))
        assert residual <= pred.roundoff_bound(8, beta)


def test_routes_agree_flips():
    bound = dict(J=1e-7, E=1e-7)
    assert pred.routes_agree(dict(J=5e-8, E=6e-8), bound).verdict == HOLDS
    assert pred.routes_agree(dict(J=5e-8, E=2e-7), bound).verdict == FAILS


def test_full_rank_flips():
    assert pred.full_rank(0.19, 1e-12).verdict == HOLDS
    assert pred.full_rank(1e-13, 1e-12).verdict == FAILS


def test_first_integral_and_invariance_flip():
    assert pred.first_integral(3e-7, 1e-5).verdict == HOLDS
    assert pred.first_integral(1e-3, 1e-5).verdict == FAILS
    bound = pred.roundoff_bound(100, 1.0)
    assert pred.invariant_under_steps(1e-14, bound).verdict == HOLDS
    assert pred.invariant_under_steps(0.046, bound).verdict == FAILS


def test_repeatable_flips():
    assert pred.repeatable(1e-6, 1e-5).verdict == HOLDS
    assert pred.repeatable(1e-3, 1e-5).verdict == FAILS


def test_report_prints_the_comparison():
    from endoik.paper.reproduce.report import predicate_text

    text = predicate_text(pred.compare(2.0, "<=", 0.0, "counts"))
    assert text.startswith("2 ≤ 0:") and "counts" in text
    assert predicate_text(pred.figures()) == pred.figures().predicate


# --- the real claims, without figures or the iteration study ----------------------------------


@pytest.fixture(scope="module")
def claims():
    from endoik.common.x64 import enable_x64
    from endoik.paper.reproduce.claims import check_all, to_json
    from endoik.paper.reproduce.compute import compute

    enable_x64()
    r = compute(50, run_study=False)
    return json.loads(json.dumps(to_json(check_all(r)), allow_nan=False))


def test_every_numeric_claim_is_measured_op_threshold(claims):
    numeric = [c for c in claims if "op" in c]
    assert len(numeric) >= 10
    for c in claims:
        assert {"source", "claim", "verdict", "reason", "predicate", "measured"} <= c.keys()
        assert c["verdict"] in VERDICTS
        if c["verdict"] == UNCHECKABLE:
            continue
        if "op" in c:
            assert isinstance(c["measured"], float) and isinstance(c["threshold"], float)
            holds = OPS[c["op"]](c["measured"], c["threshold"])
            assert c["verdict"] == (HOLDS if holds else FAILS), c["claim"]
        else:
            assert isinstance(c["measured"], list | dict) and c["predicate"], c["claim"]


def test_claims_name_the_equations(claims):
    text = " ".join(c["source"] for c in claims)
    for eq in ("(29)", "(30)", "(31)", "(4)", "(26)", "(20)"):
        assert eq in text
