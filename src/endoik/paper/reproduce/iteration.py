"""The iteration (10) under the readings of :mod:`endoik.paper.reproduce.study`, as one jitted loop.

Everything a reading changes is *data* of the loop, so that many readings and
points run in one ``vmap`` and compile once per θ scheme:

* the integrator of (16) is an explicit Runge–Kutta scheme with its tableau
  and its number of steps as data (classical RK4 with ``N`` steps, or
  explicit Euler), on a scan of fixed length with zero-length steps after the
  ``N``-th; the Jacobian is the exact derivative of that discrete end point,
  by forward-mode autodiff (as for :class:`~endoik.model.integrators.RK4`);
* the right inverse is the library's closed form (26)
  (:class:`~endoik.inverses.right.ClosedFormExtendedInverse` of
  :class:`~endoik.inverses.augmenting.CoefficientScaling`) with ``ε`` as data, changed
  only where a reading says so (the exponent of the map (19), the printed
  entry of ``E``, or the L² pseudoinverse).
"""

from __future__ import annotations

from functools import partial

import jax
import jax.numpy as jnp
import numpy as np

from ...inverses.augmenting import CoefficientScaling
from ...inverses.right import ClosedFormExtendedInverse, Pseudoinverse, _lu_solve
from ...solving.status import Status

SINGULAR_RCOND = 1e-13
"""As the solver's default: stop as ``singular`` below this reciprocal condition."""
MAX_THETA = 300.0
"""Each leg of a run stops at θ = 300 (three times the paper's largest count)."""

TABLEAUS = {
    # (c, a (4×4, strictly lower), b)
    "rk4": (
        (0.0, 0.5, 0.5, 1.0),
        ((0, 0, 0, 0), (0.5, 0, 0, 0), (0, 0.5, 0, 0), (0, 0, 1.0, 0)),
        (1 / 6, 1 / 3, 1 / 3, 1 / 6),
    ),
    "euler": ((0.0, 0.0, 0.0, 0.0), ((0, 0, 0, 0),) * 4, (1.0, 0.0, 0.0, 0.0)),
}


def tableau(name: str) -> dict:
    c, a, b = TABLEAUS[name]
    return dict(rk_c=np.array(c), rk_a=np.array(a, dtype=float), rk_b=np.array(b))


def _endpoint(system, basis, q0, lam, par, length):
    """``q(T)`` of (16) by the reading's explicit RK scheme with ``par["n_steps"]`` steps."""
    h = basis.T / par["n_steps"]
    k = jnp.arange(length)
    hs = jnp.where(k < par["n_steps"], h, 0.0)
    ts = jnp.minimum(k * h, basis.T)
    c, a, b = par["rk_c"], par["rk_a"], par["rk_b"]
    # u at every stage of every step, computed at once: (length, 4, m).
    U = basis.controls(lam, ts[:, None] + c[None, :] * hs[:, None])

    def step(q, x):
        hk, Uk = x
        ks = []
        for i in range(4):
            qi = q + hk * sum(a[i, j] * ks[j] for j in range(i)) if i else q
            ks.append(system.velocity(qi, Uk[i]))
        return q + hk * sum(b[i] * ks[i] for i in range(4)), None

    qT, _ = jax.lax.scan(step, q0, (hs, U))
    return qT


def _endpoint_and_jacobian(problem, lam, par, length):
    def K(l):
        return problem.system.output(
            _endpoint(problem.system, problem.basis, problem.q0, l, par, length)
        )

    return K(lam), jax.jacfwd(K)(lam)


def _scaling(basis, eps):
    """The index structure of (19) for ``basis``, with ``ε`` (possibly traced)."""
    base = CoefficientScaling.paper(basis, 4, 1.0)
    return CoefficientScaling(base.coordinating, base.quotient, base.scale_by, eps)


def augmenting_map(basis, lam, eps, alpha):
    """``H(λ) = λ_ik (λ_i0² + ε)^(−α)`` on the quotient coefficients (eq. 19: ``α = 1/2``)."""
    s = _scaling(basis, eps)
    q = lam[np.array(s.quotient)]
    c = lam[np.array(s.scale_by)]
    return q * (c * c + eps) ** (-alpha)


def _inverse(problem, lam, J, par):
    """``(J#, rcond, J#_library)`` for one reading; ``J#_library`` is eq. (26) itself."""
    s = _scaling(problem.basis, par["eps"])
    library = ClosedFormExtendedInverse(s)(problem, lam, J)
    F0 = s.kernel(lam)
    r = len(s.coordinating)
    coord = jnp.zeros(F0.shape).at[np.array(s.coordinating), np.arange(r)].set(1.0)
    F = coord + 2.0 * par["alpha"] * (F0 - coord)  # the kernel of DH for any α
    E = J @ F
    E = E.at[2, 0].set(jnp.where(par["printed_e"], E[3, 0], E[2, 0]))
    X, _, rcond = _lu_solve(E, jnp.eye(r))
    pinv = Pseudoinverse()(problem, lam, J)
    matrix = jnp.where(par["pseudo"], pinv.matrix, F @ X)
    return matrix, jnp.where(par["pseudo"], pinv.rcond, rcond), library.matrix


