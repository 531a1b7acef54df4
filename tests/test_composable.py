"""The solve as a JAX citizen: settings are data, plug-ins subclass bases, derivatives.

- a sweep over γ or ε compiles the solver once;
- a user's own right inverse and augmenting map, a few lines each, solve the
  paper's point A;
- ``solve`` runs under ``jit`` and ``vmap``; with an extended inverse the
  derivative of ``sol.lam`` with respect to the target, ``q0`` and ``λ0`` is
  the implicit function's, checked against central differences of re-solves;
- the pseudoinverse's solution has no derivative, and says why.
"""

from __future__ import annotations

import logging
from dataclasses import replace

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import endoik as ek
from endoik.paper.experiment import PAPER_LAM0, initial_state, paper_solver
from endoik.solving.implicit import NoDerivativeError


@pytest.fixture(scope="module")
def point_a(basis, chained):
    return ek.Problem.create(chained, initial_state("A"), basis=basis)


class CompileCounter(logging.Handler):
    """Collects the messages ``jax.log_compiles`` writes for each compilation."""

    def __init__(self):
        super().__init__()
        self.names = []

    def emit(self, record):
        text = record.getMessage()
        if text.startswith("Compiling "):
            self.names.append(text)


def compilations(fn) -> list[str]:
    """The compilations ``fn()`` triggers."""
    counter = CompileCounter()
    logger = logging.getLogger("jax")
    logger.addHandler(counter)
    old = logger.level
    logger.setLevel(logging.DEBUG)
    try:
        with jax.log_compiles():
            fn()
    finally:
        logger.removeHandler(counter)
        logger.setLevel(old)
    return counter.names


def test_a_gamma_sweep_compiles_once(point_a):
    ek.solve(point_a, paper_solver(gamma=0.9), PAPER_LAM0)  # warm: compiled here

    def sweep():
        for gamma in np.linspace(0.3, 1.2, 10):
            sol = ek.solve(point_a, paper_solver(gamma=float(gamma)), PAPER_LAM0)
            assert sol.success

    assert compilations(sweep) == []


def test_an_eps_sweep_compiles_once(point_a, basis):
    def solver(eps):
        H = ek.CoefficientScaling.paper(basis, 4, eps)
        return ek.JacobianIK(ek.ClosedFormExtendedInverse(H), gamma=1.0)

    ek.solve(point_a, solver(1e-3), PAPER_LAM0)
    iterations = []

    def sweep():
        for eps in np.logspace(-8, -2, 10):
            iterations.append(int(ek.solve(point_a, solver(float(eps)), PAPER_LAM0).iterations))

    assert compilations(sweep) == []
    assert len(iterations) == 10


def test_the_counter_sees_a_new_compilation(point_a):
    """The counter itself: a new max_iter (static) does compile."""
    assert compilations(lambda: ek.solve(point_a, paper_solver(max_iter=777), PAPER_LAM0))


# -- plug-ins written by a user -------------------------------------------------------


class LeastSquaresInverse(ek.RightInverse):
    """The Euclidean pseudoinverse Jᵀ(JJᵀ)⁻¹ (not the L² one)."""

    name = "euclidean"
    measure_name = "det JJᵀ"

    def __call__(self, problem, lam, J):
        W = J @ J.T
        return ek.InverseResult(J.T @ jnp.linalg.inv(W), jnp.linalg.det(W), jnp.asarray(1.0))


class SelectQuotient(ek.AugmentingMap):
    """H(λ) = the four quotient coefficients of the paper, unscaled."""

    def __call__(self, lam):
        return lam[jnp.array([1, 2, 6, 7])]


def test_a_user_written_inverse_solves_point_a(point_a):
    sol = ek.solve(point_a, ek.JacobianIK(LeastSquaresInverse(), gamma=0.5), PAPER_LAM0)
    assert sol.success and sol.measure_name == "det JJᵀ"
    np.testing.assert_allclose(sol.endpoint, 0.0, atol=1e-6)


def test_a_user_written_map_solves_point_a_and_stays_on_its_leaf(point_a):
    H = SelectQuotient()
    solver = ek.JacobianIK(ek.ExtendedInverse(H), gamma=1.0)
    sol = ek.solve(point_a, solver, PAPER_LAM0)
    assert sol.success
    # A linear H is conserved exactly by every step along the annihilated direction.
    np.testing.assert_allclose(H(sol.lam), H(jnp.asarray(PAPER_LAM0)), atol=1e-12)
    with pytest.raises(ek.InputError, match="closed-form kernel"):
        ek.ClosedFormExtendedInverse(H)


def test_plain_objects_are_refused_as_plugins():
    with pytest.raises(ek.InputError, match="inverse"):
        ek.JacobianIK(lambda problem, lam, J: None)
    with pytest.raises(ek.InputError, match="step"):
        ek.JacobianIK(ek.Pseudoinverse(), step=lambda *a: None)


# -- JAX transformations --------------------------------------------------------------


