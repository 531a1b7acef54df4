"""The compiled loop of :mod:`endoik.manipulators.fused` (numba, ``nogil``): RK4 on the
platform with its sensitivities, the arm's forward kinematics and its Jacobian, the L²
pseudoinverse of the product space and the Euler steps (10).

Imported only when a fused manipulator solve runs.  Per problem, ``out`` gets the row of
:func:`endoik.solving.dispatch._pack`: the nine scalars, ``λ``, ``K(λ)`` and the state at
``T`` (the platform's, then the joint coordinates).

* ``P`` — the platform basis at the quarter steps of the ``N``-step grid, ``(4N + 1, m,
  p_u)``: the ``N``-step scheme reads every second and fourth row, the refined ``2N``-step
  one (the check of the integration) every row and second row;
* ``dims`` — ``[model (0 unicycle, 1 car), n, m, p_u, p_j, r, N, max_iter]``;
* ``params`` — ``[T, wheelbase, γ, tol, singular_rcond, divergence, refinement gain]``;
* the arm: ``origins (p_j, 4, 4)``, ``tip``, ``mount`` (4 × 4), ``axes (p_j, 3)``,
  ``prismatic``, ``middle``, ``half`` and ``bounded`` (``(p_j,)``: ``x = c + h sin z`` where
  bounded), and ``Minv``, the inverse of the product metric's Gram matrix.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..model.exact_kernel import COMPILE
from ..solving.fused_kernel import (
    CONVERGED,
    DIVERGED,
    INACCURATE,
    MAX_ITERATIONS,
    NON_FINITE,
    RUNNING,
    SCALARS,
    SINGULAR,
    TINY,
    _nanmin,
    _norm_of_difference,
)


@njit(**COMPILE)
def _stage(model, L, q, S, P, row, lam, f, dS, with_S):
    """One stage: ``f = G(q) u(t)`` and, with ``with_S``, ``dS = A S + G P(t)`` at
    ``(q, S)``, for the unicycle (0) or the car (1) (their sparse ``A`` and ``G`` written
    out)."""
    pu = P.shape[2]
    u0, u1 = 0.0, 0.0
    for j in range(pu):
        u0 += P[row, 0, j] * lam[j]
        u1 += P[row, 1, j] * lam[j]
    c, s = math.cos(q[2]), math.sin(q[2])
    if model == 0:
        f[0], f[1], f[2] = u0 * c, u0 * s, u1
        if with_S:
            a02, a12 = -u0 * s, u0 * c
            for j in range(pu):
                s2 = S[2, j]
                dS[0, j] = a02 * s2 + c * P[row, 0, j]
                dS[1, j] = a12 * s2 + s * P[row, 0, j]
                dS[2, j] = P[row, 1, j]
    else:
        cp, sp = math.cos(q[3]), math.sin(q[3])
        f[0], f[1], f[2], f[3] = u0 * c * cp, u0 * s * cp, u0 * sp / L, u1
        if with_S:
            a02, a03 = -u0 * s * cp, -u0 * c * sp
            a12, a13 = u0 * c * cp, -u0 * s * sp
            a23 = u0 * cp / L
            g00, g10, g20 = c * cp, s * cp, sp / L
            for j in range(pu):
                s2, s3, p0 = S[2, j], S[3, j], P[row, 0, j]
                dS[0, j] = a02 * s2 + a03 * s3 + g00 * p0
                dS[1, j] = a12 * s2 + a13 * s3 + g10 * p0
                dS[2, j] = a23 * s3 + g20 * p0
                dS[3, j] = P[row, 1, j]


@njit(**COMPILE)
def _platform(model, L, q0, lam, P, N, stride, T, with_S, q, S, qs, Ss, ks, dks):
    """RK4 of the platform (and of ``S = ∂q/∂λ_u``) in ``N`` steps, reading ``P`` every
    ``stride`` quarter steps of the grid; ``q(T)`` into ``q`` and ``S``."""
    n, pu = q.shape[0], P.shape[2]
    h = T / N
    for i in range(n):
        q[i] = q0[i]
    S[:, :] = 0.0
    for k in range(N):
        base = 2 * stride * k
        for g in range(4):
            row = base if g == 0 else (base + 2 * stride if g == 3 else base + stride)
            if g == 0:
                _stage(model, L, q, S, P, row, lam, ks[0], dks[0], with_S)
                continue
            a = h if g == 3 else 0.5 * h
            for i in range(n):
                qs[i] = q[i] + a * ks[g - 1, i]
            if with_S:
                for i in range(n):
                    for j in range(pu):
                        Ss[i, j] = S[i, j] + a * dks[g - 1, i, j]
            _stage(model, L, qs, Ss, P, row, lam, ks[g], dks[g], with_S)
        w = h / 6.0
        for i in range(n):
            q[i] = q[i] + w * (ks[0, i] + 2.0 * ks[1, i] + 2.0 * ks[2, i] + ks[3, i])
        if with_S:
            for i in range(n):
                for j in range(pu):
                    S[i, j] = S[i, j] + w * (
                        dks[0, i, j] + 2.0 * dks[1, i, j] + 2.0 * dks[2, i, j] + dks[3, i, j]
                    )


@njit(**COMPILE)
def _times(A, B, out):
    """``out = A B`` for 4 × 4 matrices."""
    for i in range(4):
        for k in range(4):
            s = 0.0
            for j in range(4):
                s += A[i, j] * B[j, k]
            out[i, k] = s


@njit(**COMPILE)
def _tool(q, z, arm, r, y, Jq, Jx, frames, M, T, tmp):
    """The tool's position (its first ``r`` coordinates) at the platform state ``q`` and
    joint coordinates ``z``; ``Jq = ∂y/∂q`` and ``Jx = ∂y/∂z``."""
    origins, tip, B, axes, prismatic, middle, half, bounded = arm
    p = z.shape[0]
    T[:, :] = 0.0
    for i in range(4):
        T[i, i] = 1.0
    for j in range(p):
        x = middle[j] + half[j] * math.sin(z[j]) if bounded[j] else z[j]
        a0, a1, a2 = axes[j, 0], axes[j, 1], axes[j, 2]
        M[:, :] = 0.0
        M[3, 3] = 1.0
        if prismatic[j]:
            M[0, 0] = M[1, 1] = M[2, 2] = 1.0
            M[0, 3], M[1, 3], M[2, 3] = a0 * x, a1 * x, a2 * x
        else:  # Rodrigues: I + sin x K + (1 − cos x) K², K the axis's cross matrix
            s, c1 = math.sin(x), 1.0 - math.cos(x)
            M[0, 0] = 1.0 - c1 * (a1 * a1 + a2 * a2)
            M[1, 1] = 1.0 - c1 * (a0 * a0 + a2 * a2)
            M[2, 2] = 1.0 - c1 * (a0 * a0 + a1 * a1)
            M[0, 1], M[1, 0] = -s * a2 + c1 * a0 * a1, s * a2 + c1 * a0 * a1
            M[0, 2], M[2, 0] = s * a1 + c1 * a0 * a2, -s * a1 + c1 * a0 * a2
            M[1, 2], M[2, 1] = -s * a0 + c1 * a1 * a2, s * a0 + c1 * a1 * a2
        _times(T, origins[j], tmp)
        _times(tmp, M, T)
        frames[j, :, :] = T
    _times(T, tip, tmp)
    t0, t1, t2 = tmp[0, 3], tmp[1, 3], tmp[2, 3]  # the tool in the arm's base frame
    l0 = B[0, 0] * t0 + B[0, 1] * t1 + B[0, 2] * t2 + B[0, 3]  # ... in the platform's
    l1 = B[1, 0] * t0 + B[1, 1] * t1 + B[1, 2] * t2 + B[1, 3]
    l2 = B[2, 0] * t0 + B[2, 1] * t1 + B[2, 2] * t2 + B[2, 3]
    c, s = math.cos(q[2]), math.sin(q[2])
    world = (q[0] + c * l0 - s * l1, q[1] + s * l0 + c * l1, l2)
    for i in range(r):
        y[i] = world[i]
    Jq[:, :] = 0.0
    Jq[0, 0], Jq[1, 1] = 1.0, 1.0
    Jq[0, 2], Jq[1, 2] = -s * l0 - c * l1, c * l0 - s * l1
    for j in range(p):
        F = frames[j]
        w0 = F[0, 0] * axes[j, 0] + F[0, 1] * axes[j, 1] + F[0, 2] * axes[j, 2]
        w1 = F[1, 0] * axes[j, 0] + F[1, 1] * axes[j, 1] + F[1, 2] * axes[j, 2]
        w2 = F[2, 0] * axes[j, 0] + F[2, 1] * axes[j, 1] + F[2, 2] * axes[j, 2]
        if prismatic[j]:
            v0, v1, v2 = w0, w1, w2
        else:  # ω × (tool − joint)
            d0, d1, d2 = t0 - F[0, 3], t1 - F[1, 3], t2 - F[2, 3]
            v0, v1, v2 = w1 * d2 - w2 * d1, w2 * d0 - w0 * d2, w0 * d1 - w1 * d0
        b0 = B[0, 0] * v0 + B[0, 1] * v1 + B[0, 2] * v2
        b1 = B[1, 0] * v0 + B[1, 1] * v1 + B[1, 2] * v2
        b2 = B[2, 0] * v0 + B[2, 1] * v1 + B[2, 2] * v2
        dx = half[j] * math.cos(z[j]) if bounded[j] else 1.0
        dw = (c * b0 - s * b1, s * b0 + c * b1, b2)
        for i in range(r):
            Jx[i, j] = dw[i] * dx


@njit(**COMPILE)
def _evaluate(q0, lam, P, dims, params, arm, refined, y, J, qT, work):
    """``K(λ)`` and (unless ``refined``) its Jacobian; the state at ``T`` into ``qT``."""
    model, n, pu, pj, r, N = dims[0], dims[1], dims[3], dims[4], dims[5], dims[6]
    T, L = params[0], params[1]
    q, S, qs, Ss, ks, dks, z, Jq, Jx, frames, M, Tm, tmp = work
    if refined:
        _platform(model, L, q0, lam, P, 2 * N, 1, T, False, q, S, qs, Ss, ks, dks)
    else:
        _platform(model, L, q0, lam, P, N, 2, T, True, q, S, qs, Ss, ks, dks)
    for j in range(pj):
        z[j] = q0[n + j] + lam[pu + j]
    _tool(q, z, arm, r, y, Jq, Jx, frames, M, Tm, tmp)
    qT[:n] = q
    qT[n:] = z
    if not refined:
        for i in range(r):
            for k in range(pu):
                s = 0.0
                for b in range(n):
                    s += Jq[i, b] * S[b, k]
                J[i, k] = s
            for k in range(pj):
                J[i, pu + k] = Jx[i, k]


@njit(**COMPILE)
def _solve_square(W, B, X):
    """``X = W⁻¹ B`` by Gaussian elimination with partial pivoting (inf or NaN where ``W`` is
    singular, as XLA's solve gives them)."""
    r = W.shape[0]
    A = W.copy()
    X[:, :] = B
    for col in range(r):
        best, piv = -1.0, col
        for i in range(col, r):
            if abs(A[i, col]) > best:
                best, piv = abs(A[i, col]), i
        if piv != col:
            for k in range(r):
                A[col, k], A[piv, k] = A[piv, k], A[col, k]
            for k in range(X.shape[1]):
                X[col, k], X[piv, k] = X[piv, k], X[col, k]
        for i in range(col + 1, r):
            f = A[i, col] / A[col, col]
            for k in range(col, r):
                A[i, k] -= f * A[col, k]
            for k in range(X.shape[1]):
                X[i, k] -= f * X[col, k]
    for i in range(r - 1, -1, -1):
        for k in range(X.shape[1]):
            s = X[i, k]
            for j in range(i + 1, r):
                s -= A[i, j] * X[j, k]
            X[i, k] = s / A[i, i]


@njit(**COMPILE)
def _pseudoinverse(J, Minv, Mat, JMi, W, X, eye):
    """``Mat = M⁻¹Jᵀ(J M⁻¹ Jᵀ)⁻¹``; ``(σ_min(J) in the metric, reciprocal condition)``
    (the eigenvalues of the 2 × 2 ``J M⁻¹ Jᵀ`` in closed form, others by LAPACK)."""
    r, p = J.shape
    for i in range(r):
        for k in range(p):
            s = 0.0
            for j in range(p):
                s += J[i, j] * Minv[j, k]
            JMi[i, k] = s
    finite = True
    for i in range(r):
        for k in range(r):
            s = 0.0
            for j in range(p):
                s += JMi[i, j] * J[k, j]
            W[i, k] = s
            finite = finite and math.isfinite(s)
    if not finite:
        low, high = math.nan, math.nan
    elif r == 2:
        mean, half = 0.5 * (W[0, 0] + W[1, 1]), 0.5 * (W[0, 0] - W[1, 1])
        root = math.hypot(half, W[0, 1])
        low, high = mean - root, mean + root
    else:
        evals = np.linalg.eigvalsh(W)
        low, high = evals[0], evals[-1]
    _solve_square(W, eye, X)
    for a in range(p):
        for k in range(r):
            s = 0.0
            for j in range(r):
                s += JMi[j, a] * X[j, k]
            Mat[a, k] = s
    rcond = low / max(high, TINY) if finite else math.nan
    return (math.sqrt(max(low, 0.0)) if finite else math.nan), rcond


@njit(**COMPILE)
def solve_batch(q0s, targets, lam0s, P, dims, params, arm, Minv, out):
    """Solve each row (see the module's notes); ``out`` gets the packed rows."""
    n, pj, r, max_iter = dims[1], dims[4], dims[5], dims[7]
    gamma, tol, singular_rcond, divergence, gain = params[2:7]
    p = lam0s.shape[1]
    nq = n + pj
    y, y_new, J, J_new = np.empty(r), np.empty(r), np.empty((r, p)), np.empty((r, p))
    qT, qT_new, y_check = np.empty(nq), np.empty(nq), np.empty(r)
    lam, trial, ediff, Mat = np.empty(p), np.empty(p), np.empty(r), np.empty((p, r))
    pu = dims[3]
    work = (np.empty(n), np.empty((n, pu)), np.empty(n), np.empty((n, pu)), np.empty((4, n)),
            np.empty((4, n, pu)), np.empty(pj), np.empty((r, n)), np.empty((r, pj)),
            np.empty((pj, 4, 4)), np.empty((4, 4)), np.empty((4, 4)), np.empty((4, 4)))  # fmt: skip
    JMi, W, X, eye = np.empty((r, p)), np.empty((r, r)), np.empty((r, r)), np.eye(r)
    for row in range(q0s.shape[0]):
        q0, target, o = q0s[row], targets[row], out[row]
        lam[:] = lam0s[row]
        _evaluate(q0, lam, P, dims, params, arm, False, y, J, qT, work)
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
            measure, rcond = _pseudoinverse(J, Minv, Mat, JMi, W, X, eye)
            finite_d = True
            for a in range(p):
                s = 0.0
                for b in range(r):
                    s += Mat[a, b] * ediff[b]
                finite_d = finite_d and math.isfinite(s)
                trial[a] = lam[a] - gamma * s
            _evaluate(q0, trial, P, dims, params, arm, False, y_new, J_new, qT_new, work)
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
                qT[:] = qT_new
                err = err_new
            evals += 1
            min_rcond = _nanmin(min_rcond, rcond)
            min_measure = _nanmin(min_measure, abs(measure))
        measure, rcond = _pseudoinverse(J, Minv, Mat, JMi, W, X, eye)
        _evaluate(q0, lam, P, dims, params, arm, True, y_check, J_new, qT_new, work)
        verified = _norm_of_difference(y_check, target, r)
        integration = _norm_of_difference(y_check, y, r)
        if status == CONVERGED and not (verified + integration / (gain - 1.0) < tol):
            status = INACCURATE
        o[0], o[1], o[2], o[3] = status, k, evals, err
        o[4], o[5] = measure, _nanmin(min_rcond, rcond)
        o[6], o[7], o[8] = _nanmin(min_measure, abs(measure)), verified, integration
        o[SCALARS : SCALARS + p] = lam
        o[SCALARS + p : SCALARS + p + r] = y
        o[SCALARS + p + r : SCALARS + p + r + nq] = qT
