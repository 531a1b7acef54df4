"""OMPL on a planning scene, judged by endoik's checker.

Two peers, from the scene's start:

* :func:`ompl_control_plan`: a kinodynamic planner of ``ompl.control`` (RRT by
  default) on the scene's own ODE;
* :func:`ompl_reeds_shepp_plan`, car scenes only: a geometric planner of
  ``ompl.geometric`` (AORRTC by default) on Reeds–Shepp curves, whose path is
  turned into the car's controls.

**Control planner.**  The state space is a bounded ``R^n`` of the scene's
state (headings not wrapped, so OMPL's distance is the checker's goal error
``‖q(T) − y_d‖``): ``x, y`` in a box around the obstacles, start and goal
(5 m of room, cut by axis-aligned half-planes), headings within ``π`` of the
start's and the goal's, every state bound (steering ``φ``) as a bound of the
space.  The controls are the scene's inputs within their bounds, each held for
1 to ``max_steps`` steps of ``step`` seconds; the propagator is one RK4 step
per propagation step of the equations of ``casadi_plan``.  A state is valid
when it is within the bounds (the hitch angle too) and every body keeps the
scene's ``margin`` from every obstacle (:func:`validity`).  The goal is
``ob.GoalState`` at the scene's goal; its threshold starts at ``radius`` and
shrinks by ``shrink`` each time OMPL solves it exactly, down to the scene's
``tol``, while the time limit lasts (the planner keeps its tree).  The path
kept is the one closest to the goal; ``goal_radius`` is the smallest region
solved exactly (``None``: none).  OMPL 2.0.1's Python bindings cannot
construct ``SST`` or ``PDST``; of ``RRT``, ``KPIECE1`` and ``EST``, RRT
reaches closest.

**Reeds–Shepp.**  The turning radius is the steering bound's; the segments of
each curve of the path are recovered (:func:`rs_segments`) and driven at the
speed bound with the steering held, the wheels turned at the bound rate ``w``
between segments with the car at a standstill (:func:`car_controls`), so
``φ`` stays continuous and every bound holds.

**Judging.**  OMPL's path lasts ``duration`` seconds, not the scene's ``T``.
The system is driftless, so the controls are time-scaled onto ``[0, T]``:
``ũ(s) = (d/T) u(s d/T)`` drives along the same path.  When ``d ≤ T`` the
scaled controls keep their bounds; when ``d > T`` they exceed them by the
factor ``d/T`` and the checker says so (if the goal is reached,
``status_at_duration`` is the verdict on the unscaled controls over
``[0, d]``).  The scene's rest-to-rest condition is not imposed (the checker
does not judge it).  The controls, held on intervals (:class:`Intervals`), are
re-integrated with DOP853 and judged by
:func:`endoik.planning.checker.check`, as endoik's plans are; the
checker integrates one interval at a time (the basis's ``breakpoints``).
``error_piecewise`` is the goal error of this module's own integration, one
interval at a time, as a cross-check.
"""

from __future__ import annotations

import math
import time

import numpy as np

from endoik.model.bases import Basis


class Intervals(Basis):
    """Zero-order hold on consecutive intervals of the given ``durations`` (each input)."""

    def __init__(self, n_inputs: int, durations):
        d = np.asarray(durations, dtype=float)
        object.__setattr__(self, "sizes", (len(d),) * n_inputs)
        object.__setattr__(self, "T", float(d.sum()))
        object.__setattr__(self, "durations", d)
        object.__setattr__(self, "edges", np.concatenate([[0.0], np.cumsum(d)]))
        self.__post_init__()

    def functions(self, t, count):
        t = np.asarray(t, dtype=float)
        k = np.clip(np.searchsorted(self.edges, t, side="right") - 1, 0, len(self.durations) - 1)
        return (k[..., None] == np.arange(count)).astype(float)

    def function_norms_squared(self, count):
        return self.durations[:count].copy()

    @property
    def breakpoints(self):
        """Where the controls switch: the checker integrates between them."""
        return self.edges[1:-1]