def test_solve_under_jit_equals_the_eager_solve_on_the_leaf(point_a, paper_map):
    """Under jit the iterate is moved onto the leaf H = H(λ0); K and H then hold there."""
    solver = paper_solver(gamma=1.0)
    traced = jax.jit(lambda y: ek.solve(point_a.replace(target=y), solver, PAPER_LAM0))
    sol = traced(jnp.zeros(4))
    assert isinstance(sol, ek.Solution) and int(sol.status_code) == ek.Status.CONVERGED
    np.testing.assert_allclose(sol.endpoint, 0.0, atol=1e-12)
    np.testing.assert_allclose(paper_map(sol.lam), paper_map(jnp.asarray(PAPER_LAM0)), rtol=1e-12)
    eager = ek.solve(point_a, solver, PAPER_LAM0)
    # The eager iterate is the same solution, up to the drift of H of the Euler steps.
    assert np.linalg.norm(sol.lam - eager.lam) < 0.05 * np.linalg.norm(eager.lam)


def test_solve_under_vmap(point_a):
    solver = paper_solver(gamma=1.0)
    targets = jnp.array([[0.0, 0, 0, 0], [0.5, 0.1, 0, 0], [-0.3, 0, 0.2, 0.1]])
    lams = jax.vmap(lambda y: ek.solve(point_a.replace(target=y), solver, PAPER_LAM0).lam)(targets)
    for y, lam in zip(targets, lams, strict=True):
        np.testing.assert_allclose(ek.endpoint(point_a, lam), y, atol=1e-10)


def central_differences(f, x, h):
    cols = [(f(x + h * e) - f(x - h * e)) / (2 * h) for e in np.eye(x.shape[0])]
    return np.stack(cols, axis=-1)


@pytest.mark.parametrize("wrt", ["target", "q0", "lam0"])
def test_the_derivative_of_the_solution_matches_central_differences(point_a, wrt):
    solver = paper_solver(gamma=1.0)
    y0, q0, lam0 = jnp.zeros(4), jnp.asarray(point_a.q0), jnp.asarray(PAPER_LAM0)

    def lam_of(x):
        data = dict(target=y0, q0=q0, lam0=lam0) | {wrt: x}
        problem = point_a.replace(q0=data["q0"], target=data["target"])
        return ek.solve(problem, solver, data["lam0"]).lam

    x = dict(target=y0 + 0.1, q0=q0, lam0=lam0)[wrt]
    f = jax.jit(lam_of)
    exact = np.asarray(jax.jacfwd(f)(x))
    # h = 1e-6: H varies on the scale √ε ≈ λ20 = 0.0024, so h = 1e-5 leaves an
    # O(h²) error of 3e-6 in the differences themselves (measured; 3e-8 at 1e-6).
    fd = central_differences(lambda z: np.asarray(f(z)), np.asarray(x), 1e-6)
    assert np.max(np.abs(exact - fd)) <= 1e-6 * np.max(np.abs(fd))
    # Reverse mode gives the same derivative.
    np.testing.assert_allclose(jax.jacrev(f)(x), exact, rtol=1e-10, atol=1e-12)


def test_the_derivative_by_the_target_is_the_extended_inverse(point_a):
    """∂λ*/∂y_d = J#(λ*), the extended inverse at the solution (eq. 13)."""
    solver = paper_solver(gamma=1.0)
    f = jax.jit(lambda y: ek.solve(point_a.replace(target=y), solver, PAPER_LAM0).lam)
    y = jnp.array([0.2, -0.1, 0.05, 0.0])
    lam = f(y)
    _, J = ek.endpoint_and_jacobian(point_a.replace(target=y), lam)
    J_sharp = solver.inverse(point_a, lam, J).matrix
    np.testing.assert_allclose(jax.jacfwd(f)(y), J_sharp, rtol=1e-9, atol=1e-12)


def test_the_pseudoinverse_solution_has_no_derivative(point_a):
    solver = ek.JacobianIK(ek.Pseudoinverse(), gamma=1.0)
    f = jax.jit(lambda y: ek.solve(point_a.replace(target=y), solver, PAPER_LAM0).lam)
    f(jnp.zeros(4))  # the value is fine
    with pytest.raises(NoDerivativeError, match="depends on the path"):
        jax.jacfwd(f)(jnp.zeros(4))


def test_throw_inside_jit_is_refused(point_a):
    with pytest.raises(ek.InputError, match="throw"):
        jax.jit(
            lambda y: ek.solve(point_a.replace(target=y), paper_solver(), PAPER_LAM0, throw=True)
        )(jnp.zeros(4))


def test_replace_keeps_settings_as_data():
    solver = paper_solver()
    faster = replace(solver, gamma=0.7)
    assert float(faster.gamma) == 0.7 and faster.inverse == solver.inverse


def test_second_derivatives_are_implicit_too(point_a, basis):
    """d²E/ds² of the plan's control energy along a line of targets, against differences."""
    solver = paper_solver(gamma=1.0)
    gram = jnp.asarray(np.diag(basis.gram()))
    b = jnp.array([0.0, 1.0, 0.0, 0.5])

    def energy(s):
        lam = ek.solve(point_a.replace(target=s * b), solver, PAPER_LAM0).lam
        return jnp.sum(gram * lam * lam)

    slope = jax.jit(jax.grad(energy))
    curvature = float(jax.jit(jax.grad(jax.grad(energy)))(0.3))
    h = 1e-4
    fd = (float(slope(0.3 + h)) - float(slope(0.3 - h))) / (2 * h)
    assert curvature == pytest.approx(fd, rel=1e-6)
