"""Step rules: the fixed Euler step of eq. (10) and the adaptive step-length control."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import endoik as ek
from endoik.model.kinematics import endpoint, endpoint_and_jacobian
from endoik.paper.experiment import PAPER_LAM0, paper_inverse, paper_problem, paper_solver
from endoik.solving.stepping import AdaptiveStep, FixedStep

REGULAR = "ABDEFH"


@pytest.fixture(scope="module")
def paper_runs():
    """The paper's inverse on A–H, at γ = 0.2 and with the adaptive step."""
    problem = paper_problem()
    fixed = ek.solve(problem, paper_solver(), PAPER_LAM0)
    adaptive = ek.solve(problem, paper_solver(step=AdaptiveStep(), max_iter=100), PAPER_LAM0)
    return problem, fixed, adaptive


def _single(point):
    problem = paper_problem(point)
    return problem.replace(q0=problem.q0[0], target=problem.target[0])


def test_default_step_is_the_euler_step_of_eq_10(paper_runs):
    problem, fixed, _ = paper_runs
    explicit = ek.solve(problem, paper_solver(step=FixedStep(0.2)), PAPER_LAM0)
    np.testing.assert_array_equal(explicit.iterations, fixed.iterations)
    np.testing.assert_array_equal(explicit.lam, fixed.lam)
    # One fused pass at the start and one per iteration (and one for the step
    # rejected as singular at C and G), nothing else.
    rejected = (fixed.status_code == ek.Status.SINGULAR).astype(int)
    np.testing.assert_array_equal(fixed.function_evaluations, fixed.iterations + 1 + rejected)
    assert rejected.sum() == 2


@pytest.mark.parametrize("point", REGULAR)
def test_adaptive_step_converges_in_far_fewer_iterations(paper_runs, point):
    _, fixed, adaptive = paper_runs
    i = "ABCDEFGH".index(point)
    assert fixed.status[i] == ek.Status.CONVERGED
    assert adaptive.status[i] == ek.Status.CONVERGED
    assert adaptive.error[i] < 1e-6
    # The integration does not fake the result: the refined integrator agrees.
    assert adaptive.verified_error[i] < 1e-6
    np.testing.assert_allclose(adaptive.q_final[i], 0.0, atol=1e-6)
    assert 5 * adaptive.iterations[i] <= fixed.iterations[i]
    # Trial end points are counted on top of the fused passes.
    assert adaptive.function_evaluations[i] >= 2 * adaptive.iterations[i] + 1
    assert adaptive.function_evaluations[i] < fixed.function_evaluations[i]


def test_adaptive_step_keeps_the_annihilation_property():
    """The move is α J# e: DH annihilates it, so H is conserved to first order."""
    problem = _single("B")
    inverse = paper_inverse()
    H = inverse.augmenting_map
    lam = jnp.asarray(PAPER_LAM0)
    y, J = endpoint_and_jacobian(problem, lam)
    e = y - problem.target
    d = inverse(problem, lam, J).matrix @ e
    move = jax.jit(AdaptiveStep())(problem, lam, d, e)
    delta = np.asarray(move.lam - lam)
    DH = np.asarray(jax.jacfwd(H)(lam))
    assert np.linalg.norm(delta) > 1.0  # a long step ...
    assert np.linalg.norm(DH @ delta) < 1e-12 * np.linalg.norm(delta)  # ... along ker DH
    np.testing.assert_allclose(delta, -float(move.length) * np.asarray(d), rtol=1e-12)


def test_accepted_length_agrees_with_the_linear_error_model():
    """Recompute the acceptance test at the returned length; the doubled length failed."""
    problem = _single("C")
    inverse = ek.Pseudoinverse()
    rule = AdaptiveStep(agreement=0.5)
    lam = jnp.asarray(PAPER_LAM0)
    y, J = endpoint_and_jacobian(problem, lam)
    e = y - problem.target
    d = inverse(problem, lam, J).matrix @ e
    move = jax.jit(rule)(problem, lam, d, e)
    alpha = float(move.length)
    assert 0.0 < alpha < 1.0  # at C the Newton step leaves the flow: it must backtrack
    assert int(move.evaluations) >= 2

    def gap(a):
        e_new = np.asarray(endpoint(problem, lam - a * d) - problem.target)
        return np.linalg.norm(e_new - (1.0 - a) * np.asarray(e)) / (a * np.linalg.norm(e))

    assert gap(alpha) <= 0.5
    assert gap(alpha / rule.shrink) > 0.5


def test_first_trial_is_capped_near_singularities():
    problem = _single("A")
    rule = AdaptiveStep(max_length=2.0, max_backtracks=0)
    lam = jnp.asarray(PAPER_LAM0)
    e = endpoint(problem, lam) - problem.target
    huge = jnp.zeros(8).at[0].set(1e9)  # a direction as long as J# e near a singularity
    move = jax.jit(rule)(problem, lam, huge, e)
    m = np.diag(problem.basis.gram())
    step_length = np.sqrt(np.sum(m * np.asarray(move.lam - lam) ** 2))
    cap = 2.0 * max(np.sqrt(np.sum(m * np.asarray(lam) ** 2)), 1.0)
    np.testing.assert_allclose(step_length, cap, rtol=1e-12)


def test_pseudoinverse_with_adaptive_step_solves_c_and_g():
    problem = paper_problem("CG")
    solver = paper_solver(inverse=ek.Pseudoinverse(), step=AdaptiveStep(), max_iter=100)
    sol = ek.solve(problem, solver, PAPER_LAM0)
    assert np.all(sol.success)
    assert np.all(sol.iterations < 20)


@pytest.mark.parametrize(
    "kwargs",
    [dict(shrink=1.5), dict(shrink=0.0), dict(agreement=1.0), dict(max_length=-1.0)],
)
def test_bad_settings_are_input_errors(kwargs):
    with pytest.raises(ek.InputError):
        AdaptiveStep(**kwargs)


def test_solver_rejects_a_step_that_is_not_a_rule():
    with pytest.raises(ek.InputError, match="step"):
        ek.JacobianIK(paper_inverse(), step=0.5)
