"""The exact end-point map of the chained form: no time grid, no integration error.

For the chained form (16) in ``n`` states,
``q1' = u1``, ``q2' = u2``, ``q_k' = q_{k-1} u1`` (``k = 3..n``), the state is
an iterated integral of the controls.  With ``U(t) = ∫_0^t u1`` and
``D(s) = U(T) − U(s)``, differentiating under the integral sign shows::

    q1(T) = q1(0) + U(T),
    q_k(T) = Σ_{j=2..k} q_j(0) U(T)^{k-j}/(k-j)!  +  ∫_0^T D(s)^{k-2}/(k-2)! u2(s) ds,   k ≥ 2.

With ``u1 = Σ_a λ1a φ_a`` and ``u2 = Σ_b λ2b ψ_b`` (eq. 17, truncated) this is
a polynomial in ``λ`` of degree ``n − 1``: ``q_k(T)`` contracts the iterated
integrals ``M_m[a1..am, b] = ∫ ΔΦ_{a1}(s) ⋯ ΔΦ_{am}(s) ψ_b(s) ds`` of the
basis (``ΔΦ_a = Φ_a(T) − Φ_a(s)``, ``Φ_a = ∫_0^s φ_a``, a path signature of
the basis) with ``λ1`` ``m`` times and ``λ2`` once.

The tensors are kept in factored form: a Gauss–Legendre rule ``(s_g, w_g)``
that integrates the products exactly (polynomial bases) or to round-off
(Fourier bases; the number of nodes is raised until the moments agree with
those of a 256-node rule to a few tens of units of round-off) gives
``M_m = Σ_g w_g ΔΦ(s_g)^{⊗m} ⊗ ψ(s_g)``.  Contracting that with ``λ`` costs
``O(G (p + n))`` flops instead of ``O(p^m)``: one small matrix-vector product
for ``D(s_g)``, one for ``u2(s_g)``, the powers ``D^m/m!`` and one more
product.  The Jacobian ``S = ∂q(T)/∂λ`` is the exact derivative of the same
polynomial, written out (not autodiff, which is slower here; see docs/benchmarks.md).
The nodes, weights and basis values are NumPy constants computed when the
solver is traced and cached per ``(basis, n)``.

:class:`Exact` is an integrator in the sense of :mod:`endoik.model.integrators`: it
evaluates ``K`` and ``J`` exactly to round-off, so its :meth:`Exact.refined`
is itself, the verified error equals the error and the integration error is 0.
It accepts only systems that declare the chained structure
(``ControlSystem.structure == "chained"``, as :func:`~endoik.model.systems.chained_form`
does) or the power form ``q_k' = q1^{k-2}/(k-2)! u2`` (``"power"``,
:func:`~endoik.model.systems.power_form`), whose end point
``q_k(T) = q_k(0) + ∫ X^{k-2}/(k-2)! u2`` with ``X = q1(0) + U`` is evaluated
by the same rule; any other system is refused with
:class:`~endoik.common.errors.InputError`.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import ClassVar, final

import jax.numpy as jnp
import numpy as np

from ..common.errors import InputError
from ..common.validate import integer_at_least
from ..common.x64 import enable_x64
from .integrators import Integrator

CHAINED = "chained"
"""The value of ``ControlSystem.structure`` for the chained form (16) in any dimension."""
POWER = "power"
"""The value of ``ControlSystem.structure`` for the power form (``systems.power_form``)."""

_NODE_COUNTS = (4, 6, 8, 10, 12, 14, 16, 20, 24, 28, 32, 40, 48, 56, 64, 80, 96, 112, 128)
_REFERENCE_NODES = 256
_AGREEMENT = 64.0 * np.finfo(float).eps


def check_system(system, argument: str = "integrator") -> None:
    """Raise :class:`InputError` unless ``system`` declares the chained or the power structure."""
    if getattr(system, "structure", None) not in (CHAINED, POWER) or system.n_inputs != 2:
        raise InputError(
            argument,
            "a system in chained form (16) or power form for the exact end-point map (the "
            "built-in chained, chained-N and car-chained); use RK4 for other systems",
            f"Exact() with the system {getattr(system, 'name', type(system).__name__)!r}",
        )


def _antiderivatives(basis, s, count, i):
    """``Φ(s) = ∫_0^s φ`` of input ``i``'s first ``count`` functions, shape ``s.shape + (count,)``.

    In closed form for the Fourier basis (27) and the shifted Legendre basis;
    by a 64-node Gauss–Legendre rule on ``[0, s]`` for any other basis.
    """
    from .bases import FourierBasis, LegendreBasis

    s = np.asarray(s, dtype=float)
    if isinstance(basis, FourierBasis):
        cols = [s]
        for j in range(1, count):
            k = (j + 1) // 2
            arg = k * basis.omega * s
            cols.append((1.0 - np.cos(arg) if j % 2 == 1 else np.sin(arg)) / (k * basis.omega))
        return np.stack(cols, axis=-1)
    if isinstance(basis, LegendreBasis):
        # ∫_{-1}^x P_k = (P_{k+1} − P_{k−1}) / (2k + 1) for k ≥ 1, and x + 1 for k = 0.
        x = 2.0 * s / basis.T - 1.0
        P = basis.functions(s, count + 1)
        cols = [x + 1.0] + [(P[..., k + 1] - P[..., k - 1]) / (2 * k + 1) for k in range(1, count)]
        return 0.5 * basis.T * np.stack(cols, axis=-1)
    x, w = np.polynomial.legendre.leggauss(64)
    nodes = s[..., None] * (0.5 * (x + 1.0))
    return 0.5 * s[..., None] * np.einsum("...gc,g->...c", _functions(basis, i, nodes, count), w)


def _functions(basis, i, t, count):
    """Input ``i``'s block of ``P(t)``, shape ``t.shape + (count,)`` (NumPy)."""
    P = basis.matrix(np.asarray(t, dtype=float))
    start = basis.offset(i)
    return P[..., i, start : start + count]


