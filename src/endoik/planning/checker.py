"""An independent check of a plan on the continuous trajectory.

Nothing here shares code with the planner's integration or geometry: the
state equations are integrated again from ``λ`` with SciPy's DOP853
(``rtol = atol = 1e-10``; piece by piece between the ``breakpoints`` of a
basis whose functions jump, such as the peers' piecewise-constant controls),
sampled at ``max(1000, 10 × steps + 1)`` instants, and every sample is
checked against

* every bound, in the bound's units (inputs from ``u(t) = P(t) λ`` directly);
* the exact footprint–obstacle geometry with shapely: the clearance is the
  Euclidean distance when apart; the penetration depth when overlapping is the
  length of the shortest translation that separates the two convex shapes
  (separating axes for two polygons, exact formulas with discs and
  half-planes).

:func:`check` returns a :class:`Check` whose ``verdict`` is ``converged``
(goal within ``tol``, headings compared modulo 2π, every bound within
``BOUND_TOL``, no penetration),
``infeasible`` (goal reached, a constraint broken: ``worst`` names it) or
``not_reached``.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import shapely

from ..solving.status import Status
from .geometry import Circle, HalfPlane, Rectangle, sat_clearance

BOUND_TOL = 1e-6
"""A bound holds when it is broken by at most this much, in its own units."""

PENETRATION_TOL = 1e-9
"""A footprint penetrates an obstacle when it reaches deeper than this (metres; round-off)."""


@dataclass(frozen=True)
class Check:
    """What the independent check measured.

    Attributes
    ----------
    verdict : str
        ``converged``, ``infeasible`` or ``not_reached``.
    goal_error : float
        ``‖k(q(T)) − y_d‖`` of the re-integrated trajectory.
    max_violation : dict
        The largest violation of each bound by name, and ``collision``, the
        largest penetration depth; 0 when the constraint holds.
    min_clearance : float
        The smallest footprint–obstacle distance (negative: penetration).
    worst : str or None
        The constraint broken most (relative to its tolerance), if any.
    t, q, u : arrays
        The samples.
    path_length : float
        Length of the path of the reference point ``(x, y)``.
    reversals : int
        Sign changes of the speed ``v``.
    """

    verdict: str
    goal_error: float
    max_violation: dict
    min_clearance: float
    worst: str | None
    t: np.ndarray
    q: np.ndarray
    u: np.ndarray
    path_length: float
    reversals: int

    @property
    def status(self) -> Status:
        """The verdict as a member of the one status vocabulary."""
        return Status[self.verdict.upper()]

    def summary(self) -> dict:
        """The verdict and the measures of a plan as plain values (a benchmark row)."""
        keys = ("worst", "path_length", "reversals", "min_clearance")
        return dict(status=self.verdict, error=self.goal_error) | {
            k: getattr(self, k) for k in keys
        }


MAX_EVALUATIONS = 100_000
"""Most evaluations of ``G(q)u`` one re-integration may take (some seconds): beyond them
the plan is reported not re-integrated (``not_reached``, worst ``integration``), as a
plan whose integration blows up is."""


class _OverBudget(Exception):
    pass


def integrate(system, basis, q0, lam, samples: int):
    """``(t, q, u)`` at ``samples`` instants on ``[0, T]`` by DOP853 from ``λ`` (NaN states
    when the integration fails or takes more than :data:`MAX_EVALUATIONS`)."""
    import jax
    from scipy.integrate import solve_ivp

    from ..common.x64 import enable_x64

    enable_x64()
    lam = np.asarray(lam, dtype=float)
    G = jax.jit(system.vector_fields)
    controls = getattr(basis, "controls_at", None) or (lambda t, lam: basis.matrix(t) @ lam)

    calls = [0]

    def rhs(t, q, last):
        # Within a piece [a, b), the controls of the piece: at b, those just before it.
        calls[0] += 1
        if calls[0] > MAX_EVALUATIONS:
            raise _OverBudget
        return np.asarray(G(q)) @ controls(np.array(min(t, last), dtype=float), lam)

    t = np.linspace(0.0, basis.T, samples)
    nan = np.full((samples, len(q0)), np.nan)
    if not np.all(np.isfinite(lam)):
        return t, nan, np.full((samples, basis.n_inputs), np.nan)
    # A basis whose functions jump (piecewise-constant controls) is integrated one
    # piece at a time, so that no short piece is stepped over.
    breaks = np.clip(np.asarray(getattr(basis, "breakpoints", ()), dtype=float), 0.0, basis.T)
    edges = np.unique(np.concatenate([[0.0], breaks, [basis.T]]))
    q, rows = np.asarray(q0, dtype=float), []
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        inside = t[(t >= a) & ((t < b) | (b == basis.T))]
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # a blow-up ends as NaN samples
            last = np.nextafter(b, a) if b < basis.T else b
            try:
                sol = solve_ivp(
                    rhs,
                    (a, b),
                    q,
                    method="DOP853",
                    rtol=1e-10,
                    atol=1e-10,
                    t_eval=inside,
                    dense_output=True,
                    args=(last,),
                )
            except _OverBudget:  # controls so large that no answer comes in bounded time
                sol = None
        y = None if sol is None else np.asarray(sol.y, dtype=float).reshape(len(q), -1)
        if sol is None or not sol.success or y.shape[1] != inside.size:  # a piece may hold none
            return t, nan, basis.matrix(t) @ lam
        rows.append(y.T)
        q = sol.sol(b)
    return t, np.concatenate(rows), basis.matrix(t) @ lam


def goal_offset(system, q, goal) -> np.ndarray:
    """``k(q) − y_d`` with the headings (outputs named ``theta…``) wrapped to ``[−π, π)``:
    a pose reached with a heading 2π away is reached."""
    d = np.asarray(system.output(q), dtype=float) - np.asarray(goal, dtype=float)
    for i, name in enumerate(system.output_names):
        if name.startswith("theta"):
            d[i] = (d[i] + np.pi) % (2.0 * np.pi) - np.pi
    return d


def path_length(q) -> float:
    """Length of the polyline of the reference point ``(x, y)``."""
    return float(np.sum(np.linalg.norm(np.diff(q[:, :2], axis=0), axis=1)))


def reversals(v, eps: float = 1e-9) -> int:
    """How often the speed ``v`` changes sign (values within ``eps`` of 0 are skipped)."""
    s = np.sign(v[np.abs(v) > eps])
    return int(np.sum(s[1:] != s[:-1]))


def body_polygons(vehicle, q):
    """The bodies at one state: shapely polygons for rectangles, ``(centre, r)`` for discs."""
    poses = np.asarray(vehicle.poses(np.asarray(q, dtype=float)))
    out = []
    for body, pose in zip(vehicle.bodies, poses, strict=True):
        c, s = np.cos(pose[2]), np.sin(pose[2])
        R = np.array([[c, -s], [s, c]])
        if isinstance(body, Rectangle):
            out.append(shapely.Polygon(pose[:2] + body.corners_local() @ R.T))
        else:
            for center in np.asarray(body.centers, dtype=float):
                out.append((pose[:2] + R @ center, body.radius))
    return out


def obstacle_clearance(body, obstacle) -> float:
    """Signed clearance: the distance when apart, minus the penetration depth when overlapping."""
    if isinstance(obstacle, HalfPlane):
        n = np.asarray(obstacle.normal)
        if isinstance(body, tuple):
            return float(body[0] @ n - obstacle.offset - body[1])
        pts = np.asarray(body.exterior.coords)[:-1]
        return float(np.min(pts @ n - obstacle.offset))
    if isinstance(obstacle, Circle):
        center, r = shapely.Point(obstacle.center), obstacle.radius
        if isinstance(body, tuple):
            return float(np.linalg.norm(body[0] - np.asarray(obstacle.center)) - r - body[1])
        if body.contains(center):
            return -(r + body.exterior.distance(center))
        return float(body.distance(center) - r)
    poly = shapely.Polygon(obstacle.points)
    if isinstance(body, tuple):
        point, r = shapely.Point(body[0]), body[1]
        if poly.contains(point):
            return -(r + poly.exterior.distance(point))
        return float(poly.distance(point) - r)
    gap = body.distance(poly)
    if gap > 0:
        return float(gap)
    return float(sat_clearance(np.asarray(body.exterior.coords)[:-1], obstacle.array, np))


def sample_count(steps: int) -> int:
    """Samples of a check (and of a motion report): ``max(1000, 10 × steps + 1)``."""
    return max(1000, 10 * int(steps) + 1)


def _bound_values(vehicle, name, t, q, u):
    s = vehicle.system
    if name in s.input_names:
        return u[:, s.input_names.index(name)]
    if name in s.state_names:
        return q[:, s.state_names.index(name)]
    if name in vehicle.derived_names:
        return np.asarray(vehicle.derived(q))[:, vehicle.derived_names.index(name)]
    h = float(t[1] - t[0])
    return np.asarray(vehicle.motion(q, u, h))[:, vehicle.motion_names.index(name)]


def sample_clearances(vehicle, q, obstacles):
    """``(clearance (samples,), obstacle index (samples,))``: each sample's smallest signed
    clearance over bodies and obstacles (shapely distances, vectorised; penetration depths
    by separating axes where a body overlaps a polygon)."""
    n = len(q)
    best = np.full(n, np.inf)
    which = np.zeros(n, dtype=int)
    for k in range(len(vehicle.bodies)):
        bodies = _body_column(vehicle, q, k)
        for j, obs in enumerate(obstacles):
            c = _clearance_column(bodies, obs)
            better = c < best
            best[better], which[better] = c[better], j
    return best, which


def _body_column(vehicle, q, k):
    """Body ``k`` at every sample: shapely polygons (rectangles) or ``(centres, r)`` (discs)."""
    poses = (
        np.stack([np.asarray(vehicle.poses(qk))[k] for qk in q])
        if vehicle.name == "car-trailer"
        else q[:, :3]
    )
    body = vehicle.bodies[k]
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    R = np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)  # (n, 2, 2)
    if isinstance(body, Rectangle):
        corners = poses[:, None, :2] + np.einsum("nij,cj->nci", R, body.corners_local())
        return ("rect", corners, shapely.polygons(corners))
    centers = poses[:, None, :2] + np.einsum(
        "nij,cj->nci", R, np.asarray(body.centers, dtype=float)
    )
    return ("discs", centers, body.radius)


def _clearance_column(bodies, obs) -> np.ndarray:
    kind, pts, extra = bodies
    if isinstance(obs, HalfPlane):
        d = pts @ np.asarray(obs.normal) - obs.offset
        return d.min(1) - (extra if kind == "discs" else 0.0)
    if isinstance(obs, Circle):
        if kind == "discs":
            return (
                np.min(np.linalg.norm(pts - np.asarray(obs.center), axis=-1), axis=1)
                - obs.radius
                - extra
            )
        center = shapely.Point(obs.center)
        d = shapely.distance(extra, center)
        inside = d == 0.0
        out = d - obs.radius
        out[inside] = -(obs.radius + shapely.distance(shapely.boundary(extra[inside]), center))
        return out
    poly = shapely.Polygon(obs.points)
    if kind == "discs":
        flat = shapely.points(pts.reshape(-1, 2))
        d = shapely.distance(flat, poly).reshape(pts.shape[:2])
        inside = shapely.contains(poly, flat).reshape(pts.shape[:2])
        depth = shapely.distance(flat, poly.exterior).reshape(pts.shape[:2])
        return np.min(np.where(inside, -depth, d) - extra, axis=1)
    d = shapely.distance(extra, poly)
    for i in np.flatnonzero(d == 0.0):
        d[i] = sat_clearance(pts[i], obs.array, np)
    return d


def swept_collisions(vehicle, q, obstacles):
    """``(area, obstacle name)``: the largest overlap of the region a body sweeps between two
    consecutive samples with an obstacle (0 when none meets one).

    The region is the convex hull of the body at both samples (it holds the body moved
    linearly between them), widened by how far the body's corners leave that linear motion:
    a corner's deviation from its chord is at most ``h²/8 max‖p''‖``, here a quarter of the
    larger second difference of its sampled positions (a factor 2 of room).  A rigid body's
    deviation is affine in the body point, so its corners bound it.  Discs sweep capsules.
    """
    worst, name = 0.0, None
    for k in range(len(vehicle.bodies)):
        kind, pts, extra = _body_column(vehicle, q, k)
        d2 = np.zeros(pts.shape[:2])
        d2[1:-1] = np.linalg.norm(pts[2:] - 2 * pts[1:-1] + pts[:-2], axis=-1)
        eps = 0.25 * np.maximum(d2[:-1], d2[1:]).max(1) + 1e-12
        if kind == "rect":
            hulls = shapely.convex_hull(shapely.multipoints(np.concatenate([pts[:-1], pts[1:]], 1)))
            regions = shapely.buffer(hulls, eps, quad_segs=2)
        else:
            # every disc sweeps a capsule from one sample to the next
            segs = shapely.linestrings(np.stack([pts[:-1], pts[1:]], 2).reshape(-1, 2, 2))
            regions = shapely.buffer(segs, extra + np.repeat(eps, pts.shape[1]), quad_segs=4)
        for obs in obstacles:
            area = _overlap_areas(regions, obs)
            if area.size and area.max() > worst:
                worst, name = float(area.max()), obs.name
    return worst, name


def _overlap_areas(regions, obs) -> np.ndarray:
    if isinstance(obs, HalfPlane):
        n = np.asarray(obs.normal)
        far = 1e6
        t = np.array([-n[1], n[0]])
        p0 = n * obs.offset
        shape = shapely.Polygon(
            [p0 - far * t, p0 + far * t, p0 + far * t - far * n, p0 - far * t - far * n]
        )
    elif isinstance(obs, Circle):
        shape = shapely.Point(obs.center).buffer(obs.radius, quad_segs=64)
    else:
        shape = shapely.Polygon(obs.points)
    tree = shapely.STRtree(regions)
    hit = tree.query(shape, predicate="intersects")
    out = np.zeros(len(regions))
    if len(hit):
        out[hit] = shapely.area(shapely.intersection(regions[hit], shape))
    return out


SWEPT_AREA_TOL = 1e-10
"""A swept region meets an obstacle when they overlap by more than this (m²; round-off)."""


def check(scene, basis, lam, steps: int, tol: float | None = None) -> Check:
    """Check the plan ``λ`` of ``scene`` (on ``basis``) independently of the planner."""
    vehicle = scene.vehicle
    s = vehicle.system
    tol = scene.tol if tol is None else tol
    samples = sample_count(steps)
    t, q, u = integrate(s, basis, scene.start, lam, samples)
    if not np.all(np.isfinite(q)):
        return Check(
            Status.NOT_REACHED.label, float("inf"), {}, float("nan"), "integration", t, q, u, 0.0, 0
        )
    goal_error = float(np.linalg.norm(goal_offset(s, q[-1], scene.goal)))
    viol = {}
    for name, (lo, hi) in scene.bounds.items():
        x = _bound_values(vehicle, name, t, q, u)
        viol[name] = float(max(0.0, np.max(lo - x), np.max(x - hi)))
    clearance, worst_obstacle = float("inf"), None
    if scene.obstacles:
        c, which = sample_clearances(vehicle, q, scene.obstacles)
        i = int(np.argmin(c))
        clearance, worst_obstacle = float(c[i]), scene.obstacles[which[i]].name
    viol["collision"] = float(max(0.0, -clearance))
    swept, swept_obstacle = (
        swept_collisions(vehicle, q, scene.obstacles) if scene.obstacles else (0.0, None)
    )
    viol["swept_collision"] = swept
    broken = {name: v / _tolerance(name) for name, v in viol.items() if v > _tolerance(name)}
    worst = None
    if broken:
        worst = max(broken, key=broken.get)
        if worst == "collision":
            worst = f"collision with {worst_obstacle}"
        elif worst == "swept_collision":
            worst = f"collision with {swept_obstacle} between samples"
    if goal_error >= tol:
        verdict = Status.NOT_REACHED.label
    elif broken:
        verdict = Status.INFEASIBLE.label
    else:
        verdict = Status.CONVERGED.label
    return Check(
        verdict,
        goal_error,
        viol,
        float(clearance),
        worst,
        t,
        q,
        u,
        path_length(q),
        reversals(u[:, 0]),
    )


def _tolerance(name: str) -> float:
    if name == "collision":
        return PENETRATION_TOL
    if name == "swept_collision":
        return SWEPT_AREA_TOL
    return BOUND_TOL
