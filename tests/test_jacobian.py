"""The Jacobian (4) four ways: sensitivities, transition-matrix quadrature, jacfwd, differences."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import endoik as ek
from endoik.model.kinematics import endpoint, endpoint_and_jacobian
from endoik.model.linearisation import jacobian_by_transition_matrix, linearise


def unicycle_with_position_output():
    def G(q):
        return jnp.array([[jnp.cos(q[2]), 0.0], [jnp.sin(q[2]), 0.0], [0.0, 1.0]])

    def k(q):  # a nonlinear output: the position of a point ahead of the axle
        return jnp.array([q[0] + 0.3 * jnp.cos(q[2]), q[1] + 0.3 * jnp.sin(q[2])])

    return ek.ControlSystem.from_functions(G, k, n_states=3, name="unicycle-ahead")


CASES = {
    "chained-fourier": lambda: ek.Problem.create(
        ek.chained_form(),
        [3.0, 1.0, -2.0, 0.5],
        basis=ek.FourierBasis((1, 2)),
        integrator=ek.RK4(100),
    ),
    "unicycle-legendre": lambda: ek.Problem.create(
        unicycle_with_position_output(),
        [0.5, -1.0, 0.3],
        basis=ek.LegendreBasis((2, 3), T=2.0),
        integrator=ek.RK4(100),
    ),
}

_sens = jax.jit(endpoint_and_jacobian)
_jacfwd = jax.jit(jax.jacfwd(endpoint, argnums=1))
_end = jax.jit(endpoint)


def central_differences(problem, lam, h=1e-5):
    cols = []
    for j in range(lam.size):
        e = np.zeros(lam.size)
        e[j] = h
        cols.append(
            (np.asarray(_end(problem, lam + e)) - np.asarray(_end(problem, lam - e))) / (2 * h)
        )
    return np.stack(cols, axis=1)


@pytest.fixture(scope="module", params=sorted(CASES))
def problem(request):
    return CASES[request.param]()


lams = arrays(np.float64, 8, elements=st.floats(-2.0, 2.0))


@settings(max_examples=10, deadline=None)
@given(lam=lams)
def test_four_ways_agree(problem, lam):
    lam = (
        lam[: problem.basis.size] if problem.basis.size <= 8 else np.resize(lam, problem.basis.size)
    )
    y, J = (np.asarray(a) for a in _sens(problem, lam))
    scale = max(1.0, np.abs(J).max())
    np.testing.assert_allclose(
        y, np.asarray(_end(problem, lam)), atol=1e-13 * max(1, np.abs(y).max())
    )
    # jacfwd differentiates the same discrete RK4 map: agreement to round-off.
    np.testing.assert_allclose(J, np.asarray(_jacfwd(problem, lam)), atol=1e-12 * scale)
    # Central differences: truncation O(h²) and round-off O(ε/h).
    np.testing.assert_allclose(J, central_differences(problem, lam), atol=1e-7 * scale)
    # Eq. (4) by transition matrix and Simpson quadrature: an O(h⁴) discretisation of its own.
    np.testing.assert_allclose(J, jacobian_by_transition_matrix(problem, lam), atol=1e-6 * scale)


def test_adaptive_integrator_gives_the_same_jacobian(problem):
    lam = np.linspace(-1, 1, problem.basis.size)
    adaptive = problem.replace(integrator=ek.Adaptive(rtol=1e-11, atol=1e-13))
    y1, J1 = _sens(problem, lam)
    y2, J2 = jax.jit(endpoint_and_jacobian)(adaptive, lam)
    np.testing.assert_allclose(np.asarray(y2), np.asarray(y1), atol=1e-7)
    np.testing.assert_allclose(np.asarray(J2), np.asarray(J1), atol=1e-6)


def test_transition_matrix_of_the_chained_form(basis):
    """Φ32(T,t) = ∫_t^T u1 = Φ43(T,t) and Φ42(T,t) = (∫_t^T u1)²/2, as under eq. (28)."""
    problem = ek.Problem.create(ek.chained_form(), [1.0, 0.2, 0.0, 0.0], basis=basis)
    lam = np.array([-5.2, -0.08, -0.01, 0.0024, 0.005, -0.007, -0.005, 0.0004])
    lin = linearise(problem, lam)
    t, w = lin.time, 2 * np.pi
    tail = lam[0] * (1 - t) + lam[1] * (np.cos(w * t) - 1) / w - lam[2] * np.sin(w * t) / w
    Phi = lin.transition
    np.testing.assert_allclose(Phi[:, 2, 1], tail, atol=1e-9)
    np.testing.assert_allclose(Phi[:, 3, 2], tail, atol=1e-9)
    np.testing.assert_allclose(Phi[:, 3, 1], tail**2 / 2, atol=1e-8)
    np.testing.assert_allclose(Phi[:, [0, 1], [0, 1]], 1.0, atol=1e-14)
    # B(t) as printed under (28): columns (1, 0, q2, q3) and (0, 1, 0, 0).
    np.testing.assert_allclose(lin.B[:, 2, 0], lin.states[:, 1])
    np.testing.assert_allclose(lin.B[:, 3, 0], lin.states[:, 2])
