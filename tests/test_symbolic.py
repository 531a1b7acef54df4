"""The SymPy derivation of E and det E (eqs. 28–31) against the solver and against itself."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

import endoik as ek
from endoik.paper import symbolic
from endoik.paper.singularities import e_matrix_numerical


@pytest.fixture(scope="module")
def derivation():
    return symbolic.derive()


@pytest.mark.parametrize("T", [1.0, 0.6, 2.5])
def test_symbolic_E_equals_numerical_J_F(T):
    """All sixteen entries of E and det E, at random configurations, initial states and ε."""
    rng = np.random.default_rng(int(10 * T))
    lam = rng.normal(size=(4, 8))
    q0 = rng.normal(size=(4, 4))
    eps = 10.0 ** rng.uniform(-6, 0)
    basis = ek.FourierBasis((1, 2), T)
    E_num = e_matrix_numerical(lam, q0, eps, basis, ek.RK4(400))
    E_fun = symbolic.e_matrix_function()
    det_fun = symbolic.det_e_function()
    for i in range(len(lam)):
        E_sym = np.array(E_fun(lam[i], q0[i], eps, T), dtype=float)
        np.testing.assert_allclose(E_num[i], E_sym, rtol=1e-8, atol=1e-9 * np.abs(E_sym).max())
        det_sym = det_fun(*lam[i, :3], T)
        assert np.linalg.det(E_num[i]) == pytest.approx(det_sym, rel=1e-6)


def _vanishes(expr, rng, trials=5) -> bool:
    """``expr`` is zero at random values of its symbols (T > 0)."""
    names = sorted(expr.free_symbols, key=str)
    f = sp.lambdify(names, expr, "numpy")
    for _ in range(trials):
        values = [abs(rng.normal()) + 0.3 if str(s) == "T" else rng.normal() for s in names]
        if abs(complex(f(*values))) > 1e-9:
            return False
    return True


def test_transition_matrix_solves_eq7():
    """Φ(T, t) of (7): ∂Φ(T,t)/∂t = −Φ(T,t) A(t) (the adjoint form of (7)) and Φ(T,T) = I.

    (Differentiating in T would also move ω = 2π/T, so the check is in t.)
    """
    sym = symbolic.symbols()
    Phi = symbolic.transition_matrix()
    T, t = sym.T, sym.t
    u1 = symbolic.to_real(symbolic.controls(sym)[0])
    A = sp.zeros(4, 4)
    A[2, 1] = A[3, 2] = u1
    rng = np.random.default_rng(0)
    residual = Phi.diff(t) + Phi * A
    assert all(_vanishes(residual[i, j], rng) for i in range(4) for j in range(4))
    at_T = Phi.subs(t, T) - sp.eye(4)
    assert all(_vanishes(at_T[i, j], rng) for i in range(4) for j in range(4))
    assert _vanishes(Phi[3, 1] - Phi[2, 1] ** 2 / 2, rng)  # Φ42 = Φ32²/2


def test_trajectory_solves_the_chained_form():
    sym = symbolic.symbols()
    q = symbolic.trajectory()
    u1, u2 = (symbolic.to_real(u) for u in symbolic.controls(sym))
    t = sym.t
    rhs = (u1, u2, u1 * q[1], u1 * q[2])
    rng = np.random.default_rng(1)
    for qi, fi in zip(q, rhs, strict=True):
        assert _vanishes(qi.diff(t) - fi, rng)
    assert all(_vanishes(x.subs(t, 0) - x0, rng) for x, x0 in zip(q, sym.q0, strict=True))


def test_the_residual_check_can_fail():
    sym = symbolic.symbols()
    assert not _vanishes(symbolic.trajectory()[3] - sym.q0[3], np.random.default_rng(2))


@pytest.mark.parametrize("k,n", [(0, 1), (1, -2), (2, 3), (3, 0)])
def test_integrate_matches_sympy(k, n):
    """The monomial integrator against SymPy's general integration of tᵏ e^{inωt}."""
    sym = symbolic.symbols()
    t, T = sym.t, sym.T
    z = sym.time.z
    ours = symbolic.integrate(t**k * z**n, sym.time, symbolic.Time.at(0), symbolic.Time.at(T))
    ref = sp.integrate(t**k * sp.exp(sp.I * n * sym.omega * t), (t, 0, T))
    assert sp.simplify(ours - ref) == 0


def test_eq30_holds_for_T1_with_factor_T7(derivation):
    sym = symbolic.symbols()
    assert derivation.eq30_residual_T1 == 0
    assert sp.simplify(derivation.det_over_eq30 - sym.T**7) == 0
    assert sp.simplify(derivation.upper_left - sym.T * sp.eye(2)) == sp.zeros(2, 2)


def test_eq31_after_the_typo(derivation):
    assert derivation.eq31_holds


def test_det_depends_on_u1_only(derivation):
    sym = symbolic.symbols()
    free = derivation.det.free_symbols
    assert free <= {sym.T, *sym.lam[:3]}


def test_printed_entry_31_differs(derivation):
    checks = symbolic.printed_entries_check()
    wrong = [k for k, ok in checks.items() if not ok]
    assert len(wrong) == 1 and wrong[0].startswith("(3,1)") and "as printed" in wrong[0]