def piecewise_error(scene, durations, controls) -> float:
    """The goal error with the integration restarted at every switch of the controls.

    DOP853 over one interval at a time (``rtol = atol = 1e-10``), so that no
    interval is stepped over; the checker integrates across the switches.
    """
    from scipy.integrate import solve_ivp

    f = vector_field(scene.vehicle)
    q = np.asarray(scene.start, dtype=float)
    for h, u in zip(durations, controls, strict=True):
        sol = solve_ivp(
            lambda t, x, u=u: f(x, u), (0.0, h), q, method="DOP853", rtol=1e-10, atol=1e-10
        )
        q = sol.y[:, -1]
    return float(np.linalg.norm(q - np.asarray(scene.goal)))


def judge(scene, durations, controls, steps: int) -> dict:
    """Check controls held for ``durations`` (rows of ``controls``), time-scaled onto ``[0, T]``."""
    from endoik.planning.checker import check

    durations = np.asarray(durations, dtype=float)
    controls = np.asarray(controls, dtype=float)
    m = controls.shape[1]
    d = float(durations.sum())
    scale = d / scene.T
    c = check(scene, Intervals(m, durations / scale), (controls * scale).T.reshape(-1), steps)
    out = c.summary() | dict(
        duration=d, error_piecewise=piecewise_error(scene, durations, controls)
    )
    if d > scene.T and c.verdict == "infeasible":
        native = check(scene, Intervals(m, durations), controls.T.reshape(-1), steps)
        out["status_at_duration"] = native.verdict
        out["worst_at_duration"] = native.worst
    return out


def vector_field(vehicle):
    """``f(q, u)`` of the scene's vehicle in plain floats (the equations of ``casadi_plan``)."""
    if vehicle.name == "unicycle":
        return lambda q, u: (u[0] * math.cos(q[2]), u[0] * math.sin(q[2]), u[1])
    wheelbase = vehicle.parameters["wheelbase"]
    d = vehicle.parameters.get("hitch_length")

    def f(q, u):
        v = u[0] * math.cos(q[3])
        out = [v * math.cos(q[2]), v * math.sin(q[2]), u[0] * math.sin(q[3]) / wheelbase, u[1]]
        if d is not None:
            out.append(v * math.sin(q[2] - q[4]) / d)
        return out

    return f


def rk4(f, q, u, h):
    """One classical Runge–Kutta step of ``q' = f(q, u)`` with ``u`` held."""
    k1 = f(q, u)
    k2 = f([a + 0.5 * h * b for a, b in zip(q, k1, strict=True)], u)
    k3 = f([a + 0.5 * h * b for a, b in zip(q, k2, strict=True)], u)
    k4 = f([a + h * b for a, b in zip(q, k3, strict=True)], u)
    return [
        a + h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
        for a, b1, b2, b3, b4 in zip(q, k1, k2, k3, k4, strict=True)
    ]


def state_box(scene, room: float = 5.0):
    """Lower and upper bounds of the state for OMPL's space (see the module docstring)."""
    from endoik.planning.region import scene_region

    s = scene.vehicle.system
    lo, hi = scene_region(scene, room)
    lows, highs = list(lo), list(hi)
    ends = np.stack([scene.start, scene.goal])
    for i, name in enumerate(s.state_names[2:], start=2):
        if name in scene.bounds:
            a, b = scene.bounds[name]
        else:
            a, b = ends[:, i].min() - math.pi, ends[:, i].max() + math.pi
        lows.append(a)
        highs.append(b)
    return np.asarray(lows), np.asarray(highs)


def _rect_gap(corners, axes, poly, normals):
    """The widest separation of two convex polygons along their edge normals (SAT).

    Negative when they overlap; otherwise a lower bound of their distance.
    """
    gap = -math.inf
    for a, b in axes + normals:
        pa = [a * x + b * y for x, y in corners]
        pb = [a * x + b * y for x, y in poly]
        gap = max(gap, min(pb) - max(pa), min(pa) - max(pb))
    return gap


