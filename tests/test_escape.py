"""Escaping the C/G singularity: which inverse solves which point, and why."""

from __future__ import annotations

import json
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import endoik as ek
from endoik.apps.conditioning import conditioning_along
from endoik.cli import main
from endoik.inverses.maps import AmplitudeExchange, escape_map
from endoik.model.kinematics import endpoint, endpoint_and_jacobian
from endoik.paper.experiment import PAPER_LAM0, POINTS, paper_inverse, paper_problem, paper_solver
from endoik.solving.stepping import AdaptiveStep

STEPS = 200  # RK4 steps: the integration error of every solution below stays under 1e-7


@pytest.fixture(scope="module")
def runs(basis):
    """The paper's points at γ = 0.2 with three inverses, and the exchange map adaptively."""
    problem = paper_problem(POINTS, STEPS)
    exchange = ek.ClosedFormExtendedInverse(escape_map(basis))
    out = {
        "extended": ek.solve(problem, paper_solver(), PAPER_LAM0),
        "exchange": ek.solve(problem, paper_solver(inverse=exchange), PAPER_LAM0),
        "pseudo": ek.solve(problem, paper_solver(inverse=ek.Pseudoinverse()), PAPER_LAM0),
        "exchange+adaptive": ek.solve(
            problem, paper_solver(inverse=exchange, step=AdaptiveStep(), max_iter=100), PAPER_LAM0
        ),
    }
    return problem, out


def _solved(sol) -> str:
    return "".join(p for p, ok in zip(POINTS, sol.success, strict=True) if ok)


def _single(problem, i):
    return problem.replace(q0=problem.q0[i], target=problem.target[i])


def test_which_inverse_solves_which_point(runs):
    _, out = runs
    assert _solved(out["extended"]) == "ABDEFH"
    assert _solved(out["exchange"]) == POINTS
    assert _solved(out["pseudo"]) == POINTS
    assert _solved(out["exchange+adaptive"]) == POINTS
    assert np.all(out["exchange+adaptive"].iterations <= 5)


@pytest.mark.parametrize("method", ["exchange", "pseudo", "exchange+adaptive"])
@pytest.mark.parametrize("point", "CG")
def test_end_point_reached_at_c_and_g_is_the_target(runs, method, point):
    """Re-integrate the returned controls with 4× the steps; the car ends at the target."""
    problem, out = runs
    i = POINTS.index(point)
    sol = out[method]
    fine = _single(problem, i).replace(integrator=ek.RK4(4 * STEPS))
    reached = np.asarray(endpoint(fine, jnp.asarray(sol.lam[i])))
    np.testing.assert_allclose(reached, problem.target[i], atol=1e-6)
    assert sol.verified_error[i] < 1e-6
    # q1(T) = q1(0) + λ10 T: the solution needs λ10 = 0, the paper's obstacle.
    assert abs(sol.lam[i][0]) < 1e-6


def test_paper_map_fails_at_c_by_an_algorithmic_singularity(runs, basis):
    """Along the run σ_min(J) stays away from 0 while J restricted to ker DH collapses."""
    problem, out = runs
    i = POINTS.index("C")
    sol = out["extended"][i]
    assert sol.status == ek.Status.SINGULAR
    cond = conditioning_along(_single(problem, i), sol.lam_history, paper_inverse().augmenting_map)
    assert np.min(cond["sigma_min_J"]) > 0.1
    assert cond["sigma_min_restricted"][-1] < 1e-8
    # H is conserved, so ũ1 shrinks with λ10: the leaf holds no configuration with λ10 = 0
    # and the wiggle the target needs.
    amplitude = np.linalg.norm(sol.lam_history[:, 1:3], axis=1)
    assert amplitude[-1] < 1e-3 * amplitude[0]


def test_exchange_map_stays_regular_along_its_run(runs, basis):
    problem, out = runs
    i = POINTS.index("C")
    sol = out["exchange"][i]
    cond = conditioning_along(_single(problem, i), sol.lam_history, escape_map(basis))
    assert np.min(cond["sigma_min_restricted"]) > 1e-3
    assert np.all(cond["sigma_min_restricted"] <= cond["sigma_min_J"] + 1e-12)
    # The oscillation of u1 grew as its mean went to 0.
    assert np.linalg.norm(sol.lam[1:3]) > 10 * np.linalg.norm(PAPER_LAM0[1:3])


