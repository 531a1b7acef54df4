"""The vehicles a scene can name: their systems, bodies, parameters and default bounds.

A :class:`Vehicle` joins a :class:`~endoik.model.systems.ControlSystem` to what a
planner needs beyond it: the poses ``(x, y, θ)`` of its rigid bodies along a
state (the car and each trailer), its footprints, the derived quantities a
bound may name (the hitch angles ``hitch_i = θ_{i−1} − θ_i``), the bounds a
driver accepts by default (steering ``|φ| ≤ 0.6`` rad, hitch ``|hitch_i| ≤ 1``
rad), and what the front end needs: the sharpest arc it drives, its scale, the
state the second input steers.  Each kind of vehicle is one final class:
:class:`Car`, :class:`CarTrailer` (any number of trailers), :class:`Unicycle`,
and :class:`SystemVehicle` for a user's own system.  No code outside a vehicle
asks for a vehicle's kind; a new vehicle is a new class registered in
:data:`VEHICLES`.
"""

from __future__ import annotations

import abc
import functools
import math
from dataclasses import dataclass, field
from typing import ClassVar, final

import jax.numpy as jnp
import numpy as np

from ..common.errors import InputError
from ..common.validate import finite_number as _number
from .geometry import Discs, Rectangle

DEFAULT_STEERING_LIMIT = 0.6
"""Default steering bound ``|φ| ≤ 0.6`` rad (about 34°, a passenger car's)."""

DEFAULT_HITCH_LIMIT = 1.0
"""Default hitch bound ``|θ_{i−1} − θ_i| ≤ 1`` rad (about 57°, short of a jackknife)."""


def _xp(q):
    return np if isinstance(q, np.ndarray) else jnp


