"""An independent check of a plan on the continuous trajectory.

The check shares no code with the planner: it reads the problem as plain data
(:meth:`~endoik.planning.scene.Scene.describe`: the vehicle's kind, parameters
and footprints as numbers, the start, the goal, the bounds by name, the
obstacles as arrays, ``tol`` and ``margin``) and keeps its own models of the
vehicles in NumPy (:data:`MODELS`, keyed by the description's ``model``: their
state equations, the poses of their rigid bodies, the hitch angles, the motion
quantities), its own integration and its own geometry.  Only the plan's data is
taken as it is: the controls ``u(t) = P(t) λ`` of the basis.  The modules it
imports are NumPy, SciPy, shapely, :mod:`endoik.common` and the one status
vocabulary, :class:`~endoik.solving.status.Status`.

The state equations are integrated again from ``λ`` with SciPy's DOP853
(``rtol = atol = 1e-10``; piece by piece between the ``breakpoints`` of a
basis whose functions jump, such as the peers' piecewise-constant controls),
sampled at ``max(1000, 10 × steps + 1)`` instants, and every sample is
checked against

* every bound, in the bound's units (inputs from ``u(t) = P(t) λ`` directly);
* the exact footprint–obstacle geometry with shapely: the clearance is the
  Euclidean distance when apart; the penetration depth when overlapping is the
  length of the shortest translation that separates the two convex shapes
  (separating axes for two polygons, exact formulas with discs and
  half-planes);
* the scene's ``margin``, when the scene sets one (the default is only the
  planner's target): every body keeps at least that clearance.

Between two samples, the region a body sweeps (:func:`swept_regions`) may not
overlap an obstacle, and, when the margin is checked, keeps the margin from it
too.

:func:`check` returns a :class:`Check` whose ``status`` is ``converged``
(goal within ``tol``, headings compared modulo 2π, every bound within
``BOUND_TOL``, no penetration, the margin kept), ``infeasible`` (goal reached,
a constraint broken: ``worst`` names it) or ``not_reached``.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
import shapely

from ..solving.status import Status

BOUND_TOL = 1e-6
"""A bound holds when it is broken by at most this much, in its own units."""

PENETRATION_TOL = 1e-9
"""A footprint penetrates an obstacle when it reaches deeper than this (metres; round-off)."""

MARGIN_TOL = 1e-9
"""A margin is kept when the clearance falls short of it by at most this (metres; round-off)."""

SWEPT_AREA_TOL = 1e-10
"""A swept region meets an obstacle when they overlap by more than this (m²; round-off)."""

MAX_EVALUATIONS = 100_000
"""Most evaluations of ``G(q)u`` one re-integration may take (some seconds): beyond them
the plan is reported not re-integrated (``not_reached``, worst ``integration``), as a
plan whose integration blows up is."""


@dataclass(frozen=True)
class Check:
    """What the independent check measured.

    Attributes
    ----------
    status : Status
        ``CONVERGED``, ``INFEASIBLE`` or ``NOT_REACHED``.
    goal_error : float
        ``‖q(T) − goal‖`` of the re-integrated trajectory (headings modulo 2π).
    max_violation : dict
        The largest violation of each bound by name; ``collision``, the largest
        penetration depth at the samples, and ``swept_collision``, the largest overlap
        (m²) between them; with a margin checked, ``margin`` and ``swept_margin``, how
        far the clearance falls short of it at the samples and between them.  0 when
        the constraint holds.
    min_clearance : float
        The smallest footprint–obstacle distance at the samples (negative: penetration).
    worst : str or None
        The constraint broken most (relative to its tolerance), if any.
    t, q, u : arrays
        The samples.
    path_length : float
        Length of the path of the reference point ``(x, y)``.
    reversals : int
        Changes of gear: sign changes of the reference point's speed along its heading.
    margin : float or None
        The margin checked (None: the scene set none, so none was checked).
    """

    status: Status
    goal_error: float
    max_violation: dict
    min_clearance: float
    worst: str | None
    t: np.ndarray
    q: np.ndarray
    u: np.ndarray
    path_length: float
    reversals: int
    margin: float | None = None

    @property
    def verdict(self) -> str:
        """The status's label: ``converged``, ``infeasible`` or ``not_reached``."""
        return self.status.label

    def summary(self) -> dict:
        """The verdict and the measures of a plan as plain values (a benchmark row)."""
        keys = ("worst", "path_length", "reversals", "min_clearance")
        return dict(status=self.status.label, error=self.goal_error) | {
            k: getattr(self, k) for k in keys
        }