def iterate(problem, lam0, par, scheme, cap, length, gamma, tol):
    """Run (10) from ``lam0`` through the case's waypoints until ``‖e‖₁ < tol`` at the last.

    A leg ends when the 1-norm error, the largest of the three norms tried,
    is below ``tol``; the count for each norm is read off the error history.
    One Euler step uses the end point and Jacobian at ``λ_k`` (computed at
    the end of the previous step); an RK4 step in θ adds three stages,
    evaluated in one ``lax.scan``.
    """
    basis = problem.basis
    aug = _scaling(basis, par["eps"])
    y0, J0 = _endpoint_and_jacobian(problem, lam0, par, length)
    legs = par["legs"]

    def target_of(leg):
        last_is_home = par["home_last"] & (leg == legs - 1)
        return jnp.where(last_is_home, y0, par["waypoints"][leg])

    def velocity(lam, y, J, target):
        X, rcond, X_lib = _inverse(problem, lam, J, par)
        return -gamma * X @ (y - target), rcond, X_lib

    def body(c):
        lam, y, J = c["lam"], c["y"], c["J"]
        target = target_of(c["leg"])
        h = par["dtheta"]
        k1, rc, X_lib = velocity(lam, y, J, target)
        DH = jax.jacfwd(aug)(lam)
        residuals = jnp.stack(
            [
                jnp.max(jnp.abs(J @ X_lib - jnp.eye(J.shape[0]))),  # identity (14)
                jnp.max(jnp.abs(DH @ X_lib)),  # annihilation (15)
            ]
        )
        # Their round-off scales ‖J‖‖F‖‖E⁻¹‖ and ‖DH‖‖F‖‖E⁻¹‖ (Frobenius norms, E = J F).
        F_lib = aug.kernel(lam)
        inv_scale = jnp.linalg.norm(F_lib) * jnp.linalg.norm(jnp.linalg.inv(J @ F_lib))
        scales = jnp.stack([jnp.linalg.norm(J), jnp.linalg.norm(DH)]) * inv_scale
        if scheme == "euler":
            lam_new = lam + h * k1
        else:

            def stage(k_prev, a):
                point = lam + a * h * k_prev
                y_s, J_s = _endpoint_and_jacobian(problem, point, par, length)
                k_s, rc_s, _ = velocity(point, y_s, J_s, target)
                return k_s, (k_s, rc_s)

            _, (ks, rcs) = jax.lax.scan(stage, k1, jnp.array([0.5, 0.5, 1.0]))
            rc = jnp.minimum(rc, jnp.min(rcs))
            lam_new = lam + h / 6.0 * (k1 + 2.0 * ks[0] + 2.0 * ks[1] + ks[2])
        y_new, J_new = _endpoint_and_jacobian(problem, lam_new, par, length)
        e = y_new - target
        err = jnp.sum(jnp.abs(e))
        singular = (rc < SINGULAR_RCOND) | ~jnp.all(jnp.isfinite(lam_new))
        arrived = err < tol
        turn = arrived & (c["leg"] < legs - 1)
        status = jnp.select(
            [singular, ~jnp.isfinite(err), arrived & ~turn, c["k"] + 1 >= c["limit"]],
            [Status.SINGULAR, Status.NON_FINITE, Status.CONVERGED, Status.MAX_ITERATIONS],
            Status.RUNNING,
        ).astype(jnp.int32)
        ok = ~singular
        k = jnp.where(ok, c["k"] + 1, c["k"])
        H = augmenting_map(basis, lam_new, par["eps"], par["alpha"])
        drift = jnp.max(jnp.abs(H - c["h0"]) / jnp.maximum(jnp.abs(c["h0"]), 1e-300))
        keep = partial(jnp.where, ok)
        slot = jnp.minimum(k, cap)
        return dict(
            c,
            k=k,
            leg=jnp.where(ok & turn, c["leg"] + 1, c["leg"]),
            turns=jnp.where(ok & turn, c["turns"].at[c["leg"]].set(k), c["turns"]),
            lam=keep(lam_new, lam),
            y=keep(y_new, y),
            J=keep(J_new, J),
            status=status,
            h_drift=keep(jnp.maximum(c["h_drift"], drift), c["h_drift"]),
            residuals=jnp.maximum(c["residuals"], residuals),
            scales=jnp.maximum(c["scales"], scales),
            e_hist=keep(c["e_hist"].at[slot].set(e), c["e_hist"]),
            lam10=keep(c["lam10"].at[slot].set(lam_new[0]), c["lam10"]),
        )

    e0 = y0 - target_of(0)
    init = dict(
        k=jnp.asarray(0),
        limit=jnp.ceil(MAX_THETA * legs / par["dtheta"]).astype(jnp.int32),
        leg=jnp.asarray(0),
        turns=jnp.full((par["waypoints"].shape[0],), -1),
        lam=lam0,
        y=y0,
        J=J0,
        h0=augmenting_map(basis, lam0, par["eps"], par["alpha"]),
        status=jnp.where(jnp.sum(jnp.abs(e0)) < tol, Status.CONVERGED, Status.RUNNING).astype(
            jnp.int32
        ),
        h_drift=jnp.asarray(0.0),
        residuals=jnp.zeros(2),
        scales=jnp.zeros(2),
        e_hist=jnp.full((cap + 1, e0.shape[0]), jnp.nan).at[0].set(e0),
        lam10=jnp.full((cap + 1,), jnp.nan).at[0].set(lam0[0]),
    )
    return jax.lax.while_loop(lambda c: c["status"] == Status.RUNNING, body, init)


@partial(jax.jit, static_argnums=(1, 2))
def run_batch(problem, scheme, sizes, lam0, par, gamma, tol):
    """``vmap`` of :func:`iterate` over ``problem.q0``, ``lam0`` and ``par`` (batched)."""
    cap, length = sizes

    def one(q, l, p):
        return iterate(problem.replace(q0=q, target=q), l, p, scheme, cap, length, gamma, tol)

    return jax.vmap(one)(problem.q0, lam0, par)
