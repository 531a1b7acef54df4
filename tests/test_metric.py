"""The L² metric of a basis whose functions are not orthogonal (the rest-to-rest basis).

The pseudoinverse must give, of all coefficient steps that realise a task-space
step, the one of least L² norm ``‖u‖ = √(λᵀ M λ)`` with ``M`` the full Gram
matrix, checked here against a dense reference computed another way (the
null space of ``J`` and a quadrature of ``∫ uᵀu dt``).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

import endoik as ek
from endoik.model import metric
from endoik.model.bases import RestBasis


@pytest.fixture(scope="module")
def rest_problem():
    basis = RestBasis(ek.FourierBasis((2, 3), T=1.0))
    problem = ek.Problem.create(ek.chained_form(), q0=[1.0, 0.5, -0.3, 0.2], basis=basis)
    lam = np.random.default_rng(0).normal(size=basis.size)
    return problem, lam


def _quadrature_norm(basis, x, nodes=4001):
    """``√∫₀ᵀ u(t)ᵀu(t) dt`` of ``u = P(t) x`` by the trapezoidal rule on a fine grid."""
    t = np.linspace(0.0, basis.T, nodes)
    u = np.asarray(basis.matrix(t)) @ x
    return np.sqrt(np.trapezoid(np.sum(u * u, axis=-1), t))


def test_the_rest_basis_metric_is_not_diagonal_and_is_the_l2_one(rest_problem):
    problem, _ = rest_problem
    basis = problem.basis
    M = metric.gram(basis)
    assert not basis.metric_is_diagonal
    assert np.max(np.abs(M - np.diag(np.diag(M)))) > 1e-3  # the case the bug hid
    x = np.random.default_rng(1).normal(size=basis.size)
    assert float(metric.norm(basis, x)) == pytest.approx(_quadrature_norm(basis, x), rel=1e-6)


def test_the_pseudoinverse_step_has_the_least_l2_norm(rest_problem):
    problem, lam = rest_problem
    basis = problem.basis
    J = np.asarray(ek.jacobian(problem, lam))
    Jp = np.asarray(ek.Pseudoinverse()(problem, lam, J).matrix)
    e = np.random.default_rng(2).normal(size=J.shape[0])
    step = Jp @ e
    np.testing.assert_allclose(J @ step, e, atol=1e-9)  # a right inverse
    # Every other solution is step + N z; the least-norm one is M-orthogonal to ker J.
    N = sla.null_space(J)
    M = metric.gram(basis)
    np.testing.assert_allclose(N.T @ M @ step, 0.0, atol=1e-9)
    # Against a dense reference: the least-squares solution in whitened coordinates.
    L = np.linalg.cholesky(M)
    w = np.linalg.lstsq(J @ np.linalg.inv(L.T), e, rcond=None)[0]
    np.testing.assert_allclose(step, np.linalg.solve(L.T, w), rtol=1e-8, atol=1e-10)
    # And the diagonal-only metric (the earlier code) gives a longer control.
    diag_step = (J / np.diag(M)).T @ np.linalg.solve((J / np.diag(M)) @ J.T, e)
    np.testing.assert_allclose(J @ diag_step, e, atol=1e-9)
    assert _quadrature_norm(basis, step) < _quadrature_norm(basis, diag_step) * (1 - 1e-4)


def test_the_damped_inverse_tends_to_the_pseudoinverse(rest_problem):
    problem, lam = rest_problem
    J = np.asarray(ek.jacobian(problem, lam))
    Jp = np.asarray(ek.Pseudoinverse()(problem, lam, J).matrix)
    Jd = np.asarray(ek.DampedPseudoinverse(damping=1e-7)(problem, lam, J).matrix)
    np.testing.assert_allclose(Jd, Jp, rtol=1e-6, atol=1e-8)


def test_solve_with_a_rest_basis_converges_and_rests(rest_problem):
    problem, _ = rest_problem
    basis = problem.basis
    solver = ek.JacobianIK(ek.Pseudoinverse(), gamma=0.5, tol=1e-6)
    lam0 = np.full(basis.size, 0.1)
    sol = ek.solve(problem, solver, lam0)
    assert sol.status == ek.Status.CONVERGED, sol.message
    u_ends = np.asarray(basis.matrix(np.array([0.0, basis.T]))) @ np.asarray(sol.lam)
    np.testing.assert_allclose(u_ends, 0.0, atol=1e-12)  # rest to rest


@pytest.mark.parametrize("basis", [ek.FourierBasis((1, 2), T=2.0), ek.LegendreBasis((2, 3), T=1.5)])
def test_orthogonal_bases_keep_the_diagonal_path(basis):
    M = metric.gram(basis)
    assert basis.metric_is_diagonal
    np.testing.assert_allclose(M, np.diag(np.diag(M)), atol=1e-12)
    x = np.random.default_rng(3).normal(size=basis.size)
    assert float(metric.norm(basis, x)) == pytest.approx(_quadrature_norm(basis, x), rel=1e-6)


def test_the_exact_map_takes_a_rest_basis(rest_problem):
    """The exact chained-form map on the rest-to-rest basis: the end point of RK4, and a
    solve that reaches the same configuration."""
    problem, lam = rest_problem
    exact = problem.replace(integrator=ek.Exact())
    fine = problem.replace(integrator=ek.RK4(4000))
    np.testing.assert_allclose(ek.endpoint(exact, lam), ek.endpoint(fine, lam), atol=1e-10)
    solver = ek.JacobianIK(ek.Pseudoinverse(), gamma=0.5, tol=1e-6)
    lam0 = np.full(problem.basis.size, 0.1)
    a, b = ek.solve(exact, solver, lam0), ek.solve(problem, solver, lam0)
    assert a.status == b.status == ek.Status.CONVERGED
    np.testing.assert_allclose(a.lam, b.lam, rtol=1e-5, atol=1e-5)
