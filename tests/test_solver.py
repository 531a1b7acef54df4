"""The continuation method (10): the paper's experiment, conservation of H, batches, statuses."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
import pytest

import endoik as ek
from endoik.paper.experiment import (
    PAPER_LAM0,
    POINTS,
    paper_problem,
    paper_reported,
    paper_solver,
    run_experiment,
)


@pytest.fixture(scope="module")
def experiment():
    return {row["point"]: row for row in run_experiment()}


@pytest.mark.parametrize("point", "ABDEFH")
def test_regular_points_converge(experiment, point):
    row = experiment[point]
    assert row["status"] == "converged"
    assert row["error"] < 1e-6
    assert row["verified_error"] < 1e-6  # the integration does not fake the result
    sol = row["solution"]
    assert sol.error_history[0] > 1.0 and sol.error_history[-1] < 1e-6
    np.testing.assert_allclose(sol.q_final, 0.0, atol=1e-6)


@pytest.mark.parametrize("point", "CG")
def test_points_on_the_y4_axis_fail(experiment, point):
    row = experiment[point]
    assert row["status"] != "converged"
    assert row["error"] > 1e-3
    sol = row["solution"]
    assert sol.iterations < 1000  # ended early, with its status, not by the iteration limit
    # The run drives λ10 towards 0, where det E vanishes (the paper's explanation).
    assert abs(sol.lam_history[-1, 0]) < 0.05 * abs(PAPER_LAM0[0])
    assert abs(sol.measure_history[-1]) < 1e-6 * abs(sol.measure_history[0])


def test_iteration_counts_are_recorded_beside_the_paper(experiment):
    reported = paper_reported()
    for point in POINTS:
        row = experiment[point]
        assert row["paper_iterations"] == reported[point][0]
        if row["status"] == "converged":
            assert 10 < row["iterations"] < 1000


def test_augmenting_map_drift_is_second_order_in_gamma(paper_map):
    """H is a first integral of the flow (15); Euler steps drift by O(γ²) each, O(γ) in all."""
    problem = paper_problem("A")
    problem = problem.replace(q0=problem.q0[0], target=problem.target[0])
    drift = []
    for gamma in (0.2, 0.1, 0.05):
        sol = ek.solve(problem, paper_solver(gamma=gamma), PAPER_LAM0)
        assert sol.success
        H = sol.augmenting_history
        drift.append(np.abs(H - H[0]).max())
    assert drift[0] > drift[1] > drift[2]
    assert 1.6 < drift[0] / drift[1] < 2.5 and 1.6 < drift[1] / drift[2] < 2.5


def test_batch_equals_single():
    batch = ek.solve(paper_problem(), paper_solver(), PAPER_LAM0)
    for i, point in enumerate(POINTS):
        single_problem = paper_problem(point)
        single_problem = single_problem.replace(
            q0=single_problem.q0[0], target=single_problem.target[0]
        )
        single = ek.solve(single_problem, paper_solver(), PAPER_LAM0)
        b = batch[i]
        assert b.status == single.status
        assert int(b.iterations) == int(single.iterations)
        # C and G end near an algorithmic singularity, where round-off is amplified.
        scale = np.abs(single.lam).max() if b.success else np.abs(single.lam).max() * 1e3
        np.testing.assert_allclose(b.lam, single.lam, rtol=0, atol=1e-12 * scale)
        np.testing.assert_allclose(b.error_history, single.error_history, rtol=1e-9, atol=1e-13)


def _point_a():
    problem = paper_problem("A")
    return problem.replace(q0=problem.q0[0], target=problem.target[0])


def test_iteration_limit_and_throw():
    problem = _point_a()
    sol = ek.solve(problem, paper_solver(max_iter=5), PAPER_LAM0)
    assert sol.status == ek.Status.MAX_ITERATIONS and int(sol.iterations) == 5
    assert not sol.success and "iteration limit" in sol.message
    with pytest.raises(ek.SolveError) as info:
        ek.solve(problem, paper_solver(max_iter=5), PAPER_LAM0, throw=True)
    assert info.value.solution.status == ek.Status.MAX_ITERATIONS


def test_divergence_ends_the_run_early():
    sol = ek.solve(_point_a(), paper_solver(gamma=40.0), PAPER_LAM0)
    assert sol.status == ek.Status.DIVERGED
    assert int(sol.iterations) < 20


def test_non_finite_values_are_a_status():
    # q' = u q²: finite-time blow-up for a large enough constant control.
    system = ek.ControlSystem.from_functions(lambda q: jnp.array([[q[0] ** 2]]), n_states=1)
    problem = ek.Problem.create(system, [1.0], target=[0.5], basis=ek.FourierBasis((0,)))
    sol = ek.solve(problem, ek.JacobianIK(ek.Pseudoinverse(), gamma=1.0), [2.0])
    assert sol.status == ek.Status.NON_FINITE
    assert "non-finite" in sol.message


def test_pseudoinverse_solves_a_regular_point():
    problem = _point_a()
    sol = ek.solve(problem, ek.JacobianIK(ek.Pseudoinverse(), gamma=0.5), PAPER_LAM0)
    assert sol.success and sol.verified_error < 1e-6
    # The fixed step integrates once at λ0 and once per iteration; the JSON summary says so.
    summary = sol.to_dict()
    assert summary["function_evaluations"] == summary["iterations"] + 1 == int(sol.iterations) + 1
    assert summary["status"] == "converged" and summary["error"] < 1e-6


def test_bad_solver_settings_are_refused():
    inverse = ek.Pseudoinverse()
    for kwargs, name in [
        (dict(gamma=0.0), "gamma"),
        (dict(tol=-1.0), "tol"),
        (dict(max_iter=-1), "max_iter"),
    ]:
        with pytest.raises(ek.InputError, match=name):
            ek.JacobianIK(inverse, **kwargs)
    with pytest.raises(ek.InputError, match="lam0"):
        ek.solve(_point_a(), paper_solver(), [1.0, 2.0])
    with pytest.raises(ek.InputError, match="lam0"):
        ek.solve(_point_a(), paper_solver(), [np.nan] * 8)
