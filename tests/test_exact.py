"""The exact end-point map of the chained form (``endoik.model.exact``).

Checked against an independent symbolic integration of the chained form with
SymPy, against RK4 (fourth-order convergence to it), against the closed form
of sinusoidal steering (Murray & Sastry), and its Jacobian against autodiff.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import sympy as sp

import endoik as ek
from endoik.common.errors import InputError, SystemDefinitionError
from endoik.model.exact import quadrature_rule
from endoik.paper.experiment import PAPER_LAM0, paper_problem, paper_solver

BASES = [
    ek.FourierBasis((1, 2), T=1.0),
    ek.FourierBasis((2, 1), T=2.5),
    ek.LegendreBasis((2, 3), T=0.7),
    ek.LegendreBasis((1, 4), T=3.0),
]


def _random(basis, n, seed):
    rng = np.random.default_rng(seed)
    return rng.uniform(-1.5, 1.5, n), rng.uniform(-1.5, 1.5, basis.size)


def _exact(basis, n, q0, lam):
    return np.asarray(ek.Exact().endpoint(ek.chained_form(n), basis, jnp.asarray(q0), lam))


# --- SymPy ---------------------------------------------------------------------------------


def _sympy_functions(basis, t):
    """The basis functions of each input as SymPy expressions of ``t``."""
    T = sp.nsimplify(basis.T)
    if isinstance(basis, ek.FourierBasis):
        w = 2 * sp.pi / T
        out = []
        for h in basis.harmonics:
            block = [sp.Integer(1)]
            for k in range(1, h + 1):
                block += [sp.sin(k * w * t), sp.cos(k * w * t)]
            out.append(block)
        return out
    x = 2 * t / T - 1
    return [[sp.legendre(k, x) for k in range(d + 1)] for d in basis.degrees]


def _sympy_endpoint(basis, q0, lam):
    """``q(T)`` of the chained form by symbolic integration of (16), state by state."""
    t, s = sp.symbols("t s", real=True)
    blocks = _sympy_functions(basis, t)
    it = iter(lam)
    u1, u2 = (sum(next(it) * f for f in block) for block in blocks)
    q = [q0[i] + sp.integrate(u.subs(t, s), (s, 0, t)) for i, u in enumerate((u1, u2))]
    for k in range(2, len(q0)):
        integrand = sp.expand((q[k - 1] * u1).subs(t, s))
        q.append(q0[k] + sp.integrate(integrand, (s, 0, t)))
    T = sp.nsimplify(basis.T)
    return np.array([float(sp.N(qk.subs(t, T), 30)) for qk in q])


@pytest.mark.parametrize(
    "basis,n",
    [
        (ek.FourierBasis((1, 1), T=1.0), 3),
        (ek.FourierBasis((1, 2), T=1.0), 4),
        (ek.FourierBasis((1, 1), T=2.0), 4),
        (ek.LegendreBasis((1, 2), T=1.5), 4),
    ],
    ids=str,
)
def test_endpoint_equals_symbolic_integration(basis, n):
    rng = np.random.default_rng(n)
    q0 = [sp.Rational(int(v), 8) for v in rng.integers(-16, 16, n)]
    lam = [sp.Rational(int(v), 16) for v in rng.integers(-24, 24, basis.size)]
    want = _sympy_endpoint(basis, q0, lam)
    got = _exact(basis, n, np.array(q0, float), jnp.array(np.array(lam, float)))
    np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-13)


def test_jacobian_equals_symbolic_derivative():
    """n = 3, one harmonic each, symbolic λ: K and J = ∂K/∂λ from SymPy."""
    basis = ek.FourierBasis((1, 1), T=1.0)
    t, s = sp.symbols("t s", real=True)
    lam = sp.symbols("l0:6", real=True)
    w = 2 * sp.pi
    u1 = lam[0] + lam[1] * sp.sin(w * t) + lam[2] * sp.cos(w * t)
    u2 = lam[3] + lam[4] * sp.sin(w * t) + lam[5] * sp.cos(w * t)
    q0 = (sp.Rational(1, 3), sp.Rational(-1, 2), sp.Rational(2, 5))
    q1 = q0[0] + sp.integrate(u1.subs(t, s), (s, 0, t))
    q2 = q0[1] + sp.integrate(u2.subs(t, s), (s, 0, t))
    q3 = q0[2] + sp.integrate(sp.expand((q2 * u1).subs(t, s)), (s, 0, t))
    K = sp.Matrix([q.subs(t, 1) for q in (q1, q2, q3)])
    K_fn = sp.lambdify([lam], K, "numpy")
    J_fn = sp.lambdify([lam], K.jacobian(lam), "numpy")
    at = np.array([0.7, -0.3, 0.25, 0.4, -0.6, 0.15])
    q, S = ek.Exact().endpoint_and_sensitivity(
        ek.chained_form(3), basis, jnp.asarray(np.array(q0, float)), jnp.asarray(at)
    )
    np.testing.assert_allclose(q, np.ravel(K_fn(at)), rtol=1e-13, atol=1e-14)
    np.testing.assert_allclose(S, np.asarray(J_fn(at), float), rtol=1e-13, atol=1e-14)


# --- Murray & Sastry: sinusoidal steering ---------------------------------------------------


@pytest.mark.parametrize("a,b", [(1.0, 1.0), (-2.5, 0.75), (4.0, -3.0)])
def test_sinusoidal_steering_closed_form(a, b):
    """u1 = a sin ωt, u2 = b cos 2ωt from 0 moves only q4, by a²bπ/(4ω³) (n = 4).

    The closed form along the way (integrating (16) by hand):
    q1 = a(1 − cos ωt)/ω, q2 = b sin 2ωt/(2ω),
    q3 = ab(sin ωt/ω − sin 3ωt/(3ω))/(4ω); q4(T) as above.
    """
    T = 1.7
    basis = ek.FourierBasis((1, 2), T=T)
    w = 2 * np.pi / T
    lam = np.zeros(basis.size)
    lam[basis.index(0, 1)] = a  # sin ωt of u1
    lam[basis.index(1, 4)] = b  # cos 2ωt of u2
    integrator = ek.Exact()
    system = ek.chained_form(4)
    qT = np.asarray(integrator.endpoint(system, basis, jnp.zeros(4), jnp.asarray(lam)))
    # Round-off: sums of some 20 terms of size up to a²|b|·T³ (ε ≈ 2.2e-16).
    tol = 64 * np.finfo(float).eps * max(1.0, a * a * abs(b))
    np.testing.assert_allclose(qT, [0, 0, 0, a * a * b * np.pi / (4 * w**3)], atol=tol)
    t, q, _ = integrator.trajectory(system, basis, jnp.zeros(4), jnp.asarray(lam))
    t = np.asarray(t)
    q1 = a * (1 - np.cos(w * t)) / w
    q2 = b * np.sin(2 * w * t) / (2 * w)
    q3 = a * b * (np.sin(w * t) / w - np.sin(3 * w * t) / (3 * w)) / (4 * w)
    np.testing.assert_allclose(np.asarray(q)[:, :3], np.stack([q1, q2, q3], 1), atol=tol)


def test_sinusoidal_steering_of_q3():
    """n = 3: u1 = a sin ωt, u2 = b cos ωt moves only q3, by abπ/ω² over one period."""
    a, b, T = 1.3, -0.8, 2.0
    basis = ek.FourierBasis((1, 1), T=T)
    w = 2 * np.pi / T
    lam = np.array([0.0, a, 0.0, 0.0, 0.0, b])
    qT = _exact(basis, 3, np.zeros(3), jnp.asarray(lam))
    np.testing.assert_allclose(qT, [0, 0, a * b * np.pi / w**2], atol=1e-14)


# --- RK4 and autodiff ------------------------------------------------------------------------


@pytest.mark.parametrize("basis", BASES, ids=str)
def test_rk4_converges_to_it_at_fourth_order(basis):
    n = 5
    system = ek.chained_form(n)
    q0, lam = _random(basis, n, 3)
    q0, lam = jnp.asarray(q0), jnp.asarray(lam)
    exact_q, exact_S = ek.Exact().endpoint_and_sensitivity(system, basis, q0, lam)
    steps = (64, 128, 256, 512)
    errors, s_errors = [], []
    for N in steps:
        q, S = ek.RK4(N).endpoint_and_sensitivity(system, basis, q0, lam)
        errors.append(float(jnp.max(jnp.abs(q - exact_q))))
        s_errors.append(float(jnp.max(jnp.abs(S - exact_S))))
    for e in (errors, s_errors):
        orders = np.log2(np.array(e[:-1]) / np.array(e[1:]))
        assert np.all(orders > 3.8) and abs(orders[-1] - 4.0) < 0.25, (e, orders)


@pytest.mark.parametrize("basis", BASES, ids=str)
@pytest.mark.parametrize("n", [3, 4, 6])
def test_jacobian_matches_autodiff(basis, n):
    system = ek.chained_form(n)
    q0, lam = _random(basis, n, n)
    integrator = ek.Exact()
    q, S = integrator.endpoint_and_sensitivity(system, basis, jnp.asarray(q0), jnp.asarray(lam))
    auto = jax.jacfwd(lambda x: integrator.endpoint(system, basis, jnp.asarray(q0), x))(
        jnp.asarray(lam)
    )
    np.testing.assert_allclose(q, _exact(basis, n, q0, jnp.asarray(lam)), rtol=1e-15, atol=1e-15)
    np.testing.assert_allclose(S, auto, rtol=1e-12, atol=1e-13)


@pytest.mark.parametrize("basis", BASES[:3], ids=str)
def test_trajectory_is_exact_along_the_way(basis):
    """Every point of the trajectory is the exact end point of the shorter horizon."""
    n = 4
    system = ek.chained_form(n)
    q0, lam = _random(basis, n, 7)
    t, q, u = ek.Exact(points=21).trajectory(system, basis, jnp.asarray(q0), jnp.asarray(lam))
    assert np.asarray(t).shape == (21,) and np.asarray(q).shape == (21, n)
    np.testing.assert_allclose(q[0], q0, atol=1e-15)
    np.testing.assert_allclose(q[-1], _exact(basis, n, q0, jnp.asarray(lam)), atol=1e-13)
    fine = ek.RK4(20 * 64).trajectory(system, basis, jnp.asarray(q0), jnp.asarray(lam))[1]
    np.testing.assert_allclose(q, np.asarray(fine)[::64], atol=1e-11)
    np.testing.assert_allclose(u, basis.controls(lam, np.asarray(t)), atol=1e-15)


def test_quadrature_rule_is_exact_for_polynomials():
    """Legendre bases need only ⌈(degree + 1)/2⌉ nodes; the rule stops there or near it."""
    basis = ek.LegendreBasis((2, 3), T=1.0)
    rule = quadrature_rule(basis, 4)
    degree = 2 * (2 + 1) + 3  # ΔΦ² ψ: (deg u1 + 1)·2 + deg u2
    assert rule.nodes <= (degree + 1) // 2 + 2


# --- The power form ------------------------------------------------------------------------


def test_power_form_equals_symbolic_integration():
    """q1' = u1, q2' = u2, q_k' = q1^{k-2}/(k-2)! u2, integrated by SymPy (n = 4)."""
    basis = ek.FourierBasis((1, 1), T=1.5)
    t, s = sp.symbols("t s", real=True)
    u1, u2 = (
        sum(c * f for c, f in zip(cs, block, strict=True))
        for cs, block in zip(
            (
                [sp.Rational(3, 4), sp.Rational(-1, 2), sp.Rational(1, 4)],
                [sp.Rational(1, 8), sp.Rational(5, 8), sp.Rational(-3, 8)],
            ),
            _sympy_functions(basis, t),
            strict=True,
        )
    )
    q0 = [sp.Rational(1, 2), sp.Rational(-1, 4), sp.Rational(1, 3), sp.Rational(2, 3)]
    q1 = q0[0] + sp.integrate(u1.subs(t, s), (s, 0, t))
    T = sp.nsimplify(basis.T)
    want = [q1.subs(t, T), q0[1] + sp.integrate(u2.subs(t, s), (s, 0, T))]
    for k in (3, 4):
        integrand = sp.expand((q1 ** (k - 2) / sp.factorial(k - 2) * u2).subs(t, s))
        want.append(q0[k - 1] + sp.integrate(integrand, (s, 0, T)))
    lam = np.array([0.75, -0.5, 0.25, 0.125, 0.625, -0.375])
    got = ek.Exact().endpoint(ek.power_form(4), basis, jnp.asarray(np.array(q0, float)), lam)
    np.testing.assert_allclose(got, [float(sp.N(w, 30)) for w in want], rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize("basis", BASES[:3], ids=str)
def test_power_form_against_rk4_and_autodiff(basis):
    n = 5
    system = ek.power_form(n)
    q0, lam = _random(basis, n, 11)
    q0, lam = jnp.asarray(q0), jnp.asarray(lam)
    integrator = ek.Exact()
    q, S = integrator.endpoint_and_sensitivity(system, basis, q0, lam)
    auto = jax.jacfwd(lambda x: integrator.endpoint(system, basis, q0, x))(lam)
    np.testing.assert_allclose(S, auto, rtol=1e-12, atol=1e-13)
    qr, Sr = ek.RK4(2000).endpoint_and_sensitivity(system, basis, q0, lam)
    np.testing.assert_allclose(q, qr, atol=1e-10)
    np.testing.assert_allclose(S, Sr, atol=1e-10)
    t, traj, _ = ek.Exact(points=11).trajectory(system, basis, q0, lam)
    fine = ek.RK4(10 * 200).trajectory(system, basis, q0, lam)[1]
    np.testing.assert_allclose(traj, np.asarray(fine)[::200], atol=1e-10)
    np.testing.assert_allclose(traj[-1], q, atol=1e-13)


# --- Declared structure and refusal ----------------------------------------------------------


def test_non_chained_system_is_refused():
    from endoik.robots import unicycle

    with pytest.raises(InputError, match="unicycle"):
        ek.Problem.create(unicycle(), np.zeros(3), integrator=ek.Exact())


def test_declared_structure_is_checked():
    from endoik.model.systems import chained_vector_fields

    user = ek.ControlSystem.from_functions(chained_vector_fields, n_states=5, structure="chained")
    ek.Problem.create(user, np.zeros(5), integrator=ek.Exact())  # accepted

    def wrong(q):
        return chained_vector_fields(q).at[0, 1].set(q[0])

    with pytest.raises(SystemDefinitionError, match="structure"):
        ek.ControlSystem.from_functions(wrong, n_states=4, structure="chained")
    undeclared = ek.ControlSystem.from_functions(chained_vector_fields, n_states=4)
    with pytest.raises(InputError, match="Exact"):
        ek.Problem.create(undeclared, np.zeros(4), integrator=ek.Exact())


def test_refined_is_itself():
    integrator = ek.Exact()
    assert integrator.refined() is integrator and integrator.name == "exact"
    assert integrator.is_exact and not getattr(ek.RK4(), "is_exact", False)


# --- The paper's experiment ------------------------------------------------------------------


def paper_runs(tol: float = 1e-6, refinements: int = 4):
    """The paper's eight points with RK4(100) and with the exact map (same solver settings)."""
    rk4 = paper_problem()
    exact = rk4.replace(integrator=ek.Exact())
    solver = paper_solver()
    solver = ek.JacobianIK(
        solver.inverse, gamma=solver.gamma, tol=tol, max_iter=1000, refinements=refinements
    )
    return ek.solve(rk4, solver, PAPER_LAM0), ek.solve(exact, solver, PAPER_LAM0)


def test_paper_experiment_with_the_exact_map():
    rk4, exact = paper_runs()
    assert np.array_equal(rk4.success, exact.success)  # the same points converge
    assert np.all(np.abs(rk4.iterations - exact.iterations)[exact.success] <= 5)
    ok = exact.success
    assert np.all(exact.integration_error == 0.0)
    np.testing.assert_array_equal(exact.verified_error, exact.error)
    # Independent verification: the end points of the final λ with dopri8 at tight tolerances.
    check = paper_problem().replace(integrator=ek.Adaptive(1e-14, 1e-15, "dopri8"))
    from endoik.model.kinematics import endpoint

    for i in np.flatnonzero(ok):
        one = check.replace(q0=jnp.asarray(check.q0[i]), target=jnp.asarray(check.target[i]))
        y = np.asarray(jax.jit(endpoint)(one, jnp.asarray(exact.lam[i])))
        assert np.max(np.abs(y - exact.endpoint[i])) < 1e-12


def test_paper_experiment_to_round_off():
    """At tol 1e-12 the exact map converges with verified error below 1e-12; RK4(100) cannot.

    RK4(100) without refinement ends ``inaccurate`` there (its integration error
    dominates); refined, RK4 needs more steps for the same answer.
    """
    rigid, exact = paper_runs(tol=1e-12, refinements=0)
    ok = exact.success
    assert ok.sum() >= 6
    assert np.all(exact.verified_error[ok] < 1e-12)
    assert np.all(rigid.verified_error[ok] > 1e-12)  # RK4(100) integration error dominates
    assert np.all(rigid.status[ok] == ek.Status.INACCURATE)