@dataclass(frozen=True, eq=False)
class Vehicle(abc.ABC):
    """A system with its bodies: what a scene's footprint and bounds refer to,
    and the bounds a driver accepts by default.

    Attributes
    ----------
    system : ControlSystem
    bodies : tuple
        One footprint per rigid body (:class:`Rectangle` or :class:`Discs`).
    parameters : dict
    default_bounds : dict
        ``name -> (low, high)``, applied unless a scene overrides them.
    """

    system: object
    bodies: tuple
    parameters: dict = field(default_factory=dict)
    default_bounds: dict = field(default_factory=dict)

    kind: ClassVar[str] = ""
    """The ``system`` name a scene gives for this vehicle."""

    default_harmonics: ClassVar[tuple[int, ...]] = (3, 4)
    """Harmonics per input of the local planner's Fourier basis."""

    searchable: ClassVar[bool] = True
    """Whether the front end (hybrid A* over the :attr:`pose_states`: the first body's pose
    and the trailers' headings) plans this vehicle; else the local planner does, which
    needs ``T``."""

    local_first: ClassVar[bool] = False
    """Whether a scene with ``T`` goes to the local planner first (one smooth motion on that
    very horizon), and to the front end only when that plan fails: for a vehicle whose
    search ends near the goal only (the trailers' headings) and leaves the refinement a
    correction to make at the end."""

    @property
    def name(self) -> str:
        return self.kind or self.system.name

    # -- the model ---------------------------------------------------------------------

    @property
    def derived_names(self) -> tuple[str, ...]:
        """Names of the derived quantities a bound may name (the hitch angles)."""
        return ()

    def derived(self, q):
        """The derived quantities of a state (or of states, ``(..., n)``), last axis."""
        return q[..., :0]

    @property
    def motion_names(self) -> tuple[str, ...]:
        """Quantities of the motion a bound may name: ``a = dv/dt``, the first input's rate."""
        return ("a",)

    def motion(self, q, u, h):
        """The :attr:`motion_names` quantities on a uniform grid of spacing ``h``: ``(N, k)``
        from states ``q (N, n)`` and inputs ``u (N, m)`` at the same instants (rates by
        central differences, one-sided at the ends)."""
        return _xp(q).gradient(u[:, 0], h)[:, None]

    @property
    def bound_names(self) -> tuple[str, ...]:
        s = self.system
        return tuple(s.input_names) + tuple(s.state_names) + self.derived_names + self.motion_names

    def time_exponent(self, name: str) -> int:
        """How a bounded quantity scales when the plan runs ``α`` times faster: ``α^e``
        (inputs and speeds 1, accelerations 2, states and hitch angles 0)."""
        if name in self.system.input_names or name == "rear_speed":
            return 1
        if name in ("a", "rear_acceleration"):
            return 2
        return 0

    def poses(self, q):
        """The pose ``(x, y, θ)`` of each body, ``(bodies, 3)``; NumPy in, NumPy out."""
        xp = _xp(q)
        return xp.stack([xp.stack([q[0], q[1], q[2]])])

    def describe(self) -> dict:
        """The vehicle as plain data (what the independent check reads): ``model`` (the
        ``system`` name), ``wheelbase`` and ``hitch_lengths`` where it has them, and
        ``bodies``, one footprint per rigid body (``shape`` ``rectangle`` with ``length``,
        ``width``, ``rear_overhang``; or ``discs`` with ``radius`` and local ``centers``)."""
        out = dict(model=self.name, bodies=[b.describe() for b in self.bodies])
        if "wheelbase" in self.parameters:
            out["wheelbase"] = float(self.parameters["wheelbase"])
        if "hitch_lengths" in self.parameters:
            out["hitch_lengths"] = [float(d) for d in self.parameters["hitch_lengths"]]
        return out

    # -- what the front end needs -------------------------------------------------------

    steering_state: ClassVar[int | None] = 2
    """The state the second input drives, fitted by the seed (a car's steering angle, a
    unicycle's heading); ``None``: the seed fits every input to the path instead."""

    def seed_harmonics(self, speed: int, steer: int) -> tuple[int, ...]:
        """The seed's harmonics per input, from those of the speed and of the steering."""
        return (speed, steer)

    def scale(self) -> tuple[float, float]:
        """``(width, length)`` of the first body: the search's cells and its cost of a gear
        change follow them."""
        body = self.bodies[0]
        if isinstance(body, Discs):
            c = np.asarray(body.centers, dtype=float).reshape(-1, 2)
            size = 2.0 * (body.radius + float(np.max(np.abs(c)))) if len(c) else 0.0
            return size, size
        return body.width, body.length

    @abc.abstractmethod
    def arc_curvature(self, bounds: dict, lock: float) -> float:
        """The largest curvature of the front end's arcs under ``bounds`` (``lock``: the
        fraction of the steering bound used, for vehicles that steer)."""

    def steering_of(self, curvature):
        """The steering state along arcs of ``curvature`` (seeded from the path), or ``None``
        when the vehicle has no steering state."""
        return None

    @property
    def pose_states(self) -> tuple[int, ...]:
        """The state coordinates a front-end node carries: the first body's ``(x, y, θ)``,
        then the states its path drives (the trailers' headings), :meth:`pose_rates`."""
        return (0, 1, 2)

    def pose_rates(self, heading, extra):
        """Rates of the :attr:`pose_states` after the first three per metre of the first
        body's signed travel, given its ``heading`` (``(...)``) and their values ``extra``
        (``(..., E)``); NumPy.  Zero columns for a single body."""
        return np.zeros_like(extra)


@final
@dataclass(frozen=True, eq=False)
class Unicycle(Vehicle):
    """The unicycle ``(x, y, θ)`` with inputs ``(v, ω)`` and a disc body."""

    kind: ClassVar[str] = "unicycle"
    default_harmonics: ClassVar[tuple[int, ...]] = (3, 3)

    def arc_curvature(self, bounds: dict, lock: float) -> float:
        """One over the body's radius (at least 25 cm): turns about as tight as the body."""
        return 1.0 / max(self.bodies[0].radius, 0.25)