def validity(scene, margin: float, box=None):
    """``valid(q)``: ``q`` within ``box`` (:func:`state_box`'s) and the bounds, ``margin`` clear.

    A body is clear of an obstacle when its bounding circle is; else when a
    cheap exact or conservative test says so (a rectangle's deepest corner for
    a half-plane, its signed distance to a disc's centre, the separating-axis
    gap for a polygon, as in :mod:`endoik.planning.geometry`); in the
    band where that test cannot decide, the exact
    :func:`~endoik.planning.geometry.obstacle_clearance` does.
    """
    from endoik.planning.geometry import (
        Circle,
        HalfPlane,
        Rectangle,
        obstacle_clearance,
        polygon_halfplanes,
    )
    from endoik.planning.vehicles import body_polygons

    veh = scene.vehicle
    lows, highs = state_box(scene) if box is None else box
    hitch = scene.bounds.get("hitch1")
    d = veh.parameters.get("hitch_length")
    parts = []  # (body index, local centre, bounding radius, rectangle or None), as body_polygons
    for i, body in enumerate(veh.bodies):
        if isinstance(body, Rectangle):
            c = (0.5 * body.length - body.rear_overhang, 0.0)
            box_ = (c[0], 0.5 * body.length, 0.5 * body.width, body.corners_local().tolist())
            parts.append((i, c, 0.5 * math.hypot(body.length, body.width), box_))
        else:
            parts += [(i, tuple(c), body.radius, None) for c in body.centers]
    obstacles = []  # (obstacle, kind, data)
    for o in scene.obstacles:
        if isinstance(o, Circle):
            obstacles.append((o, "circle", (o.center, o.radius)))
        elif isinstance(o, HalfPlane):
            obstacles.append((o, "plane", (*o.normal, o.offset)))
        else:
            N, b = polygon_halfplanes(o.array)
            obstacles.append((o, "polygon", (N.tolist(), b.tolist(), o.array.tolist())))

    def gap_of(kind, data, x, y, c, s, px, py, r, rect):
        """A lower bound of the clearance, and whether one below ``margin`` is sure."""
        if kind == "circle":
            (ox, oy), radius = data
            if rect is None:
                return math.hypot(px - ox, py - oy) - radius - r, True
            mid, hl, hw, _ = rect
            u, w = c * (ox - x) + s * (oy - y), -s * (ox - x) + c * (oy - y)
            dx, dy = abs(u - mid) - hl, abs(w) - hw
            out = math.hypot(max(dx, 0.0), max(dy, 0.0)) + min(max(dx, dy), 0.0)
            return out - radius, True
        if kind == "plane":
            a, b, e = data
            if rect is None:
                return a * px + b * py - e - r, True
            corners = [(x + c * u - s * w, y + s * u + c * w) for u, w in rect[3]]
            return min(a * u + b * w - e for u, w in corners), True
        N, b, poly = data
        edge = max(n0 * px + n1 * py - bb for (n0, n1), bb in zip(N, b, strict=True))
        if rect is None or edge - r >= margin:
            return edge - r, edge < 0.0  # a disc's centre inside the polygon
        pts = [(x + c * u - s * w, y + s * u + c * w) for u, w in rect[3]]
        gap = _rect_gap(pts, [(c, s), (-s, c)], poly, N)
        return gap, gap < 0.0

    def valid(q) -> bool:
        if any(x < a or x > b for x, a, b in zip(q, lows, highs, strict=True)):
            return False
        poses = [(q[0], q[1], q[2])]
        if d is not None:
            if not hitch[0] <= q[2] - q[4] <= hitch[1]:
                return False
            poses.append((q[0] - d * math.cos(q[4]), q[1] - d * math.sin(q[4]), q[4]))
        polys = None
        for k, (i, (cx, cy), r, rect) in enumerate(parts):
            x, y, th = poses[i]
            c, s = math.cos(th), math.sin(th)
            px, py = x + c * cx - s * cy, y + s * cx + c * cy
            for o, kind, data in obstacles:
                gap, sure = gap_of(kind, data, x, y, c, s, px, py, r, rect)
                if gap >= margin:
                    continue
                if sure:
                    return False
                if polys is None:
                    polys = body_polygons(veh, np.asarray(q, dtype=float))
                if obstacle_clearance(polys[k], o) < margin:
                    return False
        return True

    return valid


