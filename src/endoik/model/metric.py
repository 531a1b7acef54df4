"""The L² metric of eq. (2) in coefficient coordinates, ``M = ∫₀ᵀ P(t)ᵀ P(t) dt``.

``M`` is diagonal for the orthogonal bases (Fourier, Legendre, segments) and a full
symmetric positive definite matrix for others (the rest-to-rest basis, whose
functions are combinations of orthogonal ones).  Every use of the metric goes
through these functions, which take the cheap diagonal path only when
:attr:`~endoik.model.bases.Basis.metric_is_diagonal` promises it.  With the
Cholesky factor ``M = L Lᵀ``, the whitened coordinates are ``w = Lᵀ λ``
(``‖λ‖_M = ‖w‖₂``); for a diagonal ``M``, ``L = diag(√M_kk)``.
"""

from __future__ import annotations

import jax.numpy as jnp
import jax.scipy.linalg as jsl
import numpy as np


def gram(basis) -> np.ndarray:
    """``M`` as a ``p × p`` array."""
    return np.asarray(basis.gram(), dtype=float)


def _diagonal(basis):
    return jnp.asarray(np.diag(gram(basis))) if basis.metric_is_diagonal else None


def _cholesky(basis):
    return jnp.asarray(np.linalg.cholesky(gram(basis)))


def times_inverse(basis, A):
    """``A M⁻¹`` for a matrix ``A`` of ``p`` columns (``J M⁻¹`` of the L² pseudoinverse)."""
    d = _diagonal(basis)
    if d is not None:
        return A / d
    L = _cholesky(basis)
    return jsl.cho_solve((L, True), A.T).T


def norm(basis, x):
    """``‖x‖_M = √(xᵀ M x)`` over the last axis."""
    d = _diagonal(basis)
    if d is not None:
        return jnp.sqrt(jnp.sum(d * x * x, axis=-1))
    M = jnp.asarray(gram(basis))
    return jnp.sqrt(jnp.einsum("...i,ij,...j->...", x, M, x))


def whiten_rows(basis, A):
    """``A L⁻ᵀ``: a linear map of ``λ`` written in the whitened coordinates ``w = Lᵀ λ``."""
    d = _diagonal(basis)
    if d is not None:
        return A / jnp.sqrt(d)
    L = _cholesky(basis)
    return jsl.solve_triangular(L, A.T, lower=True).T


def whiten_vectors(basis, X):
    """``Lᵀ X``: vectors (columns) of coefficients in the whitened coordinates."""
    d = _diagonal(basis)
    if d is not None:
        return jnp.sqrt(d)[:, None] * X
    return _cholesky(basis).T @ X