@dataclass(frozen=True, eq=False)
class _Steered(Vehicle):
    """A vehicle with a kinematic car in front: states ``(x, y, θ, φ, …)``, inputs
    ``(v, w)`` (front-wheel speed and steering rate), ``θ' = v sin φ / L``: its rear axle
    follows arcs of curvature ``tan φ / L``."""

    steering_state: ClassVar[int] = 3

    @property
    def motion_names(self) -> tuple[str, ...]:
        """``a = dv/dt``, the rear-axle speed ``v cos φ`` and its rate ``rear_acceleration``."""
        return ("rear_speed", "a", "rear_acceleration")

    def motion(self, q, u, h):
        xp = _xp(q)
        v = u[:, 0]
        rear = v * xp.cos(q[:, 3])
        return xp.stack([rear, xp.gradient(v, h), xp.gradient(rear, h)], axis=1)

    def arc_curvature(self, bounds: dict, lock: float) -> float:
        """``tan(lock · φ_max) / L`` (``φ_max`` the steering bound, at most 1.4 rad)."""
        phi = min(abs(x) for x in bounds.get("phi", (-DEFAULT_STEERING_LIMIT,) * 2))
        return math.tan(lock * min(phi, 1.4)) / self.parameters["wheelbase"]

    def steering_of(self, curvature):
        return np.arctan(self.parameters["wheelbase"] * np.asarray(curvature))


@final
@dataclass(frozen=True, eq=False)
class Car(_Steered):
    """The kinematic car ``(x, y, θ, φ)`` with a rectangular body."""

    kind: ClassVar[str] = "car"


@final
@dataclass(frozen=True, eq=False)
class CarTrailer(_Steered):
    """The car with trailers ``(x, y, θ, φ, θ_1, …, θ_N)``: a body per trailer, hitched at
    the car's rear axle (``hitch_lengths``, axle to axle)."""

    kind: ClassVar[str] = "car-trailer"
    local_first: ClassVar[bool] = True  # its search ends the trailers near the goal only

    @property
    def derived_names(self) -> tuple[str, ...]:
        return tuple(f"hitch{i + 1}" for i in range(len(self.bodies) - 1))

    def derived(self, q):
        n = len(self.bodies) - 1
        headings = [q[..., 2]] + [q[..., 4 + i] for i in range(n)]
        pairs = zip(headings[:-1], headings[1:], strict=True)
        return _xp(q).stack([a - b for a, b in pairs], axis=-1)

    @property
    def pose_states(self) -> tuple[int, ...]:
        """The car's ``(x, y, θ)`` and each trailer's heading."""
        return (0, 1, 2) + tuple(range(4, 3 + len(self.bodies)))

    def pose_rates(self, heading, extra):
        """``dθ_i/dσ = ∏_{j<i} cos(θ_{j−1} − θ_j) · sin(θ_{i−1} − θ_i) / d_i`` per metre ``σ``
        of the car's rear axle: the system's drift field divided by ``v cos φ``."""
        out = np.empty_like(extra)
        speed, ahead = 1.0, heading
        for i, d in enumerate(self.parameters["hitch_lengths"]):
            th = extra[..., i]
            out[..., i] = speed * np.sin(ahead - th) / d
            speed, ahead = speed * np.cos(ahead - th), th
        return out

    def poses(self, q):
        xp = _xp(q)
        poses = [xp.stack([q[0], q[1], q[2]])]
        p = xp.stack([q[0], q[1]])
        for i, d in enumerate(self.parameters["hitch_lengths"]):
            th = q[4 + i]
            p = p - d * xp.stack([xp.cos(th), xp.sin(th)])
            poses.append(xp.stack([p[0], p[1], th]))
        return xp.stack(poses)


