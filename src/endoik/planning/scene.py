"""A planning problem in one TOML file: the vehicle, the horizon, start, goal, bounds, obstacles.

Keys (``[...]`` tables, ``[[...]]`` arrays of tables)::

    system = "car"              # car, car-trailer, unicycle, or a system file (.toml, .py);
                                # or a mobile manipulator (unicycle-3link, car-2link, a file
                                # with an [arm] table): goal is then the tool's task point
    pose = ["x", "y", "theta"]  # a system file's: the state names of the body's pose
    T = 8.0                     # optional horizon (s); absent: the shortest within the bounds
    start = [x, y, θ, φ]        # the state at t = 0
    goal = [x, y, θ, φ]         # the task-space point k(q(T)) (the whole state)
    rest = false                # optional: u(0) = u(T) = 0
    tol = 1e-3                  # optional: goal tolerance
    margin = 0.02               # optional: clearance kept from obstacles (checked if given)
    [planner]                   # optional: the planner's settings by name (not the problem)
    name, description           # optional
    [parameters]                # wheelbase; hitch_length for car-trailer
    [footprint]                 # length, width, rear_overhang (or radius for the unicycle)
    [[footprint.trailers]]      # the trailer's length, width, rear_overhang
    [bounds]                    # inputs, states, hitch angles, a, rear_speed,
                                # rear_acceleration by name: [low, high]
    drop_overlapping = false    # optional: drop the pieces that overlap the start or the
                                # goal footprint (sensor noise), and report them
    [[obstacles]]               # type = circle | box | polygon | halfplane | polyline |
                                # points (a sensor's chains and returns)

Polygons are simple, in either orientation, convex or not (split into convex
pieces).  A ``polyline`` (``points``, an open chain, and ``thickness``, default 0) is one box
per segment; ``points`` (``points`` and ``radius``) is one disc per point.
Coordinates are world coordinates (up to :data:`MAX_WORLD` in
magnitude): the scene is planned in a local frame whose origin is the start's
position, and reported back in world coordinates.

Every problem in a file raises :class:`~endoik.common.errors.InputError` naming the
key: a missing key, a bound with low > high or an unknown name, a
self-intersecting polygon, a start outside a bound, a start or goal whose
footprint overlaps an obstacle (named).
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field, fields
from importlib import resources
from pathlib import Path

import numpy as np

from ..common.errors import InputError, brief
from ..common.textfile import read_text
from ..common.validate import finite_number as _number
from .geometry import Circle, HalfPlane, Polygon, box
from .polygons import convex_pieces, simple_polygon
from .vehicles import Vehicle, make_vehicle

MAX_WORLD = 1e10
"""Largest world coordinate (metres): the float64 spacing there is 2e-6 m."""

MAX_EXTENT = 1e5
"""Largest distance of anything in a scene from its start (metres)."""

REQUIRED = ("system", "start", "goal")
OPTIONAL = (
    "T",
    "parameters",
    "footprint",
    "bounds",
    "obstacles",
    "rest",
    "tol",
    "margin",
    "name",
    "description",
    "pose",
    "planner",
    "drop_overlapping",
    "arm_radius",
    "arm_obstacles",
)
ARM_KEYS = ("arm_radius", "arm_obstacles")
"""The keys of a scene whose vehicle carries an arm only."""
MOVED = {
    "harmonics": "local.harmonics",
    "steps": "local.steps",
    "weight": "weight",
    "starts": "local.starts",
    "lam0": "local.lam0",
}
"""Planner settings that scenes once held, and their names in the ``[planner]`` table."""
OBSTACLE_KEYS = {
    "circle": ("center", "radius"),
    "box": ("center", "size", "angle"),
    "polygon": ("points",),
    "halfplane": ("normal", "offset"),
    "polyline": ("points", "thickness"),
    "points": ("points", "radius"),
}
OPTIONAL_OBSTACLE_KEYS = ("angle", "thickness")

MIN_LINE_WIDTH = 1e-3
"""Metres: a polyline of ``thickness = 0`` is a chain of boxes this wide (a segment has no
area and every piece is a convex polygon); the extra half-millimetre each side is obstacle,
on the safe side."""

MAX_PIECES = 20_000
"""Most convex pieces in a scene (a polyline's segments, a point cloud's points, a
polygon's convex parts, counted together)."""


@dataclass(frozen=True, eq=False)
class Scene:
    """One planning problem, checked."""

    name: str
    vehicle: Vehicle
    T: float | None
    start: np.ndarray
    goal: np.ndarray
    bounds: dict
    obstacles: tuple
    rest: bool = False
    tol: float = 1e-3
    margin: float = 0.02
    description: str = ""
    planner: tuple = ()
    source: str = ""
    overridden: tuple[str, ...] = field(default_factory=tuple)
    origin: tuple[float, float] = (0.0, 0.0)
    given: tuple[str, ...] = field(default_factory=tuple)
    """The top-level keys the scene's table gave (``margin`` among them: a margin to check)."""
    dropped: tuple[str, ...] = field(default_factory=tuple)
    """The pieces left out because they overlap the start or the goal footprint
    (``drop_overlapping = true``), by name."""

    @classmethod
    def from_toml(cls, path) -> Scene:
        """A scene file (TOML) by path, or a built-in scene by name."""
        return load_scene(path)

    @classmethod
    def from_dict(cls, data: dict, name: str = "scene") -> Scene:
        """A scene from its table (the TOML file's keys)."""
        return scene_from_dict(data, name, "dict")

    @classmethod
    def from_tpcap(cls, path) -> Scene:
        """A case file of the TPCAP parking benchmark (:mod:`~endoik.planning.tpcap`)."""
        from .tpcap import read_tpcap

        return scene_from_dict(read_tpcap(path), Path(path).stem, str(path))

    def describe(self) -> dict:
        """The problem as plain data, in the local frame (what the independent check reads):
        ``vehicle`` (:meth:`Vehicle.describe`), ``start``, ``goal``, ``bounds`` by name
        (``[low, high]``), ``obstacles`` (each a convex piece: ``type`` ``polygon`` with
        counter-clockwise ``points``, ``circle`` with ``center`` and ``radius``, ``halfplane``
        with ``normal`` and ``offset``; and its ``name``), ``tol``, ``margin`` and
        ``margin_given`` (whether the scene set its margin: only then is it checked)."""
        return dict(
            vehicle=self.vehicle.describe(),
            start=np.asarray(self.start, dtype=float).tolist(),
            goal=np.asarray(self.goal, dtype=float).tolist(),
            bounds={k: [float(lo), float(hi)] for k, (lo, hi) in self.bounds.items()},
            obstacles=[o.describe() for o in self.obstacles],
            tol=float(self.tol),
            margin=float(self.margin),
            margin_given="margin" in self.given,
        )

    def to_world(self, q) -> np.ndarray:
        """States ``(..., n)`` of the local frame in world coordinates."""
        q = np.array(q, dtype=float)
        q[..., :2] += np.asarray(self.origin)
        return q

    def with_start(self, start) -> Scene:
        """The same scene from another start, in its local frame (checked like a scene's own:
        its length, finite entries within :data:`MAX_EXTENT`, bounds, footprint clear)."""
        from dataclasses import replace

        s = self.vehicle.system
        try:
            values = np.asarray(start, dtype=float).tolist()
        except (TypeError, ValueError, OverflowError):
            raise InputError("start", "an array of numbers", brief(start)) from None
        q = _vector(values, "start", s.n_states, s.state_names, MAX_EXTENT)
        new = replace(self, start=q)
        _refuse_overlaps(new, _overlaps(new))
        return new


def builtin_names() -> tuple[str, ...]:
    """The built-in scenes shipped with the package."""
    folder = resources.files(__package__) / "scenes"
    return tuple(sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml")))


def builtin_text(name: str) -> str:
    """The TOML text of a built-in scene (a template for a scene file of one's own)."""
    if name not in builtin_names():
        raise InputError(
            "scene", f"one of the built-in scenes ({', '.join(builtin_names())})", repr(name)
        )
    return (resources.files(__package__) / "scenes" / f"{name}.toml").read_text()


def load_scene(spec: str):
    """A built-in scene by name, a scene file by path, or a TPCAP case (``.csv``): a
    :class:`Scene`, or a :class:`~endoik.planning.reach.ReachScene` for a vehicle with
    an arm."""
    text_spec = str(spec)
    if text_spec.lower().endswith(".csv"):
        return Scene.from_tpcap(text_spec)
    if text_spec in builtin_names():
        text = builtin_text(text_spec)
        source = f"built-in:{text_spec}"
    else:
        path = Path(text_spec)
        if not path.is_file():
            raise InputError(
                "scene",
                f"a scene file or one of the built-in scenes ({', '.join(builtin_names())})",
                repr(text_spec),
            )
        text = read_text(path, "scene")
        source = str(path)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError("scene", "a TOML file", f"{source}: {exc}") from None
    except RecursionError:
        raise InputError("scene", "a TOML file nested at most a few levels", source) from None
    builtin = source.startswith("built-in")
    default_name = text_spec if builtin else Path(text_spec).stem
    folder = resources.files(__package__) / "scenes" if builtin else Path(text_spec).parent
    return scene_from_dict(data, default_name, source, folder)


def scene_from_dict(
    data: dict, default_name: str = "scene", source: str = "", folder=None, vehicle=None
):
    """Check a parsed scene table and build a :class:`Scene` (a system file it names is
    looked for in ``folder``, the scene file's, else the working folder); a
    :class:`~endoik.planning.reach.ReachScene` when ``system`` is a mobile manipulator.
    ``vehicle``: the vehicle to use instead of the one ``system`` names."""
    _check_keys(data)
    system = data["system"]
    if not isinstance(system, str):
        raise InputError(
            "system", "a built-in name such as 'car', or a system file's path", repr(system)
        )
    if vehicle is None:
        from .reach import is_manipulator

        mm = is_manipulator(system, folder)
        if mm is not None:
            return _reach_scene(data, mm, default_name, source, folder)
        for key in ARM_KEYS:
            if key in data:
                raise InputError(key, "a vehicle with an arm (a mobile manipulator's system)")
        parameters = _table(data.get("parameters", {}), "parameters")
        footprint = _table(data.get("footprint", {}), "footprint")
        vehicle = make_vehicle(system, parameters, footprint, data.get("pose"), folder)
    T = _horizon(data)
    start, goal, origin = _start_and_goal(data, vehicle)
    bounds, overridden = _bounds(data, vehicle)
    obstacles = _obstacles(data, origin)
    scene = Scene(
        name=_text(data.get("name", default_name), "name", 200),
        vehicle=vehicle,
        T=T,
        start=start,
        goal=goal,
        bounds=bounds,
        obstacles=obstacles,
        description=_text(data.get("description", ""), "description", 10_000, "\n\t"),
        source=source,
        overridden=overridden,
        origin=(float(origin[0]), float(origin[1])),
        given=tuple(data),
        **_task_keys(data),
        planner=_planner_table(data),
    )
    drop = data.get("drop_overlapping", False)
    if not isinstance(drop, bool):
        raise InputError("drop_overlapping", "true or false", repr(drop))
    _check_bounds_at_start(scene)
    overlaps = _overlaps(scene)
    if not drop:
        _refuse_overlaps(scene, overlaps)
        return scene
    from dataclasses import replace

    gone = {id(o) for o, _, _ in overlaps}
    kept = tuple(o for o in scene.obstacles if id(o) not in gone)
    return replace(scene, obstacles=kept, dropped=tuple(o.name for o, _, _ in overlaps))


def _reach_scene(data: dict, mm, default_name: str, source: str, folder):
    """The :class:`~endoik.planning.reach.ReachScene` of a scene table whose ``system`` is
    the mobile manipulator ``mm``: its platform's scene, and the tool's target."""
    from .reach import ReachScene, platform_vehicle

    if "parameters" in data:
        raise InputError("parameters", "no [parameters] for a mobile manipulator (it has its own)")
    if "pose" in data:
        raise InputError("pose", "no pose for a mobile manipulator (its platform's is x, y, theta)")
    footprint = _table(data.get("footprint", {}), "footprint")
    vehicle = platform_vehicle(mm, footprint)
    target = _vector(data["goal"], "goal", len(mm.task_names), mm.task_names, MAX_WORLD)
    platform = {k: v for k, v in data.items() if k not in ARM_KEYS}
    platform["goal"] = data["start"]  # the placement is chosen when planning
    scene = scene_from_dict(platform, default_name, source, folder, vehicle=vehicle)
    target[:2] -= np.asarray(scene.origin)
    if np.max(np.abs(target[:2])) > MAX_EXTENT:
        raise InputError(
            "goal", f"a position within {MAX_EXTENT:g} m of the start", target[:2].tolist()
        )
    return ReachScene(scene, mm, target, *_arm_obstacles(data, scene.origin))


def _arm_obstacles(data: dict, origin) -> tuple:
    """``(obstacles, radius)`` of the arm's links: ``[[arm_obstacles]]`` and ``arm_radius``."""
    from ..manipulators.links import ArmObstacle

    radius = _number(data.get("arm_radius", 0.05), "arm_radius")
    if not 0.0 <= radius <= MAX_EXTENT:
        raise InputError("arm_radius", f"a radius within [0, {MAX_EXTENT:g}] m", radius)
    entries = data.get("arm_obstacles", [])
    if not isinstance(entries, list) or len(entries) > 1000:
        raise InputError("arm_obstacles", "at most 1000 [[arm_obstacles]] tables", type(entries))
    found = tuple(
        ArmObstacle.from_entry(e, f"arm_obstacles[{i}]", origin) for i, e in enumerate(entries)
    )
    return found, radius


_DEFAULTS = {f.name: f.default for f in fields(Scene)}
"""The defaults of the optional scene keys: the :class:`Scene` fields' own."""


def _check_keys(data) -> None:
    if not isinstance(data, dict):
        raise InputError("scene", "a table of scene keys (a dict)", type(data).__name__)
    for key in REQUIRED:
        if key not in data:
            raise InputError(key, f"the key {key!r} in the scene (required: {', '.join(REQUIRED)})")
    for key in data:
        if key in MOVED:
            raise InputError(
                key,
                f"{MOVED[key]} in the [planner] table (a setting of the planner, not the scene's)",
                repr(key),
            )
        if key not in REQUIRED + OPTIONAL:
            raise InputError(key, f"a scene key ({', '.join(REQUIRED + OPTIONAL)})", repr(key))


def _horizon(data: dict) -> float | None:
    if "T" not in data:
        return None
    T = _number(data["T"], "T")
    if not 1e-3 <= T <= 1e5:
        raise InputError("T", "a horizon within [1e-3, 1e5] s (or no T: the shortest)", T)
    return T


def _start_and_goal(data: dict, vehicle):
    """Start and goal in the local frame, and the frame's origin (the start's position)."""
    s = vehicle.system
    start = _vector(data["start"], "start", s.n_states, s.state_names, MAX_WORLD)
    goal = _vector(data["goal"], "goal", s.n_outputs, s.output_names, MAX_WORLD)
    origin = np.array([start[0], start[1]])
    start[:2] -= origin
    goal[:2] -= origin
    if np.max(np.abs(goal[:2])) > MAX_EXTENT:
        raise InputError(
            "goal", f"a position within {MAX_EXTENT:g} m of the start", goal[:2].tolist()
        )
    return start, goal, origin


def _bounds(data: dict, vehicle) -> tuple[dict, tuple[str, ...]]:
    """The vehicle's default bounds with the scene's ``[bounds]``, and the names overridden."""
    bounds = dict(vehicle.default_bounds)
    overridden = []
    for name, value in _table(data.get("bounds", {}), "bounds").items():
        if name not in vehicle.bound_names:
            raise InputError(
                f"bounds.{name}",
                f"an input, state or hitch name of {vehicle.name} "
                f"({', '.join(vehicle.bound_names)})",
                repr(name),
            )
        pair = _vector(value, f"bounds.{name}", 2, ("low", "high"))
        if pair[0] > pair[1]:
            raise InputError(f"bounds.{name}", "low <= high", f"[{pair[0]:g}, {pair[1]:g}]")
        if name in bounds:
            overridden.append(name)
        bounds[name] = (float(pair[0]), float(pair[1]))
    return bounds, tuple(overridden)


def _obstacles(data: dict, origin) -> tuple:
    raw = data.get("obstacles", [])
    if not isinstance(raw, list):
        raise InputError("obstacles", "an array of tables [[obstacles]]", type(raw).__name__)
    if len(raw) > MAX_OBSTACLES:
        raise InputError("obstacles", f"at most {MAX_OBSTACLES} obstacles", len(raw))
    pieces = []
    for i, o in enumerate(raw):
        pieces += _obstacle(o, i, origin)
        if len(pieces) > MAX_PIECES:
            raise InputError("obstacles", f"at most {MAX_PIECES} convex pieces in all", "more")
    return tuple(pieces)


def _task_keys(data: dict) -> dict:
    """``rest``, ``tol`` and ``margin``, checked."""
    rest = data.get("rest", _DEFAULTS["rest"])
    if not isinstance(rest, bool):
        raise InputError("rest", "true or false", repr(rest))
    tol = _number(data.get("tol", _DEFAULTS["tol"]), "tol")
    margin = _number(data.get("margin", _DEFAULTS["margin"]), "margin")
    if not 1e-9 <= tol <= 0.1:
        raise InputError("tol", "a goal tolerance within [1e-9, 0.1]", tol)
    if not 0 <= margin <= 10:
        raise InputError("margin", "a clearance within [0, 10] m", margin)
    return dict(rest=rest, tol=tol, margin=margin)


def _planner_table(data: dict) -> tuple:
    """The ``[planner]`` table: settings by dotted name, checked against
    :class:`~endoik.planning.settings.PlannerSettings` (``(name, value)`` pairs)."""
    from .settings import PlannerSettings, flat_table

    table = data.get("planner", {})
    flat = flat_table(table, "planner")
    PlannerSettings().with_overrides(flat, "planner")  # every name and value checked
    return tuple((k, tuple(v) if isinstance(v, list) else v) for k, v in flat.items())


def _check_bounds_at_start(scene: Scene) -> None:
    """Every bound on a state or a derived quantity holds at the start."""
    s = scene.vehicle.system
    for name, (lo, hi) in scene.bounds.items():
        if name in scene.vehicle.motion_names:
            continue
        if name in s.state_names:
            value = scene.start[s.state_names.index(name)]
        elif name in scene.vehicle.derived_names:
            value = np.asarray(scene.vehicle.derived(scene.start[None]))[0][
                scene.vehicle.derived_names.index(name)
            ]
        else:
            continue
        if not lo <= value <= hi:
            raise InputError("start", f"{name} within its bound [{lo:g}, {hi:g}]", f"{value:g}")


def _overlaps(scene: Scene) -> list:
    """``(piece, "start" | "goal", depth)`` for each piece that overlaps the start or the
    goal footprint (the goal's only when the goal is a whole state), each piece once."""

    from .geometry import BoxIndex, obstacle_clearance
    from .vehicles import body_polygons

    s = scene.vehicle.system
    points = [("start", scene.start)]
    if tuple(s.output_names) == tuple(s.state_names):
        points.append(("goal", scene.goal))
    index = BoxIndex.of_obstacles(scene.obstacles)
    found, seen = [], set()
    for label, q in points:
        polys = body_polygons(scene.vehicle, np.asarray(q, dtype=float))
        lo, hi = np.reshape(_bounding_box(polys), (2, 2))
        near = index.pairs(lo[None], hi[None])[1]
        for i in sorted(set(near.tolist()) | _halfplanes(scene.obstacles)):
            obs = scene.obstacles[i]
            gap = min(obstacle_clearance(p, obs) for p in polys)
            if gap < 0 and i not in seen:
                seen.add(i)
                found.append((obs, label, -gap))
    return found


def _refuse_overlaps(scene: Scene, overlaps) -> None:
    if overlaps:
        obs, label, depth = overlaps[0]
        more = f" (and {len(overlaps) - 1} more pieces)" if len(overlaps) > 1 else ""
        raise InputError(
            label,
            "a footprint clear of every obstacle (or drop_overlapping = true)",
            f"it overlaps obstacle {obs.name!r} by {depth:.3g} m{more}",
        )


def _halfplanes(obstacles) -> set:
    return {i for i, o in enumerate(obstacles) if isinstance(o, HalfPlane)}


def _bounding_box(polys) -> tuple:
    """``(xmin, ymin, xmax, ymax)`` of footprint pieces (shapely polygons, or
    ``(centre, radius)``)."""
    lo, hi = np.full(2, np.inf), np.full(2, -np.inf)
    for p in polys:
        if isinstance(p, tuple):
            c, r = np.asarray(p[0], dtype=float), float(p[1])
            lo, hi = np.minimum(lo, c - r), np.maximum(hi, c + r)
        else:
            b = np.asarray(p.bounds, dtype=float)
            lo, hi = np.minimum(lo, b[:2]), np.maximum(hi, b[2:])
    return (*lo, *hi)


MAX_OBSTACLES = 1000
"""Most obstacles in a scene."""


def _obstacle(entry, i: int, origin) -> list:
    """The obstacle ``entry`` in the local frame: one or more convex pieces."""
    where = f"obstacles[{i}]"
    if not isinstance(entry, dict):
        raise InputError(where, "a table", type(entry).__name__)
    kind = entry.get("type")
    if kind not in OBSTACLE_KEYS:
        raise InputError(f"{where}.type", f"one of {', '.join(OBSTACLE_KEYS)}", repr(kind))
    name = str(entry.get("name", f"{kind} {i + 1}"))
    keys = OBSTACLE_KEYS[kind]
    for key in entry:
        if key not in keys + ("type", "name"):
            raise InputError(f"{where}.{key}", f"a key of a {kind} ({', '.join(keys)})", repr(key))
    for key in keys:
        if key not in entry and key not in OPTIONAL_OBSTACLE_KEYS:
            raise InputError(f"{where}.{key}", f"the key {key!r} of a {kind}")
    if kind == "circle":
        c = _vector(entry["center"], f"{where}.center", 2, None, MAX_WORLD) - origin
        r = _number(entry["radius"], f"{where}.radius")
        if not 0 < r <= MAX_EXTENT:
            raise InputError(f"{where}.radius", f"a radius within (0, {MAX_EXTENT:g}] m", r)
        return [Circle(tuple(c.tolist()), r, name)]
    if kind == "box":
        c = _vector(entry["center"], f"{where}.center", 2, None, MAX_WORLD) - origin
        size = _vector(entry["size"], f"{where}.size", 2, ("length", "width"))
        if np.any(size <= 0) or np.any(size > MAX_EXTENT):
            raise InputError(
                f"{where}.size", f"a length and width within (0, {MAX_EXTENT:g}] m", size.tolist()
            )
        angle = _number(entry.get("angle", 0.0), f"{where}.angle")
        return [box(c, size, angle, name)]
    if kind == "polygon":
        raw = entry["points"]
        if not isinstance(raw, list) or len(raw) > 10_000:
            raise InputError(f"{where}.points", "a list of at most 10000 points [x, y]")
        for p in raw:
            _vector(p, f"{where}.points", 2, ("x", "y"), MAX_WORLD)
        local = (np.asarray(raw, dtype=float) - origin).tolist()
        poly = simple_polygon(local, f"{where}.points")
        return [Polygon(tuple(map(tuple, piece.tolist())), name) for piece in convex_pieces(poly)]
    if kind in ("polyline", "points"):
        return _sensor_pieces(entry, kind, where, name, origin)
    n = _vector(entry["normal"], f"{where}.normal", 2, None)
    scale = float(np.max(np.abs(n)))
    if scale == 0:
        raise InputError(f"{where}.normal", "a non-zero normal")
    n = n / scale  # no overflow in the norm
    norm = float(np.linalg.norm(n))
    offset = _number(entry["offset"], f"{where}.offset") / scale
    if abs(offset / norm) > MAX_WORLD:
        raise InputError(f"{where}.offset", f"a line within {MAX_WORLD:g} m of the origin", offset)
    offset = offset / norm - float((n / norm) @ origin)
    return [HalfPlane(tuple((n / norm).tolist()), offset, name)]


def _point_list(raw, where: str, least: int, origin) -> np.ndarray:
    """``points`` as an ``(n, 2)`` array in the local frame, ``least ≤ n ≤ MAX_PIECES``."""
    if not isinstance(raw, list) or not least <= len(raw) <= MAX_PIECES:
        raise InputError(where, f"a list of {least} to {MAX_PIECES} points [x, y]", brief(raw))
    for p in raw:
        _vector(p, where, 2, ("x", "y"), MAX_WORLD)
    return np.asarray(raw, dtype=float) - origin


def _sensor_pieces(entry, kind: str, where: str, name: str, origin) -> list:
    """A ``polyline`` as one box per segment (``thickness`` wide, :data:`MIN_LINE_WIDTH` at
    least; a segment of zero length is left out), ``points`` as one disc per point."""
    if kind == "points":
        pts = _point_list(entry["points"], f"{where}.points", 1, origin)
        r = _number(entry["radius"], f"{where}.radius")
        if not 0 < r <= MAX_EXTENT:
            raise InputError(f"{where}.radius", f"a radius within (0, {MAX_EXTENT:g}] m", r)
        return [Circle(tuple(p.tolist()), r, f"{name} point {j + 1}") for j, p in enumerate(pts)]
    pts = _point_list(entry["points"], f"{where}.points", 2, origin)
    t = _number(entry.get("thickness", 0.0), f"{where}.thickness")
    if not 0 <= t <= MAX_EXTENT:
        raise InputError(f"{where}.thickness", f"a thickness within [0, {MAX_EXTENT:g}] m", t)
    width = max(t, MIN_LINE_WIDTH)
    out = []
    for j, (a, b) in enumerate(zip(pts[:-1], pts[1:], strict=True)):
        d = b - a
        length = float(np.hypot(*d))
        if length == 0.0:
            continue
        angle = float(np.arctan2(d[1], d[0]))
        size = (length + (width if t > 0 else 0.0), width)  # a thick line's joints are covered
        out.append(box(0.5 * (a + b), size, angle, f"{name} segment {j + 1}"))
    if not out:
        raise InputError(f"{where}.points", "a chain with a segment of non-zero length")
    return out


def _text(value, where: str, longest: int, allowed: str = "") -> str:
    """Printable text (no control characters but those ``allowed``), at most ``longest``."""
    import unicodedata

    if not isinstance(value, str) or len(value) > longest:
        raise InputError(where, f"a string of at most {longest} characters", brief(value))
    bad = [c for c in value if unicodedata.category(c).startswith("C") and c not in allowed]
    if bad:
        raise InputError(where, "printable text (no control characters)", ascii(bad[0]))
    return value


def _table(value, where):
    if not isinstance(value, dict):
        raise InputError(where, "a table", type(value).__name__)
    return dict(value)


def _vector(value, where, length, names, limit=None):
    if not isinstance(value, list) or not all(
        isinstance(v, int | float) and not isinstance(v, bool) for v in value
    ):
        raise InputError(where, "an array of numbers", brief(value))
    arr = np.asarray([_number(v, where) for v in value], dtype=float)
    if length is not None and arr.shape != (length,):
        spelled = f" ({', '.join(names)})" if names else ""
        raise InputError(where, f"{length} numbers{spelled}", len(value))
    if limit is not None and np.any(np.abs(arr) > limit):
        raise InputError(where, f"numbers with |x| <= {limit:g}", brief(value))
    return arr
