"""``converged`` means the continuous end point is within ``tol``.

Each converged plan is re-integrated independently of endoik's integrators
(SciPy's DOP853 at rtol 1e-12 on ``u(t) = P(t) λ``) and its end point must be
within the tolerance.  The integration refines itself when the discrete
problem converged but the refined end point misses; a run that still misses
ends ``inaccurate``, never ``converged``.
"""

from __future__ import annotations

import json

import jax
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import endoik as ek
from endoik.cli import main
from endoik.paper.experiment import PAPER_LAM0, paper_problem, paper_solver
from endoik.robots import registry
from endoik.solving.loop import continuous_error_bound


def continuous_endpoint(system, basis, q0, lam):
    """``k(q(T))`` by DOP853 at rtol 1e-12: an integrator endoik does not use."""
    G = jax.jit(system.vector_fields)
    lam = np.asarray(lam, float)

    def rhs(t, q):
        u = basis.matrix(np.array([t]))[0] @ lam
        return np.asarray(G(q)) @ u

    sol = solve_ivp(rhs, (0.0, basis.T), np.asarray(q0, float), "DOP853", rtol=1e-12, atol=1e-12)
    assert sol.success
    return np.asarray(system.output(sol.y[:, -1]))


def cli_solve(argv, capsys):
    code = main(["solve", *argv, "--json"])
    out, err = capsys.readouterr()
    return code, json.loads(out)


def test_continuous_check_is_independent():
    """The checker itself: Murray–Sastry's sinusoid end point of the chained form (16)."""
    a, b, T = 0.7, -0.4, 1.5
    basis = ek.FourierBasis((1, 2), T=T)
    lam = np.zeros(8)
    lam[1], lam[5] = a, b  # u1 = a sin ωt, u2 = b cos ωt
    w = 2 * np.pi / T
    q = continuous_endpoint(ek.chained_form(), basis, [0, 0, 0, 0], lam)
    expected = [0.0, 0.0, a * b * T / (2 * w), -a * a * b * T / (2 * w * w)]
    np.testing.assert_allclose(q, expected, atol=1e-10)


@pytest.mark.parametrize(
    "argv",
    [
        ["--system", "car", "--q0", "0,0,0,0", "--target", "10,3,0,0"],
        ["--system", "car", "--q0", "0,0,0,0", "--target", "0,-0.5,0,0", "--inverse", "pseudo"],
        ["--system", "car", "--q0", "0,0,0,0", "--target", "0,-0.5,0,0", "--inverse", "extended"],
        ["--system", "chained", "--q0", "10,0,0,0"],
        ["--system", "chained", "--q0", "-3,2,1,-4", "--tol", "1e-8", "--gamma", "1"],
        ["--system", "unicycle", "--q0", "0,0,0", "--target", "1,1,0.5"],
    ],
)
def test_converged_plans_reach_the_target_on_the_continuous_trajectory(argv, capsys):
    code, report = cli_solve(argv, capsys)
    system = registry.get_system(report["system"])
    basis = ek.FourierBasis(tuple(report["harmonics"]), T=report["T"])
    y = continuous_endpoint(system, basis, report["q0"], report["lam"])
    miss = float(np.linalg.norm(y - np.asarray(report["target"])))
    if report["status"] == "converged":
        assert code == 0
        assert report["verified_error"] < report["tol"]
        assert miss < report["tol"], (report["integrator"], miss)
    else:
        # Not converged is honest only if the continuous end point is not known to be in tol.
        assert code == 1
        assert report["status"] in ("inaccurate", "max_iterations", "singular", "diverged")


def test_random_chained_problems_at_a_tight_tolerance():
    """Random starts at tol 1e-8: every converged run is within 1e-8 when re-integrated."""
    rng = np.random.default_rng(7)
    basis = ek.FourierBasis((1, 2))
    system = ek.chained_form()
    q0 = rng.uniform(-5, 5, (8, 4))
    problem = ek.Problem.create(system, q0, basis=basis)
    sol = ek.solve(problem, ek.JacobianIK(ek.Pseudoinverse(), gamma=1.0, tol=1e-8), PAPER_LAM0)
    assert np.all(sol.success)
    assert np.any(sol.refinements > 0)  # RK4(100) alone would not have done
    for i in range(len(q0)):
        miss = np.linalg.norm(continuous_endpoint(system, basis, q0[i], sol.lam[i]))
        assert miss < 1e-8
        bound = continuous_error_bound(ek.RK4(), sol.verified_error[i], sol.integration_error[i])
        assert bound < 1e-8


