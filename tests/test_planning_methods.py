"""The planner's iterations and fallbacks, checked from outside.

* the Levenberg–Marquardt loop (``methods.iterate``, ``"stacked"``) on fits whose
  minimiser is known: a linear one in closed form, a nonlinear one with zero residual;
* the ``"penalty"`` method (Janiak & Tchoń's extended error) on a unicycle whose first
  guess drives through an obstacle;
* the local planner's relaxation continuation, the global planner's fallback
  candidates and its refinement, through ``plan_local`` and ``endoik.plan``.

Every plan is re-integrated here by SciPy from its coefficients, with the controls
and the unicycle's equations written here, and its goal, bounds and clearances
measured on that trajectory.
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
import pytest
import shapely
from replay import replay
from scipy.integrate import solve_ivp

import endoik as ek
from endoik.planning import local
from endoik.planning.constraints import Constraints
from endoik.planning.geometry import Discs
from endoik.planning.methods import REACHED, STALLED, iterate
from endoik.planning.search import SearchSettings
from endoik.planning.vehicles import SystemVehicle

RADIUS = 0.3
"""The unicycle's disc in every scene here."""


def fourier_controls(harmonics, T, lam):
    """``u(t)`` of eq. (27): per input ``1, sin ωt, cos ωt, …, sin hωt, cos hωt``."""
    lam = np.asarray(lam, dtype=float)
    w = 2.0 * np.pi / T

    def u(t):
        t = np.asarray(t, dtype=float)
        out, o = [], 0
        for h in harmonics:
            cols = [np.ones_like(t)]
            for k in range(1, h + 1):
                cols += [np.sin(k * w * t), np.cos(k * w * t)]
            out.append(np.stack(cols, axis=-1) @ lam[o : o + 1 + 2 * h])
            o += 1 + 2 * h
        assert o == lam.size
        return np.stack(out, axis=-1)

    return u


def unicycle_run(u, T, q0=(0.0, 0.0, 0.0), samples=3001):
    """``(t, q, u)``: ``x' = v cos θ, y' = v sin θ, θ' = ω`` by DOP853 on a dense grid."""

    def rhs(t, q):
        v, w = u(t)
        return [v * np.cos(q[2]), v * np.sin(q[2]), w]

    t = np.linspace(0.0, T, samples)
    sol = solve_ivp(rhs, (0.0, T), q0, t_eval=t, method="DOP853", rtol=1e-11, atol=1e-12)
    assert sol.success
    return t, sol.y.T, u(t)


def disc_clearance(q, obstacles):
    """The smallest distance from the disc at each of the states ``q`` to the obstacles given
    as scene tables (circles, boxes without angle, half-planes): negative when it overlaps."""
    worst = np.inf
    for o in obstacles:
        if o["type"] == "circle":
            d = np.linalg.norm(q[:, :2] - o["center"], axis=1) - o["radius"]
        elif o["type"] == "box":
            (cx, cy), (L, W) = o["center"], o["size"]
            box = shapely.box(cx - L / 2, cy - W / 2, cx + L / 2, cy + W / 2)
            d = shapely.distance(shapely.points(q[:, :2]), box)
            d = np.where(shapely.contains_xy(box, q[:, 0], q[:, 1]), -1.0, d)
        else:
            n = np.asarray(o["normal"], dtype=float)
            d = q[:, :2] @ n - o["offset"]
        worst = min(worst, float(np.min(d)))
    return worst - RADIUS


def unicycle_scene(obstacles, bounds=None, **keys):
    data = dict(
        system="unicycle",
        start=[0.0, 0.0, 0.0],
        goal=[4.0, 0.0, 0.0],
        footprint=dict(radius=RADIUS),
        bounds=bounds or dict(v=[-2.0, 2.0], omega=[-1.5, 1.5]),
        obstacles=obstacles,
        **keys,
    )
    return ek.Scene.from_dict(data)


def assert_within_bounds(names, signals, bounds, slack=1e-6):
    for name, (lo, hi) in bounds.items():
        x = signals[:, names.index(name)]
        assert lo - slack <= x.min() and x.max() <= hi + slack, name


# -- the Levenberg–Marquardt loop on fits with a known minimiser --------------------------------


