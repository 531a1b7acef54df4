"""The robots: closed-form motions, the car's feedback transformation, parking, trailers."""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

import endoik as ek
from endoik.apps.parking import parallel_parking
from endoik.common.errors import InputError
from endoik.robots import CarChainedForm, car, car_trailers, unicycle
from endoik.robots.car import car_vector_fields
from endoik.robots.chained_car import feedback_matrix

STEPS = 400  # RK4 error ~ h^4: far below the tolerances used here
T = 1.0
OMEGA = 2.0 * math.pi / T
BASIS = ek.FourierBasis((1, 1), T)  # (u_i0, u_i1 sin ωt, u_i1 cos ωt) for each input

angles = st.floats(-1.4, 1.4, allow_subnormal=False)  # XLA flushes subnormals to zero
small = st.floats(-2.0, 2.0, allow_subnormal=False)


@jax.jit
def _trajectory(problem, lam):
    return ek.trajectory(problem, lam)


def motion(system, q0, lam):
    problem = ek.Problem.create(system, q0, basis=BASIS, integrator=ek.RK4(STEPS))
    t, q, u = _trajectory(problem, jnp.asarray(lam, dtype=float))
    return np.asarray(t), np.asarray(q), np.asarray(u)


# -- the unicycle -----------------------------------------------------------------------


@settings(max_examples=20, deadline=None)
@given(x0=small, y0=small, th0=angles, v=small, w=st.floats(0.2, 3.0))
def test_unicycle_constant_controls_drive_a_circle(x0, y0, th0, v, w):
    t, q, _ = motion(unicycle(), [x0, y0, th0], [v, 0, 0, w, 0, 0])
    th = th0 + w * t
    expected = np.stack(
        [x0 + v / w * (np.sin(th) - np.sin(th0)), y0 - v / w * (np.cos(th) - np.cos(th0)), th],
        axis=1,
    )
    np.testing.assert_allclose(q, expected, atol=1e-9)


@settings(max_examples=20, deadline=None)
@given(th0=angles, a=small, b=small, c=small, s=small)
def test_unicycle_sinusoidal_controls(th0, a, b, c, s):
    # ω(t) = c + b sin ωt and v = a ω(t): then x' = a (sin θ)', y' = −a (cos θ)'.
    t, q, _ = motion(unicycle(), [0.3, -0.2, th0], [a * c, a * b, 0, c, b, 0])
    th = th0 + c * t + b * (1.0 - np.cos(OMEGA * t)) / OMEGA
    np.testing.assert_allclose(q[:, 2], th, atol=1e-9)
    np.testing.assert_allclose(q[:, 0], 0.3 + a * (np.sin(th) - np.sin(th0)), atol=1e-9)
    np.testing.assert_allclose(q[:, 1], -0.2 - a * (np.cos(th) - np.cos(th0)), atol=1e-9)
    # v = s cos ωt with ω ≡ 0: a straight line along the heading.
    t, q, _ = motion(unicycle(), [0.0, 0.0, th0], [0, 0, s, 0, 0, 0])
    dist = s * np.sin(OMEGA * t) / OMEGA
    np.testing.assert_allclose(q[:, 0], dist * np.cos(th0), atol=1e-9)
    np.testing.assert_allclose(q[:, 1], dist * np.sin(th0), atol=1e-9)


# -- the car ----------------------------------------------------------------------------


@settings(max_examples=20, deadline=None)
@given(th0=angles, phi0=st.floats(0.1, 1.2, allow_subnormal=False), v=small)
def test_car_constant_speed_fixed_steering_drives_a_circle(th0, phi0, v):
    wheelbase = 1.0
    t, q, _ = motion(car(wheelbase), [1.0, 2.0, th0, phi0], [v, 0, 0, 0, 0, 0])
    th = th0 + v * math.sin(phi0) / wheelbase * t
    R = wheelbase / math.tan(phi0)
    np.testing.assert_allclose(q[:, 2], th, atol=1e-9)
    np.testing.assert_allclose(q[:, 0], 1.0 + R * (np.sin(th) - np.sin(th0)), atol=1e-9)
    np.testing.assert_allclose(q[:, 1], 2.0 - R * (np.cos(th) - np.cos(th0)), atol=1e-9)
    np.testing.assert_allclose(q[:, 3], phi0, atol=1e-12)