@final
@dataclass(frozen=True, eq=False)
class SystemVehicle(Vehicle):
    """A user's own system: its body's pose is ``(x, y, θ)`` at the state coordinates named
    in ``pose`` (the position the first two states, the heading any), its output the whole
    state, and the bounds are by the system's own input and state names.

    ``source`` is the system file's table when the system came from a TOML file (the
    independent check builds its own model from its expressions), else ``None`` (the check
    then evaluates the system's own ``G(q)`` in NumPy).

    A system whose state is its pose and that drives every arc of the plane
    (:attr:`drives_arcs`: a differential drive, a unicycle written as a file) is searched
    like the unicycle, and seeded with the inputs that drive the path
    (:attr:`steering_state` ``None``); any other is planned by the local planner, which
    needs ``T``.
    """

    pose: tuple = ("x", "y", "theta")
    source: dict | None = None
    steering_state: ClassVar[int | None] = None
    local_first: ClassVar[bool] = True

    def __post_init__(self):
        names = tuple(self.system.state_names)
        if len(self.pose) != 3:
            raise InputError("pose", "three state names: x, y and the heading", repr(self.pose))
        for name in self.pose:
            if name not in names:
                raise InputError(
                    "pose", f"state names of {self.system.name} ({', '.join(names)})", repr(name)
                )
        if tuple(self.pose[:2]) != names[:2]:
            raise InputError(
                "pose",
                f"the position first: the first two states of {self.system.name} "
                f"({', '.join(names[:2])}), then the heading",
                repr(list(self.pose)),
            )
        probe = np.linspace(0.3, 0.9, len(names))
        if self.system.n_outputs != len(names) or not np.allclose(
            np.asarray(self.system.output(probe)), probe
        ):
            raise InputError(
                "system", "a system whose output is its state (y = q: the goal is a state)"
            )

    @property
    def pose_index(self) -> tuple[int, int, int]:
        return tuple(self.system.state_names.index(n) for n in self.pose)

    @property
    def searchable(self) -> bool:
        return self.drives_arcs

    @functools.cached_property
    def drives_arcs(self) -> bool:
        """Whether the state is the pose ``(x, y, θ)`` and ``G(q)`` spans every velocity of
        an arc, ``(cos θ, sin θ, κ)`` for ``κ`` up to the search's sharpest, at sampled
        poses (least squares, to round-off): then the front end's arcs and Reeds–Shepp
        shots are paths the system drives."""
        if self.system.n_states != 3 or self.pose_index != (0, 1, 2):
            return False
        kappa = self.arc_curvature({}, 1.0)
        for q in np.random.default_rng(0).uniform(-3.0, 3.0, size=(8, 3)):
            G = np.asarray(self.system.vector_fields(q), dtype=float)
            for k in (-kappa, 0.0, kappa):
                w = np.array([math.cos(q[2]), math.sin(q[2]), k])
                u = np.linalg.lstsq(G, w, rcond=None)[0]
                if np.linalg.norm(G @ u - w) > 1e-9 * (1.0 + np.linalg.norm(w)):
                    return False
        return True

    def seed_harmonics(self, speed: int, steer: int) -> tuple[int, ...]:
        """Every input gets the steering's harmonics (its inputs mix speed and turning)."""
        return (max(speed, steer),) * self.system.n_inputs

    def poses(self, q):
        xp = _xp(q)
        i, j, k = self.pose_index
        return xp.stack([xp.stack([q[i], q[j], q[k]])])

    def arc_curvature(self, bounds: dict, lock: float) -> float:
        return 2.0 / max(self.scale()[1], 0.5)

    def describe(self) -> dict:
        """Plain data for the independent check: ``model = "system"``, the state and input
        names, ``pose``, the ``bodies``, and the system file's ``G`` and ``parameters``
        (``expressions``) or, for a system given in Python, ``fields``, ``G(q)`` in NumPy."""
        s = self.system
        out = dict(
            model="system",
            name=s.name,
            states=list(s.state_names),
            inputs=list(s.input_names),
            pose=list(self.pose),
            bodies=[b.describe() for b in self.bodies],
        )
        if self.source is not None:
            out["expressions"] = dict(
                G=[[str(e) for e in row] for row in self.source["G"]],
                parameters=dict(self.source.get("parameters", {})),
            )
        else:
            out["fields"] = lambda q: np.asarray(s.vector_fields(q), dtype=float)
        return out