@pytest.mark.parametrize("rows", [3, 40])
def test_the_damped_step_is_the_core_damped_inverse_for_wide_and_tall_jacobians(rows):
    """``−(JᵀJ + μM)⁻¹Jᵀe = −M⁻¹Jᵀ(JM⁻¹Jᵀ + μI)⁻¹e`` (push-through), on a Legendre basis whose
    Gram matrix is not the identity; the right-hand side is formed here with NumPy."""
    from endoik.planning.methods import damped_step

    basis = ek.LegendreBasis((3, 3), 2.0)
    system = ek.ControlSystem.from_functions(
        lambda q: jnp.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]]) + 0.0 * q[0], n_states=3
    )
    problem = ek.Problem.create(system, np.zeros(3), np.ones(3), basis=basis)
    rng = np.random.default_rng(rows)
    p = basis.size
    J, e, mu = rng.normal(size=(rows, p)), rng.normal(size=rows), 0.37
    M = np.asarray(basis.gram())
    assert not np.allclose(M, np.eye(p))  # the metric matters
    Minv = np.linalg.inv(M)
    expected = -Minv @ J.T @ np.linalg.solve(J @ Minv @ J.T + mu * np.eye(rows), e)
    got = damped_step(problem, jnp.zeros(p), jnp.asarray(J), jnp.asarray(e), mu, jnp.asarray(M))
    np.testing.assert_allclose(np.asarray(got), expected, rtol=1e-10, atol=1e-12)


def test_levenberg_marquardt_finds_the_closed_form_minimiser_of_a_linear_fit():
    """``q' = (u1, u2, 0)`` with Fourier controls: the states on the grid are linear in λ,
    ``q_i(t) = q0_i + λ_i0 t + λ_i1 (1 − cos ωt)/ω + λ_i2 sin(ωt)/ω``, so following a
    reference it cannot follow (a parabola, an exponential, a heading it never turns to) is a
    linear least-squares problem.  Its minimiser is computed here in closed form; the goal
    is put where that minimiser ends, so the minimiser of the whole residual is the same
    whatever the rows' weights."""
    T, N = 2.0, 100
    G = jnp.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]])
    system = ek.ControlSystem.from_functions(lambda q: G + 0.0 * q[0], n_states=3)
    vehicle = SystemVehicle(system, (Discs(RADIUS),), pose=tuple(system.state_names))
    cons = Constraints(vehicle, (), (), margin=0.0, weight=1.0, contacts=4)  # no bound, no obstacle

    t = np.linspace(0.0, T, N + 1)  # the RK4 grid
    w = 2.0 * np.pi / T
    reference = np.stack([0.5 * t**2, 0.2 * np.exp(t), np.full_like(t, 0.3)], axis=1)
    q0 = np.array([0.1, -0.2, 0.0])
    A = np.stack([t, (1.0 - np.cos(w * t)) / w, np.sin(w * t) / w], axis=1)
    fits = [np.linalg.lstsq(A, reference[:, i] - q0[i], rcond=None)[0] for i in range(2)]
    lam_star = np.concatenate(fits)
    goal = q0 + T * np.array([lam_star[0], lam_star[3], 0.0])  # sin and cos integrate to 0
    left = np.linalg.norm(A @ fits[0] + q0[0] - reference[:, 0])
    assert left > 0.05  # a fit with a residual, not an interpolation

    basis = ek.FourierBasis((1, 1), T)
    problem = ek.Problem.create(system, q0, goal, basis=basis, integrator=ek.RK4(N))
    out = iterate(problem, cons, np.zeros(6), "stacked", 0.0, 300, reference=reference, track=1.0)
    assert int(out.code) == STALLED and int(out.iterations) < 300  # no step lowers ‖e‖² more
    # RK4 integrates sin and cos on the grid to O(h⁴): the minimiser to about 1e-8.
    np.testing.assert_allclose(out.lam, lam_star, rtol=0, atol=1e-7)
    assert float(out.goal) < 1e-7


