"""A planning problem in one TOML file: the vehicle, the horizon, start, goal, bounds, obstacles.

Keys (``[...]`` tables, ``[[...]]`` arrays of tables)::

    system = "car"              # car, car-trailer or unicycle
    T = 8.0                     # horizon (s)
    start = [x, y, θ, φ]        # the state at t = 0
    goal = [x, y, θ, φ]         # the task-space point k(q(T)) (the whole state)
    rest = false                # optional: u(0) = u(T) = 0
    tol = 1e-3                  # optional: goal tolerance
    harmonics = [3, 4]          # optional: Fourier harmonics per input
    steps = 200                 # optional: RK4 steps on [0, T]
    margin = 0.02               # optional: clearance kept from obstacles in the plan
    weight = 10.0               # optional: the penalty weight w of the planner
    starts = 1                  # optional: initial guesses tried at once by the first run
    name, description           # optional
    [parameters]                # wheelbase; hitch_length for car-trailer
    [footprint]                 # length, width, rear_overhang (or radius for the unicycle)
    [[footprint.trailers]]      # the trailer's length, width, rear_overhang
    [bounds]                    # inputs, states, hitch angles by name: [low, high]
    [[obstacles]]               # type = circle | box | polygon | halfplane

Every problem in a file raises :class:`~endoik.common.errors.InputError` naming the
key: a missing key, a bound with low > high or an unknown name, a clockwise
or non-convex polygon, a start outside a bound, a start or goal whose
footprint overlaps an obstacle (named).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from ...common.errors import InputError
from ...common.validate import integer_at_least
from .geometry import Circle, HalfPlane, Polygon, box, check_convex_ccw
from .vehicles import Vehicle, make_vehicle

REQUIRED = ("system", "T", "start", "goal")
OPTIONAL = (
    "parameters",
    "footprint",
    "bounds",
    "obstacles",
    "rest",
    "tol",
    "harmonics",
    "steps",
    "margin",
    "weight",
    "starts",
    "name",
    "description",
    "lam0",
)
OBSTACLE_KEYS = {
    "circle": ("center", "radius"),
    "box": ("center", "size", "angle"),
    "polygon": ("points",),
    "halfplane": ("normal", "offset"),
}


@dataclass(frozen=True, eq=False)
class Scene:
    """One planning problem, checked."""

    name: str
    vehicle: Vehicle
    T: float
    start: np.ndarray
    goal: np.ndarray
    bounds: dict
    obstacles: tuple
    rest: bool = False
    tol: float = 1e-3
    harmonics: tuple[int, ...] = (3, 4)
    steps: int = 200
    margin: float = 0.02
    weight: float = 10.0
    starts: int = 1
    description: str = ""
    lam0: tuple[float, ...] | None = None
    source: str = ""
    overridden: tuple[str, ...] = field(default_factory=tuple)

    def with_start(self, start) -> Scene:
        """The same scene from another start (checked like a scene's own)."""
        from dataclasses import replace

        new = replace(self, start=np.asarray(start, dtype=float))
        _check_start_goal(new)
        return new


def builtin_names() -> tuple[str, ...]:
    """The built-in scenes shipped with the package."""
    folder = resources.files(__package__) / "scenes"
    return tuple(sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml")))


def load_scene(spec: str) -> Scene:
    """A built-in scene by name, or a scene file by path."""
    text_spec = str(spec)
    if text_spec in builtin_names():
        text = (resources.files(__package__) / "scenes" / f"{text_spec}.toml").read_text()
        source = f"built-in:{text_spec}"
    else:
        path = Path(text_spec)
        if not path.is_file():
            raise InputError(
                "scene",
                f"a scene file or one of the built-in scenes ({', '.join(builtin_names())})",
                repr(text_spec),
            )
        text = path.read_text()
        source = str(path)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError("scene", "a TOML file", f"{source}: {exc}") from None
    default_name = text_spec if source.startswith("built-in") else Path(text_spec).stem
    return scene_from_dict(data, default_name, source)


def scene_from_dict(data: dict, default_name: str = "scene", source: str = "") -> Scene:
    """Check a parsed scene table and build a :class:`Scene`."""
    for key in REQUIRED:
        if key not in data:
            raise InputError(key, f"the key {key!r} in the scene (required: {', '.join(REQUIRED)})")
    for key in data:
        if key not in REQUIRED + OPTIONAL:
            raise InputError(key, f"a scene key ({', '.join(REQUIRED + OPTIONAL)})", repr(key))
    system = data["system"]
    if not isinstance(system, str):
        raise InputError("system", "a built-in name such as 'car'", repr(system))
    parameters = _table(data.get("parameters", {}), "parameters")
    footprint = _table(data.get("footprint", {}), "footprint")
    vehicle = make_vehicle(system, parameters, footprint)
    T = _number(data["T"], "T")
    if T <= 0:
        raise InputError("T", "a horizon > 0", T)
    sysm = vehicle.system
    start = _vector(data["start"], "start", sysm.n_states, sysm.state_names)
    goal = _vector(data["goal"], "goal", sysm.n_outputs, sysm.output_names)

    bounds = dict(vehicle.default_bounds)
    overridden = []
    for name, value in _table(data.get("bounds", {}), "bounds").items():
        if name not in vehicle.bound_names:
            raise InputError(
                f"bounds.{name}",
                f"an input, state or hitch name of {system} ({', '.join(vehicle.bound_names)})",
                repr(name),
            )
        pair = _vector(value, f"bounds.{name}", 2, ("low", "high"))
        if pair[0] > pair[1]:
            raise InputError(f"bounds.{name}", "low <= high", f"[{pair[0]:g}, {pair[1]:g}]")
        if name in bounds:
            overridden.append(name)
        bounds[name] = (float(pair[0]), float(pair[1]))

    raw = data.get("obstacles", [])
    if not isinstance(raw, list):
        raise InputError("obstacles", "an array of tables [[obstacles]]", type(raw).__name__)
    obstacles = tuple(_obstacle(o, i) for i, o in enumerate(raw))

    harmonics = data.get("harmonics", [3, 4] if system != "unicycle" else [3, 3])
    if (
        not isinstance(harmonics, list)
        or len(harmonics) != sysm.n_inputs
        or not all(isinstance(h, int) and not isinstance(h, bool) and h >= 1 for h in harmonics)
    ):
        raise InputError("harmonics", f"{sysm.n_inputs} integers >= 1", repr(harmonics))
    steps = integer_at_least(data.get("steps", 200), "steps", 10)
    rest = data.get("rest", False)
    if not isinstance(rest, bool):
        raise InputError("rest", "true or false", repr(rest))
    tol = _number(data.get("tol", 1e-3), "tol")
    margin = _number(data.get("margin", 0.02), "margin")
    if tol <= 0:
        raise InputError("tol", "a number > 0", tol)
    if margin < 0:
        raise InputError("margin", "a number >= 0", margin)
    weight = _number(data.get("weight", 10.0), "weight")
    if weight <= 0:
        raise InputError("weight", "a number > 0", weight)
    starts = integer_at_least(data.get("starts", 1), "starts", 1)
    lam0 = data.get("lam0")
    if lam0 is not None:
        lam0 = tuple(float(v) for v in _vector(lam0, "lam0", None, None))
    scene = Scene(
        name=str(data.get("name", default_name)),
        vehicle=vehicle,
        T=T,
        start=start,
        goal=goal,
        bounds=bounds,
        obstacles=obstacles,
        rest=rest,
        tol=tol,
        harmonics=tuple(harmonics),
        steps=steps,
        margin=margin,
        weight=weight,
        starts=starts,
        description=str(data.get("description", "")),
        lam0=lam0,
        source=source,
        overridden=tuple(overridden),
    )
    _check_start_goal(scene)
    return scene


def _check_start_goal(scene: Scene):
    from .checker import body_polygons, obstacle_clearance

    s = scene.vehicle.system
    for name, (lo, hi) in scene.bounds.items():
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
    points = [("start", scene.start)]
    if tuple(s.output_names) == tuple(s.state_names):
        points.append(("goal", scene.goal))
    for label, q in points:
        polys = body_polygons(scene.vehicle, np.asarray(q, dtype=float))
        for obs in scene.obstacles:
            gap = min(obstacle_clearance(p, obs) for p in polys)
            if gap < 0:
                raise InputError(
                    label,
                    "a footprint clear of every obstacle",
                    f"it overlaps obstacle {obs.name!r} by {-gap:.3g} m",
                )


def _obstacle(entry, i: int):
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
        if key not in entry and key != "angle":
            raise InputError(f"{where}.{key}", f"the key {key!r} of a {kind}")
    if kind == "circle":
        c = _vector(entry["center"], f"{where}.center", 2, None)
        r = _number(entry["radius"], f"{where}.radius")
        if r <= 0:
            raise InputError(f"{where}.radius", "a radius > 0", r)
        return Circle(tuple(c.tolist()), r, name)
    if kind == "box":
        c = _vector(entry["center"], f"{where}.center", 2, None)
        size = _vector(entry["size"], f"{where}.size", 2, ("length", "width"))
        if np.any(size <= 0):
            raise InputError(f"{where}.size", "a length and width > 0", size.tolist())
        angle = _number(entry.get("angle", 0.0), f"{where}.angle")
        return box(c, size, angle, name)
    if kind == "polygon":
        pts = check_convex_ccw(entry["points"], f"{where}.points")
        return Polygon(tuple(map(tuple, pts.tolist())), name)
    n = _vector(entry["normal"], f"{where}.normal", 2, None)
    norm = float(np.linalg.norm(n))
    if norm == 0:
        raise InputError(f"{where}.normal", "a non-zero normal")
    offset = _number(entry["offset"], f"{where}.offset")
    return HalfPlane(tuple((n / norm).tolist()), offset / norm, name)


def _table(value, where):
    if not isinstance(value, dict):
        raise InputError(where, "a table", type(value).__name__)
    return dict(value)


def _number(value, where):
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise InputError(where, "a finite number", repr(value))
    return float(value)


def _vector(value, where, length, names):
    if not isinstance(value, list) or not all(
        isinstance(v, int | float) and not isinstance(v, bool) for v in value
    ):
        raise InputError(where, "an array of numbers", repr(value))
    arr = np.asarray(value, dtype=float)
    if length is not None and arr.shape != (length,):
        spelled = f" ({', '.join(names)})" if names else ""
        raise InputError(where, f"{length} numbers{spelled}", len(value))
    if not np.all(np.isfinite(arr)):
        raise InputError(where, "finite numbers", repr(value))
    return arr