@dataclass(frozen=True)
class _Rule:
    """Nodes on [0, T] and the basis values the exact map contracts, for one ``(basis, n)``."""

    weights: np.ndarray  # (G,)
    phi1: np.ndarray  # (G, p1): Φ1(s_g)
    dphi: np.ndarray  # (G, p1): Φ1(T) − Φ1(s_g)
    phi1_T: np.ndarray  # (p1,): Φ1(T)
    psi: np.ndarray  # (G, p2): input 2's functions at s_g
    wpsi: np.ndarray  # (G, p2): w_g ψ(s_g)
    nodes: int


def _rule_with(basis, G: int) -> _Rule:
    x, w = np.polynomial.legendre.leggauss(G)
    T = basis.T
    s, weights = 0.5 * T * (x + 1.0), 0.5 * T * w
    p1, p2 = basis.sizes
    phi1 = _antiderivatives(basis, s, p1, 0)
    phi1_T = _antiderivatives(basis, np.array(T), p1, 0)
    psi = _functions(basis, 1, s, p2)
    return _Rule(weights, phi1, phi1_T[None] - phi1, phi1_T, psi, weights[:, None] * psi, G)


def _moments(rule: _Rule, degree: int) -> np.ndarray:
    """``Σ_g w_g ΔΦ_a(s_g)^m ψ_b(s_g)`` for ``m = 0..degree``: the diagonals of ``M_m``.

    The diagonals hold the integrands of the highest degree (Legendre) and the
    highest frequencies and powers of ``t`` (Fourier) that occur in ``M_m``,
    so a rule that integrates them to round-off integrates the whole tensor.
    """
    powers = rule.dphi[None] ** np.arange(degree + 1)[:, None, None]  # (m, G, p1)
    return np.concatenate(
        [np.einsum("mga,gb->mab", powers, rule.wpsi).ravel(), rule.phi1_T, rule.weights @ rule.dphi]
    )


