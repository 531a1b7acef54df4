"""Symbolic derivation of ``det E`` for the chained form, eqs. (28)–(31), with SymPy.

Everything is derived from the definitions, nothing is typed in from the
paper's results: the controls are eq. (27) with a general horizon ``T``
(``ω = 2π/T``), the trajectory ``q(t)`` is integrated from eq. (16),
``A(t)`` and ``B(t)`` follow from eq. (6), the transition matrix ``Φ(T, t)``
from eq. (7) (``A`` is strictly lower triangular, so the integral equation
``Φ(τ,t) = I + ∫_t^τ A(s) Φ(s,t) ds`` is solved row by row), ``F(t)`` is the
matrix of eq. (23) and ``E = ∫_0^T Φ(T,t) B(t) F(t) dt`` is eq. (28).

The paper's printed formulas, eq. (30) and eq. (31), are kept here only as the
claims to be compared with the derivation; :func:`derive` returns both sides
and their differences.  Findings (see :class:`Derivation`):

* the upper-left block of ``E`` is ``T·I₂`` (the paper's ``I₂`` needs
  ``∫φ0 = 1``, i.e. ``T = 1``), so ``det E = T² · (eq. 29)``;
* ``det E = T⁷ · (eq. 30)``: eq. (30) holds exactly for ``T = 1``;
* eq. (31) is eq. (30) after the H-invariance substitution, once its index
  typo ``λ_{001} → λ_{010}`` is corrected.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import sympy as sp


@dataclass(frozen=True)
class Symbols:
    """The SymPy symbols of the derivation.

    ``lam`` holds ``λ10, λ11, λ12, λ20, …, λ24`` (the order of eq. 27);
    ``lam0`` holds the initial ``λ010, λ011, λ012`` used by eq. (31).
    """

    t: sp.Symbol
    T: sp.Symbol
    eps: sp.Symbol
    time: object
    lam: tuple[sp.Symbol, ...]
    q0: tuple[sp.Symbol, ...]
    lam0: tuple[sp.Symbol, ...]

    @property
    def omega(self):
        return 2 * sp.pi / self.T


@lru_cache(maxsize=1)
def symbols() -> Symbols:
    """The symbols, created once."""
    names = ("10", "11", "12", "20", "21", "22", "23", "24")
    t = sp.Symbol("t", real=True)
    return Symbols(
        t=t,
        time=Time(t, sp.Symbol("z_t", nonzero=True)),
        T=sp.Symbol("T", positive=True),
        eps=sp.Symbol("epsilon", nonnegative=True),
        lam=tuple(sp.Symbol(f"lambda{n}", real=True) for n in names),
        q0=tuple(sp.Symbol(f"q0{i}", real=True) for i in range(1, 5)),
        lam0=tuple(sp.Symbol(f"lambda0{n}", real=True) for n in names[:3]),
    )


@dataclass(frozen=True)
class Time:
    """A time variable ``v`` with the symbol ``z`` that stands for ``e^{iωv}``.

    Every expression of the derivation is a polynomial in the times and a
    Laurent polynomial in their ``z``: products stay expanded sums of
    monomials, and :func:`integrate` integrates monomial by monomial.
    """

    v: sp.Expr
    z: sp.Expr

    @classmethod
    def named(cls, name: str) -> Time:
        return cls(sp.Symbol(name, real=True), sp.Symbol(f"z_{name}", nonzero=True))

    @classmethod
    def at(cls, value) -> Time:
        """A fixed instant: ``0`` or ``T`` (where ``e^{iωT} = 1``)."""
        return cls(value, sp.Integer(1))


def basis_functions(sym: Symbols, time: Time | None = None):
    """``(φ0, φ1, φ2, φ3, φ4) = (1, sin ωt, cos ωt, sin 2ωt, cos 2ωt)`` of eq. (27)."""
    z = (time or sym.time).z
    sin = [(z**k - z**-k) / (2 * sp.I) for k in (1, 2)]
    cos = [(z**k + z**-k) / 2 for k in (1, 2)]
    return (sp.Integer(1), sin[0], cos[0], sin[1], cos[1])


def controls(sym: Symbols, time: Time | None = None):
    """``(u1(t), u2(t))`` of eq. (27)."""
    phi = basis_functions(sym, time)
    lam = sym.lam
    u1 = sum(lam[k] * phi[k] for k in range(3))
    u2 = sum(lam[3 + k] * phi[k] for k in range(5))
    return u1, u2


def _vector_fields(q):
    """``G(q)`` of the chained form (16)."""
    return sp.Matrix([[1, 0], [0, 1], [q[1], 0], [q[2], 0]])


def integrate(expr, time: Time, lower: Time, upper: Time, omega=None):
    """``∫_lower^upper expr dv`` for a polynomial in ``v`` and Laurent polynomial in ``z``.

    Monomial by monomial: ``∫ vᵏ e^{bv} dv = e^{bv} Σ_j (−1)ʲ k!/(k−j)! v^{k−j} / b^{j+1}``
    with ``b = i n ω`` for ``zⁿ`` (``n ≠ 0``); exact, and much faster than
    general-purpose integration.
    """
    omega = symbols().omega if omega is None else omega
    v, z = time.v, time.z
    groups: dict[tuple[int, int], list] = {}
    for term in sp.Add.make_args(sp.expand(expr)):
        c, k = term.as_coeff_exponent(v)
        c, n = c.as_coeff_exponent(z)
        if c.has(v) or c.has(z) or not (k.is_Integer and n.is_Integer and k >= 0):
            raise ValueError(f"not a monomial in {v} and {z}: {term}")
        groups.setdefault((int(k), int(n)), []).append(c)
    total = sp.Integer(0)
    for (k, n), coefficients in groups.items():
        if n == 0:
            anti = v ** (k + 1) / (k + 1)
        else:
            b = sp.I * n * omega
            anti = z**n * sum(
                (-1) ** j * sp.factorial(k) / sp.factorial(k - j) * v ** (k - j) / b ** (j + 1)
                for j in range(k + 1)
            )
        hi = anti.xreplace({v: upper.v, z: upper.z})
        lo = anti.xreplace({v: lower.v, z: lower.z})
        total += sp.Add(*coefficients) * (hi - lo)
    return sp.expand(total)


def to_real(expr, sym: Symbols | None = None):
    """Replace ``z_t`` by ``e^{iωt}`` and write the result with sines and cosines."""
    sym = sym or symbols()
    value = expr.xreplace({sym.time.z: sp.exp(sp.I * sym.omega * sym.t)})
    return sp.expand(sp.expand_complex(value))


def _shift(expr, old: Time, new: Time):
    return expr.xreplace({old.v: new.v, old.z: new.z})


@lru_cache(maxsize=1)
def _trajectory():
    sym = symbols()
    s, zero = Time.named("s"), Time.at(0)
    u1, u2 = controls(sym, s)
    q1 = sym.q0[0] + integrate(u1, s, zero, sym.time)
    q2 = sym.q0[1] + integrate(u2, s, zero, sym.time)
    q3 = sym.q0[2] + integrate(u1 * _shift(q2, sym.time, s), s, zero, sym.time)
    q4 = sym.q0[3] + integrate(u1 * _shift(q3, sym.time, s), s, zero, sym.time)
    return (q1, q2, q3, q4)


def trajectory() -> tuple[sp.Expr, ...]:
    """``q(t)`` of eq. (16) driven by (27) from ``q0``, integrated in closed form."""
    return tuple(to_real(x) for x in _trajectory())


@lru_cache(maxsize=1)
def _transition():
    sym = symbols()
    s, tau = Time.named("s"), Time.named("tau")
    q = sp.Matrix(sp.symbols("x1:5", real=True))
    u = sp.Matrix(sp.symbols("v1:3", real=True))
    A_of = (_vector_fields(q) * u).jacobian(q)  # eq. (6)
    u1, u2 = controls(sym, s)
    A = A_of.subs({u[0]: u1, u[1]: u2})
    if any(A[i, j] != 0 for i in range(4) for j in range(i, 4)):
        raise AssertionError("A(t) of the chained form is expected strictly lower triangular")
    n = 4
    Phi = sp.zeros(n, n)  # Φ(τ, t), a function of τ and t
    for i in range(n):
        for j in range(n):
            integrand = sum(A[i, k] * _shift(Phi[k, j], tau, s) for k in range(i))
            Phi[i, j] = int(i == j) + integrate(integrand, s, sym.time, tau)
    return Phi.applyfunc(lambda f: _shift(f, tau, Time.at(sym.T)))


def transition_matrix() -> sp.Matrix:
    """``Φ(T, t)`` of eq. (7) for the chained form, solved from ``Φ = I + ∫ A Φ``.

    ``A = ∂(G(q)u)/∂q`` (eq. 6) depends on ``u1`` only and is strictly lower
    triangular, so row ``i`` of ``Φ(τ, t)`` needs only the rows above it.
    """
    return _transition().applyfunc(to_real)


def kernel_matrix(sym: Symbols, gains=None) -> sp.Matrix:
    """``F(t)`` (2 × 4) of eq. (23) for the coordinating ``(λ10, λ20, λ21, λ22)``.

    ``gains = (a1, a2)`` stand for ``λ_i0/(λ_i0² + ε)``; by default they are
    those expressions (placeholders keep the integrands polynomial).
    """
    phi = basis_functions(sym)
    lam = sym.lam
    a1, a2 = gains if gains is not None else kernel_gains(sym)
    u1_tilde = lam[1] * phi[1] + lam[2] * phi[2]
    u2_tilde = lam[6] * phi[3] + lam[7] * phi[4]
    return sp.Matrix(
        [
            [phi[0] + a1 * u1_tilde, 0, 0, 0],
            [0, phi[0] + a2 * u2_tilde, phi[1], phi[2]],
        ]
    )


def kernel_gains(sym: Symbols):
    """``(λ10/(λ10² + ε), λ20/(λ20² + ε))``, the gains of the quotient terms in (23)."""
    lam, eps = sym.lam, sym.eps
    return lam[0] / (lam[0] ** 2 + eps), lam[3] / (lam[3] ** 2 + eps)


def inner(f, g, sym: Symbols | None = None):
    """``<f, g> = ∫_0^T f g dt`` of eq. (2)."""
    sym = sym or symbols()
    return integrate(f * g, sym.time, Time.at(0), Time.at(sym.T))


def paper_eq30(sym: Symbols | None = None) -> sp.Expr:
    """The paper's eq. (30), as printed (the claim)."""
    sym = sym or symbols()
    l10, l11, l12 = sym.lam[:3]
    return l10 / (64 * sp.pi**3) * (8 * l10**2 + l12**2 - 6 * l10 * l12 - l11**2)


