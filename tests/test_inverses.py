"""Right inverses: identity (14), annihilation (15), closed form (26) = generic (13),
L² minimality of the pseudoinverse, and eq. (30)."""

from __future__ import annotations

import math

import jax
import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import endoik as ek
from endoik.model.kinematics import endpoint_and_jacobian

_sens = jax.jit(endpoint_and_jacobian)
lam_strategy = arrays(np.float64, 8, elements=st.floats(-3.0, 3.0)).filter(
    lambda x: abs(x[0]) > 0.05 and abs(x[3]) > 0.05
)
q0_strategy = st.lists(st.floats(-5, 5), min_size=4, max_size=4)


def jac(problem, lam):
    return np.asarray(_sens(problem, lam)[1])


@pytest.fixture(scope="module")
def make_problem(chained, basis):
    def make(q0):
        return ek.Problem.create(chained, q0, basis=basis, integrator=ek.RK4(100))

    return make


@settings(max_examples=30, deadline=None)
@given(lam=lam_strategy, q0=q0_strategy)
def test_identity_and_annihilation(make_problem, paper_map, lam, q0):
    problem = make_problem(q0)
    J = jac(problem, lam)
    DH = np.asarray(jax.jacfwd(paper_map)(lam))
    for inverse in (ek.ExtendedInverse(paper_map), ek.ClosedFormExtendedInverse(paper_map)):
        res = inverse(problem, lam, J)
        assume(res.rcond >= 1e-10)  # else an algorithmic singularity: no inverse exists
        X = np.asarray(res.matrix)
        cond = 1.0 / float(res.rcond)
        np.testing.assert_allclose(J @ X, np.eye(4), atol=1e-12 * cond)  # eq. (14)
        np.testing.assert_allclose(DH @ X, 0.0, atol=1e-12 * cond)  # eq. (15)


@settings(max_examples=30, deadline=None)
@given(lam=lam_strategy, q0=q0_strategy)
def test_closed_form_equals_generic(make_problem, paper_map, lam, q0):
    problem = make_problem(q0)
    J = jac(problem, lam)
    generic = ek.ExtendedInverse(paper_map)(problem, lam, J)
    closed = ek.ClosedFormExtendedInverse(paper_map)(problem, lam, J)
    assume(closed.rcond >= 1e-8)  # away from the algorithmic singularities
    scale = np.abs(np.asarray(closed.matrix)).max()
    np.testing.assert_allclose(
        np.asarray(closed.matrix),
        np.asarray(generic.matrix),
        atol=1e-9 * scale / float(closed.rcond),
    )
    # det J̄ = det E · Π 1/√(λ_i0² + ε) over the quotient coefficients (the block structure of J̄).
    eps = paper_map.eps
    scale_det = 1 / ((lam[0] ** 2 + eps) * (lam[3] ** 2 + eps))
    assert math.isclose(
        abs(float(generic.measure)), abs(float(closed.measure)) * scale_det, rel_tol=1e-6
    )


@settings(max_examples=30, deadline=None)
@given(lam=lam_strategy, q0=q0_strategy)
def test_eq_30_det_E(make_problem, paper_map, lam, q0):
    """det E = λ10/(64π³)(8λ10² + λ12² − 6λ10λ12 − λ11²), for T = 1, whatever q0 and u2.

    The computed E carries the RK4 discretisation error, O(h⁴): 400 steps keep it below 1e-8.
    """
    problem = make_problem(q0).replace(integrator=ek.RK4(400))
    res = ek.ClosedFormExtendedInverse(paper_map)(problem, lam, jac(problem, lam))
    l10, l11, l12 = lam[:3]
    formula = l10 / (64 * math.pi**3) * (8 * l10**2 + l12**2 - 6 * l10 * l12 - l11**2)
    scale = abs(l10) * (8 * l10**2 + l12**2 + 6 * abs(l10 * l12) + l11**2) / (64 * math.pi**3)
    assert abs(float(res.measure) - formula) <= 1e-8 * scale