def ompl_control_plan(
    scene,
    planner: str = "RRT",
    time_limit: float = 20.0,
    step: float = 0.05,
    max_steps: int = 40,
    radius: float = 1.0,
    shrink: float = 0.5,
    seed: int = 1,
) -> dict:
    """Plan ``scene`` from its start with an OMPL control planner; the checker's verdict and more.

    Parameters
    ----------
    scene : Scene
    planner : str
        ``RRT``, ``KPIECE1`` or ``EST`` (``ompl.control``).
    time_limit : float
        Seconds of planning in all (every goal region together).
    step, max_steps : float, int
        The propagation step and the longest a control is held (in steps).
    radius, shrink : float
        The first goal region's radius and its factor after each exact solution.
    seed : int
        OMPL's random seed.

    Returns
    -------
    dict
        ``status`` (the checker's verdict), ``worst``, ``seconds`` (OMPL's),
        ``error`` (goal error), ``path_length``, ``reversals``,
        ``min_clearance``, ``duration``, ``error_piecewise`` (see the module
        docstring) and OMPL's ``planner``, ``exact``, ``goal_radius``,
        ``goal_radius_tried``, ``ompl_error`` (its own goal distance),
        ``time_limit``, ``controls`` (how many intervals).
    """
    import ompl.base as ob
    import ompl.control as oc
    import ompl.util as ou

    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(seed)
    s = scene.vehicle.system
    n, m = s.n_states, s.n_inputs
    goal = np.asarray(scene.goal, dtype=float)
    lows, highs = state_box(scene)
    space = ob.RealVectorStateSpace(n)
    sb = ob.RealVectorBounds(n)
    for i in range(n):
        sb.setLow(i, float(lows[i]))
        sb.setHigh(i, float(highs[i]))
    space.setBounds(sb)
    space.registerDefaultProjection(ob.RealVectorOrthogonalProjectionEvaluator(space, [0, 1]))
    cspace = oc.RealVectorControlSpace(space, m)
    cb = ob.RealVectorBounds(m)
    for j, name in enumerate(s.input_names):
        lo, hi = scene.bounds[name]
        cb.setLow(j, lo)
        cb.setHigh(j, hi)
    cspace.setBounds(cb)

    f = vector_field(scene.vehicle)
    valid = validity(scene, scene.margin)

    def propagate(start, control, duration, result):
        q = rk4(f, [start[i] for i in range(n)], (control[0], control[1]), duration)
        for i in range(n):
            result[i] = q[i]

    si = oc.SpaceInformation(space, cspace)
    si.setStatePropagator(propagate)
    si.setStateValidityChecker(lambda st: valid([st[i] for i in range(n)]))
    si.setPropagationStepSize(step)
    si.setMinMaxControlDuration(1, max_steps)
    si.setup()
    start, target = si.allocState(), si.allocState()
    for i in range(n):
        start[i], target[i] = float(scene.start[i]), float(goal[i])
    region = ob.GoalState(si)
    region.setState(target)
    pdef = ob.ProblemDefinition(si)
    pdef.addStartState(start)
    pdef.setGoal(region)
    algo = getattr(oc, planner)(si)
    algo.setProblemDefinition(pdef)
    algo.setup()

    best, solved, r = None, None, radius
    t0 = time.perf_counter()
    while (left := time_limit - (time.perf_counter() - t0)) > 0:
        region.setThreshold(r)
        algo.solve(ob.timedPlannerTerminationCondition(left))
        exact = pdef.hasExactSolution()
        if pdef.hasSolution():
            path = pdef.getSolutionPath()
            end = path.getState(path.getStateCount() - 1)
            dist = float(np.linalg.norm([end[i] for i in range(n)] - goal))
            if best is None or dist < best[0]:
                controls = [[c[j] for j in range(m)] for c in path.getControls()]
                best = (dist, path.getControlDurations(), controls, exact)
        if not exact:
            break
        solved = r
        if r <= scene.tol:
            break
        r = max(r * shrink, scene.tol)
        pdef.clearSolutionPaths()
    seconds = time.perf_counter() - t0
    info = dict(planner=planner, time_limit=time_limit, seconds=seconds)
    info.update(goal_radius=solved, goal_radius_tried=r)
    if best is None:
        return dict(status="not_reached", worst=None, error=float("inf"), exact=False, **info)
    dist, durations, controls, exact = best
    checked = judge(scene, durations, controls, len(controls))
    return dict(checked, exact=exact, ompl_error=dist, controls=len(controls), **info)


