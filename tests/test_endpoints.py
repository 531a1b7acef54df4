"""Exact end points: Murray–Sastry sinusoid steering of the chained form, and polynomial motions."""

from __future__ import annotations

import math

import jax
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import endoik as ek
from endoik.model.kinematics import endpoint

_end = jax.jit(endpoint)
small = st.floats(-3.0, 3.0)


def sinusoid_displacement(a, b, T, second_harmonic):
    """One period of u1 = a sin ωt with u2 = b cos ωt (or b cos 2ωt), ω = 2π/T.

    Derived by hand: q1 and q2 return; with b cos ωt, Δq3 = abT/(2ω) and
    Δq4 = −a²bT/(2ω²); with b cos 2ωt, Δq3 = 0 and Δq4 = a²bT/(8ω²).
    Independent of q0 (the chained form's drift-free Lie bracket motions).
    """
    w = 2 * math.pi / T
    if second_harmonic:
        return np.array([0.0, 0.0, 0.0, a * a * b * T / (8 * w * w)])
    return np.array([0.0, 0.0, a * b * T / (2 * w), -a * a * b * T / (2 * w * w)])


@settings(max_examples=15, deadline=None)
@given(
    a=small,
    b=small,
    q0=st.lists(small, min_size=4, max_size=4),
    T=st.floats(0.5, 2.0),
    second=st.booleans(),
)
def test_murray_sastry_sinusoids(a, b, q0, T, second):
    basis = ek.FourierBasis((1, 2), T=T)
    lam = np.zeros(8)
    lam[1] = a  # λ11: u1 = a sin ωt
    lam[7 if second else 5] = b  # λ24 (cos 2ωt) or λ22 (cos ωt)
    problem = ek.Problem.create(ek.chained_form(), q0, basis=basis, integrator=ek.RK4(400))
    got = np.asarray(_end(problem, lam)) - np.asarray(q0)
    np.testing.assert_allclose(got, sinusoid_displacement(a, b, T, second), atol=1e-8)


@settings(max_examples=15, deadline=None)
@given(
    a=small,
    b=small,
    q0=st.lists(small, min_size=4, max_size=4),
    T=st.floats(0.5, 2.0),
    steps=st.integers(1, 4),
)
def test_constant_controls_are_integrated_exactly(a, b, q0, T, steps):
    """Constant u: the chained form's solution is a cubic in t, which RK4 integrates exactly."""
    basis = ek.FourierBasis((1, 2), T=T)
    lam = np.zeros(8)
    lam[0], lam[3] = a, b
    q10, q20, q30, q40 = q0
    exact = [
        q10 + a * T,
        q20 + b * T,
        q30 + a * (q20 * T + b * T**2 / 2),
        q40 + a * (q30 * T + a * q20 * T**2 / 2 + a * b * T**3 / 6),
    ]
    problem = ek.Problem.create(ek.chained_form(), q0, basis=basis, integrator=ek.RK4(steps))
    np.testing.assert_allclose(np.asarray(_end(problem, lam)), exact, atol=1e-12, rtol=1e-12)


def test_adaptive_integrator_hits_the_sinusoid_end_point():
    basis = ek.FourierBasis((1, 2))
    lam = np.zeros(8)
    lam[1], lam[5] = 1.3, -0.7
    problem = ek.Problem.create(
        ek.chained_form(),
        [0.0, 0.0, 0.0, 0.0],
        basis=basis,
        integrator=ek.Adaptive(rtol=1e-12, atol=1e-14, method="dopri8"),
    )
    np.testing.assert_allclose(
        np.asarray(endpoint(problem, lam)), sinusoid_displacement(1.3, -0.7, 1.0, False), atol=1e-10
    )


def test_rk4_error_is_fourth_order():
    basis = ek.FourierBasis((1, 2))
    lam = np.array([-5.2, -0.8, -0.1, 0.5, 1.0, -0.7, -0.5, 0.4])
    q0 = [1.0, 0.0, 0.0, 1.0]
    exact = np.asarray(
        endpoint(
            ek.Problem.create(
                ek.chained_form(), q0, basis=basis, integrator=ek.Adaptive(1e-13, 1e-15, "dopri8")
            ),
            lam,
        )
    )
    errs = [
        np.abs(
            np.asarray(
                _end(
                    ek.Problem.create(ek.chained_form(), q0, basis=basis, integrator=ek.RK4(n)), lam
                )
            )
            - exact
        ).max()
        for n in (25, 50)
    ]
    assert 12 < errs[0] / errs[1] < 20  # 2⁴ = 16