def paper_eq31(sym: Symbols | None = None) -> sp.Expr:
    """The paper's eq. (31) with ``λ_{001}`` read as ``λ_{010}`` (the claim)."""
    sym = sym or symbols()
    l10, eps = sym.lam[0], sym.eps
    a, b, c = sym.lam0
    return (
        l10
        / (64 * sp.pi**3 * (a**2 + eps))
        * (
            (8 * (a**2 + eps) + c**2 - b**2) * l10**2
            - 6 * l10 * c * sp.sqrt(l10**2 + eps) * sp.sqrt(a**2 + eps)
            + (c**2 - b**2) * eps
        )
    )


def h_invariance(sym: Symbols | None = None) -> dict:
    """``λ11, λ12`` on the level set of H through ``λ0`` (the step before eq. 31)."""
    sym = sym or symbols()
    l10, eps = sym.lam[0], sym.eps
    a, b, c = sym.lam0
    scale = sp.sqrt((l10**2 + eps) / (a**2 + eps))
    return {sym.lam[1]: b * scale, sym.lam[2]: c * scale}


@dataclass(frozen=True)
class Derivation:
    """The derived ``E``, ``det E`` and their comparison with eqs. (29)–(31).

    Attributes
    ----------
    E : Matrix
        ``E`` of eq. (28), all sixteen entries in closed form.
    upper_left : Matrix
        Rows 1–2, columns 1–2 of ``E`` (``T·I₂``); rows 1–2 vanish in columns 3–4.
    det : Expr
        ``det E``, factored.
    eq29 : Expr
        The right-hand side of eq. (29) computed from ``Φ32, Φ42``.
    det_over_eq29 : Expr
        ``det E / eq. (29)`` (``T²``).
    det_over_eq30 : Expr
        ``det E / eq. (30)`` (``T⁷``): eq. (30) holds for ``T = 1``.
    eq30_residual_T1 : Expr
        ``det E − eq. (30)`` at ``T = 1`` (zero when eq. (30) holds).
    family_det : Expr
        ``det E`` with the H invariance substituted (any ``T``).
    eq31_residual : Expr
        ``family_det − eq. (31)`` at ``T = 1`` (zero when eq. (31), typo
        corrected, holds).
    """

    E: sp.Matrix
    upper_left: sp.Matrix
    det: sp.Expr
    eq29: sp.Expr
    det_over_eq29: sp.Expr
    det_over_eq30: sp.Expr
    eq30_residual_T1: sp.Expr
    family_det: sp.Expr
    eq31_residual: sp.Expr

    @property
    def eq30_holds(self) -> bool:
        return self.eq30_residual_T1 == 0

    @property
    def eq31_holds(self) -> bool:
        return self.eq31_residual == 0