# ---------------------------------------------------------------- the vehicles' models


class CarModel:
    """The kinematic car with ``n ≥ 0`` trailers, front-wheel drive, no wheel slipping.

    State ``(x, y, θ, φ, θ1, …, θn)``: the rear-axle midpoint, heading, steering angle,
    then the trailers' headings; inputs ``(v, w)``, the front wheels' speed and the
    steering rate.  With wheelbase ``l`` and hitch lengths ``d_i``::

        x' = v cos θ cos φ,  y' = v sin θ cos φ,  θ' = v sin φ / l,  φ' = w,
        θ_i' = (v_{i−1} / d_i) sin(θ_{i−1} − θ_i),  v_i = v_{i−1} cos(θ_{i−1} − θ_i),

    with ``θ0 = θ`` and ``v0 = v cos φ`` (the rear axle's speed).  Trailer ``i`` is hitched
    at the middle of the axle ahead, its own axle ``d_i`` behind the hitch.
    """

    input_names = ("v", "w")

    def __init__(self, wheelbase: float, hitch_lengths=()):
        self.wheelbase = float(wheelbase)
        self.hitch_lengths = tuple(float(d) for d in hitch_lengths)
        n = len(self.hitch_lengths)
        self.state_names = ("x", "y", "theta", "phi") + tuple(f"theta{i + 1}" for i in range(n))
        self.derived_names = tuple(f"hitch{i + 1}" for i in range(n))
        self.motion_names = ("rear_speed", "a", "rear_acceleration")
        self.n_bodies = 1 + n

    def fields(self, q) -> np.ndarray:
        """``G(q)``, ``(n, 2)``: the columns of ``v`` and ``w``."""
        n = len(self.state_names)
        G = np.zeros((n, 2))
        th, ph = float(q[2]), float(q[3])
        rear = math.cos(ph)  # v0 / v
        G[0, 0], G[1, 0] = math.cos(th) * rear, math.sin(th) * rear
        G[2, 0] = math.sin(ph) / self.wheelbase
        G[3, 1] = 1.0
        speed, ahead = rear, th
        for i, d in enumerate(self.hitch_lengths):
            th_i = float(q[4 + i])
            G[4 + i, 0] = speed * math.sin(ahead - th_i) / d
            speed, ahead = speed * math.cos(ahead - th_i), th_i
        return G

    def headings(self, q) -> np.ndarray:
        """``(N, 1 + n)``: the car's heading, then each trailer's."""
        return np.concatenate([q[:, 2:3], q[:, 4:]], axis=1)

    def poses(self, q) -> np.ndarray:
        """``(N, bodies, 3)``: each body's reference point and heading (the car's rear axle,
        each trailer's axle)."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        point, out = q[:, :2], [q[:, :3]]
        for i, d in enumerate(self.hitch_lengths):
            th = q[:, 4 + i]
            point = point - d * np.stack([np.cos(th), np.sin(th)], axis=1)
            out.append(np.concatenate([point, th[:, None]], axis=1))
        return np.stack(out, axis=1)

    def derived(self, q) -> np.ndarray:
        """``(N, n)``: the hitch angles ``θ_{i−1} − θ_i``."""
        h = self.headings(np.atleast_2d(q))
        return h[:, :-1] - h[:, 1:]

    def motion(self, q, u, h: float) -> np.ndarray:
        """``(N, 3)``: ``rear_speed = v cos φ``, ``a = dv/dt`` and ``rear_acceleration``, the
        rates by central differences of samples ``h`` apart (one-sided at the ends)."""
        rear = u[:, 0] * np.cos(q[:, 3])
        return np.stack([rear, np.gradient(u[:, 0], h), np.gradient(rear, h)], axis=1)


class UnicycleModel:
    """The unicycle ``x' = v cos θ``, ``y' = v sin θ``, ``θ' = ω``: state ``(x, y, θ)``,
    inputs ``(v, ω)``; one body, at the state's pose."""

    state_names = ("x", "y", "theta")
    input_names = ("v", "omega")
    derived_names = ()
    motion_names = ("a",)
    n_bodies = 1

    def fields(self, q) -> np.ndarray:
        th = float(q[2])
        return np.array([[math.cos(th), 0.0], [math.sin(th), 0.0], [0.0, 1.0]])

    def poses(self, q) -> np.ndarray:
        return np.atleast_2d(np.asarray(q, dtype=float))[:, None, :3]

    def derived(self, q) -> np.ndarray:
        return np.zeros((len(np.atleast_2d(q)), 0))

    def motion(self, q, u, h: float) -> np.ndarray:
        return np.gradient(u[:, 0], h)[:, None]