def test_car_constant_speed_and_steering_rate():
    # φ = φ0 + w t and θ = θ0 + v (cos φ0 − cos φ)/(l w) in closed form; x, y by quadrature.
    wheelbase, v, w, th0, phi0 = 1.5, 1.3, 0.9, 0.2, -0.4
    t, q, _ = motion(car(wheelbase), [0.0, 0.0, th0, phi0], [v, 0, 0, w, 0, 0])
    phi = phi0 + w * t
    th = th0 + v * (math.cos(phi0) - np.cos(phi)) / (wheelbase * w)
    np.testing.assert_allclose(q[:, 3], phi, atol=1e-10)
    np.testing.assert_allclose(q[:, 2], th, atol=1e-9)

    def theta(s):
        return th0 + v * (math.cos(phi0) - math.cos(phi0 + w * s)) / (wheelbase * w)

    x = quad(lambda s: v * math.cos(theta(s)) * math.cos(phi0 + w * s), 0, T, epsabs=1e-13)[0]
    y = quad(lambda s: v * math.sin(theta(s)) * math.cos(phi0 + w * s), 0, T, epsabs=1e-13)[0]
    np.testing.assert_allclose(q[-1, :2], [x, y], atol=1e-9)


@settings(max_examples=20, deadline=None)
@given(th0=angles, phi0=st.floats(0.1, 1.2, allow_subnormal=False), a=small, b=small)
def test_car_sinusoidal_controls(th0, phi0, a, b):
    # v = a sin ωt with the wheels held: a back-and-forth arc of radius l / tan φ0.
    wheelbase = 1.0
    t, q, _ = motion(car(wheelbase), [0.0, 0.0, th0, phi0], [0, a, 0, 0, 0, 0])
    th = th0 + a * math.sin(phi0) / wheelbase * (1.0 - np.cos(OMEGA * t)) / OMEGA
    R = wheelbase / math.tan(phi0)
    np.testing.assert_allclose(q[:, 2], th, atol=1e-9)
    np.testing.assert_allclose(q[:, 0], R * (np.sin(th) - np.sin(th0)), atol=1e-9)
    np.testing.assert_allclose(q[:, 1], -R * (np.cos(th) - np.cos(th0)), atol=1e-9)
    # w = b cos ωt standing still: only the steering moves, φ = φ0 + b sin(ωt)/ω.
    t, q, _ = motion(car(wheelbase), [0.5, 0.5, th0, phi0], [0, 0, 0, 0, 0, b])
    np.testing.assert_allclose(q[:, 3], phi0 + b * np.sin(OMEGA * t) / OMEGA, atol=1e-10)
    np.testing.assert_allclose(q[:, :3], np.broadcast_to([0.5, 0.5, th0], (len(t), 3)), atol=1e-14)


@settings(max_examples=30, deadline=None)
@given(th=angles, phi=st.floats(-1.5, 1.5), v=small, w=small)
def test_car_wheels_do_not_slip_sideways(th, phi, v, w):
    wheelbase = 1.3
    q = jnp.array([0.4, -0.7, th, phi])
    qdot = car_vector_fields(q, wheelbase) @ jnp.array([v, w])

    def front(q):
        return q[:2] + wheelbase * jnp.array([jnp.cos(q[2]), jnp.sin(q[2])])

    front_velocity = jax.jvp(front, (q,), (qdot,))[1]
    rear_normal = np.array([-math.sin(th), math.cos(th)])
    front_normal = np.array([-math.sin(th + phi), math.cos(th + phi)])
    assert abs(rear_normal @ np.asarray(qdot[:2])) < 1e-12
    assert abs(front_normal @ np.asarray(front_velocity)) < 1e-12
    # The front wheels are the driven ones: they roll at speed |v|.
    assert abs(np.linalg.norm(front_velocity) - abs(v)) < 1e-12


