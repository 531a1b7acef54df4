"""Right inverses of the Jacobian, pluggable into the solver (like lineax solvers).

Every inverse is a :class:`RightInverse`: an immutable equinox module (a
PyTree whose numbers, like ``δ``, are array leaves) with one method,
``inverse(problem, lam, J) -> InverseResult``, returning the matrix ``J#`` of
shape ``(p, r)``, a singularity measure and a reciprocal condition number.
Subclass :class:`RightInverse` to write your own; subclass
:class:`ExtendedRightInverse` when your inverse keeps an augmenting map
constant (``DH J# = 0``): then its solutions are differentiable
(:mod:`endoik.solving.implicit`).  The classes below are final.

* :class:`Pseudoinverse` — the L² (Moore–Penrose) right inverse
  ``M⁻¹Jᵀ(J M⁻¹ Jᵀ)⁻¹``, with ``M`` the Gram matrix of the basis.  Its step is
  the smallest in the L² metric (2).  Measure: ``σ_min(J)`` in that metric.
* :class:`DampedPseudoinverse` — ``M⁻¹Jᵀ(J M⁻¹ Jᵀ + δ²I)⁻¹``, robust near
  singular configurations (not an exact right inverse).
* :class:`ExtendedInverse` — eq. (13): ``J#η = J̄⁻¹(η, 0)`` with
  ``J̄ = [J; DH]`` for any augmenting map ``H``; ``DH`` by autodiff.
  Measure: ``det J̄``.
* :class:`ClosedFormExtendedInverse` — eq. (26): ``F E⁻¹`` with ``E = J F``
  (eq. 25) for the coefficient-scaling map (19).  Measure: ``det E``.
"""

from __future__ import annotations

import abc
from typing import ClassVar, NamedTuple, final

import equinox as eqx
import jax
import jax.numpy as jnp
import jax.scipy.linalg as jsl

from ..common.errors import InputError
from ..common.validate import number_leaf, positive
from ..model import metric
from .augmenting import AugmentingMap, as_augmenting_map

INVERSE_NAMES = ("extended", "pseudo", "damped")
"""Names of the built-in right inverses: ``extended`` (eq. 26), ``pseudo`` (L²), ``damped``."""


class InverseResult(NamedTuple):
    matrix: jax.Array  # J#, (p, r)
    measure: jax.Array  # det E, det J̄ or σ_min
    rcond: jax.Array  # reciprocal condition estimate of the matrix that was inverted


def _lu_solve(A, B):
    """Solve ``A X = B`` by LU; also return ``det A`` and a pivot-ratio rcond estimate."""
    lu, piv = jsl.lu_factor(A)
    d = jnp.diagonal(lu)
    swaps = jnp.sum(piv != jnp.arange(piv.shape[0]))
    det = jnp.prod(d) * jnp.where(swaps % 2 == 0, 1.0, -1.0)
    ad = jnp.abs(d)
    rcond = jnp.min(ad) / jnp.maximum(jnp.max(ad), jnp.finfo(ad.dtype).tiny)
    return jsl.lu_solve((lu, piv), B), det, rcond


class RightInverse(eqx.Module):
    """A right inverse ``J#`` of the Jacobian (abstract): ``J J# = I``, or nearly.

    Subclasses set the class attributes ``name`` and ``measure_name`` and
    implement ``__call__(problem, lam, J) -> InverseResult``.
    """

    name: ClassVar[str] = "custom"
    measure_name: ClassVar[str] = "measure"

    @abc.abstractmethod
    def __call__(self, problem, lam, J) -> InverseResult:
        """``InverseResult(J#, measure, rcond)`` at ``λ`` with Jacobian ``J``."""


class ExtendedRightInverse(RightInverse):
    """A right inverse annihilated by ``DH`` for an augmenting map ``H`` (abstract).

    Its runs stay on the leaf ``H(λ) = H(λ0)``, so the solution is a
    function of the data (the implicit function theorem), with the extended
    inverse as its derivative.  Subclasses have the field ``augmenting_map``.
    """

    augmenting_map: eqx.AbstractVar[AugmentingMap]


@final
class Pseudoinverse(RightInverse):
    """The L² pseudoinverse ``M⁻¹Jᵀ(J M⁻¹ Jᵀ)⁻¹`` (minimal-norm right inverse)."""

    name: ClassVar[str] = "pseudo"
    measure_name: ClassVar[str] = "σ_min(J)"

    def __call__(self, problem, lam, J):
        JMi = metric.times_inverse(problem.basis, J)  # J M⁻¹
        W = JMi @ J.T
        evals = jnp.linalg.eigvalsh(W)
        X = jnp.linalg.solve(W, jnp.eye(W.shape[0]))
        rcond = evals[0] / jnp.maximum(evals[-1], jnp.finfo(W.dtype).tiny)
        return InverseResult(JMi.T @ X, jnp.sqrt(jnp.maximum(evals[0], 0.0)), rcond)