def _arc(pose, direction, kappa, length):
    """The pose after ``length`` metres of a curvature ``kappa`` arc in ``direction`` (±1)."""
    x, y, th = pose
    s = direction * length
    if kappa == 0.0:
        return x + s * math.cos(th), y + s * math.sin(th), th
    th1 = th + kappa * s
    dx, dy = math.sin(th1) - math.sin(th), math.cos(th) - math.cos(th1)
    return x + dx / kappa, y + dy / kappa, th1


def _wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def rs_segments(space, a, b, rho: float, ds: float = 0.01):
    """The Reeds–Shepp curve from ``a`` to ``b`` as ``[(direction, kappa, length), ...]``.

    OMPL's bindings do not expose the curve's segments, so they are read off a
    dense interpolation: each piece of ``ds`` metres has a direction and a
    curvature class ``−1, 0, 1`` (a piece across a joint, whose turning is no
    whole class, is shared by its neighbours); then Newton's method (minimum
    norm steps) fits the lengths so that the arcs join ``a`` to ``b``.
    Returns the segments and the distance left between their end and ``b``
    (not ~0 when a segment shorter than ``ds`` was missed: try a smaller one).
    """
    L = space.distance(a, b)
    K = max(int(math.ceil(L / ds)), 1)
    h = L / K
    tmp = space.allocState()
    pts = []
    for k in range(K + 1):
        space.interpolate(a, b, k / K, tmp)
        pts.append((tmp.getX(), tmp.getY(), tmp.getYaw()))
    segs, shared = [], 0.0
    for (x0, y0, t0), (x1, y1, t1) in zip(pts[:-1], pts[1:], strict=True):
        dth = _wrap(t1 - t0)
        mid = t0 + 0.5 * dth
        direction = 1 if (x1 - x0) * math.cos(mid) + (y1 - y0) * math.sin(mid) >= 0 else -1
        turn = dth * rho / (direction * h)
        if abs(turn - round(turn)) > 1e-3 or abs(turn) > 1.001:
            shared += h
        elif segs and segs[-1][:2] == [direction, round(turn)]:
            segs[-1][2] += h + shared
            shared = 0.0
        else:
            if segs:
                segs[-1][2] += 0.5 * shared
            segs.append([direction, round(turn), h + 0.5 * shared])
            shared = 0.0
    if segs:
        segs[-1][2] += shared
    else:  # shorter than one piece: a straight line
        segs = [[1, 0, L]]
    start, end = (a.getX(), a.getY(), a.getYaw()), np.array([b.getX(), b.getY(), b.getYaw()])

    def residual(lengths):
        p = start
        for (d, c, _), ell in zip(segs, lengths, strict=True):
            p = _arc(p, d, c / rho, ell)
        r = np.asarray(p) - end
        r[2] = _wrap(r[2])
        return r

    x = np.array([s_[2] for s_ in segs])
    for _ in range(30):
        r = residual(x)
        if np.linalg.norm(r) < 1e-13:
            break
        J = np.stack(
            [(residual(x + 1e-7 * e) - residual(x - 1e-7 * e)) / 2e-7 for e in np.eye(len(x))], 1
        )
        x = x - np.linalg.lstsq(J, r, rcond=None)[0]
    out = [(d if e >= 0 else -d, c / rho, abs(e)) for (d, c, _), e in zip(segs, x, strict=True)]
    return out, float(np.linalg.norm(residual(x)))


def car_controls(scene, segments):
    """Controls of the car along Reeds–Shepp segments: steer at a standstill, then drive.

    Each segment is driven at the bound speed (forward or backward) with the
    steering ``φ = atan(l κ)`` held; between segments the car stops and turns
    its wheels at the bound rate ``w`` (the footprint does not move), so ``φ``
    stays continuous.  Returns ``(durations, controls)``.
    """
    wheelbase = scene.vehicle.parameters["wheelbase"]
    v_lo, v_hi = scene.bounds["v"]
    w_lo, w_hi = scene.bounds["w"]
    durations, controls = [], []
    phi = float(scene.start[3])

    def steer(target):
        if target != phi:
            w = w_hi if target > phi else w_lo
            durations.append((target - phi) / w)
            controls.append((0.0, w))
        return target

    for direction, kappa, length in segments:
        if length <= 0.0:
            continue
        phi = steer(math.atan(wheelbase * kappa))
        v = v_hi if direction > 0 else v_lo
        durations.append(length / (abs(v) * math.cos(phi)))
        controls.append((v, 0.0))
    steer(float(scene.goal[3]))
    return durations, controls


