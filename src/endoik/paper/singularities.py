"""Algorithmic singularities of the extended Jacobian inverse along the H-invariant family.

The extended Jacobian algorithm keeps the augmenting map (19) constant, so
from ``λ0`` it can only visit configurations with ``H(λ) = H(λ0)``.  Varying
the constant ``λ10`` of ``u1`` on that level set moves the other coefficients
of ``u1`` as ``λ1k = λ01k √((λ10² + ε)/(λ010² + ε))`` (the step before
eq. 31).  On this one-parameter family ``det E`` (eq. 25) is a function of
``λ10`` alone — for the chained form it does not depend on ``q0`` nor on
``u2`` — and its zeros are the singularities the algorithm can meet:
``λ10 = 0`` (the factor ``λ10`` of eq. 30) and the algorithmic ones.

``det E`` is computed two ways:

* :func:`det_e_numerical` — ``det(J F)`` from the solver's own machinery
  (the Jacobian of :func:`endoik.model.kinematics.endpoint_and_jacobian` and the
  kernel ``F`` of :class:`~endoik.inverses.augmenting.CoefficientScaling`), for any
  basis, horizon and integrator;
* :func:`det_e_formula` — the closed form derived in :mod:`endoik.paper.symbolic`
  (the paper's basis ``h = (1, 2)`` only).

:func:`algorithmic_singularities` finds the zeros by bracketing sign changes
on a grid dense around 0 and refining each with Brent's method; exact zeros
and close pairs of roots are handled as :func:`find_roots` states.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import lru_cache, partial

import jax
import jax.numpy as jnp
import numpy as np
from scipy.optimize import brentq, minimize_scalar

from ..common.errors import InputError
from ..common.validate import as_vector, non_negative, positive
from ..common.x64 import enable_x64
from ..inverses.augmenting import CoefficientScaling
from ..inverses.right import E_matrix, Pseudoinverse
from ..model.bases import Basis, FourierBasis
from ..model.integrators import RK4
from ..model.kinematics import endpoint_and_jacobian
from ..model.systems import chained_form
from ..solving.problem import Problem
from .experiment import PAPER_EPS, PAPER_HARMONICS, PAPER_LAM0, PAPER_T


def _setup(lam0, eps, basis):
    enable_x64()
    basis = basis or FourierBasis(PAPER_HARMONICS, PAPER_T)
    lam0 = as_vector(PAPER_LAM0 if lam0 is None else lam0, "lam0", basis.size)
    eps = non_negative(PAPER_EPS if eps is None else eps, "eps")
    return lam0, eps, basis


def h_invariant_family(lam10, lam0=None, eps: float | None = None, basis: Basis | None = None):
    """Configurations with ``H(λ) = H(λ0)`` and the given ``λ10`` values.

    Parameters
    ----------
    lam10 : array (N,)
        Values of the constant coefficient of ``u1``.
    lam0 : array (p,), optional
        The initial configuration (default: the paper's λ0).
    eps : float, optional
        ``ε`` of the map (19) (default: the paper's 1e-6).
    basis : Basis, optional
        Default: the paper's Fourier basis ``h = (1, 2)``, ``T = 1``.

    Returns
    -------
    ndarray (N, p)
        ``λ0`` with ``λ10`` replaced and the other coefficients of ``u1``
        scaled by ``√((λ10² + ε)/(λ010² + ε))``; the rest unchanged.
    """
    lam0, eps, basis = _setup(lam0, eps, basis)
    lam10 = np.atleast_1d(np.asarray(lam10, dtype=float))
    first = basis.offset(0)
    own = np.arange(first + 1, first + basis.sizes[0])
    out = np.broadcast_to(lam0, lam10.shape + lam0.shape).copy()
    scale = np.sqrt((lam10**2 + eps) / (lam0[first] ** 2 + eps))
    out[..., first] = lam10
    out[..., own] = lam0[own] * scale[..., None]
    return out


def det_e_formula(lam10, lam0=None, eps: float | None = None, T: float = PAPER_T):
    """``det E`` along the family from the SymPy derivation (eq. 31 generalised to any T)."""
    from .symbolic import family_det_function

    lam0, eps, _ = _setup(lam0, eps, FourierBasis(PAPER_HARMONICS, T))
    f = family_det_function()
    lam10 = np.asarray(lam10, dtype=float)
    return np.asarray(f(lam10, lam0[0], lam0[1], lam0[2], eps, positive(T, "T")), dtype=float)


def _problem(basis, integrator):
    return _cached_problem(basis, integrator or RK4(100))


@lru_cache(maxsize=16)
def _cached_problem(basis, integrator):
    # One system object per (basis, integrator): jit caches on its identity.
    return Problem.create(_chained(), np.zeros(4), basis=basis, integrator=integrator)


@lru_cache(maxsize=1)
def _chained():
    return chained_form()


@partial(jax.jit, static_argnums=(3,))
def _e_and_sigma(problem, lam, q0, aug):
    def one(lam_k, q):
        p = problem.replace(q0=q)
        _, J = endpoint_and_jacobian(p, lam_k)
        return E_matrix(lam_k, J, aug), Pseudoinverse()(p, lam_k, J).measure

    return jax.vmap(one)(lam, q0)


CHUNK = 128
"""Configurations per compiled batch: every call runs in chunks of this size (one shape)."""


def e_matrix_numerical(
    lam,
    q0=None,
    eps: float | None = None,
    basis: Basis | None = None,
    integrator=None,
    *,
    with_sigma: bool = False,
):
    """``E = J F`` (eq. 25) of the chained form at configurations ``lam`` (N, p).

    ``J`` is the solver's Jacobian (:func:`~endoik.model.kinematics.endpoint_and_jacobian`)
    and ``F`` the kernel of the map (19) (:meth:`CoefficientScaling.kernel`).
    ``q0`` (N, 4) defaults to the origin.  With ``with_sigma=True`` also
    return ``σ_min(J)`` in the L² metric.
    """
    _, eps, basis = _setup(None, eps, basis)
    lam = np.atleast_2d(np.asarray(lam, dtype=float))
    n = lam.shape[0]
    q0 = np.zeros((n, 4)) if q0 is None else np.broadcast_to(np.asarray(q0, float), (n, 4))
    aug = CoefficientScaling.paper(basis, 4, eps)
    problem = _problem(basis, integrator)
    pad = -n % CHUNK
    lam_p = np.concatenate([lam, np.repeat(lam[:1], pad, axis=0)])
    q0_p = np.concatenate([q0, np.repeat(q0[:1], pad, axis=0)])
    parts = [
        _e_and_sigma(
            problem, jnp.asarray(lam_p[i : i + CHUNK]), jnp.asarray(q0_p[i : i + CHUNK]), aug
        )
        for i in range(0, n + pad, CHUNK)
    ]
    E = np.concatenate([np.asarray(p[0]) for p in parts])[:n]
    sigma = np.concatenate([np.asarray(p[1]) for p in parts])[:n]
    return (E, sigma) if with_sigma else E


def det_e_numerical(lam10, lam0=None, eps=None, basis=None, integrator=None, *, with_sigma=False):
    """``det(J F)`` along the family, from the solver's Jacobian and kernel ``F``.

    ``lam0``, ``eps`` (float), ``basis`` (:class:`Basis`) and ``integrator``
    default to the paper's, as in :func:`e_matrix_numerical`.  With
    ``with_sigma=True`` also return ``σ_min(J)`` in the L² metric (the
    regularity of the kinematics itself, eq. 4) at the same configurations.
    """
    lam0, eps, basis = _setup(lam0, eps, basis)
    lam = h_invariant_family(lam10, lam0, eps, basis)
    E, sigma = e_matrix_numerical(lam, None, eps, basis, integrator, with_sigma=True)
    det = np.linalg.det(E)
    return (det, sigma) if with_sigma else det


def default_grid(lam0=None, eps: float | None = None, points: int = 4001) -> np.ndarray:
    """A grid of ``λ10`` dense around 0: ``c·sinh(s)``, ``s`` uniform, 0 included.

    ``c`` is ``10⁻³ √ε`` (the algorithmic singularities scale with ``√ε``)
    and the grid reaches ``±10·max(|λ010|, 1)``.
    """
    lam0, eps, _ = _setup(lam0, eps, None)
    reach = 10.0 * max(abs(float(np.asarray(lam0)[0])), 1.0)
    c = 1e-3 * np.sqrt(eps) if eps > 0 else 1e-9
    s_max = np.arcsinh(reach / c)
    half = c * np.sinh(np.linspace(0.0, s_max, (points | 1) // 2 + 1))
    return np.concatenate([-half[:0:-1], half])  # symmetric, with 0 exactly


def find_roots(f: Callable, grid: Sequence[float], *, with_parity: bool = False):
    """Zeros of a scalar function ``f`` located from its values on ``grid``.

    What is returned, and what is promised:

    * **Sign changes.** Between two neighbouring grid points where ``f`` has
      opposite signs, one root is refined by Brent's method (to a few ulps).
    * **Exact zeros.** A grid point where ``f`` is exactly 0 is a root.  Its
      two sides are probed a millionth of the cell away, so a sign change
      in a cell next to it is still bracketed (it is not masked by the 0).
      It is a sign change when the probes have opposite signs, otherwise a
      root of even multiplicity (at the probes' resolution: roots closer to
      it than the probes count with it, e.g. a double root and a simple one
      1e-133 away make one sign change).
    * **Close pairs.** Two roots inside the cells around one grid point give
      no sign change on the grid.  Where ``|f|`` has a local minimum on the
      grid with no sign change on either side, the extremum of ``f`` between
      the two neighbours is located (bounded Brent minimisation, to 1e-10 of
      the interval): if ``f`` has the other sign there, both roots are
      returned (by Brent's method on each side); if ``f`` is exactly 0
      there, that point is returned as a root of even multiplicity.  A pair
      is returned whole or not at all, never one root of it alone, so the
      number of sign changes returned between two grid points always has the
      parity of the sign change between their values.
    * **Roots of even multiplicity** (``f`` touches 0 without changing sign)
      are returned only where ``f`` evaluates to exactly 0, on the grid or
      at a located extremum, and are then flagged as not a sign change.
      Where rounding keeps ``f`` on one side of 0 they cannot be told from a
      near miss and are not returned; where rounding makes ``f`` cross 0 they
      come out as a close pair of sign changes.
    * Missed: pairs (any even number of roots) with no local minimum of
      ``|f|`` on the grid, and pairs closer than the minimisation resolves.

    So every returned root is a sign change of ``f`` or an exact 0 of it, and
    between two consecutive ones ``f`` has one sign at every grid point and
    located extremum.

    Parameters
    ----------
    f : callable
        ``f(x)`` for an array ``x``, an array of the same shape.
    grid : array (N,)
        Points to evaluate ``f`` on (sorted here).
    with_parity : bool
        Also return, for each root, whether ``f`` changes sign there.

    Returns
    -------
    roots : ndarray
        Increasing.
    sign_change : ndarray of bool, only with ``with_parity=True``
        ``False`` for the roots of even multiplicity.
    """
    x = np.unique(np.asarray(grid, dtype=float))
    y = _finite(f(x))
    found = _sign_change_roots(f, x, y) + _exact_zero_roots(f, x, y) + _close_pair_roots(f, x, y)
    found.sort()
    roots = np.array([r for r, _ in found], dtype=float)
    odd = np.array([c for _, c in found], dtype=bool)
    return (roots, odd) if with_parity else roots


def _bracketed_root(f, a, fa, b, fb) -> list[tuple[float, bool]]:
    """The root of ``f`` in ``[a, b]`` by Brent's method, if ``fa`` and ``fb`` differ in sign."""
    if np.sign(fa) * np.sign(fb) < 0.0:  # signs, not products: those can underflow
        # A root of high multiplicity at 0 makes Brent's method bisect down to
        # xtol: up to ~2100 halvings across the range of floats.
        r = brentq(_scalar(f), a, b, xtol=1e-300, rtol=4 * np.finfo(float).eps, maxiter=_MAXITER)
        return [(r, True)]
    return []


def _sign_change_roots(f, x, y) -> list[tuple[float, bool]]:
    """One root in each grid cell whose ends have opposite signs."""
    sign = np.sign(y)
    found = []
    for i in np.flatnonzero(sign[:-1] * sign[1:] < 0.0):
        found += _bracketed_root(f, x[i], y[i], x[i + 1], y[i + 1])
    return found


def _exact_zero_roots(f, x, y) -> list[tuple[float, bool]]:
    """The exact zeros on the grid, and the sign changes in the cells beside them.

    Both sides of a zero are probed a millionth of the cell away, so the
    neighbouring cells are not masked by the 0.
    """
    zeros = np.flatnonzero(y == 0.0)
    if not zeros.size:
        return []
    cells = np.diff(x) if x.size > 1 else np.ones(1)
    below = cells[np.maximum(zeros - 1, 0)]  # at either end: the one cell there
    above = cells[np.minimum(zeros, cells.size - 1)]
    left = x[zeros] - 1e-6 * np.where(zeros > 0, below, above)
    right = x[zeros] + 1e-6 * np.where(zeros < x.size - 1, above, below)
    probes = _finite(f(np.concatenate([left, right])))
    p_left, p_right = probes[: zeros.size], probes[zeros.size :]
    found = []
    for k, i in enumerate(zeros):
        if i > 0:
            found += _bracketed_root(f, x[i - 1], y[i - 1], left[k], p_left[k])
        if i < x.size - 1:
            found += _bracketed_root(f, right[k], p_right[k], x[i + 1], y[i + 1])
        found.append((x[i], bool(np.sign(p_left[k]) * np.sign(p_right[k]) < 0.0)))
    return found


def _close_pair_roots(f, x, y) -> list[tuple[float, bool]]:
    """Pairs of roots around a dip of ``|f|`` towards 0 between grid points of one sign."""
    sign = np.sign(y)
    a = np.abs(y)
    inner = np.arange(1, x.size - 1)
    dips = inner[
        (sign[inner - 1] * sign[inner] > 0.0)
        & (sign[inner] * sign[inner + 1] > 0.0)
        & (a[inner] < a[inner - 1])
        & (a[inner] <= a[inner + 1])
    ]
    found = []
    for i in dips:
        found += _roots_at_dip(f, x[i - 1], y[i - 1], x[i + 1], y[i + 1], np.sign(y[i]))
    return found


def _roots_at_dip(f, lo, f_lo, hi, f_hi, s) -> list[tuple[float, bool]]:
    """Both roots of a close pair in ``[lo, hi]``, where ``f`` has the sign ``s`` at the ends.

    The extremum of ``f`` between them is located by bounded Brent
    minimisation (to 1e-10 of the interval): an exact 0 there is one root of
    even multiplicity, the other sign there gives a root on each side.
    """
    best = minimize_scalar(
        lambda v: s * _scalar(f)(v),
        bounds=(lo, hi),
        method="bounded",
        options=dict(xatol=1e-10 * (hi - lo)),
    )
    xm = float(best.x)
    fm = _scalar(f)(xm)
    if fm == 0.0:
        return [(xm, False)]
    if s * fm < 0.0:
        return _bracketed_root(f, lo, f_lo, xm, fm) + _bracketed_root(f, xm, fm, hi, f_hi)
    return []


_MAXITER = 4000


def _finite(values) -> np.ndarray:
    y = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(y)):
        raise InputError("f", "finite values on the grid", "non-finite values")
    return y


def _scalar(f):
    return lambda v: float(np.asarray(f(np.array([v])))[0])


@dataclass(frozen=True)
class SingularityAnalysis:
    """Zeros of ``det E(λ10)`` along the H-invariant family through ``λ0``.

    Attributes
    ----------
    lam0, eps, T :
        The family.
    roots : ndarray
        Every zero found, increasing.
    at_zero : ndarray
        The zeros at ``λ10 = 0`` (the factor ``λ10`` of eq. 30; the paper's
        "original singular configuration").
    algorithmic : ndarray
        The other zeros (``J`` is regular there: see ``sigma_min``).
    sigma_min : ndarray
        ``σ_min(J)`` (L² metric) at each root: the kinematics' own regularity.
    method : str
        ``"formula"`` (SymPy closed form) or ``"numerical"`` (``det(J F)``).
    even : ndarray
        The zeros (also in ``roots``) where ``det E`` touches 0 without
        changing sign, a root of even multiplicity: ``λ10 = 0`` when
        ``|λ011| = |λ012|``, where the second factor of eq. (30) vanishes
        too.  See :func:`find_roots` for what is found near such roots.
    """

    lam0: tuple[float, ...]
    eps: float
    T: float
    roots: np.ndarray
    at_zero: np.ndarray
    algorithmic: np.ndarray
    sigma_min: np.ndarray
    method: str
    even: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def to_dict(self) -> dict:
        """Plain JSON values: the roots as lists of floats (``lambda10`` for ``roots``)."""
        named = {"lambda10": "roots", "at_zero": "at_zero", "algorithmic": "algorithmic"}
        named |= {"sigma_min": "sigma_min", "even": "even"}
        out = {k: np.asarray(getattr(self, a), dtype=float).tolist() for k, a in named.items()}
        return out | dict(method=self.method, eps=self.eps, T=self.T, lam0=list(self.lam0))


def algorithmic_singularities(
    lam0=None,
    eps: float | None = None,
    *,
    basis: Basis | None = None,
    method: str = "numerical",
    grid=None,
    integrator=None,
) -> SingularityAnalysis:
    """Find the zeros of ``det E(λ10)`` on the H-invariant family through ``λ0``.

    Parameters
    ----------
    lam0 : array (p,), optional
        Initial configuration (default: the paper's).
    eps : float, optional
        ``ε`` of the map (19) (default: the paper's 1e-6).
    basis : Basis, optional
        Default the paper's; ``method="formula"`` needs the paper's
        ``h = (1, 2)`` (any ``T``).
    method : {"numerical", "formula"}
        ``det(J F)`` from the solver machinery, or the SymPy closed form.
    grid : array, optional
        ``λ10`` values to bracket sign changes on (default :func:`default_grid`).
    integrator : optional
        For ``method="numerical"`` (default ``RK4(100)``).
    """
    lam0, eps, basis = _setup(lam0, eps, basis)
    if method == "formula":
        if not (isinstance(basis, FourierBasis) and basis.harmonics == PAPER_HARMONICS):
            raise InputError("basis", "the paper's FourierBasis(harmonics=(1, 2))", basis)

        def f(x):
            return det_e_formula(x, lam0, eps, basis.T)

    elif method == "numerical":

        def f(x):
            return det_e_numerical(x, lam0, eps, basis, integrator)

    else:
        raise InputError("method", "'numerical' or 'formula'", repr(method))
    grid = default_grid(lam0, eps) if grid is None else np.asarray(grid, dtype=float)
    roots, sign_change = find_roots(f, grid, with_parity=True)
    scale = np.sqrt(eps) if eps > 0 else 1.0
    zero = np.abs(roots) <= 1e-9 * scale
    _, sigma = det_e_numerical(roots, lam0, eps, basis, integrator, with_sigma=True)
    return SingularityAnalysis(
        lam0=tuple(float(v) for v in lam0),
        eps=float(eps),
        T=float(basis.T),
        roots=roots,
        at_zero=roots[zero],
        algorithmic=roots[~zero],
        sigma_min=sigma,
        method=method,
        even=roots[~sign_change],
    )


def small_determinant_interval(
    threshold: float, lam0=None, eps: float | None = None, *, method: str = "formula", T=PAPER_T
) -> tuple[float, float]:
    """The interval around ``λ10 = 0`` on which ``|det E| < threshold`` along the family.

    Returns the nearest crossings of ``|det E| = threshold`` below and above 0.
    """
    lam0, eps, basis = _setup(lam0, eps, FourierBasis(PAPER_HARMONICS, T))
    positive(threshold, "threshold")

    def g(x):
        if method == "formula":
            d = det_e_formula(x, lam0, eps, T)
        else:
            d = det_e_numerical(x, lam0, eps, basis)
        return np.abs(d) - threshold

    grid = default_grid(lam0, eps)
    crossings = find_roots(g, grid)
    below, above = crossings[crossings < 0], crossings[crossings > 0]
    return (
        float(below.max()) if below.size else -np.inf,
        float(above.min()) if above.size else np.inf,
    )
