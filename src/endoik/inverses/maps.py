"""Augmenting maps beyond the paper's (19): an escape from the singularity at C and G.

Why the paper's map fails at C and G
------------------------------------
From C or G (``q0 = (0, 0, 0, ±10)``) the target needs ``q1(T) = q1(0)``,
so ``λ10 = 0``: the car may not drive forward on average and must reach
``q4`` by wiggling (the Lie bracket of the chained form).  The paper's map
(19) is conserved along the run, so ``ũ1 = (λ11, λ12)`` stays proportional
to ``√(λ10² + ε)``: as ``λ10 → 0`` the wiggle dies out too and ``u1 → 0``
everywhere, which is a singular configuration of the chained form (the
Jacobian loses rank, not only ``E``).  The leaf ``H = H(λ0)`` holds no
solution at C or G.

Two more facts fix what a better map must do.  With ``λ10 = 0`` and
``U(t) = ∫_0^t u1``, the Jacobian columns of ``u2``'s coefficients are
``∂q3/∂λ2k = −∫ U φ_k`` and ``∂q4/∂λ2k = ∫ (U²/2) φ_k``; ``U`` holds the
first harmonic only, so ``(λ21, λ22)`` move ``q3`` and ``q4`` in proportion
and any map that coordinates them is singular at ``λ10 = 0`` (eq. 30 has the
factor ``λ10`` whatever ``ũ1`` is).  ``q4`` needs the second harmonic of
``u2``, which couples to ``U²``.

The amplitude-exchange map
--------------------------
:class:`AmplitudeExchange` scales the quotient coefficients of input ``i``
by ``exp(β λ_i0²)`` instead of ``1/√(λ_i0² + ε)``::

    H(λ) = (λ11 e^{βλ10²}, λ12 e^{βλ10²}, λ22, λ23)      (coordinating λ10, λ20, λ21, λ24)

so on its leaf ``ũ1 = ũ1(λ0) exp(β (λ010² − λ10²))``: the oscillation of
``u1`` grows as its mean falls, and ``u1`` never vanishes.  With ``β = 0``
it is the plain coordinate selection ``H(λ) = λ_quotient`` (a linear map).
At ``λ10 = 0`` its matrix ``E = J F`` has ``det E = −λ12 (λ11² − λ12²)/(16 ω³)``
(derived in ``docs/beyond.md`` and checked by the tests), non-zero on the
leaf; at constant ``u1`` it is ``λ10³/(32π³)`` for ``T = 1``.

Both maps have the kernel in closed form, so they work with
:class:`~endoik.inverses.right.ClosedFormExtendedInverse` (``F E⁻¹``, eq. 26) as
well as with :class:`~endoik.inverses.right.ExtendedInverse` (autodiff).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import final

import jax.numpy as jnp
import numpy as np

from ..common.errors import InputError
from ..common.validate import non_negative, number_leaf
from ..model.bases import Basis
from .augmenting import CoefficientSplit

ESCAPE_BETA = 0.2
"""``β`` of :func:`escape_map`: the leaf through the paper's ``λ0`` multiplies
``ũ1`` by ``exp(β λ010²) ≈ 220`` when ``λ10`` reaches 0."""


@final
class AmplitudeExchange(CoefficientSplit):
    """``H(λ)``: quotient coefficients, those of input ``i`` scaled by ``exp(β λ_i0²)``.

    Parameters
    ----------
    coordinating : tuple of int
        The ``r`` coordinating coefficients (``F`` moves them).
    quotient : tuple of int
        The other ``p − r`` indices, in increasing order (``H``'s components).
    scale_by : tuple of int
        For each quotient index, the index of the constant ``λ_i0`` that
        scales it, or ``-1`` for an unscaled component.
    beta : float
        ``β ≥ 0``; ``β = 0`` gives the linear coordinate selection.
    """

    beta: float

    def __post_init__(self):
        self.beta = number_leaf(self.beta, non_negative, "beta")

    @classmethod
    def create(
        cls,
        basis: Basis,
        coordinating: Sequence[int],
        beta: float = ESCAPE_BETA,
        exchange_inputs: Sequence[int] = (0,),
    ) -> AmplitudeExchange:
        """The map for ``basis``: quotient coefficients of ``exchange_inputs`` are scaled.

        The constant coefficient of every input in ``exchange_inputs`` must be
        coordinating.
        """
        beta = non_negative(beta, "beta")
        p = basis.size
        coord = tuple(int(c) for c in coordinating)
        if len(set(coord)) != len(coord) or any(not 0 <= c < p for c in coord):
            raise InputError("coordinating", f"distinct indices in [0, {p})", coord)
        if len(coord) >= p:
            raise InputError("coordinating", f"fewer than {p} indices", len(coord))
        inputs = tuple(int(i) for i in exchange_inputs)
        if any(not 0 <= i < basis.n_inputs for i in inputs):
            raise InputError("exchange_inputs", f"input indices in [0, {basis.n_inputs})", inputs)
        for i in inputs:
            if basis.offset(i) not in coord:
                raise InputError(
                    "coordinating",
                    f"the constant {basis.labels[basis.offset(i)]} of each exchanged input",
                    coord,
                )
        quotient = tuple(j for j in range(p) if j not in coord)
        scale_by = []
        for j in quotient:
            i = max(k for k in range(basis.n_inputs) if basis.offset(k) <= j)
            scale_by.append(basis.offset(i) if i in inputs else -1)
        return cls(coord, quotient, tuple(scale_by), beta)

    @property
    def size(self) -> int:
        """``p − r``."""
        return len(self.quotient)

    def _weights(self, lam):
        idx = np.array([max(s, 0) for s in self.scale_by], dtype=int)
        scaled = np.array([s >= 0 for s in self.scale_by])
        c = lam[idx]
        return jnp.where(scaled, jnp.exp(self.beta * c * c), 1.0), c, scaled

    def __call__(self, lam):
        """``H(λ)``, shape ``(p − r,)``."""
        lam = jnp.asarray(lam)
        w, _, _ = self._weights(lam)
        return lam[np.array(self.quotient, dtype=int)] * w

    def kernel(self, lam):
        """``F`` (``p × r``) whose columns span ``ker DH`` (the role of eq. 23).

        Column ``j`` moves coordinating coefficient ``j`` by one; if it is a
        constant ``λ_i0`` that scales quotient coefficients ``λ_ik``, it moves
        them by ``−2β λ_i0 λ_ik``, so that ``d(λ_ik e^{βλ_i0²}) = 0``.
        """
        lam = jnp.asarray(lam)
        p, r = lam.shape[-1], len(self.coordinating)
        F = jnp.zeros((p, r)).at[np.array(self.coordinating), np.arange(r)].set(1.0)
        pairs = [(q, s) for q, s in zip(self.quotient, self.scale_by, strict=True) if s >= 0]
        if not pairs:
            return F
        col_of = {c: j for j, c in enumerate(self.coordinating)}
        rows = np.array([q for q, _ in pairs], dtype=int)
        cols = np.array([col_of[s] for _, s in pairs], dtype=int)
        consts = lam[np.array([s for _, s in pairs], dtype=int)]
        return F.at[rows, cols].set(-2.0 * self.beta * consts * lam[rows])


def escape_map(basis: Basis, beta: float = ESCAPE_BETA) -> AmplitudeExchange:
    """The amplitude-exchange map for the chained form on the paper's basis ``h = (1, 2)``.

    Coordinating ``(λ10, λ20, λ21, λ24)``; ``H = (λ11 e^{βλ10²}, λ12 e^{βλ10²}, λ22, λ23)``.
    """
    from ..model.bases import FourierBasis

    if not isinstance(basis, FourierBasis) or tuple(basis.harmonics) != (1, 2):
        raise InputError("basis", "the paper's Fourier basis h = (1, 2)", repr(basis))
    return AmplitudeExchange.create(basis, (0, 3, 4, 7), beta, exchange_inputs=(0,))
