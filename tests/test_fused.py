"""The fused CPU kernel (endoik.solving.fused) runs the XLA program's iteration.

Every comparison is against the same solve with ``fused=False`` (the XLA
program of endoik.solving.loop), and the end points against SciPy's DOP853:
the kernel is not trusted to check itself.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

import endoik as ek
from endoik.inverses.augmenting import CoefficientScaling
from endoik.paper.experiment import PAPER_LAM0, paper_problem, paper_solver
from endoik.solving import fused
from endoik.solving.status import Status

FIELDS = ("status_code", "iterations", "function_evaluations")


def _exact(problem):
    return problem.replace(integrator=ek.Exact())


def _check(problem, solver, lam0):
    """The solve through the kernel agrees with the one through XLA; the kernel applied."""
    assert fused.kernel_parts(problem, solver) is not None
    slow = ek.JacobianIK(**{**_settings(solver), "fused": False})
    a, b = ek.solve(problem, solver, lam0), ek.solve(problem, slow, lam0)
    _agree(a, b, np.asarray(problem.q0))
    return a


def _settings(solver):
    names = ("inverse", "gamma", "tol", "max_iter", "singular_rcond", "divergence", "record")
    return {name: getattr(solver, name) for name in names}


WELL_CONDITIONED = 1e-10
"""Runs whose E stayed above this reciprocal condition must end alike.  A run that passes
closer to a singular E amplifies round-off by 1/rcond(E) in each step (to 1e2 relative
in λ at rcond ~ 1e-18): where it stops is then round-off, for any two implementations."""


def _agree(a, b, q0, rtol=1e-9):
    """Equal statuses and counts; λ equal to ``rtol``; the rest equal to round-off."""
    well = np.minimum(np.asarray(a.min_rcond), np.asarray(b.min_rcond)) >= WELL_CONDITIONED
    if np.ndim(well) == 0:
        if not well:
            return
    else:
        a, b, q0 = a[well], b[well], q0[well]
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    scale = np.maximum(1.0, np.abs(b.lam))
    # Round-off grows by about 1/rcond(E) per step: near a singular E (the runs that end
    # singular), λ is known to fewer digits.
    amplification = 1.0 / np.clip(np.asarray(b.min_rcond), 1e-6, 1.0)
    assert np.all(np.max(np.abs(a.lam - b.lam) / scale, axis=-1) < rtol * amplification)
    # K(λ) is a polynomial of degree n − 1 in λ (q0 times powers of λ, and powers of
    # λ): its round-off is relative to its largest term, not to the small K − y_d
    # near the target.
    n = a.endpoint.shape[-1]
    terms = (1.0 + np.max(np.abs(q0), axis=-1)) * np.max(scale, axis=-1) ** (n - 1)
    for name in ("error", "verified_error", "endpoint"):
        x, y = np.asarray(getattr(a, name)), np.asarray(getattr(b, name))
        bound = 1e-12 * (terms[..., None] if name == "endpoint" else terms)
        assert np.all(np.abs(x - y) <= bound), name
    for name in ("integration_error", "measure", "min_rcond", "min_measure"):
        x, y = np.asarray(getattr(a, name)), np.asarray(getattr(b, name))
        finite = np.isfinite(y)
        np.testing.assert_array_equal(np.isfinite(x), finite, err_msg=name)
        np.testing.assert_allclose(x[finite], y[finite], rtol=1e-6, atol=1e-12, err_msg=name)


def test_status_codes_are_the_solvers():
    from endoik.solving import fused_kernel as k

    for name in ("CONVERGED", "MAX_ITERATIONS", "SINGULAR", "DIVERGED", "NON_FINITE"):
        assert getattr(k, name) == Status[name]
    assert k.RUNNING == Status.RUNNING and k.INACCURATE == Status.INACCURATE


@pytest.mark.parametrize(
    "changed",
    [
        dict(gamma=1.0),
        dict(gamma=0.2),
        dict(gamma=1.0, max_iter=1),
        dict(gamma=1.0, divergence=1e-3),
        dict(gamma=1.0, singular_rcond=0.5),
    ],
    ids=["converged", "paper-gamma", "iteration-limit", "diverged", "singular"],
)
def test_paper_points_agree_with_xla(changed):
    problem = _exact(paper_problem())
    _check(problem, paper_solver(record=False, **changed), PAPER_LAM0)


def test_every_ending_is_met():
    """The settings above end runs in each status the loop can give."""
    problem = _exact(paper_problem())
    seen = set()
    for changed in (dict(gamma=1.0), dict(max_iter=1), dict(divergence=1e-3)):
        seen |= set(ek.solve(problem, paper_solver(record=False, **changed), PAPER_LAM0).status)
    start = ek.solve(problem, paper_solver(record=False), np.full(8, 1e200))
    seen |= set(start.status)
    assert {Status.CONVERGED, Status.SINGULAR, Status.MAX_ITERATIONS, Status.DIVERGED} <= seen
    assert Status.NON_FINITE in seen


def test_random_batch_agrees_with_xla():
    rng = np.random.default_rng(7)
    q0 = rng.uniform(-10.0, 10.0, (3000, 4))
    problem = _exact(paper_problem()).replace(q0=q0, target=np.zeros_like(q0))
    for gamma in (0.3, 1.0, 1.6):
        sol = _check(problem, paper_solver(gamma=gamma, record=False), PAPER_LAM0)
        assert np.mean(sol.min_rcond >= WELL_CONDITIONED) > 0.9


PAPER_EXACT = _exact(paper_problem())
PAPER_EXACT = PAPER_EXACT.replace(q0=PAPER_EXACT.q0[0], target=PAPER_EXACT.target[0])


@settings(max_examples=50)
@given(
    q0=st.lists(st.floats(-10, 10), min_size=4, max_size=4),
    target=st.lists(st.floats(-2, 2), min_size=4, max_size=4),
    gamma=st.floats(0.1, 1.5),
)
def test_single_solves_agree_with_xla(q0, target, gamma):
    # One system object for every example: each new one is a new XLA program.
    problem = PAPER_EXACT.replace(q0=np.array(q0), target=np.array(target))
    _check(problem, paper_solver(gamma=gamma, record=False), PAPER_LAM0)


@pytest.mark.parametrize("n,basis", [(5, ek.FourierBasis((1, 3))), (6, ek.LegendreBasis((2, 5)))])
def test_longer_chains_and_other_bases_agree(n, basis):
    system = ek.chained_form(n)
    rng = np.random.default_rng(n)
    q0 = rng.uniform(-1.0, 1.0, (200, n))
    problem = ek.Problem.create(system, q0, np.zeros(n), basis, integrator=ek.Exact())
    inverse = ek.ClosedFormExtendedInverse(CoefficientScaling.paper(basis, n, 1e-6))
    solver = ek.JacobianIK(inverse, gamma=1.0, record=False, max_iter=200)
    lam0 = np.asarray(system.default_lam0) if basis.size == len(system.default_lam0) else None
    if lam0 is None:
        lam0 = np.concatenate([[1.0], 0.1 * rng.standard_normal(basis.size - 1)])
    sol = _check(problem, solver, lam0)
    assert np.mean(sol.success) > 0.5 and np.mean(sol.min_rcond >= WELL_CONDITIONED) > 0.5


def test_another_choice_of_coordinating_coefficients():
    problem = _exact(paper_problem())
    H = CoefficientScaling.create(problem.basis, (0, 2, 3, 6), eps=1e-6)
    solver = ek.JacobianIK(ek.ClosedFormExtendedInverse(H), gamma=1.0, record=False)
    _check(problem, solver, PAPER_LAM0)


def test_converged_runs_reach_the_target_by_an_independent_integration():
    """The kernel's λ re-integrated by DOP853 from the chained form's equations."""
    problem = _exact(paper_problem())
    sol = ek.solve(problem, paper_solver(gamma=1.0, record=False), PAPER_LAM0)
    basis = problem.basis
    for i in np.flatnonzero(sol.success):
        lam = sol.lam[i]

        def rhs(t, q, lam=lam):
            u = basis.matrix(np.array(t)) @ lam
            return [u[0], u[1], q[1] * u[0], q[2] * u[0]]

        run = solve_ivp(rhs, (0.0, basis.T), problem.q0[i], method="DOP853", rtol=1e-12, atol=1e-12)
        assert np.linalg.norm(run.y[:, -1] - problem.target[i]) < 1e-6


def test_a_batch_split_over_threads_equals_one_call(monkeypatch):
    rng = np.random.default_rng(3)
    q0 = rng.uniform(-10.0, 10.0, (2 * fused.CHUNK + 17, 4))
    problem = _exact(paper_problem()).replace(q0=q0, target=np.zeros_like(q0))
    solver = paper_solver(gamma=1.0, record=False)
    monkeypatch.setenv("ENDOIK_NUM_THREADS", "2")
    split = ek.solve(problem, solver, PAPER_LAM0)
    for i in (0, fused.CHUNK - 1, fused.CHUNK, len(q0) - 1):
        single = ek.solve(problem.replace(q0=q0[i], target=np.zeros(4)), solver, PAPER_LAM0)
        np.testing.assert_array_equal(single.lam, split.lam[i])
        assert single.status_code == split.status_code[i]


def test_where_it_does_not_apply_xla_runs():
    problem = _exact(paper_problem())
    solver = paper_solver(gamma=1.0, record=False)
    assert fused.kernel_parts(problem, solver) is not None
    assert fused.kernel_parts(problem, paper_solver(gamma=1.0)) is None  # histories
    assert fused.kernel_parts(paper_problem(), solver) is None  # RK4
    assert fused.kernel_parts(problem, paper_solver(record=False, fused=False)) is None
    pseudo = ek.JacobianIK(ek.Pseudoinverse(), record=False)
    assert fused.kernel_parts(problem, pseudo) is None
    adaptive = paper_solver(record=False, step=ek.AdaptiveStep())
    assert fused.kernel_parts(problem, adaptive) is None
    power = problem.replace(system=ek.power_form(4))
    assert fused.kernel_parts(power, solver) is None


def test_fused_must_be_a_bool():
    with pytest.raises(ek.InputError, match="fused"):
        paper_solver(fused="yes")


@pytest.mark.parametrize("n,basis", [(4, ek.FourierBasis((1, 2))), (6, ek.LegendreBasis((2, 5)))])
def test_the_numpy_motion_equals_the_jax_one(n, basis):
    """For NumPy arrays the exact trajectory is computed outside XLA: the same polynomial."""
    import jax.numpy as jnp

    system, exact = ek.chained_form(n), ek.Exact(points=51)
    rng = np.random.default_rng(n)
    q0, lam = rng.standard_normal(n), rng.standard_normal(basis.size)
    t, q, u = exact.trajectory(system, basis, q0, lam)
    assert all(type(x) is np.ndarray for x in (t, q, u))
    ref = exact.trajectory(system, basis, jnp.asarray(q0), jnp.asarray(lam))
    for x, y in zip((t, q, u), ref, strict=True):
        np.testing.assert_allclose(x, np.asarray(y), rtol=1e-13, atol=1e-13)
    end = ek.Problem.create(system, q0, basis=basis, integrator=exact)
    np.testing.assert_allclose(q[-1], np.asarray(ek.endpoint(end, lam)), rtol=1e-13, atol=1e-13)


def test_the_car_coordinates_stay_in_numpy():
    import jax.numpy as jnp

    from endoik.robots.chained_car import from_chained_unchecked, to_chained_unchecked

    q = np.array([[1.0, 2.0, 0.3, -0.2], [0.0, -1.0, -0.5, 0.4]])
    z = to_chained_unchecked(q)
    assert type(z) is np.ndarray and type(from_chained_unchecked(z)) is np.ndarray
    np.testing.assert_allclose(z, np.asarray(to_chained_unchecked(jnp.asarray(q))), rtol=1e-14)
    np.testing.assert_allclose(from_chained_unchecked(z), q, rtol=1e-14, atol=1e-15)


def test_a_division_by_zero_is_a_status_not_an_exception():
    """ε = 0 and λ10 = 0 make F of (23) 0/0: NaN, classified as in XLA (singular)."""
    problem = _exact(paper_problem())
    H = CoefficientScaling.paper(problem.basis, 4, eps=0.0)
    solver = ek.JacobianIK(ek.ClosedFormExtendedInverse(H), gamma=1.0, record=False)
    lam0 = np.asarray(PAPER_LAM0, dtype=float).copy()
    lam0[0] = 0.0
    fast = ek.solve(problem, solver, lam0)
    slow = ek.solve(problem, ek.JacobianIK(**{**_settings(solver), "fused": False}), lam0)
    np.testing.assert_array_equal(fast.status_code, slow.status_code)
    assert set(fast.status) == {Status.SINGULAR}


def test_one_compiled_kernel_serves_every_kind_of_input():
    """Read-only, broadcast and strided inputs reach the kernel as one array type, so numba
    compiles it once (each new type would cost a compilation of seconds)."""
    from endoik.solving.fused_kernel import solve_batch

    problem = _exact(paper_problem())  # q0 and target: read-only broadcast views
    solver = paper_solver(gamma=1.0, record=False)
    ek.solve(problem, solver, PAPER_LAM0)
    ek.solve(problem.replace(q0=problem.q0[0], target=problem.target[0]), solver, PAPER_LAM0)
    strided = np.asfortranarray(np.asarray(problem.q0))
    ek.solve(problem.replace(q0=strided), solver, np.asarray(PAPER_LAM0)[None].repeat(8, 0))
    assert len(solve_batch.signatures) == 1


def test_a_single_fused_solution_has_the_fields_of_an_xla_one():
    """Built straight from the kernel's row: the same fields, shapes and dtypes as the
    XLA path's (which go through the dictionaries of a run)."""
    from dataclasses import fields

    a, b = (
        ek.solve(PAPER_EXACT, paper_solver(gamma=1.0, record=False, fused=f), PAPER_LAM0)
        for f in (True, False)
    )
    for f in fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        assert type(x) is type(y), f.name
        if isinstance(y, np.ndarray | np.generic):
            assert np.shape(x) == np.shape(y) and np.asarray(x).dtype == np.asarray(y).dtype, f.name
    assert a.summary() == b.summary() and a.status == b.status == Status.CONVERGED
