"""Augmenting kinematics maps ``H: R^p → R^(p−r)`` (eq. 12).

:class:`CoefficientScaling` is the paper's map (19), generalised: the user
chooses ``r`` coordinating coefficients; every other (quotient) coefficient of
input ``i`` is scaled by ``1/√(λ_i0² + ε)``, where ``λ_i0`` is that input's
constant coefficient, which must be coordinating.  For the paper the
coordinating coefficients are ``(λ10, λ20, λ21, λ22)`` and::

    H(λ) = (λ11, λ12, λ23, λ24) / (√(λ10²+ε), √(λ10²+ε), √(λ20²+ε), √(λ20²+ε))

Every augmenting map is an :class:`AugmentingMap`: an equinox module (a
PyTree) whose numbers, such as ``ε``, are array leaves, so that a sweep over
them compiles once, and whose index tuples are static.  Subclass it with a
``__call__(lam)`` to write your own; add ``kernel(lam)`` (the matrix ``F`` of
eq. 23, whose columns span ``ker DH``) to use it with the closed form (26).
A plain JAX function of ``λ`` also works with
:class:`~endoik.inverses.right.ExtendedInverse`, which wraps it in
:class:`FunctionMap`.
"""

from __future__ import annotations

import abc
from collections.abc import Callable, Sequence
from typing import final

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from ..common.errors import InputError
from ..common.validate import non_negative, number_leaf
from ..model.bases import Basis


class AugmentingMap(eqx.Module):
    """An augmenting kinematics map ``H: R^p → R^(p−r)`` of eq. (12) (abstract).

    Subclasses implement ``__call__(lam) -> (p − r,)`` in JAX and may
    implement ``kernel(lam) -> (p, r)``, a basis of ``ker DH(λ)`` in closed
    form (needed by :class:`~endoik.inverses.right.ClosedFormExtendedInverse`).
    """

    @abc.abstractmethod
    def __call__(self, lam):
        """``H(λ)``."""

    def kernel(self, lam):
        """``F(λ)`` with ``DH(λ) F(λ) = 0``, columns spanning the kernel (eq. 23)."""
        raise NotImplementedError(f"{type(self).__name__} has no closed-form kernel")

    @classmethod
    def has_kernel(cls) -> bool:
        """Whether the map gives its kernel ``F`` in closed form."""
        return cls.kernel is not AugmentingMap.kernel


@final
class FunctionMap(AugmentingMap):
    """A plain JAX function ``H(λ)`` as an augmenting map (its settings are static)."""

    function: Callable = eqx.field(static=True)

    def __call__(self, lam):
        return self.function(lam)


def as_augmenting_map(value) -> AugmentingMap:
    """``value`` itself if it is an :class:`AugmentingMap`, a :class:`FunctionMap` if callable."""
    if isinstance(value, AugmentingMap):
        return value
    if callable(value):
        return FunctionMap(value)
    raise InputError("augmenting_map", "an AugmentingMap or a JAX function of λ", value)


class CoefficientSplit(AugmentingMap):
    """A map on the quotient coefficients, each scaled by a function of one other coefficient.

    The index structure shared by :class:`CoefficientScaling` (eq. 19) and
    :class:`~endoik.inverses.maps.AmplitudeExchange`: the ``r`` coordinating
    coefficients (those ``F`` moves), the ``p − r`` quotient ones (the
    components of ``H``), and for each of those the index of the coefficient
    that scales it (``-1``: none).  All three are static.
    """

    coordinating: tuple[int, ...] = eqx.field(static=True)
    quotient: tuple[int, ...] = eqx.field(static=True)
    scale_by: tuple[int, ...] = eqx.field(static=True)


DEFAULT_EPS = 1e-6
"""The regularisation ``ε`` of the map (19) unless one is given (the paper's value)."""