@functools.lru_cache(maxsize=64)
def quadrature_rule(basis, n_states: int) -> _Rule:
    """The Gauss–Legendre rule that integrates the chained form's moments to round-off.

    The integrands ``ΔΦ^m ψ`` (``m ≤ n − 2``) are polynomials of bounded
    degree for a Legendre basis and entire functions for a Fourier basis; the
    smallest rule whose moments agree with those of a 256-node rule to ``64 ε``
    (relative to their largest magnitude) is returned.
    """
    degree = n_states - 2
    reference = _moments(_rule_with(basis, _REFERENCE_NODES), degree)
    scale = max(np.max(np.abs(reference)), 1.0)
    for G in _NODE_COUNTS:
        rule = _rule_with(basis, G)
        if np.max(np.abs(_moments(rule, degree) - reference)) <= _AGREEMENT * scale:
            return rule
    raise InputError(
        "basis",
        "a basis whose functions Gauss–Legendre quadrature integrates to round-off "
        "(Fourier or Legendre) for the exact end-point map",
        repr(basis),
    )


@functools.lru_cache(maxsize=16)
def _factorials(count: int) -> np.ndarray:
    return np.array([1.0 / math.factorial(m) for m in range(count)])


def _powers(D, degree):
    """``D^m/m!`` for ``m = 0..degree`` along a new last axis (Horner-free, by products)."""
    cols = [jnp.ones_like(D)]
    for m in range(1, degree + 1):
        cols.append(cols[-1] * D * (1.0 / m))
    return jnp.stack(cols, axis=-1)


def _split(basis, lam):
    p1 = basis.sizes[0]
    return lam[:p1], lam[p1:]


def _q0_part(q0, UT, n):
    """``Σ_{j=2..k} q_j(0) U(T)^{k-j}/(k-j)!`` for ``k = 2..n`` (the free motion of q0)."""
    e = [jnp.ones_like(UT)]
    for m in range(1, n - 1):
        e.append(e[-1] * UT * (1.0 / m))
    tail = q0[1:]
    return jnp.stack([sum(tail[j] * e[k - j] for j in range(k + 1)) for k in range(n - 1)]), e


def exact_endpoint(system, basis, q0, lam):
    """``q(T)`` of the chained form, exact to round-off (no time grid)."""
    if system.structure == POWER:
        return power_endpoint_and_sensitivity(system, basis, q0, lam, jacobian=False)
    n = system.n_states
    rule = quadrature_rule(basis, n)
    l1, l2 = _split(basis, lam)
    D = rule.dphi @ l1  # U(T) − U(s_g)
    UT = rule.phi1_T @ l1
    a = (rule.wpsi @ l2) @ _powers(D, n - 2)  # ∫ D^m/m! u2, m = 0..n-2
    free, _ = _q0_part(q0, UT, n)
    return jnp.concatenate([(q0[0] + UT)[None], free + a])