def own_system(path: str, footprint: dict, pose) -> SystemVehicle:
    """A user's system file (``.toml`` or ``.py``) as a vehicle: its footprint a rectangle
    (``length``, ``width``, ``rear_overhang``) or a disc (``radius``) about the pose."""
    import tomllib
    from pathlib import Path

    from ..robots.sysfile import load

    system = load(path, argument="system")
    source = None
    if Path(path).suffix.lower() == ".toml":
        source = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    if "radius" in footprint:
        radius = _positive(footprint.pop("radius"), "footprint.radius")
        _no_more(footprint, "footprint", ("radius",))
        body = Discs(radius)
    else:
        body = _rectangle(footprint, "footprint", 1.0)
    pose = ("x", "y", "theta") if pose is None else pose
    if not isinstance(pose, list | tuple) or not all(isinstance(n, str) for n in pose):
        raise InputError("pose", "a list of three state names", repr(pose))
    return SystemVehicle(system, (body,), {}, {}, tuple(pose), source)


def body_polygons(vehicle: Vehicle, q) -> list:
    """The bodies at one state: shapely polygons for rectangles, ``(centre, r)`` for discs
    (the planner's scene checks and pictures; the independent check draws its own)."""
    import shapely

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


def _unicycle(parameters: dict, footprint: dict) -> Vehicle:
    from ..robots.unicycle import unicycle

    radius = _positive(footprint.pop("radius", 0.3), "footprint.radius")
    _no_more(footprint, "footprint", ("radius",))
    return Unicycle(unicycle(), (Discs(radius),), {})


def _car(parameters: dict, footprint: dict) -> Vehicle:
    from ..robots.car import car

    wheelbase = _positive(parameters.get("wheelbase", 2.7), "parameters.wheelbase")
    if "trailers" in footprint:
        raise InputError("footprint.trailers", "no trailer for system = 'car' (use 'car-trailer')")
    body = _rectangle(footprint, "footprint", wheelbase)
    bounds = {"phi": (-DEFAULT_STEERING_LIMIT, DEFAULT_STEERING_LIMIT)}
    return Car(car(wheelbase), (body,), {"wheelbase": wheelbase}, bounds)


def _car_trailer(parameters: dict, footprint: dict) -> Vehicle:
    """The car with as many trailers as ``[[footprint.trailers]]`` tables (one if none);
    ``hitch_length`` one length for all, or one per trailer."""
    from ..robots.trailers import MAX_TRAILERS, car_trailers

    wheelbase = _positive(parameters.get("wheelbase", 2.7), "parameters.wheelbase")
    prints = footprint.pop("trailers", None)
    prints = prints if prints is not None else [{}]
    if not isinstance(prints, list) or not 1 <= len(prints) <= MAX_TRAILERS:
        raise InputError("footprint.trailers", f"1 to {MAX_TRAILERS} [[footprint.trailers]] tables")
    if any(not isinstance(t, dict) for t in prints):
        raise InputError("footprint.trailers", "[[footprint.trailers]] tables")
    n = len(prints)
    given = parameters.get("hitch_length", 3.0)
    lengths = given if isinstance(given, list) else [given] * n
    if len(lengths) != n:
        raise InputError("parameters.hitch_length", f"one length or {n} (one per trailer)")
    ds = tuple(_positive(d, "parameters.hitch_length") for d in lengths)
    body = _rectangle(footprint, "footprint", wheelbase)
    trailers = tuple(
        _rectangle(dict(t), "footprint.trailers", d, trailer=True)
        for t, d in zip(prints, ds, strict=True)
    )
    bounds = {"phi": (-DEFAULT_STEERING_LIMIT, DEFAULT_STEERING_LIMIT)}
    bounds |= {f"hitch{i + 1}": (-DEFAULT_HITCH_LIMIT, DEFAULT_HITCH_LIMIT) for i in range(n)}
    params = {"wheelbase": wheelbase, "hitch_length": ds[0], "hitch_lengths": ds}
    return CarTrailer(car_trailers(n, wheelbase, ds), (body, *trailers), params, bounds)


