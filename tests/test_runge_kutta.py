"""The one explicit Runge–Kutta stepper: stability polynomials, data tableaus, rolled stages."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from endoik.common.x64 import enable_x64
from endoik.model.runge_kutta import CLASSICAL, EULER, Tableau, rk_step, rk_step_rolled

enable_x64()


@given(st.floats(-2.0, 2.0), st.floats(0.01, 1.0))
def test_rk4_step_of_linear_equation_is_its_taylor_polynomial(a, h):
    # x' = a x: one classical step multiplies by 1 + z + z²/2 + z³/6 + z⁴/24, z = a h.
    z = a * h
    x1 = rk_step(lambda x: a * x, jnp.asarray(1.0), h)
    assert float(x1) == pytest.approx(1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24, rel=1e-14)


@given(st.floats(-2.0, 2.0), st.floats(0.01, 1.0))
def test_euler_step_is_one_plus_z(a, h):
    x1 = rk_step(lambda x: a * x, jnp.asarray(1.0), h, tableau=EULER)
    assert float(x1) == pytest.approx(1 + a * h, rel=1e-15)


def _pendulum(x, t):
    return jnp.stack([x[1], -jnp.sin(x[0]) + 0.1 * t])


def _inputs(tableau, t, h):
    return [(t + c * h,) for c in tableau.c]


def test_rk4_is_fourth_order_on_a_nonlinear_system():
    # Global error over [0, 1] falls by 2⁴ when the step halves.
    def solve(n):
        h, x = 1.0 / n, jnp.array([1.0, 0.0])
        for k in range(n):
            x = rk_step(_pendulum, x, h, _inputs(CLASSICAL, k * h, h))
        return np.asarray(x)

    ref = solve(512)
    ratio = np.linalg.norm(solve(16) - ref) / np.linalg.norm(solve(32) - ref)
    assert 14.0 < ratio < 18.0


@pytest.mark.parametrize("tableau", [CLASSICAL, EULER], ids=lambda t: t.name)
def test_a_tableau_as_data_gives_the_static_step(tableau):
    x, h = jnp.array([0.7, -0.2]), 0.3
    static = rk_step(_pendulum, x, h, _inputs(tableau, 0.5, h), tableau)

    @jax.jit
    def data_step(arrays):
        t = Tableau.from_arrays(arrays)
        return rk_step(_pendulum, x, h, [(0.5 + t.c[i] * h,) for i in range(4)], t)

    padded = data_step(tableau.as_arrays(4))
    np.testing.assert_allclose(padded, static, rtol=1e-14, atol=1e-15)


def test_rolled_stages_equal_unrolled_ones():
    def rhs(x):
        return jnp.stack([x[1], -jnp.sin(x[0])]), jnp.sum(x)

    x, h = jnp.array([0.7, -0.2]), 0.25
    k1, _ = rhs(x)
    rolled, aux = rk_step_rolled(rhs, x, h, k1)
    unrolled = rk_step(lambda y: rhs(y)[0], x, h)
    np.testing.assert_array_equal(rolled, unrolled)
    assert aux.shape == (3,)


def test_a_pytree_state_steps_leaf_by_leaf():
    def rhs(state):
        q, Z = state
        return -q, -2.0 * Z

    q1, Z1 = rk_step(rhs, (jnp.ones(2), jnp.eye(2)), 0.1)
    np.testing.assert_allclose(q1, rk_step(lambda q: -q, jnp.ones(2), 0.1), rtol=0, atol=0)
    np.testing.assert_allclose(Z1, rk_step(lambda Z: -2.0 * Z, jnp.eye(2), 0.1), rtol=0, atol=0)


def test_rolled_step_refuses_a_scheme_with_longer_reach():
    reach = Tableau("reach", (0, 1, 1), ((), (1.0,), (1.0, 1.0)), (1.0, 1.0, 1.0), 3.0)
    with pytest.raises(ValueError, match="previous"):
        rk_step_rolled(lambda x: (x, 0.0), jnp.ones(1), 0.1, jnp.ones(1), reach)