def test_exchange_kernel_is_annihilated_by_dh(basis):
    H = escape_map(basis)
    rng = np.random.default_rng(3)
    for _ in range(3):
        lam = jnp.asarray(rng.normal(size=8))
        F = H.kernel(lam)
        DH = jax.jacfwd(H)(lam)
        assert np.max(np.abs(DH @ F)) < 1e-12 * max(1.0, float(np.max(np.abs(DH))))
        assert np.linalg.matrix_rank(np.asarray(F)) == 4


def test_selection_map_is_the_exchange_map_without_scaling(basis):
    lam = jnp.asarray(PAPER_LAM0)
    H = escape_map(basis, beta=0.0)
    np.testing.assert_array_equal(H(lam), lam[np.array([1, 2, 5, 6])])


def _det_e(problem, H, lam):
    _, J = endpoint_and_jacobian(problem, jnp.asarray(lam))
    return float(jnp.linalg.det(J @ H.kernel(jnp.asarray(lam))))


def test_det_e_formulas(basis):
    """det E of the exchange map at λ10 = 0, and at constant u1; the paper's vanishes at λ10 = 0."""
    problem = paper_problem("C", STEPS)
    problem = _single(problem, 0)
    H = escape_map(basis)
    paper = paper_inverse().augmenting_map
    omega = 2.0 * math.pi
    rng = np.random.default_rng(7)
    for _ in range(3):
        lam = rng.normal(size=8)
        lam[0] = 0.0
        expected = -lam[2] * (lam[1] ** 2 - lam[2] ** 2) / (16.0 * omega**3)
        assert _det_e(problem, H, lam) == pytest.approx(expected, rel=1e-6)
        # The paper's E at λ10 = 0 is singular whatever ũ1 is: the factor λ10 of eq. (30).
        assert abs(_det_e(problem, paper, lam)) < 1e-12
        lam[1:3] = 0.0
        lam[0] = rng.uniform(1.0, 10.0) * rng.choice([-1.0, 1.0])
        assert _det_e(problem, H, lam) == pytest.approx(lam[0] ** 3 / (32 * math.pi**3), rel=1e-6)


def test_exchange_map_rejects_bad_arguments(basis):
    with pytest.raises(ek.InputError, match="coordinating"):
        AmplitudeExchange.create(basis, (1, 3, 4, 7))  # λ10 must coordinate
    with pytest.raises(ek.InputError, match="beta"):
        AmplitudeExchange.create(basis, (0, 3, 4, 7), beta=-1.0)
    with pytest.raises(ek.InputError, match="basis"):
        escape_map(ek.LegendreBasis((2, 4)))


def test_compare_json(capsys):
    argv = ["compare", "--json", "--points", "CG", "--methods", "extended,exchange+adaptive"]
    assert main(argv + ["--repeats", "1"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [(r["method"], r["point"]) for r in rows] == [
        ("extended", "C"),
        ("extended", "G"),
        ("exchange+adaptive", "C"),
        ("exchange+adaptive", "G"),
    ]
    for r in rows:
        assert {"method", "point", "status", "iterations", "error", "wall_seconds", "lam"} <= set(r)
        assert len(r["lam"]) == 8 and r["wall_seconds"] > 0
    assert [r["status"] for r in rows] == ["singular", "singular", "converged", "converged"]
    assert all(r["verified_error"] < 1e-6 for r in rows[2:])


@pytest.mark.parametrize(
    "args, name",
    [
        (["--points", "XYZ"], "--points"),
        (["--methods", "magic"], "methods"),
        (["--steps", "0"], "--steps"),
    ],
)
def test_compare_rejects_bad_input(capsys, args, name):
    with pytest.raises(SystemExit) as info:
        main(["compare", *args])
    assert info.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and name in err[0]