def exact_endpoint_and_sensitivity(system, basis, q0, lam):
    """``(q(T), ∂q(T)/∂λ)`` of the chained form: the polynomial and its exact derivative."""
    if system.structure == POWER:
        return power_endpoint_and_sensitivity(system, basis, q0, lam)
    n = system.n_states
    rule = quadrature_rule(basis, n)
    l1, l2 = _split(basis, lam)
    D = rule.dphi @ l1
    UT = rule.phi1_T @ l1
    u2w = rule.wpsi @ l2  # w_g u2(s_g)
    Pw = _powers(D, n - 2)  # (G, n-1)
    a = u2w @ Pw
    free, e = _q0_part(q0, UT, n)
    qT = jnp.concatenate([(q0[0] + UT)[None], free + a])
    # ∂a_m/∂λ2 = Σ_g w_g D^m/m! ψ_g;  ∂a_m/∂λ1 = Σ_g w_g u2 D^{m-1}/(m-1)! ΔΦ_g.
    da_dl2 = Pw.T @ rule.wpsi  # (n-1, p2)
    lower = jnp.concatenate([jnp.zeros((1, Pw.shape[0])), (Pw[:, :-1] * u2w[:, None]).T])
    da_dl1 = lower @ rule.dphi  # (n-1, p1)
    # ∂(free motion)_k/∂λ1 = Σ_j q_j(0) e_{k-j-1} Φ1(T).
    tail = q0[1:]
    dfree = jnp.stack(
        [sum((tail[j] * e[k - j - 1] for j in range(k)), jnp.zeros_like(UT)) for k in range(n - 1)]
    )
    rows_l1 = jnp.concatenate(
        [rule.phi1_T[None], da_dl1 + dfree[:, None] * rule.phi1_T[None]], axis=0
    )
    rows_l2 = jnp.concatenate([jnp.zeros((1, da_dl2.shape[1])), da_dl2], axis=0)
    return qT, jnp.concatenate([rows_l1, rows_l2], axis=1)


def power_endpoint_and_sensitivity(system, basis, q0, lam, jacobian: bool = True):
    """The power form ``q_k' = q1^{k-2}/(k-2)! u2``: ``q_k(T) = q_k(0) + ∫ X^{k-2}/(k-2)! u2``
    with ``X(s) = q1(0) + U(s)``; with ``jacobian`` also ``∂q(T)/∂λ``."""
    n = system.n_states
    rule = quadrature_rule(basis, n)
    l1, l2 = _split(basis, lam)
    X = q0[0] + rule.phi1 @ l1  # q1(s_g)
    UT = rule.phi1_T @ l1
    u2w = rule.wpsi @ l2
    Pw = _powers(X, n - 2)
    qT = jnp.concatenate([(q0[0] + UT)[None], q0[1:] + u2w @ Pw])
    if not jacobian:
        return qT
    lower = jnp.concatenate([jnp.zeros((1, Pw.shape[0])), (Pw[:, :-1] * u2w[:, None]).T])
    rows_l1 = jnp.concatenate([rule.phi1_T[None], lower @ rule.phi1], axis=0)
    da_dl2 = Pw.T @ rule.wpsi
    rows_l2 = jnp.concatenate([jnp.zeros((1, da_dl2.shape[1])), da_dl2], axis=0)
    return qT, jnp.concatenate([rows_l1, rows_l2], axis=1)


def _is_float_vector(x) -> bool:
    return type(x) is np.ndarray and x.ndim == 1 and x.dtype == np.float64


@functools.lru_cache(maxsize=16)
def _trajectory_rule(basis, n_states: int, points: int):
    """Nested rules on ``[0, t_k]`` for the grid ``t_k`` (variable upper limit)."""
    G = quadrature_rule(basis, n_states).nodes
    x, w = np.polynomial.legendre.leggauss(G)
    t = np.linspace(0.0, basis.T, points)
    s = t[:, None] * (0.5 * (x + 1.0))  # (K, G)
    weights = 0.5 * t[:, None] * w  # (K, G)
    p1, p2 = basis.sizes
    phi1_t = _antiderivatives(basis, t, p1, 0)  # (K, p1)
    dphi = phi1_t[:, None, :] - _antiderivatives(basis, s, p1, 0)  # (K, G, p1)
    wpsi = weights[..., None] * _functions(basis, 1, s, p2)  # (K, G, p2)
    return t, phi1_t, dphi, wpsi, basis.matrix(t)


