"""The exact chained end-point map (:mod:`endoik.model.exact`) compiled outside XLA
(numba, ``nogil``), for NumPy arrays: the states along a motion.

Imported only when such a motion is asked for: numba compiles it on the first call
and keeps it in its cache.  The fused solve (:mod:`endoik.solving.fused_kernel`)
has the end point with its Jacobian; this module has the motion of a solution at
the times of :func:`endoik.model.exact._trajectory_rule`, each ``q(t_k)`` the
same polynomial as :func:`endoik.model.exact.exact_trajectory` evaluates.
"""

from __future__ import annotations

import numpy as np
from numba import njit

COMPILE = dict(cache=True, nogil=True, error_model="numpy")
"""numba's options for endoik's kernels: cached on disk, the GIL released, and IEEE
arithmetic as in NumPy and XLA (a division by zero gives inf or NaN, which the solver
classifies, instead of raising)."""


@njit(**COMPILE)
def chained_states(q0, lam, phi1_t, dphi, wpsi, out):
    """``q(t_k)`` of the chained form into the rows of ``out`` (``(K, n)``).

    ``phi1_t`` is ``Φ1(t_k)`` (``(K, p1)``); ``dphi`` and ``wpsi`` are the nested
    rules on ``[0, t_k]`` (``(K, G, p1)`` and ``(K, G, p2)``).
    """
    K, G, p1 = dphi.shape
    p2 = wpsi.shape[2]
    n = q0.shape[0]
    e = np.empty(n)
    a = np.empty(n)
    for k in range(K):
        Ut = 0.0
        for i in range(p1):
            Ut += phi1_t[k, i] * lam[i]
        e[0] = 1.0
        for m in range(1, n - 1):
            e[m] = e[m - 1] * Ut * (1.0 / m)
        for m in range(n - 1):
            a[m] = 0.0
        for g in range(G):
            D = 0.0
            for i in range(p1):
                D += dphi[k, g, i] * lam[i]
            w = 0.0
            for b in range(p2):
                w += wpsi[k, g, b] * lam[p1 + b]
            x = 1.0
            for m in range(n - 1):
                a[m] += w * x
                x = x * D * (1.0 / (m + 1))
        out[k, 0] = q0[0] + Ut
        for j in range(n - 1):
            f = 0.0
            for i in range(j + 1):
                f += q0[1 + i] * e[j - i]
            out[k, 1 + j] = f + a[j]