VEHICLES = {"car": _car, "car-trailer": _car_trailer, "unicycle": _unicycle}
"""The system names a scene may give, each with the builder of its vehicle."""

PARAMETERS = {
    "car": ("wheelbase",),
    "car-trailer": ("wheelbase", "hitch_length"),
    "unicycle": (),
}
"""The parameters each vehicle accepts in ``[parameters]``."""


def make_vehicle(
    name: str, parameters: dict, footprint: dict | None, pose=None, folder=None
) -> Vehicle:
    """Build a vehicle from a scene's ``system``, ``[parameters]`` and ``[footprint]``: a
    built-in name, or the path of a system file of one's own (``.toml`` or ``.py``, relative
    to ``folder``: the scene file's) with ``pose``, the state names of ``(x, y, θ)``."""
    from pathlib import Path

    if name.lower().endswith((".toml", ".py")):
        if parameters:
            raise InputError("parameters", "no [parameters] for a system file (it has its own)")
        path = Path(name) if folder is None or Path(name).is_absolute() else Path(folder) / name
        return own_system(str(path), dict(footprint or {}), pose)
    if pose is not None:
        raise InputError("pose", f"no pose for the built-in {name!r} (its pose is x, y, theta)")
    if name not in VEHICLES:
        raise InputError(
            "system", f"one of {', '.join(VEHICLES)}, or a .toml or .py system file", repr(name)
        )
    allowed = PARAMETERS[name]
    for key in parameters:
        if key not in allowed:
            raise InputError(
                f"parameters.{key}",
                f"a parameter of {name} ({', '.join(allowed) or 'none'})",
                repr(key),
            )
    return VEHICLES[name](parameters, dict(footprint or {}))


def _rectangle(table: dict, where: str, scale: float, trailer: bool = False) -> Rectangle:
    if "radius" in table:
        raise InputError(f"{where}.radius", "length, width and rear_overhang for a rectangle")
    defaults = (0.6 * scale, 1.6, 0.5) if trailer else (1.67 * scale, 0.67 * scale, 0.37 * scale)
    length = _positive(table.pop("length", defaults[0]), f"{where}.length")
    width = _positive(table.pop("width", defaults[1]), f"{where}.width")
    rear = _number(table.pop("rear_overhang", defaults[2]), f"{where}.rear_overhang")
    if abs(rear) > MAX_SIZE:
        raise InputError(f"{where}.rear_overhang", f"a length within ±{MAX_SIZE:g} m", rear)
    _no_more(table, where, ("length", "width", "rear_overhang"))
    return Rectangle(length, width, rear)


MAX_SIZE = 100.0
"""Largest wheelbase, hitch length, footprint dimension or overhang (metres)."""

MIN_SIZE = 1e-3
"""Smallest wheelbase, hitch length or footprint dimension (metres)."""


def _positive(value, where):
    value = _number(value, where)
    if not MIN_SIZE <= value <= MAX_SIZE:
        raise InputError(where, f"a length within [{MIN_SIZE:g}, {MAX_SIZE:g}] m", value)
    return value


def _no_more(table: dict, where: str, allowed):
    for key in table:
        raise InputError(f"{where}.{key}", f"one of the keys {', '.join(allowed)}", repr(key))