def test_levenberg_marquardt_recovers_the_controls_that_traced_a_unicycle_path():
    """A nonlinear fit with zero residual: the reference is the path of known controls
    ``λ*`` (integrated here by SciPy) and the goal its end; from a start far from ``λ*`` the
    loop must come back to it (the minimiser is unique: with ``v > 0`` the path gives the
    speed and the turning rate)."""
    T, N, h = 5.0, 200, (2, 2)
    scene = unicycle_scene([], T=T)
    lam_star = np.array([1.0, 0.2, -0.1, 0.05, 0.0, 0.3, -0.4, 0.1, 0.2, -0.1])
    u = fourier_controls(h, T, lam_star)
    t, q, _ = unicycle_run(u, T, samples=N + 1)
    assert np.all(u(np.linspace(0.0, T, 1001))[:, 0] > 0.2)

    problem = ek.Problem.create(
        scene.vehicle.system, q[0], q[-1], basis=ek.FourierBasis(h, T), integrator=ek.RK4(N)
    )
    cons = Constraints(scene.vehicle, (), (), margin=0.0, weight=1.0, contacts=4)
    lam0 = lam_star + 0.15 * np.random.default_rng(4).standard_normal(lam_star.size)
    out = iterate(problem, cons, lam0, "stacked", 0.0, 300, reference=q, track=1.0)
    assert int(out.code) == STALLED
    np.testing.assert_allclose(out.lam, lam_star, rtol=0, atol=1e-6)
    assert np.abs(lam0 - lam_star).max() > 0.1  # it did have to move


# -- the penalty method -------------------------------------------------------------------------


def test_penalty_method_clears_the_obstacle_and_reaches_the_goal():
    """From the straight drive through a disc obstacle, Janiak & Tchoń's extended error is
    driven to ``(0, 0)``; the re-integrated plan reaches the goal, keeps clear of the disc
    and within the input bounds."""
    obstacles = [dict(type="circle", center=[2.0, 0.1], radius=0.6)]
    bounds = dict(v=[-2.0, 2.0], omega=[-1.5, 1.5])
    T, h = 6.0, (3, 3)
    scene = unicycle_scene(obstacles, bounds, T=T)
    basis = ek.FourierBasis(h, T)
    problem = local.make_problem(scene, basis)
    cons = local.constraints_of(scene)
    lam0 = np.zeros(basis.size)
    lam0[0] = 4.0 / T  # straight ahead at the speed that ends at the goal

    _, q, _ = unicycle_run(fourier_controls(h, T, lam0), T)
    assert np.linalg.norm(q[-1] - scene.goal) < 1e-9  # the guess reaches the goal ...
    assert disc_clearance(q, obstacles) < -0.5  # ... through the obstacle

    out = iterate(problem, cons, lam0, "penalty", 1e-4, 300)
    assert int(out.code) == REACHED
    assert float(out.goal) < 1e-4 and float(out.violation) < 1e-9

    t, q, u = unicycle_run(fourier_controls(h, T, out.lam), T)
    assert np.linalg.norm(q[-1] - scene.goal) < 1e-5
    assert disc_clearance(q, obstacles) > 0.5 * scene.margin  # the margin, less the grid's error
    assert_within_bounds(("v", "omega"), u, bounds)


# -- the local planner's relaxation -------------------------------------------------------------

TWO_DISCS = [
    dict(type="circle", center=[1.5, 0.0], radius=0.5),
    dict(type="circle", center=[2.5, 0.4], radius=0.5),
]


def test_the_relaxation_continuation_plans_what_the_direct_run_cannot():
    """Two discs across the straight drive: the run on the scene itself from the local
    planner's guess stops short; the continuation (bounds widened and the obstacles let
    in, then tightened stage by stage) gives a plan, which the re-integration confirms."""
    bounds = dict(v=[-2.0, 2.0], omega=[-1.5, 1.5])
    scene = unicycle_scene(TWO_DISCS, bounds, T=8.0)
    max_iter = 300

    direct = local.plan_local(scene, "stacked", max_iter, continuation=False)
    assert direct.status != ek.Status.CONVERGED
    assert direct.iterations <= max_iter
    h, T = direct.basis.harmonics, direct.basis.T
    _, q, _ = unicycle_run(fourier_controls(h, T, direct.lam), T)
    miss = np.linalg.norm(q[-1] - scene.goal)
    assert miss > scene.tol or disc_clearance(q, TWO_DISCS) < 0.0  # a real failure

    result = ek.plan(scene, ek.PlannerSettings(method="local", max_iter=max_iter))
    assert result.success, result.message
    assert result.iterations > max_iter  # more than the direct run: the continuation ran
    report = result.to_dict()
    assert report["basis"] == dict(kind="fourier", harmonics=list(h), T=T, rest=False)
    t, q, u = unicycle_run(fourier_controls(h, T, report["lam"]), T)
    assert np.linalg.norm(q[-1] - scene.goal) < scene.tol
    assert disc_clearance(q, TWO_DISCS) >= 0.0
    assert_within_bounds(("v", "omega"), u, bounds)