@final
class DampedPseudoinverse(RightInverse):
    """The damped (singularity-robust) inverse ``M⁻¹Jᵀ(J M⁻¹ Jᵀ + δ² I)⁻¹``.

    Parameters
    ----------
    damping : float
        ``δ > 0``.
    """

    damping: float = 1e-3
    name: ClassVar[str] = "damped"
    measure_name: ClassVar[str] = "σ_min(J)"

    def __post_init__(self):
        self.damping = number_leaf(self.damping, positive, "damping")

    def __call__(self, problem, lam, J):
        JMi = metric.times_inverse(problem.basis, J)
        W = JMi @ J.T
        evals = jnp.linalg.eigvalsh(W)
        r = W.shape[0]
        X = jnp.linalg.solve(W + self.damping**2 * jnp.eye(r), jnp.eye(r))
        # The damped system is never singular: report the conditioning of W + δ²I.
        rcond = (evals[0] + self.damping**2) / (evals[-1] + self.damping**2)
        return InverseResult(JMi.T @ X, jnp.sqrt(jnp.maximum(evals[0], 0.0)), rcond)


@final
class ExtendedInverse(ExtendedRightInverse):
    """The extended Jacobian inverse (13) for any augmenting map ``H``.

    ``J̄ = [J; DH]`` (``p × p``) with ``DH`` by forward-mode autodiff, and
    ``J# = J̄⁻¹ [I_r; 0]``.  It satisfies the identity property (14)
    ``J J# = I`` and the annihilation property (15) ``DH J# = 0``.

    Parameters
    ----------
    augmenting_map : AugmentingMap or callable
        ``H(λ) -> (p − r,)``: an :class:`~endoik.inverses.augmenting.AugmentingMap`
        such as :class:`~endoik.inverses.augmenting.CoefficientScaling`, or a plain
        JAX function (wrapped in :class:`~endoik.inverses.augmenting.FunctionMap`).
    """

    augmenting_map: AugmentingMap
    name: ClassVar[str] = "extended"
    measure_name: ClassVar[str] = "det J̄"

    def __post_init__(self):
        self.augmenting_map = as_augmenting_map(self.augmenting_map)

    def __call__(self, problem, lam, J):
        r, p = J.shape
        DH = jax.jacfwd(self.augmenting_map)(lam)
        Jbar = jnp.concatenate([J, DH], axis=0)
        rhs = jnp.eye(p, r)
        X, det, rcond = _lu_solve(Jbar, rhs)
        return InverseResult(X, det, rcond)


@final
class ClosedFormExtendedInverse(ExtendedRightInverse):
    """The closed form ``J# = F E⁻¹`` of eq. (26), ``E = J F`` of eq. (25).

    Valid for the coefficient-scaling map (19) on any system: ``F`` (eq. 23)
    spans the kernel of ``DH``, so ``F (J F)⁻¹`` is the unique right inverse
    annihilated by ``DH``.  It inverts an ``r × r`` matrix instead of ``p × p``.

    Parameters
    ----------
    augmenting_map : AugmentingMap
        A map with its kernel ``F`` in closed form, such as
        :class:`~endoik.inverses.augmenting.CoefficientScaling` (eq. 23).
    """

    augmenting_map: AugmentingMap
    name: ClassVar[str] = "closed-form"
    measure_name: ClassVar[str] = "det E"

    def __post_init__(self):
        if not (
            isinstance(self.augmenting_map, AugmentingMap) and self.augmenting_map.has_kernel()
        ):
            raise InputError(
                "augmenting_map",
                "an AugmentingMap with a closed-form kernel F (such as CoefficientScaling)",
                type(self.augmenting_map).__name__,
            )

    def __call__(self, problem, lam, J):
        F = self.augmenting_map.kernel(lam)
        E = J @ F
        X, det, rcond = _lu_solve(E, jnp.eye(E.shape[0]))
        return InverseResult(F @ X, det, rcond)


def E_matrix(lam, J, augmenting_map: AugmentingMap):
    """``E = J F`` of eq. (25) for the coefficient-scaling map."""
    return J @ augmenting_map.kernel(lam)