def ompl_reeds_shepp_plan(scene, planner="AORRTC", time_limit=20.0, resolution=0.01, seed=1,
                          first=False) -> dict | None:  # fmt: skip
    """Plan a car scene with a geometric OMPL planner on Reeds–Shepp curves (``None`` otherwise).

    The turning radius is the steering bound's, ``ρ = l / tan φ_max``; a state
    is valid when the car keeps the scene's margin from every obstacle
    (checked every ``resolution`` metres along a motion); headings are OMPL's,
    in ``[−π, π)`` (a goal heading ``π`` is given as ``−π``).  The planner
    (``ompl.geometric``: ``AORRTC``, ``RRTConnect``, ``RRTstar``, ``BITstar``, ...)
    has ``time_limit`` seconds; an exact path found early is simplified by OMPL
    in the time left.  Its Reeds–Shepp curves are turned into the car's
    controls by :func:`car_controls` and judged like the control planner's;
    the checker compares headings modulo 2π.  With ``first`` the planner stops
    at its first exact solution, unsimplified: ``seconds`` is then OMPL's time
    to a path that ends exactly at the goal.  Returns the fields of
    :func:`ompl_control_plan` (no goal region: ``exact`` is OMPL's), with
    ``turning_radius`` and ``segment_fit`` (the largest distance left by
    :func:`rs_segments`).
    """
    if scene.vehicle.name != "car":
        return None
    import ompl.base as ob
    import ompl.geometric as og
    import ompl.util as ou

    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(seed)
    lo, hi = scene.bounds["phi"]
    rho = scene.vehicle.parameters["wheelbase"] / math.tan(min(-lo, hi))
    lows, highs = state_box(scene)
    space = ob.ReedsSheppStateSpace(rho)
    sb = ob.RealVectorBounds(2)
    for i in range(2):
        sb.setLow(i, float(lows[i]))
        sb.setHigh(i, float(highs[i]))
    space.setBounds(sb)
    lows[2:], highs[2:] = -np.inf, np.inf  # headings wrapped; the steering is set afterwards
    valid = validity(scene, scene.margin, (lows, highs))
    ss = og.SimpleSetup(space)
    ss.setStateValidityChecker(lambda st: valid((st.getX(), st.getY(), st.getYaw(), 0.0)))
    si = ss.getSpaceInformation()
    si.setStateValidityCheckingResolution(resolution / space.getMaximumExtent())
    start, goal = space.allocState(), space.allocState()
    for st, q in ((start, scene.start), (goal, scene.goal)):
        st.setX(float(q[0]))
        st.setY(float(q[1]))
        st.setYaw(_wrap(float(q[2])))
    ss.setStartAndGoalStates(start, goal)
    ss.setPlanner(getattr(og, planner)(si))
    t0 = time.perf_counter()
    stop = ob.timedPlannerTerminationCondition(time_limit)
    if first:
        found = ob.exactSolnPlannerTerminationCondition(ss.getProblemDefinition())
        stop = ob.plannerOrTerminationCondition(stop, found)
    ss.solve(stop)
    exact = ss.haveExactSolutionPath()
    if exact and not first and time.perf_counter() - t0 < 0.9 * time_limit:
        ss.simplifySolution(time_limit - (time.perf_counter() - t0))
    seconds = time.perf_counter() - t0
    info = dict(
        planner=f"{planner}+ReedsShepp" + (" (first solution)" if first else ""),
        time_limit=time_limit,
        turning_radius=rho,
        seconds=seconds,
        exact=exact,
    )
    if not ss.haveSolutionPath():
        return dict(status="not_reached", worst=None, error=float("inf"), **info)
    states = ss.getSolutionPath().getStates()
    segments, fit = [], 0.0
    for a, b in zip(states[:-1], states[1:], strict=True):
        for ds in (1e-2, 1e-3, 1e-4):  # finer pieces when a short segment was missed
            segs, gap = rs_segments(space, a, b, rho, ds)
            if gap < 1e-9:
                break
        segments += segs
        fit = max(fit, gap)
    durations, controls = car_controls(scene, segments)
    checked = judge(scene, durations, controls, len(controls))
    return dict(checked, controls=len(controls), segment_fit=fit, **info)
