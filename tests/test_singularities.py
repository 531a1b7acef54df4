"""Zeros of det E along the H-invariant family: the root finder, the family, both det E's."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

import endoik as ek
from endoik.common.errors import InputError
from endoik.paper import singularities as sing
from endoik.paper.experiment import PAPER_EPS, PAPER_LAM0


def _changes_sign(f, root) -> bool:
    d = max(1e-7 * abs(root), 1e-15)
    left, right = np.asarray(f(np.array([root - d, root + d])), dtype=float)
    return left * right < 0


@pytest.fixture(scope="module")
def paper_roots():
    return (
        sing.algorithmic_singularities(method="formula"),
        sing.algorithmic_singularities(method="numerical"),
    )


def test_paper_roots_are_sign_changes(paper_roots):
    formula, numerical = paper_roots
    assert formula.roots.size >= 1
    for r in formula.roots:
        assert _changes_sign(sing.det_e_formula, r)
    for r in numerical.roots:
        assert _changes_sign(sing.det_e_numerical, r)


def test_formula_and_solver_roots_agree(paper_roots):
    formula, numerical = paper_roots
    assert formula.roots.size == numerical.roots.size
    scale = np.sqrt(PAPER_EPS)
    np.testing.assert_allclose(numerical.roots, formula.roots, rtol=1e-6, atol=1e-9 * scale)
    assert np.all(np.abs(formula.algorithmic) > 0)
    assert formula.at_zero.size == 1


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    lam10=st.floats(-6.0, -0.5),
    lam11=st.floats(-0.5, 0.5),
    lam12=st.floats(-0.5, 0.5),
    log_eps=st.floats(-8.0, -2.0),
)
# A close pair next to the exact zero at λ10 = 0 (three roots within 1e-6).
@example(lam10=-0.5, lam11=0.0, lam12=1e-05, log_eps=-2.0)
# |λ11| = |λ12|: λ10 = 0 is a root of even multiplicity.
@example(lam10=-1.0, lam11=0.5, lam12=0.5, log_eps=-2.0)
# λ11 = λ12 = 0: a triple root at 0, which Brent's method bisects towards for long.
@example(lam10=-1.0, lam11=0.0, lam12=0.0, log_eps=-5.0)
# |λ11| = |λ12| ≠ 0 with x* ≈ 1e-133, far below any grid: 0 counts as a sign change.
@example(lam10=-1.0, lam11=8.849520858055231e-133, lam12=8.849520858055231e-133, log_eps=-2.0)
def test_roots_are_sign_changes_for_any_lam0_and_eps(lam10, lam11, lam12, log_eps):
    lam0 = np.array(PAPER_LAM0)
    lam0[:3] = lam10, lam11, lam12
    eps = 10.0**log_eps

    def det(x):
        return sing.det_e_formula(x, lam0, eps)

    found = sing.algorithmic_singularities(lam0, eps, method="formula")
    # Every root is a sign change, except those flagged even: exact zeros without one.
    even = np.isin(found.roots, found.even)
    for r, is_even in zip(found.roots, even, strict=True):
        if is_even:
            assert det(np.array([r]))[0] == 0.0
            assert not _changes_sign(det, r)
        else:
            assert _changes_sign(det, r)
    # λ10 = 0 is always a root (the factor λ10 of eq. 30), and the only exact zero.
    assert 0.0 in found.at_zero
    assert found.even.size == 0 or found.even.tolist() == [0.0]
    # At |λ11| = |λ12|, det E ∝ λ10²(8λ10√(ε + λ010²) − 6λ12√(ε + λ10²)): a double root
    # at 0 and a simple one at x*.  Where x* is resolved, 0 is flagged even and x* found.
    x_star = 6 * lam12 * np.sqrt(eps) / np.sqrt(64 * (eps + lam10**2) - 36 * lam12**2)
    if abs(lam11) == abs(lam12) and abs(x_star) > 1e-6 * np.sqrt(eps):
        assert found.even.tolist() == [0.0]
        assert np.min(np.abs(found.roots - x_star)) <= 1e-9 * abs(x_star)
    # Between consecutive roots (and beyond them) det E keeps one sign on a fine grid.
    edges = np.concatenate([[-1.0], found.roots, [1.0]])
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        x = np.linspace(a, b, 203)[1:-1]
        d = det(x)
        d = d[np.abs(d) > 1e-12 * np.abs(d).max()]
        assert np.all(d > 0) or np.all(d < 0)


def test_find_roots_of_tiny_values():
    # Neighbouring values of 1e-200: their product underflows to 0, their signs do not.
    roots = sing.find_roots(lambda x: 1e-200 * (x - 0.3) * (x + 0.55), np.linspace(-1, 1, 11))
    np.testing.assert_allclose(roots, [-0.55, 0.3], rtol=1e-12)


def test_find_roots_exact_zero_does_not_mask_its_neighbouring_cell():
    # f = x (x - 0.3): the root 0 is on the grid, 0.3 inside the cell (0, 0.5).
    grid = np.linspace(-1.0, 1.0, 5)
    roots, odd = sing.find_roots(lambda x: x * (x - 0.3), grid, with_parity=True)
    np.testing.assert_allclose(roots, [0.0, 0.3], rtol=1e-12, atol=1e-15)
    assert odd.all()


def test_find_roots_flags_an_even_root_on_the_grid():
    grid = np.linspace(-1.0, 1.0, 9)
    roots, odd = sing.find_roots(lambda x: x**2 * (x - 0.7), grid, with_parity=True)
    np.testing.assert_allclose(roots, [0.0, 0.7], rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(odd, [False, True])


def test_find_roots_returns_a_close_pair_whole():
    # Two roots 1e-4 apart, far inside one cell of width 0.25: no sign change on the grid.
    grid = np.linspace(-1.0, 1.0, 9)
    a, b = 0.1, 0.1 + 1e-4
    roots, odd = sing.find_roots(lambda x: (x - a) * (x - b), grid, with_parity=True)
    np.testing.assert_allclose(roots, [a, b], rtol=1e-10)
    assert odd.all()
    # Shifted above 0 the dip does not reach it: neither root, never one alone.
    assert sing.find_roots(lambda x: (x - a) * (x - b) + 1e-8, grid).size == 0


def test_find_roots_of_a_known_cubic():
    roots = sing.find_roots(lambda x: (x + 2.0) * (x - 0.5) * (x - 3.0), np.linspace(-5, 5, 101))
    np.testing.assert_allclose(roots, [-2.0, 0.5, 3.0], rtol=1e-12)


def test_family_keeps_H(paper_map):
    lam = sing.h_invariant_family(np.array([-3.0, -1e-6, 0.0, 2e-5, 7.0]))
    H0 = np.asarray(paper_map(np.asarray(PAPER_LAM0)))
    for row in lam:
        np.testing.assert_allclose(np.asarray(paper_map(row)), H0, rtol=1e-12)
        np.testing.assert_array_equal(row[3:], np.asarray(PAPER_LAM0)[3:])


def test_det_E_does_not_depend_on_q0_nor_u2():
    rng = np.random.default_rng(3)
    lam = rng.normal(size=(3, 8))
    other = lam.copy()
    other[:, 3:] = rng.normal(size=(3, 5))
    d0 = np.linalg.det(sing.e_matrix_numerical(lam))
    d1 = np.linalg.det(sing.e_matrix_numerical(other, rng.normal(size=(3, 4))))
    np.testing.assert_allclose(d1, d0, rtol=1e-9)


def test_small_determinant_interval_edges():
    lo, hi = sing.small_determinant_interval(1e-6)
    assert lo < 0 < hi
    np.testing.assert_allclose(np.abs(sing.det_e_formula([lo, hi])), 1e-6, rtol=1e-9)
    inside = np.linspace(lo, hi, 1001)[1:-1]
    assert np.all(np.abs(sing.det_e_formula(inside)) < 1e-6)


def test_numerical_method_takes_other_bases():
    basis = ek.FourierBasis((1, 2), T=2.0)
    found = sing.algorithmic_singularities(basis=basis, method="numerical")
    for r in found.roots:
        assert _changes_sign(lambda x: sing.det_e_numerical(x, basis=basis), r)


def test_bad_input():
    with pytest.raises(InputError, match="method"):
        sing.algorithmic_singularities(method="exact")
    with pytest.raises(InputError, match="lam0"):
        sing.algorithmic_singularities([1.0, 2.0])
    lam0 = np.r_[-5.2, np.full(9, 0.01)]
    with pytest.raises(InputError, match="basis"):
        sing.algorithmic_singularities(lam0, basis=ek.FourierBasis((2, 2)), method="formula")