_GAINS = sp.symbols("a1 a2", real=True)


@lru_cache(maxsize=1)
def _e_matrix_raw() -> sp.Matrix:
    """Eq. (28) with the gains of (23) kept as the placeholders ``a1, a2`` (polynomial)."""
    sym = symbols()
    B = _vector_fields(_trajectory())  # B(t) = G(q(t)), eq. (6)
    integrand = _transition() * B * kernel_matrix(sym, _GAINS)
    whole = (sym.time, Time.at(0), Time.at(sym.T))
    return integrand.applyfunc(lambda f: integrate(f, *whole))


@lru_cache(maxsize=1)
def e_matrix() -> sp.Matrix:
    """``E = ∫_0^T Φ(T,t) B(t) F(t) dt`` of eq. (28), entry by entry."""
    values = dict(zip(_GAINS, kernel_gains(symbols()), strict=True))
    return _e_matrix_raw().applyfunc(lambda f: sp.factor(f.subs(values)))


@lru_cache(maxsize=1)
def derive() -> Derivation:
    """Derive ``det E`` and compare it with eqs. (29), (30) and (31)."""
    sym = symbols()
    E = e_matrix()
    det = sp.factor(sp.simplify(E.det()))
    Phi = _transition()
    phi = basis_functions(sym)
    p32, p42 = Phi[2, 1], Phi[3, 1]
    eq29 = sp.factor(
        sp.simplify(
            inner(phi[1], p32) * inner(phi[2], p42) - inner(phi[1], p42) * inner(phi[2], p32)
        )
    )
    eq30 = paper_eq30(sym)
    det_t1 = det.subs(sym.T, 1)
    family = sp.simplify(det.subs(h_invariance(sym)))
    residual31 = sp.simplify(sp.expand(family.subs(sym.T, 1) - paper_eq31(sym)))
    return Derivation(
        E=E,
        upper_left=E[:2, :2],
        det=det,
        eq29=eq29,
        det_over_eq29=sp.simplify(det / eq29),
        det_over_eq30=sp.simplify(det / eq30),
        eq30_residual_T1=sp.simplify(sp.expand(det_t1 - eq30)),
        family_det=family,
        eq31_residual=residual31,
    )