class SystemModel:
    """A user's own system, one body at the pose named by ``pose``.

    From a system file's expressions (``description["expressions"]``: the rows of ``G`` as
    text and the named ``parameters``), SymPy turns the entries into a NumPy function here,
    apart from the planner's JAX compilation of the same file; a system given in Python
    brings its own ``fields`` (``G(q)`` in NumPy), the one thing the check then shares:
    the user's model itself.
    """

    derived_names = ()
    motion_names = ("a",)
    n_bodies = 1

    def __init__(self, d: dict):
        self.state_names = tuple(d["states"])
        self.input_names = tuple(d["inputs"])
        self.index = tuple(self.state_names.index(n) for n in d["pose"])
        self.angle_names = (d["pose"][2],)
        if "expressions" in d:
            self._G = _lambdified(d["expressions"], self.state_names)
        else:
            self._G = d["fields"]

    def fields(self, q) -> np.ndarray:
        return np.asarray(self._G(np.asarray(q, dtype=float)), dtype=float).reshape(
            len(self.state_names), len(self.input_names)
        )

    def poses(self, q) -> np.ndarray:
        q = np.atleast_2d(np.asarray(q, dtype=float))
        return q[:, None, list(self.index)]

    def derived(self, q) -> np.ndarray:
        return np.zeros((len(np.atleast_2d(q)), 0))

    def motion(self, q, u, h: float) -> np.ndarray:
        return np.gradient(u[:, 0], h)[:, None]


def _lambdified(expressions: dict, states):
    """``G(q)`` in NumPy from a system file's entries (text, already checked by the file's
    loader) and parameters."""
    import sympy as sp

    symbols = {name: sp.Symbol(name, real=True) for name in states}
    values = {k: float(v) for k, v in expressions.get("parameters", {}).items()}
    rows = [
        [sp.sympify(str(e).replace("^", "**"), locals=symbols).subs(values) for e in row]
        for row in expressions["G"]
    ]
    f = sp.lambdify([list(symbols.values())], sp.Matrix(rows), modules="numpy")
    return lambda q: np.asarray(f(q), dtype=float)


MODELS = {
    "car": lambda d: CarModel(d["wheelbase"]),
    "car-trailer": lambda d: CarModel(d["wheelbase"], d["hitch_lengths"]),
    "unicycle": lambda d: UnicycleModel(),
    "system": SystemModel,
}
"""The checker's own vehicle models, by a description's ``model``."""


@dataclass(frozen=True, eq=False)
class Body:
    """A footprint in the body's frame: a rectangle (``corners``, ``(4, 2)``) or discs of one
    ``radius`` at ``centers`` (``(k, 2)``)."""

    shape: str
    corners: np.ndarray | None = None
    centers: np.ndarray | None = None
    radius: float = 0.0


