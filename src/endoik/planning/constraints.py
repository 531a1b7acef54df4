"""Constraints as an extension of the end-point map (Janiak & Tchoń, 2011).

Janiak and Tchoń add to the control system one state per kind of constraint,
driven by the constraint violations (an exterior penalty)::

    z_c' = Σ max(0, g_c(q(t), u(t)))²,   z_c(0) = 0,

and ask the extended end point ``K̃(λ) = (k(q(T)), z(T))`` to equal
``(y_d, 0)``.  A feasible plan has ``z(T) = 0``.  Here ``g_c ≤ 0`` are

* input bounds ``low + μ ≤ u_i(t) ≤ high − μ``,
* state bounds (and derived quantities such as hitch angles), alike,
* footprint–obstacle clearances ``clearance(body, obstacle) ≥ margin``
  (:func:`~endoik.planning.geometry.clearance`, all obstacles at once by
  :func:`~endoik.planning.geometry.packed_clearances` on the packing the search's
  :class:`~endoik.planning.collision.Collider` reads too),

with small margins ``μ`` that keep the exterior penalty's solution (which sits
on the constraint boundary) strictly inside the true bounds.

:class:`Constraints` evaluates the violations on the integration grid (inputs on a
grid ``input_refine`` times finer; states too with ``between_points``, by cubic
Hermite interpolation of the grid's states and rates).  Two residual vectors are built from
them:

* :meth:`Constraints.extended_error` — Janiak & Tchoń's ``K̃(λ) − (y_d, 0)``
  with the three ``z_c(T)`` (inputs, states, collision), the integral by the
  trapezoidal rule on the grid;
* :meth:`Constraints.stacked_error` — the goal error stacked with the
  violations themselves, ``√(w h) max(0, g_c(t_j))``.  Its squared norm is the
  same penalty ``w ∫ Σ max(0, g)²``, but each violation keeps a row of its
  own, so a Gauss–Newton step sees where and how much each bound is broken,
  and the residual is linear (not quadratic) in the violation.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from .geometry import PackedObstacles, packed_clearances


@functools.lru_cache(maxsize=64)
def packed_of(obstacles: tuple) -> PackedObstacles:
    """The packing of a tuple of obstacles (made once per tuple)."""
    return PackedObstacles.of(obstacles)


def _hermite(q, f, h, refine: int):
    """States at ``refine`` times the grid's density by cubic Hermite interpolation of the
    grid's states ``q (N, n)`` and rates ``f = G(q)u (N, n)``: a bound broken between two
    grid points, where a state moves fast, is seen (the error is ``O(h⁴)``, as RK4's)."""
    s = (jnp.arange(refine) / refine)[:, None, None]
    h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
    h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
    a, b, fa, fb = q[:-1], q[1:], f[:-1], f[1:]
    inner = h00 * a + h10 * h * fa + h01 * b + h11 * h * fb  # (refine, N-1, n)
    inner = jnp.swapaxes(inner, 0, 1).reshape(-1, q.shape[1])
    return jnp.concatenate([inner, q[-1:]])


@dataclass(frozen=True)
class Constraints:
    """The constraints of a scene on a given problem grid.

    Parameters
    ----------
    vehicle : Vehicle
    obstacles : tuple
    bounds : tuple
        ``(name, (low, high))`` pairs over the vehicle's bound names (hashable,
        so that one scene's constraints compile once).
    margin : float
        Clearance kept from every obstacle in the plan (metres).
    weight : float
        Penalty weight ``w``.
    contacts : int
        Collision rows per grid point in the stacked residual: the largest violations (a
        body meets at most a few obstacles at once; the rest are zero rows that only cost
        time).
    bound_margin : float
        Fraction of each bound's width kept inside it.
    input_refine : int
        Inputs are checked on a grid this many times finer than the integrator's.
    between_points : bool
        State bounds also between grid points: each grid step's worst of ``input_refine``
        sub-samples, the states there by cubic Hermite interpolation.
    relax_length : float
        A relaxation ``ρ ≥ 0`` (the ``relax`` argument) widens every bound by
        ``ρ`` times its half-width and lets the footprint reach
        ``ρ · relax_length`` metres into the obstacles: ``ρ = 0`` is the scene.
    """

    vehicle: object
    obstacles: tuple
    bounds: tuple
    margin: float  # the scene's (Scene.margin): no second default here
    weight: float  # the planner's (PlannerSettings.weight)
    contacts: int  # the planner's (PlannerSettings.refine.contacts)
    bound_margin: float = 0.005
    input_refine: int = 4
    relax_length: float = 1.0
    between_points: bool = False

    def _split(self):
        s = self.vehicle.system
        inputs, states, derived, motion = [], [], [], []
        for name, (lo, hi) in self.bounds:
            mu = self.bound_margin * (hi - lo)
            if name in self.vehicle.motion_names:
                motion.append((self.vehicle.motion_names.index(name), lo + mu, hi - mu))
            elif name in s.input_names:
                inputs.append((s.input_names.index(name), lo + mu, hi - mu))
            elif name in s.state_names:
                states.append((s.state_names.index(name), lo + mu, hi - mu))
            else:
                derived.append((self.vehicle.derived_names.index(name), lo + mu, hi - mu))
        return inputs, states, derived, motion

    @staticmethod
    def _bound_violation(values, rows, relax):
        if not rows:
            return jnp.zeros(values.shape[:1] + (0,))
        idx = np.array([r[0] for r in rows])
        slack = relax * 0.5 * jnp.asarray([r[2] - r[1] for r in rows])
        lo = jnp.asarray([r[1] for r in rows]) - slack
        hi = jnp.asarray([r[2] for r in rows]) + slack
        x = values[:, idx]
        return jnp.concatenate([jnp.maximum(lo - x, 0.0), jnp.maximum(x - hi, 0.0)], axis=1)

    def violations(self, problem, lam, relax=0.0, near=None):
        """Violations on the grid: ``(inputs, states, collision)``, each ``(points, k)``, ≥ 0.

        Also returns the grid ``t`` and the states ``q`` on it.  With ``near`` (a
        :class:`~endoik.planning.geometry.NearPieces` of the grid's instants) each instant
        is measured against its own pieces and the half-planes only (the broad phase);
        without, against every obstacle.
        """
        integ = problem.integrator
        t, q, _ = integ.trajectory(problem.system, problem.basis, problem.q0, lam)
        fine = np.linspace(0.0, problem.basis.T, self.input_refine * (t.shape[0] - 1) + 1)
        u = problem.basis.matrix(fine) @ lam
        inputs, states, derived, motion = self._split()
        v_in = self._bound_violation(u, inputs, relax)
        r = self.input_refine if self.between_points else 1
        q_fine = q
        if r > 1:
            f = jax.vmap(problem.system.velocity)(q, u[:: self.input_refine])
            q_fine = _hermite(q, f, problem.basis.T / (t.shape[0] - 1), r)
        fine_v = jnp.concatenate(
            [
                self._bound_violation(q_fine, states, relax),
                self._bound_violation(self.vehicle.derived(q_fine), derived, relax),
            ],
            axis=1,
        )  # the worst of each grid step's sub-samples: one row per grid point, as before
        worst = jnp.max(fine_v[:-1].reshape(q.shape[0] - 1, r, fine_v.shape[1]), axis=1)
        v_st = jnp.concatenate(
            [
                jnp.concatenate([worst, fine_v[-1:]]),
                self._motion_violation(q, u[:: self.input_refine], motion, relax, problem.basis.T),
            ],
            axis=1,
        )
        margin = self.margin - relax * self.relax_length
        if near is None:
            clear = jax.vmap(self._clearances_jvp)(q)
        else:
            clear = jax.vmap(self._clearances_jvp)(q, near)
        v_col = jnp.maximum(margin - clear, 0.0)
        return t, q, (v_in, v_st, v_col)

    def _motion_violation(self, q, u, rows, relax, T):
        """Violations of the bounds on :attr:`Vehicle.motion_names` quantities on the grid."""
        if not rows:
            return jnp.zeros(q.shape[:1] + (0,))
        h = T / (q.shape[0] - 1)
        return self._bound_violation(self.vehicle.motion(q, u, h), rows, relax)

    def _clearances(self, q, near=None):
        """Every body's clearance from every obstacle (or from an instant's ``near`` pieces
        and the half-planes) at one state ``q``."""
        poses = self.vehicle.poses(q)
        packed = packed_of(self.obstacles)
        if near is not None:
            packed = near.packed(packed.planes)
        parts = [
            packed_clearances(body, poses[b], packed) for b, body in enumerate(self.vehicle.bodies)
        ]
        return jnp.concatenate(parts)

    def _clearances_jvp(self, q, near=None):
        """:meth:`_clearances` whose derivative is taken with respect to ``q`` once.

        The planner differentiates the residual in the direction of every
        coefficient of ``λ`` (one tangent each); here the clearances' Jacobian
        with respect to the few states is formed once per grid point and the
        tangents only multiply it, which is the same derivative at a fraction
        of the cost (the clearances dominate the cost of a step otherwise).
        The pieces ``near`` are data, not differentiated.
        """

        @jax.custom_jvp
        def f(x, pieces):
            return self._clearances(x, pieces)

        @f.defjvp
        def f_jvp(primals, tangents):
            (x, pieces), (dx, _) = primals, tangents
            value = self._clearances(x, pieces)
            return value, jax.jacfwd(lambda y: self._clearances(y, pieces))(x) @ dx

        return f(q, near)

    def goal_error(self, problem, q_final):
        return problem.system.output(q_final) - problem.target

    def stacked_error(
        self, problem, lam, weight=None, relax=0.0, reference=None, track=0.0, near=None
    ):
        """The goal error stacked with ``√(w h)``-weighted violations on the grid.

        With a ``reference`` ``(points, n)`` on the grid, the rows
        ``√(track h) (q(t_j) − q_ref(t_j))`` follow (a path to stay near while
        the weight ``track`` is not 0).
        """
        weight = self.weight if weight is None else weight
        t, q, (v_in, v_st, v_col) = self.violations(problem, lam, relax, near)
        h = problem.basis.T / (t.shape[0] - 1)
        w = jnp.sqrt(weight * h)
        win = jnp.sqrt(weight * h / self.input_refine)
        if v_col.shape[1] > self.contacts:  # the deepest few at each instant: every row of
            v_col = jax.lax.top_k(v_col, self.contacts)[0]  # a feasible plan is zero anyway
        rows = [
            self.goal_error(problem, q[-1]),
            win * v_in.ravel(),
            w * v_st.ravel(),
            w * v_col.ravel(),
        ]
        if reference is not None:
            rows.append(jnp.sqrt(track * h) * (q - reference).ravel())
        return jnp.concatenate(rows)

    def extended_error(self, problem, lam, weight=None, relax=0.0, near=None):
        """``K̃(λ) − (y_d, 0)`` with ``z_c(T) = w ∫ Σ max(0, g_c)² dt`` (Janiak & Tchoń)."""
        weight = self.weight if weight is None else weight
        t, q, parts = self.violations(problem, lam, relax, near)
        z = []
        for part in parts:
            pen = jnp.sum(part**2, axis=1)
            dt = problem.basis.T / (pen.shape[0] - 1)
            z.append(weight * dt * (jnp.sum(pen) - 0.5 * (pen[0] + pen[-1])))
        return jnp.concatenate([self.goal_error(problem, q[-1]), jnp.stack(z)])

    def effort_rows(self, problem, lam, smooth):
        """``√(s h) u_i(t_j)`` for the steering inputs, ``√(a / h) Δv_j`` and ``√(d h) v_j``
        for the drive speed on the inputs' grid, ``smooth = (s, a, d)``: their squared norm
        is ``s ∫ Σ u_i² dt + a ∫ (dv/dt)² dt + d ∫ v² dt``, the effort of :mod:`~.effort`
        and the drive's energy (which keeps the path from growing)."""
        steering, acceleration, drive = smooth[0], smooth[1], smooth[2]
        steps = getattr(problem.integrator, "steps", 100)
        fine = np.linspace(0.0, problem.basis.T, self.input_refine * steps + 1)
        u = problem.basis.matrix(fine) @ lam
        h = problem.basis.T / (len(fine) - 1)
        return jnp.concatenate(
            [
                jnp.sqrt(steering * h) * u[:, 1:].ravel(),
                jnp.sqrt(acceleration / h) * jnp.diff(u[:, 0]),
                jnp.sqrt(drive * h) * u[:, 0],
            ]
        )

    def goal_size(self, problem) -> int:
        return problem.system.n_outputs
