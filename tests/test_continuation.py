"""The one continuation loop, on a linear kinematics whose iteration counts are known exactly."""

import math

import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from endoik.common.x64 import enable_x64
from endoik.solving.continuation import Direction, Move, continuation
from endoik.solving.status import Status

enable_x64()

A = jnp.array([[1.0, 2.0, 0.0], [0.0, 1.0, -1.0]])


def _pieces(gamma, rcond=1.0):
    """K(λ) = Aλ with the pseudoinverse: each Euler step multiplies e by exactly 1 − γ."""

    def evaluate(lam):
        return A @ lam, A

    def direction(lam, y, J, e):
        return Direction(jnp.linalg.pinv(J) @ e, jnp.asarray(rcond), None)

    def step(lam, d, e, target):
        return Move(lam - gamma * d.direction, jnp.asarray(0), jnp.asarray(jnp.inf))

    return evaluate, direction, step


def _expected_count(e0, tol, gamma):
    return math.ceil(math.log(tol / e0) / math.log(1.0 - gamma))


@given(st.floats(0.05, 0.9), st.sampled_from([1e-3, 1e-6, 1e-9]))
def test_iterations_are_the_geometric_count(gamma, tol):
    target = jnp.array([[1.0, -2.0]])
    e0 = float(jnp.linalg.norm(target[0]))
    k_exact = math.log(tol / e0) / math.log(1.0 - gamma)
    if abs(k_exact - round(k_exact)) < 1e-6:  # a count at a rounding tie: not decidable
        return
    out = continuation(*_pieces(gamma), jnp.zeros(3), target, tol=tol, max_iter=10_000,
                       singular_rcond=1e-13)  # fmt: skip
    assert int(out["status"]) == Status.CONVERGED
    assert int(out["k"]) == _expected_count(e0, tol, gamma)
    np.testing.assert_allclose(A @ out["lam"], target[0], atol=tol)


def test_waypoints_are_reached_in_turn_and_the_turns_recorded():
    targets = jnp.array([[1.0, 0.0], [0.0, 1.0]])
    gamma, tol = 0.5, 1e-6
    out = continuation(*_pieces(gamma), jnp.zeros(3), targets, tol=tol, max_iter=1000,
                       singular_rcond=1e-13, legs=2)  # fmt: skip
    first = _expected_count(1.0, tol, gamma)
    assert int(out["status"]) == Status.CONVERGED
    assert int(out["turns"][0]) == first
    np.testing.assert_allclose(A @ out["lam"], targets[1], atol=tol)
    assert int(out["k"]) > first


def test_a_singular_pass_is_not_taken():
    lam0 = jnp.array([0.3, 0.1, -0.2])
    out = continuation(*_pieces(0.5, rcond=1e-20), lam0, jnp.array([[1.0, 1.0]]), tol=1e-9,
                       max_iter=100, singular_rcond=1e-13)  # fmt: skip
    assert int(out["status"]) == Status.SINGULAR
    assert int(out["k"]) == 0
    np.testing.assert_array_equal(out["lam"], lam0)


def test_growth_beyond_the_bound_is_divergence():
    out = continuation(*_pieces(-1.0), jnp.zeros(3), jnp.array([[1.0, 1.0]]), tol=1e-9,
                       max_iter=100, singular_rcond=1e-13, divergence=10.0)  # fmt: skip
    assert int(out["status"]) == Status.DIVERGED
    # ‖e‖ doubles each pass from √2: the bound 10·√2 is passed at the fourth (2⁴ > 10).
    assert int(out["k"]) == 4


@pytest.mark.parametrize("order", [1, 2, np.inf])
def test_the_stopping_norm(order):
    target = jnp.array([[3.0, -4.0]])
    out = continuation(*_pieces(0.5), jnp.zeros(3), target, tol=1e-3, max_iter=1000,
                       singular_rcond=1e-13, order=order)  # fmt: skip
    e0 = float(np.linalg.norm(np.asarray(target[0]), ord=order))
    assert int(out["k"]) == _expected_count(e0, 1e-3, 0.5)