def test_a_coarse_integration_is_inaccurate_not_converged():
    """RK4 with 3 steps: the discrete problem converges, the continuous one does not."""
    basis = ek.FourierBasis((1, 2))
    problem = ek.Problem.create(
        ek.chained_form(), [10, 0, 0, 0], basis=basis, integrator=ek.RK4(steps=3)
    )
    inverse = ek.ClosedFormExtendedInverse(ek.CoefficientScaling.paper(basis, 4, 1e-6))
    rigid = ek.solve(problem, ek.JacobianIK(inverse, gamma=1.0, refinements=0), PAPER_LAM0)
    assert rigid.error < 1e-6  # the discrete problem converged ...
    assert rigid.status is ek.Status.INACCURATE  # ... but the status says what it means
    assert not rigid.success and "too coarse" in rigid.message
    refined = ek.solve(problem, ek.JacobianIK(inverse, gamma=1.0), PAPER_LAM0)
    assert refined.status is ek.Status.CONVERGED and refined.refinements >= 1
    assert refined.integrator_used.steps == 3 * 2 ** int(refined.refinements)
    # The history runs on across the refinement and ends at the final error.
    assert refined.error_history.shape == (int(refined.iterations) + 1,)
    assert refined.error_history[-1] == pytest.approx(float(refined.error))
    miss = np.linalg.norm(continuous_endpoint(ek.chained_form(), basis, [10, 0, 0, 0], refined.lam))
    assert miss < 1e-6
    with pytest.raises(ek.SolveError):
        ek.solve(problem, ek.JacobianIK(inverse, gamma=1.0, refinements=0), PAPER_LAM0, throw=True)


def test_batch_refinement_matches_single_runs():
    """A batch refines only its inaccurate runs and agrees with the runs solved one by one."""
    basis = ek.FourierBasis((1, 2))
    q0 = np.array([[10.0, 0, 0, 0], [0.5, 0.2, 0.1, 0.05]])
    problem = ek.Problem.create(ek.chained_form(), q0, basis=basis, integrator=ek.RK4(steps=6))
    solver = ek.JacobianIK(ek.Pseudoinverse(), gamma=1.0, tol=1e-9)
    batch = ek.solve(problem, solver, PAPER_LAM0)
    for i in range(2):
        one = ek.solve(problem.replace(q0=q0[i], target=problem.target[i]), solver, PAPER_LAM0)
        assert int(batch.refinements[i]) == int(one.refinements)
        assert int(batch.iterations[i]) == int(one.iterations)
        np.testing.assert_allclose(batch.lam[i], one.lam, rtol=1e-10, atol=1e-12)
        # The batch trajectory stays on the problem's own grid (7 points).
        assert batch.states.shape[1] == 7
        np.testing.assert_allclose(batch.states[i], one.states[:: 2 ** int(one.refinements)])


def test_the_paper_runs_are_unchanged():
    """No paper point refines: statuses, iterations and λ equal those of RK4(100) alone."""
    problem = paper_problem()
    default = ek.solve(problem, paper_solver(), PAPER_LAM0)
    from dataclasses import replace

    rigid = ek.solve(problem, replace(paper_solver(), refinements=0), PAPER_LAM0)
    assert np.all(default.refinements == 0)
    np.testing.assert_array_equal(default.status_code, rigid.status_code)
    np.testing.assert_array_equal(default.iterations, rigid.iterations)
    np.testing.assert_array_equal(default.lam, rigid.lam)
    ok = default.success
    assert np.all(default.verified_error[ok] < 1e-6)


def test_histories_do_not_grow_with_max_iter():
    """max_iter 10⁸ at point A: the histories are capped, the answer is the same."""
    batch = paper_problem("A")
    problem = batch.replace(q0=batch.q0[0], target=batch.target[0])
    big = replace_solver(max_iter=10**8)
    sol = ek.solve(problem, big, PAPER_LAM0)
    assert big.history_length == big.max_history + 1
    assert sol.success and sol.error_history.shape == (int(sol.iterations) + 1,)
    capped = replace_solver(max_history=10)
    short = ek.solve(problem, capped, PAPER_LAM0)
    assert short.history_truncated and short.error_history.shape == (11,)
    np.testing.assert_array_equal(short.error_history, sol.error_history[:11])
    assert int(short.iterations) == int(sol.iterations)


def replace_solver(**changes):
    from dataclasses import replace

    return replace(paper_solver(), **changes)