@lru_cache(maxsize=1)
def det_e_function():
    """``det E(λ10, λ11, λ12, T)`` as a NumPy function (eq. 30 generalised to any T)."""
    sym = symbols()
    return sp.lambdify((*sym.lam[:3], sym.T), derive().det, "numpy")


@lru_cache(maxsize=1)
def e_matrix_function():
    """All of ``E(λ, q0, ε, T)`` as a NumPy function returning a 4 × 4 array."""
    sym = symbols()
    return sp.lambdify((sym.lam, sym.q0, sym.eps, sym.T), e_matrix(), "numpy")


@lru_cache(maxsize=1)
def family_det_function():
    """``det E`` along the H-invariant family, ``f(λ10, λ010, λ011, λ012, ε, T)``."""
    sym = symbols()
    return sp.lambdify((sym.lam[0], *sym.lam0, sym.eps, sym.T), derive().family_det, "numpy")


def printed_entries_check() -> dict[str, bool]:
    """Compare entries of ``E`` with the integrals printed after eq. (28).

    Returns, for each entry ``"(i,j): printed integrand"``, whether the
    printed integral equals the derived entry.  The printed (3, 1) entry
    repeats the (4, 1) one; the derived (3, 1) entry is ``∫(φ0 + …)q2 dt``,
    which is listed too.
    """
    sym = symbols()
    E = _e_matrix_raw()
    q = _trajectory()
    Phi = _transition()
    p32, p42 = Phi[2, 1], Phi[3, 1]
    phi = basis_functions(sym)
    F = kernel_matrix(sym, _GAINS)
    f1, f2 = F[0, 0], F[1, 1]
    printed = {
        "(1,1): ∫(φ0 + λ10ũ1/(λ10²+ε)) dt": (0, 0, f1),
        "(3,1): ∫(φ0 + λ10ũ1/(λ10²+ε))(q3 + q2Φ32) dt (as printed)": (
            2,
            0,
            f1 * (q[2] + q[1] * p32),
        ),
        "(3,1): ∫(φ0 + λ10ũ1/(λ10²+ε)) q2 dt (corrected)": (2, 0, f1 * q[1]),
        "(4,1): ∫(φ0 + λ10ũ1/(λ10²+ε))(q3 + q2Φ32) dt": (3, 0, f1 * (q[2] + q[1] * p32)),
        "(2,2): ∫(φ0 + λ20ũ2/(λ20²+ε)) dt": (1, 1, f2),
        "(3,2): ∫(φ0 + λ20ũ2/(λ20²+ε))Φ32 dt": (2, 1, f2 * p32),
        "(4,2): ∫(φ0 + λ20ũ2/(λ20²+ε))Φ42 dt": (3, 1, f2 * p42),
        "(3,3): <φ1, Φ32>": (2, 2, phi[1] * p32),
        "(3,4): <φ2, Φ32>": (2, 3, phi[2] * p32),
        "(4,3): <φ1, Φ42>": (3, 2, phi[1] * p42),
        "(4,4): <φ2, Φ42>": (3, 3, phi[2] * p42),
    }
    out = {}
    for label, (i, j, integrand) in printed.items():
        value = integrate(integrand, sym.time, Time.at(0), Time.at(sym.T))
        out[label] = bool(sp.expand(value - E[i, j]) == 0)
    return out