# -- the feedback transformation to the chained form -------------------------------------

TRANSFORM = CarChainedForm(wheelbase=1.7)


@settings(max_examples=50, deadline=None)
@given(x=small, y=small, th=st.floats(-1.5, 1.5), phi=st.floats(-1.5, 1.5))
def test_feedback_transformation_and_inverse_are_identity(x, y, th, phi):
    q = np.array([x, y, th, phi])
    np.testing.assert_allclose(TRANSFORM.from_chained(TRANSFORM.to_chained(q)), q, atol=1e-9)


@settings(max_examples=50, deadline=None)
@given(z=st.lists(st.floats(-5, 5), min_size=4, max_size=4))
def test_inverse_transformation_then_transformation_is_identity(z):
    q = TRANSFORM.from_chained(z)
    assert np.all(np.abs(q[2:]) < math.pi / 2)  # T⁻¹ lands inside the domain
    np.testing.assert_allclose(TRANSFORM.to_chained(q), z, rtol=1e-9, atol=1e-9)


@settings(max_examples=50, deadline=None)
@given(th=st.floats(-1.4, 1.4), phi=st.floats(-1.4, 1.4), u1=small, u2=small)
def test_chained_velocities_match_the_cars(th, phi, u1, u2):
    """d/dt T(q) = G_chained(T(q)) u when the car is driven by v = V(q) u (eq. 16)."""
    wheelbase = TRANSFORM.wheelbase
    q = jnp.array([0.3, -1.2, th, phi])
    u = jnp.array([u1, u2])
    v = TRANSFORM.car_inputs(q, u)
    np.testing.assert_allclose(
        np.asarray(feedback_matrix(q, wheelbase) @ u), v, rtol=1e-12, atol=1e-12
    )
    zdot = TRANSFORM.jacobian(q) @ (car_vector_fields(q, wheelbase) @ v)
    chained = ek.chained_form().vector_fields(jnp.asarray(TRANSFORM.to_chained(q))) @ u
    np.testing.assert_allclose(np.asarray(zdot), np.asarray(chained), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(TRANSFORM.chained_inputs(q, v), u, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize(
    "q, symbol",
    [
        ([0, 0, 2.0, 0], "θ"),
        ([0, 0, -math.pi / 2, 0], "θ"),
        ([0, 0, 0, 1.6], "φ"),
        ([[0, 0, 0, 0], [0, 0, 0, -3.0]], "φ"),  # one bad row in a batch
    ],
)
def test_transformation_refuses_states_outside_its_domain(q, symbol):
    with pytest.raises(InputError) as info:
        TRANSFORM.to_chained(q, name="q0")
    assert info.value.argument == "q0"
    assert symbol in str(info.value) and "π/2" in str(info.value)


@pytest.fixture(scope="module")
def chained_car_solution():
    """A car task solved in chained coordinates with the paper's algorithm."""
    from endoik.paper.experiment import PAPER_LAM0, paper_solver

    q0_car = np.array([-4.0, 1.5, 0.3, -0.2])
    target_car = np.zeros(4)
    problem = ek.Problem.create(
        ek.chained_form(),
        TRANSFORM.to_chained(q0_car),
        TRANSFORM.to_chained(target_car),
        basis=ek.FourierBasis((1, 2), 1.0),
        integrator=ek.RK4(200),
    )
    sol = ek.solve(problem, paper_solver(), PAPER_LAM0)
    return q0_car, target_car, sol


def test_chained_solution_maps_back_to_a_car_motion(chained_car_solution):
    q0_car, target_car, sol = chained_car_solution
    assert sol.success
    motion_ = TRANSFORM.car_motion(sol.time, sol.states, sol.inputs)
    np.testing.assert_allclose(motion_.states[0], q0_car, atol=1e-12)
    np.testing.assert_allclose(motion_.states[-1], target_car, atol=1e-5)
    # Drive the physical car with the same controls through the feedback: same motion.
    closed_loop = TRANSFORM.closed_loop()
    problem = ek.Problem.create(
        closed_loop, q0_car, basis=ek.FourierBasis((1, 2), 1.0), integrator=ek.RK4(400)
    )
    _, q, _ = jax.jit(ek.trajectory)(problem, jnp.asarray(sol.lam))
    np.testing.assert_allclose(np.asarray(q)[::2], motion_.states, atol=1e-5)


# -- parallel parking ---------------------------------------------------------------------


@pytest.fixture(scope="module")
def parking():
    task = parallel_parking()  # half a wheelbase to the right
    return task, task.solve()


def test_parallel_parking_converges_with_sign_changing_controls(parking):
    task, sol = parking
    assert sol.success, sol.message
    assert sol.verified_error < 1e-5
    np.testing.assert_allclose(sol.q_final, task.problem.target, atol=1e-5)
    v, w = sol.inputs[:, 0], sol.inputs[:, 1]
    assert v.min() < -0.1 and v.max() > 0.1, "the car must drive both forward and backward"
    assert w.min() < -0.1 and w.max() > 0.1, "it must steer both ways"
    # A drivable motion: the car never turns across the kerb, the wheels never past 90°.
    assert np.all(np.abs(sol.states[:, 2:]) < math.pi / 2)


def test_parallel_parking_rejects_a_bad_offset():
    with pytest.raises(InputError):
        parallel_parking(offset=0.0)


# -- the car with trailers ------------------------------------------------------------------


@settings(max_examples=25, deadline=None)
@given(
    angles_=st.lists(st.floats(-1.2, 1.2), min_size=5, max_size=5),
    v=small,
    w=small,
)
def test_trailer_axles_do_not_slip_sideways(angles_, v, w):
    n, lengths = 3, (0.8, 1.1, 0.6)
    system = car_trailers(n, wheelbase=1.2, lengths=lengths)
    th, phi, *thetas = angles_
    q = jnp.array([0.2, 0.1, th, phi, *thetas])
    qdot = system.velocity(q, jnp.array([v, w]))
    # The first four rows are the car's own model.
    np.testing.assert_allclose(
        np.asarray(qdot[:4]), np.asarray(car_vector_fields(q[:4], 1.2) @ jnp.array([v, w]))
    )

    def axles(q):
        points, p = [], q[:2]
        for i in range(n):
            p = p - lengths[i] * jnp.array([jnp.cos(q[4 + i]), jnp.sin(q[4 + i])])
            points.append(p)
        return jnp.stack(points)

    velocities = np.asarray(jax.jvp(axles, (q,), (qdot,))[1])
    for i, heading in enumerate(thetas):
        normal = np.array([-math.sin(heading), math.cos(heading)])
        assert abs(normal @ velocities[i]) < 1e-12


def test_car_with_a_trailer_solves_point_to_point():
    from endoik.robots.registry import initial_configuration, make_inverse

    system = car_trailers(1)
    basis = ek.FourierBasis(system.default_harmonics, 1.0)
    target = [2.0, 1.0, 0.0, 0.0, 0.0]
    problem = ek.Problem.create(system, np.zeros(5), target, basis=basis)
    inverse = make_inverse(system.extras["default_inverse"], basis, system.n_outputs)
    sol = ek.solve(problem, ek.JacobianIK(inverse), initial_configuration(system, basis))
    assert sol.success, sol.message
    np.testing.assert_allclose(sol.q_final, target, atol=1e-5)


def test_robots_refuse_bad_parameters():
    with pytest.raises(InputError):
        car(0.0)
    with pytest.raises(InputError):
        car_trailers(0)
    with pytest.raises(InputError):
        car_trailers(2, lengths=(1.0,))
    with pytest.raises(InputError):
        CarChainedForm(wheelbase=-1.0)
