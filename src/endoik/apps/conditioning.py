"""How close a run comes to singular and algorithmically singular configurations.

Two numbers per configuration, both in the L² metric (2) of the controls:

* ``σ_min(J)`` — the smallest singular value of the Jacobian ``J M^{-1/2}``.
  It is 0 exactly at singular configurations (for the chained form: ``u1 = 0``)
  and ``1/σ_min(J)`` is the norm of the pseudoinverse.
* ``σ_min(J|ker DH)`` — the smallest singular value of ``J`` restricted to the
  kernel of ``DH``, i.e. of ``J N`` with ``N`` an M-orthonormal basis of
  ``ker DH``.  ``1/σ_min(J|ker DH)`` is the norm of the extended inverse
  ``N (J N)⁻¹`` (eq. 13).  It never exceeds ``σ_min(J)``; where it is 0 while
  ``σ_min(J) > 0`` the configuration is an algorithmic singularity.

Unlike ``det E`` these do not depend on how ``H`` or ``F`` are scaled, so
they compare different augmenting maps on one axis.
"""

from __future__ import annotations

from functools import partial

import jax
import jax.numpy as jnp
import numpy as np

from ..common.x64 import enable_x64
from ..model import metric
from ..model.kinematics import endpoint_and_jacobian


def conditioning_along(problem, lams, augmenting_map=None) -> dict:
    """``σ_min(J)`` and ``σ_min(J|ker DH)`` at each configuration of ``lams``.

    Parameters
    ----------
    problem : Problem
        Unbatched.
    lams : array (k, p)
        Configurations, e.g. ``Solution.lam_history`` (NaN rows are skipped
        and give NaN).
    augmenting_map : callable, optional
        ``H``; without it only ``σ_min(J)`` is computed.

    Returns
    -------
    dict of arrays (k,)
        ``sigma_min_J`` and, with a map, ``sigma_min_restricted``.
    """
    enable_x64()
    lams = np.atleast_2d(np.asarray(lams, dtype=float))
    ok = np.all(np.isfinite(lams), axis=1)
    safe = np.where(ok[:, None], lams, 0.0)
    s_j, s_r = _conditioning(problem, augmenting_map, jnp.asarray(safe))
    out = dict(sigma_min_J=np.where(ok, np.asarray(s_j), np.nan))
    if augmenting_map is not None:
        out["sigma_min_restricted"] = np.where(ok, np.asarray(s_r), np.nan)
    return out


@partial(jax.jit, static_argnums=(1,))
def _conditioning(problem, augmenting_map, lams):
    basis = problem.basis

    def one(lam):
        _, J = endpoint_and_jacobian(problem, lam)
        JW = metric.whiten_rows(basis, J)  # J L⁻ᵀ, M = L Lᵀ
        s_j = jnp.linalg.svd(JW, compute_uv=False)[-1]
        if augmenting_map is None:
            return s_j, jnp.nan
        # An orthonormal basis Q of ker DH in the whitened coordinates w = Lᵀ λ:
        # from the map's closed-form kernel F when it has one, else from DH.
        if hasattr(augmenting_map, "kernel"):
            Q, _ = jnp.linalg.qr(metric.whiten_vectors(basis, augmenting_map.kernel(lam)))
        else:
            DH = jax.jacfwd(augmenting_map)(lam)
            _, _, vt = jnp.linalg.svd(metric.whiten_rows(basis, DH))
            Q = vt[DH.shape[0] :].T
        s_r = jnp.linalg.svd(JW @ Q, compute_uv=False)[-1]
        return s_j, s_r

    return jax.vmap(one)(lams)