def _body(d: dict) -> Body:
    if d["shape"] == "rectangle":
        back, front = -float(d["rear_overhang"]), float(d["length"]) - float(d["rear_overhang"])
        w = 0.5 * float(d["width"])
        return Body("rect", corners=np.array([[back, -w], [front, -w], [front, w], [back, w]]))
    if d["shape"] == "discs":
        centers = np.asarray(d["centers"], dtype=float).reshape(-1, 2)
        return Body("discs", centers=centers, radius=float(d["radius"]))
    raise ValueError(f"no footprint shape {d['shape']!r} in the checker")


@dataclass(frozen=True, eq=False)
class Vehicle:
    """A model with its footprints, one per rigid body."""

    model: object
    bodies: tuple

    @property
    def bound_names(self) -> tuple[str, ...]:
        m = self.model
        return m.input_names + m.state_names + m.derived_names + m.motion_names


def vehicle_of(description: dict) -> Vehicle:
    """The checker's vehicle from a plain description (``model``, parameters, ``bodies``)."""
    kind = description["model"]
    if kind not in MODELS:
        raise ValueError(f"no model {kind!r} in the checker (it knows {', '.join(MODELS)})")
    model = MODELS[kind](description)
    bodies = tuple(_body(b) for b in description["bodies"])
    if len(bodies) != model.n_bodies:
        raise ValueError(f"{kind}: {model.n_bodies} footprints, not {len(bodies)}")
    return Vehicle(model, bodies)


# ---------------------------------------------------------------- obstacles


@dataclass(frozen=True, eq=False)
class Obstacle:
    """A convex obstacle: ``kind`` ``polygon`` (``points``, counter-clockwise), ``circle``
    (``center``, ``radius``) or ``halfplane`` (unit ``normal``, ``offset``: the obstacle is
    ``n·p < offset``)."""

    kind: str
    name: str
    points: np.ndarray | None = None
    center: np.ndarray | None = None
    radius: float = 0.0
    normal: np.ndarray | None = None
    offset: float = 0.0

    @property
    def shape(self):
        """The obstacle as shapely geometry (a half-plane: none)."""
        if self.kind == "polygon":
            return shapely.Polygon(self.points)
        if self.kind == "circle":
            return shapely.Point(self.center)
        return None


def obstacle_of(d: dict) -> Obstacle:
    """The checker's obstacle from its plain description."""
    kind, name = d["type"], str(d.get("name", d["type"]))
    if kind == "polygon":
        return Obstacle(kind, name, points=np.asarray(d["points"], dtype=float).reshape(-1, 2))
    if kind == "circle":
        return Obstacle(
            kind, name, center=np.asarray(d["center"], dtype=float), radius=float(d["radius"])
        )
    if kind == "halfplane":
        n = np.asarray(d["normal"], dtype=float)
        norm = float(np.linalg.norm(n))
        return Obstacle(kind, name, normal=n / norm, offset=float(d["offset"]) / norm)
    raise ValueError(f"no obstacle type {kind!r} in the checker")


def penetration(A, B) -> float:
    """The depth by which the convex polygons ``A`` and ``B`` (vertex arrays) overlap: the
    smallest overlap of their projections on the edge normals of both (separating axes)."""
    return float(penetrations(np.asarray(A)[None], B)[0])


def penetrations(A, B) -> np.ndarray:
    """:func:`penetration` of each polygon of ``A (k, a, 2)`` into the one ``B (b, 2)``."""

    def normals(P):
        edges = np.roll(P, -1, axis=-2) - P
        n = np.stack([-edges[..., 1], edges[..., 0]], axis=-1)
        return n / np.linalg.norm(n, axis=-1, keepdims=True)

    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    axes = np.concatenate([normals(A), np.broadcast_to(normals(B), (len(A),) + B.shape)], 1)
    a = np.einsum("kvd,kxd->kvx", A, axes)
    b = np.einsum("vd,kxd->kvx", B, axes)
    depth = np.minimum(a.max(1) - b.min(1), b.max(1) - a.min(1))
    return np.maximum(depth.min(1), 0.0)


# ---------------------------------------------------------------- integration


class _OverBudget(Exception):
    pass


