"""Rest-to-rest controls: a basis whose functions vanish at ``t = 0`` and ``t = T``.

``u(0) = u(T) = 0`` is a linear condition ``E λ = 0`` on the coefficients of
any basis (``E`` stacks ``P(0)`` and ``P(T)``).  :class:`RestBasis` wraps a
basis and keeps, input by input, an orthonormal basis ``N_i`` of the null
space of that block of ``E``: its functions are ``φ(t) N_i``.  For the
Fourier basis (27) this is the span of ``sin kωt`` and ``cos kωt − 1``.  The
condition is exact for every coefficient vector, so no penalty is needed.
"""

from __future__ import annotations

import numpy as np

from ...model.bases import Basis, _array_module


class RestBasis(Basis):
    """The functions of ``base`` that vanish at both ends of ``[0, T]``.

    Its functions are not orthogonal: its metric (:meth:`gram`) is block-diagonal,
    not diagonal.

    Parameters
    ----------
    base : Basis
        For instance ``FourierBasis((3, 4), T)``.
    """

    metric_is_diagonal = False

    def __init__(self, base: Basis):
        blocks = []
        sizes = []
        for s in base.sizes:
            ends = base.functions(np.array([0.0, base.T]), s)  # (2, s)
            _, sv, vt = np.linalg.svd(ends)
            rank = int(np.sum(sv > 1e-10 * max(sv.max(), 1.0)))
            null = vt[rank:].T  # (s, s - rank)
            blocks.append(null)
            sizes.append(null.shape[1])
        object.__setattr__(self, "base", base)
        object.__setattr__(self, "null_spaces", tuple(blocks))
        object.__setattr__(self, "sizes", tuple(sizes))
        object.__setattr__(self, "T", base.T)
        self.__post_init__()

    def __setattr__(self, name, value):
        raise AttributeError("RestBasis is immutable")

    def __hash__(self):
        return hash((RestBasis, self.base))

    def __eq__(self, other):
        return isinstance(other, RestBasis) and other.base == self.base

    def matrix(self, t):
        xp = _array_module(t)
        t = xp.asarray(t, dtype=xp.float64)
        rows = []
        for i, (s, null) in enumerate(zip(self.base.sizes, self.null_spaces, strict=True)):
            phi = self.base.functions(t, s) @ xp.asarray(null)
            left = xp.zeros(t.shape + (self.offset(i),))
            right = xp.zeros(t.shape + (self.size - self.offset(i) - null.shape[1],))
            rows.append(xp.concatenate([left, phi, right], axis=-1))
        return xp.stack(rows, axis=-2)

    def gram(self) -> np.ndarray:
        """``∫ P(t)ᵀ P(t) dt`` by the base's Gram matrix (block-diagonal, not diagonal)."""
        g = np.diag(self.base.gram())
        out = np.zeros((self.size, self.size))
        for i, null in enumerate(self.null_spaces):
            gi = g[self.base.offset(i) : self.base.offset(i) + null.shape[0]]
            o = self.offset(i)
            out[o : o + null.shape[1], o : o + null.shape[1]] = null.T @ (gi[:, None] * null)
        return out

    def __repr__(self):
        return f"RestBasis({self.base!r})"