# -- the global planner: fallback candidates and refinement -------------------------------------

GAP = 1.0
"""Width of the door in the wall below."""

DOOR = [
    dict(type="box", center=[2.0, (1.5 + GAP / 2) / 2], size=[0.2, 1.5 - GAP / 2]),
    dict(type="box", center=[2.0, -(1.5 + GAP / 2) / 2], size=[0.2, 1.5 - GAP / 2]),
    dict(type="halfplane", normal=[0.0, 1.0], offset=-1.5),
    dict(type="halfplane", normal=[0.0, -1.0], offset=-1.5),
    dict(type="halfplane", normal=[1.0, 0.0], offset=-1.0),
    dict(type="halfplane", normal=[-1.0, 0.0], offset=-5.0),
]


def replayed(result):
    """The plan of ``result`` re-integrated by ``replay`` (its segment basis's formula)."""
    report = result.to_dict()
    assert report["basis"]["kind"] == "segments"
    return replay(report, "unicycle", {})


def test_a_later_candidate_with_less_clearance_takes_the_door_the_first_cannot():
    """The first candidate's clearance (0.25 m) does not fit the disc through the door
    (0.5 m from its middle to either side, 0.3 m of disc); its search fails.  With one
    candidate the planner gives up; with the fallbacks a later candidate, with less
    clearance, takes the door, and the re-integrated plan passes it."""
    scene = unicycle_scene(DOOR, dict(v=[-1.5, 1.5], omega=[-1.5, 1.5]), rest=True)
    S = SearchSettings.for_scene(2 * RADIUS, 2 * RADIUS, RADIUS, margin=0.25)
    assert RADIUS + S.margin > GAP / 2

    first = ek.plan(scene, ek.PlannerSettings(search=S, candidates=1, time_limit=3.0))
    assert not first.success and first.lam is None
    assert first.search["margin"] == S.margin and first.search["outcome"] != "found"

    result = ek.plan(scene, ek.PlannerSettings(search=S, candidates=4, time_limit=20.0))
    assert result.success, result.message
    assert result.search["outcome"] == "found"
    assert RADIUS + result.search["margin"] <= GAP / 2 < RADIUS + S.margin

    t, q, u = replayed(result)
    assert np.linalg.norm(q[-1] - scene.goal) < scene.tol
    assert disc_clearance(q, DOOR) >= 0.0
    crossing = np.argmin(np.abs(q[:, 0] - 2.0))
    assert abs(q[crossing, 1]) < GAP / 2 - RADIUS  # through the door
    assert np.allclose(u[[0, -1]], 0.0, atol=1e-9)  # rest to rest


def test_the_refinement_holds_a_state_bound_the_front_end_ignores():
    """The front end keeps the footprint clear of the obstacles but knows nothing of a
    bound on the heading: its path round the disc turns past it.  The refinement (and the
    check) hold it: the re-integrated plan stays within ``|θ| ≤ 0.6``."""
    obstacles = [
        dict(type="circle", center=[2.0, 0.0], radius=0.4),
        dict(type="halfplane", normal=[0.0, 1.0], offset=-1.5),
        dict(type="halfplane", normal=[0.0, -1.0], offset=-1.5),
    ]
    bounds = dict(v=[-1.5, 1.5], omega=[-1.5, 1.5], theta=[-0.6, 0.6])
    scene = unicycle_scene(obstacles, bounds, rest=True)
    result = ek.plan(scene)
    assert result.success, result.message
    assert np.abs(result.path.poses[:, 2]).max() > 0.6 + 0.1  # the front end's path breaks it

    t, q, u = replayed(result)
    assert np.linalg.norm(q[-1] - scene.goal) < scene.tol
    assert disc_clearance(q, obstacles) >= 0.0
    assert_within_bounds(("x", "y", "theta"), q, dict(theta=bounds["theta"]))
    assert_within_bounds(("v", "omega"), u, dict(v=bounds["v"], omega=bounds["omega"]))


@pytest.mark.parametrize("settings", [dict(max_iter=0), dict(candidates=0), dict(method="x")])
def test_bad_planner_settings_are_refused(settings):
    with pytest.raises(ek.InputError):
        ek.PlannerSettings(**settings)