@final
class CoefficientScaling(CoefficientSplit):
    """The augmenting map (19), generalised to any basis and choice of coordinates.

    Parameters
    ----------
    coordinating : tuple of int
        Indices of the ``r`` coordinating coefficients.
    quotient : tuple of int
        The other ``p − r`` indices, in increasing order.
    scale_by : tuple of int
        For each quotient index, the index of its input's constant ``λ_i0``.
    eps : float
        The regularisation ``ε ≥ 0``.
    """

    eps: float

    def __post_init__(self):
        self.eps = number_leaf(self.eps, non_negative, "eps")

    @classmethod
    def create(cls, basis: Basis, coordinating: Sequence[int], eps: float = DEFAULT_EPS):
        """Build the map for ``basis`` with the given coordinating indices."""
        eps = non_negative(eps, "eps")
        p = basis.size
        coord = tuple(int(c) for c in coordinating)
        if len(set(coord)) != len(coord) or any(not 0 <= c < p for c in coord):
            raise InputError("coordinating", f"distinct indices in [0, {p})", coord)
        quotient = tuple(j for j in range(p) if j not in coord)
        scale_by = []
        for j in quotient:
            i = max(i for i in range(basis.n_inputs) if basis.offset(i) <= j)
            constant = basis.offset(i)
            if constant not in coord:
                raise InputError(
                    "coordinating",
                    f"the constant coefficient {basis.labels[constant]} of every input with "
                    "quotient coefficients",
                    coord,
                )
            scale_by.append(constant)
        return cls(coord, quotient, tuple(scale_by), eps)

    @classmethod
    def paper(cls, basis: Basis, n_outputs: int = 4, eps: float = DEFAULT_EPS):
        """The paper's choice of coordinating coefficients, for any basis.

        The constant ``λ_i0`` of every input, then the lowest coefficients of
        the last input, ``n_outputs`` in all (:func:`coordinating_coefficients`,
        which also covers a last input with too few).  For ``h = (1, 2)`` and
        ``n_outputs = 4``: ``(λ10, λ20, λ21, λ22)``.
        """
        return cls.create(basis, coordinating_coefficients(basis, n_outputs), eps)

    @property
    def size(self) -> int:
        """``p − r``."""
        return len(self.quotient)

    def __call__(self, lam):
        """``H(λ)`` of eq. (19) in coefficient coordinates."""
        lam = jnp.asarray(lam)
        q = lam[np.array(self.quotient, dtype=int)]
        c = lam[np.array(self.scale_by, dtype=int)]
        return q / jnp.sqrt(c * c + self.eps)

    def kernel(self, lam):
        """The matrix ``F`` of eq. (23), in coefficient coordinates, shape ``(p, r)``.

        Its columns span the kernel of ``DH``: column ``j`` moves coordinating
        coefficient ``j`` by one and, if it is the constant ``λ_i0`` of input
        ``i``, moves that input's quotient coefficients by
        ``λ_i0 λ_ik/(λ_i0² + ε)``, so that ``DH F = 0`` (the annihilation
        property (15)).
        """
        lam = jnp.asarray(lam)
        p, r = lam.shape[-1], len(self.coordinating)
        F = jnp.zeros((p, r)).at[np.array(self.coordinating), np.arange(r)].set(1.0)
        col_of = {c: j for j, c in enumerate(self.coordinating)}
        rows = np.array(self.quotient, dtype=int)
        cols = np.array([col_of[c] for c in self.scale_by], dtype=int)
        c = lam[np.array(self.scale_by, dtype=int)]
        return F.at[rows, cols].set(c * lam[rows] / (c * c + self.eps))


def coordinating_coefficients(basis, n_outputs: int) -> tuple[int, ...]:
    """Coordinating coefficients of the generalised map (19) for ``n_outputs`` task coordinates.

    The paper's choice when it fits (the
    constant ``λ_i0`` of every input, then the lowest coefficients of the
    last input); if the last input has too few, the lowest coefficients of the
    inputs before it, from the last backwards.
    """
    m = basis.n_inputs
    if n_outputs < m:
        raise InputError(
            "inverse",
            f"pseudo or damped: the extended inverse's augmenting map (19) needs each of the "
            f"{m} inputs' constants among the {n_outputs} coordinating coefficients",
            "extended",
        )
    if n_outputs > basis.size:
        raise InputError(
            "basis",
            f"at least {n_outputs} coefficients to reach the {n_outputs}-dimensional task space",
            basis.size,
        )
    chosen = [basis.offset(i) for i in range(m)]
    for i in reversed(range(m)):
        for k in range(1, basis.sizes[i]):
            if len(chosen) < n_outputs:
                chosen.append(basis.offset(i) + k)
    return tuple(sorted(chosen))
