"""The continuation method (10): the paper's experiment, conservation of H, batches, statuses."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
import pytest
from helpers import chained_endpoint

import endoik as ek
from endoik.paper.experiment import (
    PAPER_LAM0,
    PAPER_RADIUS,
    PAPER_T,
    PAPER_TOL,
    POINTS,
    paper_problem,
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


@pytest.mark.parametrize("point", POINTS)
def test_the_reproduced_row_is_the_end_point_of_its_lambda(experiment, point):
    """Each row's start, end point and errors, recomputed from its λ another way.

    The start is the paper's formula ``q0 = (r cos a, 0, 0, r sin a)`` with
    ``a = 45°·k``, evaluated here; the end point is an independent DOP853
    integration, which has to match the reported one within its own integration error
    estimate.  The converged points then really do reach the target of the continuous
    system within ``tol``, and C and G really do end far from it.
    """
    row = experiment[point]
    sol = row["solution"]
    a = np.pi / 4.0 * POINTS.index(point)  # counter-clockwise from A, 45° apart
    q0 = np.array([PAPER_RADIUS * np.cos(a), 0.0, 0.0, PAPER_RADIUS * np.sin(a)])
    np.testing.assert_allclose(row["q0"], q0, rtol=0, atol=1e-12)
    assert row["angle_deg"] == pytest.approx(np.degrees(a))
    exact = chained_endpoint(q0, np.asarray(row["lam"]), PAPER_T)
    exact_error = np.linalg.norm(exact)  # the target is the origin
    # The row's numbers are those of its own λ (the solution it came from).
    np.testing.assert_array_equal(row["lam"], sol.lam)
    assert row["error"] == pytest.approx(np.linalg.norm(sol.endpoint), rel=1e-12, abs=1e-15)
    assert row["iterations"] == sol.error_history.size - 1
    assert row["error"] == pytest.approx(sol.error_history[-1], rel=1e-12, abs=1e-15)
    # RK4's end point against the independent one: within twice its own error estimate.
    miss = np.linalg.norm(sol.endpoint - exact)
    assert miss <= 2.0 * row["integration_error"] + 1e-12
    assert abs(row["verified_error"] - exact_error) <= row["integration_error"] + 1e-12
    if row["status"] == "converged":
        assert exact_error < PAPER_TOL
        assert 10 < row["iterations"] < 1000
    else:
        assert exact_error > 1.0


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