def integrate(fields, basis, q0, lam, samples: int):
    """``(t, q, u)`` at ``samples`` instants on ``[0, T]`` by DOP853 from ``λ`` (NaN states
    when the integration fails or takes more than :data:`MAX_EVALUATIONS`).

    ``fields(q)`` is ``G(q)`` as an array ``(n, m)`` (a model's :meth:`fields`, or any
    system's vector fields wrapped to give arrays)."""
    from scipy.integrate import solve_ivp

    lam = np.asarray(lam, dtype=float)
    controls = getattr(basis, "controls_at", None) or (lambda t, lam: basis.matrix(t) @ lam)

    calls = [0]

    def rhs(t, q, last):
        # Within a piece [a, b), the controls of the piece: at b, those just before it.
        calls[0] += 1
        if calls[0] > MAX_EVALUATIONS:
            raise _OverBudget
        return np.asarray(fields(q)) @ controls(np.array(min(t, last), dtype=float), lam)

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


def goal_offset(model, q, goal) -> np.ndarray:
    """``q − goal`` (the goal is the whole state) with the headings (``theta…``) wrapped to
    ``[−π, π)``: a pose reached with a heading 2π away is reached."""
    d = np.asarray(q, dtype=float) - np.asarray(goal, dtype=float)
    angles = getattr(model, "angle_names", ())
    for i, name in enumerate(model.state_names):
        if name.startswith("theta") or name in angles:
            d[i] = (d[i] + np.pi) % (2.0 * np.pi) - np.pi
    return d


def path_length(q) -> float:
    """Length of the polyline of the reference point ``(x, y)``."""
    return float(np.sum(np.linalg.norm(np.diff(q[:, :2], axis=0), axis=1)))


def reversals(v, eps: float = 1e-9) -> int:
    """How often the speed ``v`` changes sign (values within ``eps`` of 0 are skipped)."""
    s = np.sign(v[np.abs(v) > eps])
    return int(np.sum(s[1:] != s[:-1]))


def forward_speed(model, q, u) -> np.ndarray:
    """The speed of the first body's reference point along its heading at each sample
    (positive forward, negative in reverse): the gear a driver would be in."""
    pose = model.poses(q)[:, 0]
    velocity = np.stack([model.fields(qk) @ uk for qk, uk in zip(q, u, strict=True)])
    index = getattr(model, "index", (0, 1, 2))
    return velocity[:, index[0]] * np.cos(pose[:, 2]) + velocity[:, index[1]] * np.sin(pose[:, 2])


def sample_count(steps: int) -> int:
    """Samples of a check (and of a motion report): ``max(1000, 10 × steps + 1)``."""
    return max(1000, 10 * int(steps) + 1)


def _bound_values(model, name, t, q, u):
    if name in model.input_names:
        return u[:, model.input_names.index(name)]
    if name in model.state_names:
        return q[:, model.state_names.index(name)]
    if name in model.derived_names:
        return model.derived(q)[:, model.derived_names.index(name)]
    if name in model.motion_names:
        h = float(t[1] - t[0])
        return model.motion(q, u, h)[:, model.motion_names.index(name)]
    raise ValueError(f"the checker knows no quantity {name!r} to bound")


# ---------------------------------------------------------------- clearances at the samples


def _body_column(vehicle: Vehicle, q, k):
    """Body ``k`` at every sample: ``("rect", corners (N, 4, 2), polygons)`` or
    ``("discs", centres (N, c, 2), radius)``."""
    poses = vehicle.model.poses(q)[:, k]
    body = vehicle.bodies[k]
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    R = np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)  # (N, 2, 2)
    if body.shape == "rect":
        corners = poses[:, None, :2] + np.einsum("nij,cj->nci", R, body.corners)
        return ("rect", corners, shapely.polygons(corners))
    centers = poses[:, None, :2] + np.einsum("nij,cj->nci", R, body.centers)
    return ("discs", centers, body.radius)