@settings(max_examples=30, deadline=None)
@given(lam=lam_strategy, q0=q0_strategy, z=arrays(np.float64, 8, elements=st.floats(-1, 1)))
# z almost in the range of Mᐨ¹Jᵀ: its kernel part is round-off (found by make fuzz).
@example(lam=np.ones(8), q0=[0.0, 0.0, 0.0, 0.0], z=np.eye(8)[0])
# z of 1e-260: z·M·z underflows to 0 (found by make fuzz).
@example(lam=np.ones(8), q0=[0.0, 0.0, 0.0, 0.0], z=np.full(8, 2.45740542e-260))
def test_pseudoinverse_step_is_l2_minimal(make_problem, basis, lam, q0, z):
    """Among all steps s with J s = η, the pseudoinverse's has the least L² norm (metric M)."""
    problem = make_problem(q0)
    J = jac(problem, lam)
    res = ek.Pseudoinverse()(problem, lam, J)
    X = np.asarray(res.matrix)
    np.testing.assert_allclose(J @ X, np.eye(4), atol=1e-9 / float(res.rcond))
    eta = np.array([1.0, -2.0, 0.5, 3.0])
    s = X @ eta
    M = basis.gram()
    # The property is homogeneous in z: scale it to max |z| = 1, so that no square underflows.
    z = z / np.abs(z).max() if np.any(z) else z
    # Project z onto ker J: any s + z_ker has the same J·step.
    Minv = np.linalg.inv(M)
    z_ker = z - Minv @ J.T @ np.linalg.solve(J @ Minv @ J.T, J @ z)
    np.testing.assert_allclose(J @ z_ker, 0, atol=1e-8 * (1 + np.abs(z).max()) / float(res.rcond))
    # z_ker is z minus its projection: it carries a round-off of order ‖z‖/rcond.
    z_size = np.sqrt(z_ker @ M @ z_ker) + 1e-7 * np.sqrt(z @ M @ z)
    assert abs(s @ M @ z_ker) <= 1e-8 * np.sqrt(s @ M @ s) * z_size / float(res.rcond)
    assert (s + z_ker) @ M @ (s + z_ker) >= s @ M @ s * (1 - 1e-12)


def test_damped_inverse_tends_to_the_pseudoinverse(make_problem):
    problem = make_problem([10.0, 0, 0, 0])
    lam = np.array([-5.2, -0.08, -0.01, 0.0024, 0.005, -0.007, -0.005, 0.0004])
    J = jac(problem, lam)
    exact = np.asarray(ek.Pseudoinverse()(problem, lam, J).matrix)
    gaps = [
        np.abs(np.asarray(ek.DampedPseudoinverse(d)(problem, lam, J).matrix) - exact).max()
        for d in (1e-2, 1e-3, 1e-4)
    ]
    assert gaps[0] > gaps[1] > gaps[2]
    assert gaps[2] < 1e-4 * np.abs(exact).max()


def test_coefficient_scaling_validation(basis):
    with pytest.raises(ek.InputError, match="coordinating"):
        ek.CoefficientScaling.create(basis, (1, 3, 4, 5))  # λ10 not coordinating
    with pytest.raises(ek.InputError, match="coordinating"):
        ek.CoefficientScaling.create(basis, (0, 0, 4, 5))
    with pytest.raises(ek.InputError, match="eps"):
        ek.CoefficientScaling.create(basis, (0, 3, 4, 5), eps=-1.0)
    H = ek.CoefficientScaling.paper(basis, 4, 1e-6)
    assert H.coordinating == (0, 3, 4, 5)  # (λ10, λ20, λ21, λ22)
    lam = np.arange(1.0, 9.0)
    expected = np.array([2, 3, 7, 8]) / np.sqrt(np.array([1, 1, 16, 16]) + 1e-6)
    np.testing.assert_allclose(np.asarray(H(lam)), expected, rtol=1e-14)


_W = np.random.default_rng(7).standard_normal((4, 8))


def nonlinear_map(lam):
    """An arbitrary augmenting map: the extended inverse (13) accepts any H."""
    import jax.numpy as jnp

    return jnp.tanh(_W @ lam) + 0.1 * lam[4:] ** 2


@settings(max_examples=20, deadline=None)
@given(lam=lam_strategy, q0=q0_strategy)
def test_extended_inverse_for_an_arbitrary_map(make_problem, lam, q0):
    problem = make_problem(q0)
    J = jac(problem, lam)
    res = ek.ExtendedInverse(nonlinear_map)(problem, lam, J)
    assume(res.rcond >= 1e-10)  # where J and DH together have full rank
    X = np.asarray(res.matrix)
    DH = np.asarray(jax.jacfwd(nonlinear_map)(lam))
    cond = 1.0 / float(res.rcond)
    np.testing.assert_allclose(J @ X, np.eye(4), atol=1e-12 * cond)
    np.testing.assert_allclose(DH @ X, 0.0, atol=1e-12 * cond)