def exact_trajectory(system, basis, q0, lam, points: int):
    """``(t, q(t), u(t))`` on ``points`` equally spaced times, each ``q(t_k)`` exact.

    For NumPy arrays ``q0`` and ``lam`` of the chained form the motion is computed
    outside XLA (:mod:`endoik.model.exact_kernel`: a few µs, where a call into
    XLA costs tens) and NumPy arrays come back; otherwise it is pure JAX.
    """
    n = system.n_states
    t, phi1_t, dphi, wpsi, P = _trajectory_rule(basis, n, points)
    if system.structure == CHAINED and _is_float_vector(q0) and _is_float_vector(lam):
        from .exact_kernel import chained_states

        q = np.empty((points, n))
        # Fresh writable copies: one argument type for numba, whatever views come in.
        chained_states(np.array(q0), np.array(lam), phi1_t, dphi, wpsi, q)
        return t.copy(), q, P @ lam
    l1, l2 = _split(basis, lam)
    Ut = phi1_t @ l1  # (K,)
    if system.structure == POWER:
        X = q0[0] + (phi1_t[:, None, :] - dphi) @ l1  # q1 at the nested nodes
        a = jnp.einsum("kg,kgm->km", wpsi @ l2, _powers(X, n - 2))
        q = jnp.concatenate([(q0[0] + Ut)[:, None], q0[1:] + a], axis=1)
        return jnp.asarray(t), q, jnp.sum(P * lam, axis=-1)
    D = dphi @ l1  # (K, G)
    a = jnp.einsum("kg,kgm->km", wpsi @ l2, _powers(D, n - 2))  # (K, n-1)
    e = [jnp.ones_like(Ut)]
    for m in range(1, n - 1):
        e.append(e[-1] * Ut * (1.0 / m))
    tail = q0[1:]
    free = jnp.stack([sum(tail[j] * e[k - j] for j in range(k + 1)) for k in range(n - 1)], -1)
    q = jnp.concatenate([(q0[0] + Ut)[:, None], free + a], axis=1)
    return jnp.asarray(t), q, jnp.sum(P * lam, axis=-1)


@final
@dataclass(frozen=True)
class Exact(Integrator):
    """The exact end-point map of the chained form (16) (and the power form), in any dimension.

    ``K(λ)`` and ``J(λ)`` are evaluated as the polynomial they are (see the
    module docstring): exact to round-off, with no time grid.  Use it like
    :class:`~endoik.model.integrators.RK4`: ``Problem.create(..., integrator=Exact())``.
    Only systems with ``structure`` ``"chained"`` or ``"power"`` are accepted.

    Parameters
    ----------
    points : int
        Number of equally spaced times of :meth:`trajectory` (default 201);
        each ``q(t_k)`` is exact too.
    """

    points: int = 201
    is_exact: ClassVar[bool] = True
    """The end point is exact to round-off: nothing to refine or verify by integration."""
    refinement_gain: ClassVar[float] = float("inf")
    """Refinement is the identity: ``integration_error`` is 0 and needs no margin."""

    def __post_init__(self):
        enable_x64()
        integer_at_least(self.points, "points", 2)

    @property
    def name(self) -> str:
        return "exact"

    def refined(self) -> Exact:
        """Itself: the map is exact to round-off, there is nothing to refine."""
        return self

    def check(self, system) -> None:
        """Raise :class:`InputError` unless ``system`` is a chained form."""
        check_system(system)

    def endpoint(self, system, basis, q0, lam):
        """``q(T)``."""
        check_system(system)
        return exact_endpoint(system, basis, q0, lam)

    def endpoint_and_sensitivity(self, system, basis, q0, lam):
        """``(q(T), S(T))`` with ``S = ∂q(T)/∂λ`` of shape ``(n, p)``."""
        check_system(system)
        return exact_endpoint_and_sensitivity(system, basis, q0, lam)

    def trajectory(self, system, basis, q0, lam):
        """``(t, q(t), u(t))`` on ``points`` equally spaced times of [0, T]."""
        check_system(system)
        return exact_trajectory(system, basis, q0, lam, self.points)