def _clearance_column(bodies, obs: Obstacle) -> np.ndarray:
    """Signed clearance of a body column from one obstacle: distance, or minus the depth."""
    kind, pts, extra = bodies
    if obs.kind == "halfplane":
        d = pts @ obs.normal - obs.offset
        return d.min(1) - (extra if kind == "discs" else 0.0)
    if obs.kind == "circle":
        if kind == "discs":
            gap = np.linalg.norm(pts - obs.center, axis=-1)
            return np.min(gap, axis=1) - obs.radius - extra
        center = obs.shape
        d = shapely.distance(extra, center)
        inside = d == 0.0  # the centre in the rectangle: depth to its boundary, plus r
        out = d - obs.radius
        out[inside] = -(obs.radius + shapely.distance(shapely.boundary(extra[inside]), center))
        return out
    poly = obs.shape
    if kind == "discs":
        flat = shapely.points(pts.reshape(-1, 2))
        d = shapely.distance(flat, poly).reshape(pts.shape[:2])
        inside = shapely.contains(poly, flat).reshape(pts.shape[:2])
        depth = shapely.distance(flat, poly.exterior).reshape(pts.shape[:2])
        return np.min(np.where(inside, -depth, d) - extra, axis=1)
    d = shapely.distance(extra, poly)
    inside = np.flatnonzero(d == 0.0)
    if inside.size:
        d[inside] = -penetrations(pts[inside], obs.points)
    return d


def sample_clearances(vehicle: Vehicle, q, obstacles, reach: float = 1.0):
    """``(clearance (samples,), obstacle index (samples,))``: each sample's smallest signed
    clearance over bodies and obstacles (shapely distances, vectorised; penetration depths
    by separating axes where a body overlaps a polygon).

    A broad phase picks the pairs: an ``STRtree`` of the obstacles' bounding boxes gives
    each sample the obstacles whose box meets the body's box widened by ``reach`` (all
    those within ``reach`` of it, and some a little farther), and only those are
    measured.  A box holds its obstacle, so an obstacle left out is more than
    ``reach`` away; a sample whose nearest candidate is farther than ``reach`` (or that has
    none) is measured again with ``reach`` doubled.  The result is the same as measuring
    every pair, whatever ``reach`` is: it only sets the cost.  Half-planes are measured at
    every sample.
    """
    n = len(q)
    best = np.full(n, np.inf)
    which = np.zeros(n, dtype=int)
    planes = [j for j, o in enumerate(obstacles) if o.kind == "halfplane"]
    others = np.array([j for j, o in enumerate(obstacles) if o.kind != "halfplane"], dtype=int)
    tree = shapely.STRtree([_envelope(obstacles[j]) for j in others]) if len(others) else None
    for k in range(len(vehicle.bodies)):
        bodies = _body_column(vehicle, q, k)
        for j in planes:
            _keep_smaller(best, which, np.arange(n), _clearance_column(bodies, obstacles[j]), j)
        if tree is None:
            continue
        lo, hi = _body_boxes(bodies)
        todo, r = np.arange(n), float(reach)
        while todo.size:
            col = np.full(n, np.inf)
            got = np.zeros(n, dtype=int)
            a, b = lo[todo] - r, hi[todo] + r  # the boxes widened by r: every box within r
            sample, piece = tree.query(shapely.box(a[:, 0], a[:, 1], b[:, 0], b[:, 1]))
            sample = todo[sample]
            order = np.argsort(piece, kind="stable")
            sample, piece = sample[order], piece[order]
            cuts = np.flatnonzero(np.diff(piece)) + 1
            for idx, pc in zip(np.split(sample, cuts), np.split(piece, cuts), strict=True):
                if idx.size:
                    j = int(others[pc[0]])
                    _keep_smaller(
                        col, got, idx, _clearance_column(_rows(bodies, idx), obstacles[j]), j
                    )
            _keep_smaller(best, which, todo, col[todo], got[todo])
            settled = col[todo] <= r
            if r > 1e12 or settled.all():
                break
            todo, r = todo[~settled], 2.0 * r
    return best, which


def _keep_smaller(best, which, idx, values, j) -> None:
    """``best[idx] = min(best[idx], values)``, with ``which`` set to ``j`` where it fell."""
    better = values < best[idx]
    best[idx[better]] = values[better]
    which[idx[better]] = j if np.ndim(j) == 0 else np.asarray(j)[better]


