"""The compiled loops of :mod:`endoik.solving.fused` (numba, ``nogil``): the exact chained
end point (16) with its Jacobian, the closed-form inverse (26) and the Euler steps (10).

Imported only when a fused solve runs (numba compiles these on their first call
and keeps them in its cache).  The arguments are packed flat so that a call
costs a few microseconds of dispatch:

* ``rule`` — ``[ΔΦ1(s_g)ᵀ (p1·G), Φ1(T) (p1), (w_g ψ(s_g))ᵀ (p2·G)]`` of
  :func:`endoik.model.exact.quadrature_rule`;
* ``dims`` — ``[n, p1, p2, G]``;
* ``inv`` — ``[r, max_iter, q, coordinating (r), quotient (q), column of the
  scaling constant of each quotient index (q), that constant's index (q)]``
  of :class:`~endoik.inverses.augmenting.CoefficientScaling`, then ``F``'s
  entries column by column in increasing row order: the column pointers
  (r + 1), the rows (p) and for each its quotient index (−1: a coordinating
  coefficient, entry 1);
* ``params`` — ``[γ, tol, singular_rcond, divergence, ε]``;
* ``out`` — per problem the row of :func:`endoik.solving.dispatch._pack`:
  the nine scalars, ``λ``, ``K(λ)`` and ``q(T)``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..model.exact_kernel import COMPILE

# The codes of endoik.solving.status.Status (a test checks that they agree).
CONVERGED, MAX_ITERATIONS, SINGULAR, DIVERGED, NON_FINITE, RUNNING, INACCURATE = 0, 1, 2, 3, 4, 5, 6
SCALARS = 9
TINY = np.finfo(np.float64).tiny


@njit(**COMPILE)
def _nanmin(a, b):
    """``min`` that propagates NaN, as ``jnp.minimum``."""
    if math.isnan(a) or math.isnan(b):
        return math.nan
    return a if a < b else b


@njit(**COMPILE)
def _norm_of_difference(x, y, count):
    s = 0.0
    for i in range(count):
        d = x[i] - y[i]
        s += d * d
    return math.sqrt(s)


@njit(**COMPILE)
def _dots(coef, rows, out, G):
    """``out[i] = Σ_g coef[g] rows[i, g]``, each sum in increasing ``g`` (four rows at a
    time, so that four independent sums share a pass over the nodes)."""
    R = rows.shape[0]
    i = 0
    while i + 4 <= R:
        s0 = s1 = s2 = s3 = 0.0
        for g in range(G):
            c = coef[g]
            s0 += c * rows[i, g]
            s1 += c * rows[i + 1, g]
            s2 += c * rows[i + 2, g]
            s3 += c * rows[i + 3, g]
        out[i], out[i + 1], out[i + 2], out[i + 3] = s0, s1, s2, s3
        i += 4
    while i < R:
        s0 = 0.0
        for g in range(G):
            s0 += coef[g] * rows[i, g]
        out[i] = s0
        i += 1


@njit(**COMPILE)
def _endpoint(q0, lam, dphiT, phi1T, wpsiT, D, u2w, c, e, P, qT, S):
    """``q(T)`` and ``S = ∂q(T)/∂λ`` of the chained form, as
    :func:`endoik.model.exact.exact_endpoint_and_sensitivity` computes them: every sum
    over the nodes in increasing order, as there."""
    n, (p1, G), p2 = qT.shape[0], dphiT.shape, wpsiT.shape[0]
    for g in range(G):
        D[g] = 0.0
        u2w[g] = 0.0
        P[0, g] = 1.0
    for a in range(p1):
        la = lam[a]
        for g in range(G):
            D[g] += dphiT[a, g] * la
    for b in range(p2):
        lb = lam[p1 + b]
        for g in range(G):
            u2w[g] += wpsiT[b, g] * lb
    for m in range(1, n - 1):
        f = 1.0 / m
        for g in range(G):
            P[m, g] = P[m - 1, g] * D[g] * f
    UT = 0.0
    for a in range(p1):
        UT += phi1T[a] * lam[a]
    e[0] = 1.0
    for m in range(1, n - 1):
        e[m] = e[m - 1] * UT * (1.0 / m)
    qT[0] = q0[0] + UT
    _dots(u2w, P, qT[1:], G)
    for k in range(n - 1):
        f = 0.0
        for j in range(k + 1):
            f += q0[1 + j] * e[k - j]
        qT[1 + k] = f + qT[1 + k]
    for a in range(p1):
        S[0, a] = phi1T[a]
    for b in range(p2):
        S[0, p1 + b] = 0.0
    for k in range(n - 1):
        _dots(P[k], wpsiT, S[1 + k, p1:], G)
        if k == 0:
            for a in range(p1):
                S[1, a] = 0.0
        else:
            for g in range(G):
                c[g] = P[k - 1, g] * u2w[g]
            _dots(c, dphiT, S[1 + k, :p1], G)
        dfree = 0.0
        for j in range(k):
            dfree += q0[1 + j] * e[k - j - 1]
        for a in range(p1):
            S[1 + k, a] = S[1 + k, a] + dfree * phi1T[a]


@njit(**COMPILE)
def _inverse(lam, J, F, eps, f, E, LU, M, perm):
    """``J# = F E⁻¹`` with ``E = J F`` (eqs. 23, 25, 26) into ``M``; ``(det E, rcond)``.

    ``F`` is sparse (one entry per row): its products are sums over its
    entries in increasing row order, which equal the dense products term for
    term.  ``E`` is factored by LU with partial pivoting, as
    :class:`~endoik.inverses.right.ClosedFormExtendedInverse` does; the
    reciprocal condition is the ratio of the smallest to the largest pivot.
    """
    coord, quot, col, const, ptr, rows, which = F
    r, q = coord.shape[0], quot.shape[0]
    for i in range(q):
        c = lam[const[i]]
        f[i] = c * lam[quot[i]] / (c * c + eps)
    for a in range(r):
        for j in range(r):
            s = 0.0
            for t in range(ptr[j], ptr[j + 1]):
                s += J[a, rows[t]] * (1.0 if which[t] < 0 else f[which[t]])
            E[a, j] = s
    LU[:, :] = E
    for j in range(r):
        perm[j] = j
    swaps = 0
    for j in range(r):
        best, big = j, abs(LU[j, j])
        for i in range(j + 1, r):
            if abs(LU[i, j]) > big:
                best, big = i, abs(LU[i, j])
        if best != j:
            swaps += 1
            for c in range(r):
                LU[j, c], LU[best, c] = LU[best, c], LU[j, c]
            perm[j], perm[best] = perm[best], perm[j]
        d = LU[j, j]
        inv_d = 1.0 / d
        f[q + j] = inv_d  # kept for the back substitution
        if d != 0.0:  # as LAPACK's getf2: scaled by the pivot's reciprocal
            for i in range(j + 1, r):
                LU[i, j] *= inv_d
                for c in range(j + 1, r):
                    LU[i, c] -= LU[i, j] * LU[j, c]
    det, dmin, dmax = 1.0, math.inf, 0.0
    for j in range(r):
        det *= LU[j, j]
        a = abs(LU[j, j])
        dmin = _nanmin(dmin, a)
        dmax = a if a > dmax or math.isnan(a) else dmax
    if swaps % 2 == 1:
        det = -det
    rcond = dmin / max(dmax, TINY) if not math.isnan(dmax) else math.nan
    # E⁻¹ column by column: L U x = P e_c; then J# = F E⁻¹.
    X = E  # E is not needed any more
    for c in range(r):
        for i in range(r):
            s = 1.0 if perm[i] == c else 0.0
            for k in range(i):
                s -= LU[i, k] * X[k, c]
            X[i, c] = s
        for i in range(r - 1, -1, -1):
            s = X[i, c]
            for k in range(i + 1, r):
                s -= LU[i, k] * X[k, c]
            X[i, c] = s * f[q + i]
    for j in range(r):
        for b in range(r):
            M[coord[j], b] = X[j, b]
    for i in range(q):
        for b in range(r):
            M[quot[i], b] = f[i] * X[col[i], b]
    return det, rcond


@njit(**COMPILE)
def solve_batch(q0s, targets, lam0s, rule, dims, inv, params, out):
    """Solve every row of ``q0s``/``targets`` from ``lam0s`` into the rows of ``out``."""
    n, p1, p2, G = dims[0], dims[1], dims[2], dims[3]
    p = lam0s.shape[1]
    r, max_iter, q = inv[0], inv[1], inv[2]
    gamma, tol, singular_rcond = params[0], params[1], params[2]
    divergence, eps = params[3], params[4]
    dphiT = rule[: p1 * G].reshape((p1, G))
    phi1T = rule[p1 * G : p1 * G + p1]
    wpsiT = rule[p1 * G + p1 : p1 * G + p1 + p2 * G].reshape((p2, G))
    base = 3 + r + 3 * q  # where F's entries start
    F = (
        inv[3 : 3 + r],
        inv[3 + r : 3 + r + q],
        inv[3 + r + q : 3 + r + 2 * q],
        inv[3 + r + 2 * q : base],
        inv[base : base + r + 1],
        inv[base + r + 1 : base + 2 * r + 1 + q],
        inv[base + 2 * r + 1 + q :],
    )
    D, u2w, c, e = np.empty(G), np.empty(G), np.empty(G), np.empty(n)
    P = np.empty((n - 1, G))  # D^m/m!
    y, y_new, J, J_new = np.empty(n), np.empty(n), np.empty((n, p)), np.empty((n, p))
    lam, trial, d, ediff = np.empty(p), np.empty(p), np.empty(p), np.empty(r)
    f, E, LU, M = np.empty(p), np.empty((r, r)), np.empty((r, r)), np.empty((p, r))
    perm = np.empty(r, dtype=np.int64)
    for row in range(q0s.shape[0]):
        q0, target, o = q0s[row], targets[row], out[row]
        lam[:] = lam0s[row]
        _endpoint(q0, lam, dphiT, phi1T, wpsiT, D, u2w, c, e, P, y, J)
        err = _norm_of_difference(y, target, r)
        status = RUNNING
        if not math.isfinite(err):
            status = NON_FINITE
        elif err < tol:
            status = CONVERGED
        elif max_iter == 0:
            status = MAX_ITERATIONS
        k, evals, min_rcond, min_measure = 0, 1, math.inf, math.inf
        bound = divergence * max(err, 1.0)
        while status == RUNNING:
            for i in range(r):
                ediff[i] = y[i] - target[i]
            measure, rcond = _inverse(lam, J, F, eps, f, E, LU, M, perm)
            finite_d = True
            for a in range(p):
                s = 0.0
                for b in range(r):
                    s += M[a, b] * ediff[b]
                d[a] = s
                finite_d = finite_d and math.isfinite(s)
                trial[a] = lam[a] - gamma * s
            _endpoint(q0, trial, dphiT, phi1T, wpsiT, D, u2w, c, e, P, y_new, J_new)
            err_new = _norm_of_difference(y_new, target, r)
            singular = rcond < singular_rcond or not finite_d
            finite = math.isfinite(err_new)
            for a in range(p):
                finite = finite and math.isfinite(trial[a])
            if singular:
                status = SINGULAR
            elif not finite:
                status = NON_FINITE
            elif err_new > bound:
                status = DIVERGED
            elif err_new < tol:
                status = CONVERGED
            elif k + 1 >= max_iter:
                status = MAX_ITERATIONS
            if not singular:
                k += 1
                lam[:] = trial
                y[:] = y_new
                J[:, :] = J_new
                err = err_new
            evals += 1
            min_rcond = _nanmin(min_rcond, rcond)
            min_measure = _nanmin(min_measure, abs(measure))
        measure, rcond = _inverse(lam, J, F, eps, f, E, LU, M, perm)
        # The check by the refined map: the exact map is its own refinement, and the
        # end point it would recompute at λ is the one the loop holds, number for number.
        verified, integration = err, 0.0
        o[SCALARS + p + r : SCALARS + p + r + n] = y
        if status == CONVERGED and not (verified + integration / math.inf < tol):
            status = INACCURATE
        o[0], o[1], o[2], o[3] = status, k, evals, err
        o[4], o[5] = measure, _nanmin(min_rcond, rcond)
        o[6], o[7], o[8] = _nanmin(min_measure, abs(measure)), verified, integration
        o[SCALARS : SCALARS + p] = lam
        o[SCALARS + p : SCALARS + p + r] = y
