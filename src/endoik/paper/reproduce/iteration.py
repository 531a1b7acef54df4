"""The iteration (10) under the readings of :mod:`endoik.paper.reproduce.study`, as one jitted loop.

Everything a reading changes is *data* of the loop, so that many readings and
points run in one ``vmap`` and compile once per θ scheme:

* the integrator of (16) is the package's explicit Runge–Kutta step
  (:func:`~endoik.model.runge_kutta.rk_step`) with its tableau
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
from ...model.runge_kutta import CLASSICAL, EULER, TABLEAUS, Tableau, rk_step, rk_step_rolled
from ...solving.continuation import Direction, Move, continuation

SINGULAR_RCOND = 1e-13
"""As the solver's default: stop as ``singular`` below this reciprocal condition."""
MAX_THETA = 300.0
"""Each leg of a run stops at θ = 300 (three times the paper's largest count)."""

STAGES = 4
"""Every reading's scheme is padded to four stages (zero weights), so that all run in one vmap."""


def tableau(name: str) -> dict:
    """The reading's scheme for (16) as data: ``rk_c``, ``rk_a``, ``rk_b``, ``rk_divisor``."""
    arrays = TABLEAUS[name].as_arrays(STAGES)
    return {f"rk_{k}": v for k, v in arrays.items()}


def _endpoint(system, basis, q0, lam, par, length):
    """``q(T)`` of (16) by the reading's explicit RK scheme with ``par["n_steps"]`` steps."""
    h = basis.T / par["n_steps"]
    k = jnp.arange(length)
    hs = jnp.where(k < par["n_steps"], h, 0.0)
    ts = jnp.minimum(k * h, basis.T)
    scheme = Tableau.from_arrays({k: par[f"rk_{k}"] for k in ("c", "a", "b", "divisor")})
    # u at every stage of every step, computed at once: (length, 4, m).
    U = basis.controls(lam, ts[:, None] + scheme.c[None, :] * hs[:, None])

    def step(q, x):
        hk, Uk = x
        stage_inputs = [(Uk[i],) for i in range(STAGES)]
        return rk_step(system.velocity, q, hk, stage_inputs, scheme), None

    qT, _ = jax.lax.scan(step, q0, (hs, U))
    return qT


def _endpoint_and_jacobian(problem, lam, par, length):
    def K(lam_k):
        return problem.system.output(
            _endpoint(problem.system, problem.basis, problem.q0, lam_k, par, length)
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

    The package's continuation loop (:func:`~endoik.solving.continuation.continuation`)
    with the reading's end point, inverse and θ scheme.  A leg ends when the
    1-norm error, the largest of the three norms tried, is below ``tol``; the
    count for each norm is read off the error history.  One Euler step uses
    the end point and Jacobian at ``λ_k`` (computed at the end of the
    previous step); an RK4 step in θ adds three stages, evaluated in one
    ``lax.scan``.
    """
    basis = problem.basis
    aug = _scaling(basis, par["eps"])
    legs = par["legs"]

    def evaluate(lam):
        return _endpoint_and_jacobian(problem, lam, par, length)

    def direction(lam, y, J, e):
        X, rcond, X_lib = _inverse(problem, lam, J, par)
        return Direction(X @ e, rcond, X_lib)

    def stage(point, target):
        y, J = evaluate(point)
        X, rcond, _ = _inverse(problem, point, J, par)
        return -gamma * (X @ (y - target)), rcond

    def step(lam, d, e, target):
        k1, h = -gamma * d.direction, par["dtheta"]
        if scheme == "euler":
            return Move(rk_step(lambda _: k1, lam, h, tableau=EULER), 0, jnp.inf)
        lam_new, rcs = rk_step_rolled(lambda x: stage(x, target), lam, h, k1, CLASSICAL)
        return Move(lam_new, 3, jnp.min(rcs))

    y0, J0 = evaluate(lam0)
    last_is_home = par["home_last"] & (jnp.arange(par["waypoints"].shape[0]) == legs - 1)
    targets = jnp.where(last_is_home[:, None], y0[None], par["waypoints"])
    extra = _records(basis, lam0, y0 - targets[0], par, cap)
    return continuation(
        evaluate,
        direction,
        step,
        lam0,
        targets,
        tol=tol,
        max_iter=jnp.ceil(MAX_THETA * legs / par["dtheta"]).astype(jnp.int32),
        singular_rcond=SINGULAR_RCOND,
        legs=legs,
        order=1,
        start=(y0, J0),
        extra=extra,
        monitor=partial(_monitor, basis, aug, par, cap),
    )


def _records(basis, lam0, e0, par, cap) -> dict:
    """The entries :func:`_monitor` keeps in the loop's state, at their initial values."""
    return dict(
        h0=augmenting_map(basis, lam0, par["eps"], par["alpha"]),
        h_drift=jnp.asarray(0.0),
        residuals=jnp.zeros(2),
        scales=jnp.zeros(2),
        e_hist=jnp.full((cap + 1, e0.shape[0]), jnp.nan).at[0].set(e0),
        lam10=jnp.full((cap + 1,), jnp.nan).at[0].set(lam0[0]),
    )


def _monitor(basis, aug, par, cap, before, after, d, target):
    """What the study keeps along a run: residuals of (14), (15) and their scales, H drift,
    the error and λ10 histories."""
    lam, J, X_lib = before["lam"], before["J"], d.info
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
    H = augmenting_map(basis, after["lam"], par["eps"], par["alpha"])
    h0 = before["h0"]
    drift = jnp.max(jnp.abs(H - h0) / jnp.maximum(jnp.abs(h0), 1e-300))
    slot = jnp.minimum(after["k"], cap)
    moved = after["k"] > before["k"]
    keep = partial(jnp.where, moved)
    return dict(
        h_drift=keep(jnp.maximum(before["h_drift"], drift), before["h_drift"]),
        residuals=jnp.maximum(before["residuals"], residuals),
        scales=jnp.maximum(before["scales"], scales),
        e_hist=keep(before["e_hist"].at[slot].set(after["y"] - target), before["e_hist"]),
        lam10=keep(before["lam10"].at[slot].set(after["lam"][0]), before["lam10"]),
    )


@partial(jax.jit, static_argnums=(1, 2))
def run_batch(problem, scheme, sizes, lam0, par, gamma, tol):
    """``vmap`` of :func:`iterate` over ``problem.q0``, ``lam0`` and ``par`` (batched)."""
    cap, length = sizes

    def one(q, lam_k, p):
        return iterate(problem.replace(q0=q, target=q), lam_k, p, scheme, cap, length, gamma, tol)

    return jax.vmap(one)(problem.q0, lam0, par)