def _rows(bodies, idx):
    """The samples ``idx`` of a body column."""
    kind, pts, extra = bodies
    return (kind, pts[idx], extra[idx] if kind == "rect" else extra)


def _body_boxes(bodies):
    """Each sample's body as its bounding box ``(lo (N, 2), hi (N, 2))``."""
    kind, pts, extra = bodies
    pad = 0.0 if kind == "rect" else extra
    return pts.min(1) - pad, pts.max(1) + pad


def _envelope(obs: Obstacle):
    """An obstacle's bounding box (it holds the obstacle)."""
    if obs.kind == "circle":
        (x, y), r = obs.center, obs.radius
        return shapely.box(x - r, y - r, x + r, y + r)
    lo, hi = obs.points.min(0), obs.points.max(0)
    return shapely.box(lo[0], lo[1], hi[0], hi[1])


# ---------------------------------------------------------------- between the samples


def swept_regions(vehicle: Vehicle, q) -> list:
    """Per body, the regions it sweeps between consecutive samples (shapely arrays).

    A region is the convex hull of the body at both samples (it holds the body moved
    linearly between them), widened by how far the body's corners leave that linear motion:
    a corner's deviation from its chord is at most ``h²/8 max‖p''‖``, here a quarter of the
    larger second difference of its sampled positions (a factor 2 of room).  A rigid body's
    deviation is affine in the body point, so its corners bound it.  Discs sweep capsules.
    """
    out = []
    for k in range(len(vehicle.bodies)):
        kind, pts, extra = _body_column(vehicle, q, k)
        d2 = np.zeros(pts.shape[:2])
        d2[1:-1] = np.linalg.norm(pts[2:] - 2 * pts[1:-1] + pts[:-2], axis=-1)
        eps = 0.25 * np.maximum(d2[:-1], d2[1:]).max(1) + 1e-12
        if kind == "rect":
            hulls = shapely.convex_hull(shapely.multipoints(np.concatenate([pts[:-1], pts[1:]], 1)))
            out.append(shapely.buffer(hulls, eps, quad_segs=2))
        else:
            # every disc sweeps a capsule from one sample to the next
            segs = shapely.linestrings(np.stack([pts[:-1], pts[1:]], 2).reshape(-1, 2, 2))
            out.append(shapely.buffer(segs, extra + np.repeat(eps, pts.shape[1]), quad_segs=4))
    return out


def _halfplane_shape(obs: Obstacle):
    far = 1e6
    n = obs.normal
    t = np.array([-n[1], n[0]])
    p0 = n * obs.offset
    return shapely.Polygon(
        [p0 - far * t, p0 + far * t, p0 + far * t - far * n, p0 - far * t - far * n]
    )


def swept_collisions(vehicle: Vehicle, q, obstacles, regions=None):
    """``(area, obstacle name)``: the largest overlap of the region a body sweeps between two
    consecutive samples (:func:`swept_regions`) with an obstacle (0 when none meets one)."""
    worst, name = 0.0, None
    for rs in swept_regions(vehicle, q) if regions is None else regions:
        tree = shapely.STRtree(rs)
        for obs in obstacles:
            shape = (
                _halfplane_shape(obs)
                if obs.kind == "halfplane"
                else obs.shape.buffer(obs.radius, quad_segs=64)
                if obs.kind == "circle"
                else obs.shape
            )
            hit = tree.query(shape, predicate="intersects")
            if len(hit):
                area = float(shapely.area(shapely.intersection(rs[hit], shape)).max())
                if area > worst:
                    worst, name = area, obs.name
    return worst, name


def swept_clearance(vehicle: Vehicle, q, obstacles, margin: float, regions=None):
    """``(distance, obstacle name)``: the smallest distance of a region swept between two
    samples from an obstacle, among those closer than ``margin`` (``inf, None``: none is)."""
    best, name = math.inf, None
    for rs in swept_regions(vehicle, q) if regions is None else regions:
        tree = shapely.STRtree(rs)
        for obs in obstacles:
            if obs.kind == "halfplane":  # a convex region's nearest point is a vertex
                xy, idx = shapely.get_coordinates(rs, return_index=True)
                d = np.full(len(rs), np.inf)
                np.minimum.at(d, idx, xy @ obs.normal - obs.offset)
                d = np.maximum(d, 0.0)
            else:
                reach = margin + obs.radius
                hit = tree.query(obs.shape, predicate="dwithin", distance=reach)
                d = shapely.distance(rs[hit], obs.shape) - obs.radius
            if d.size and d.min() < best:
                best, name = float(d.min()), obs.name
    return (best, name) if best < margin else (math.inf, None)


# ---------------------------------------------------------------- the check


def check(scene, basis, lam, steps: int, tol: float | None = None) -> Check:
    """Check the plan ``λ`` (on ``basis``) of ``scene`` independently of the planner.

    ``scene`` is anything with ``describe()`` giving its plain description (a
    :class:`~endoik.planning.scene.Scene`), or that description itself (a dict)."""
    problem = scene if isinstance(scene, dict) else scene.describe()
    vehicle = vehicle_of(problem["vehicle"])
    model = vehicle.model
    obstacles = [obstacle_of(o) for o in problem.get("obstacles", ())]
    tol = float(problem["tol"]) if tol is None else tol
    margin = float(problem["margin"]) if problem.get("margin_given") else None
    samples = sample_count(steps)
    t, q, u = integrate(model.fields, basis, problem["start"], lam, samples)
    if not np.all(np.isfinite(q)):
        return Check(
            Status.NOT_REACHED,
            float("inf"),
            {},
            float("nan"),
            "integration",
            t,
            q,
            u,
            0.0,
            0,
            margin,
        )
    goal_error = float(np.linalg.norm(goal_offset(model, q[-1], problem["goal"])))
    viol = {}
    for name, (lo, hi) in problem.get("bounds", {}).items():
        x = _bound_values(model, name, t, q, u)
        viol[name] = float(max(0.0, np.max(lo - x), np.max(x - hi)))
    clearance, near = math.inf, None
    if obstacles:
        c, which = sample_clearances(vehicle, q, obstacles)
        i = int(np.argmin(c))
        clearance, near = float(c[i]), obstacles[which[i]].name
    viol["collision"] = float(max(0.0, -clearance))
    regions = swept_regions(vehicle, q) if obstacles else []
    swept, swept_obstacle = swept_collisions(vehicle, q, obstacles, regions)
    viol["swept_collision"] = swept
    names = {"collision": f"collision with {near}"}
    names["swept_collision"] = f"collision with {swept_obstacle} between samples"
    if margin is not None:
        viol["margin"] = float(max(0.0, margin - clearance))
        names["margin"] = f"clearance {clearance:.6g} < margin {margin:g} to {near}"
        gap, gap_obstacle = swept_clearance(vehicle, q, obstacles, margin, regions)
        viol["swept_margin"] = float(max(0.0, margin - gap))
        names["swept_margin"] = (
            f"clearance {gap:.6g} < margin {margin:g} to {gap_obstacle} between samples"
        )
    broken = {name: v / _tolerance(name) for name, v in viol.items() if v > _tolerance(name)}
    if "collision" in broken or "swept_collision" in broken:  # a collision before a margin
        broken = {k: v for k, v in broken.items() if k not in ("margin", "swept_margin")}
    if "margin" in broken:  # short of it at a sample: so is the region between
        broken.pop("swept_margin", None)
    worst = None
    if broken:
        worst = max(broken, key=broken.get)
        worst = names.get(worst, worst)
    if goal_error >= tol:
        status = Status.NOT_REACHED
    elif broken:
        status = Status.INFEASIBLE
    else:
        status = Status.CONVERGED
    return Check(
        status,
        goal_error,
        viol,
        float(clearance),
        worst,
        t,
        q,
        u,
        path_length(q),
        reversals(forward_speed(model, q, u)),
        margin,
    )


def _tolerance(name: str) -> float:
    if name == "collision":
        return PENETRATION_TOL
    if name == "swept_collision":
        return SWEPT_AREA_TOL
    if name in ("margin", "swept_margin"):
        return MARGIN_TOL
    return BOUND_TOL
