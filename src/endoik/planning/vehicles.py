"""The built-in vehicles a scene can name: their systems, bodies, parameters and default bounds.

A :class:`Vehicle` joins a :class:`~endoik.model.systems.ControlSystem` to what a
planner needs beyond it: the poses ``(x, y, θ)`` of its rigid bodies along a
state (the car and each trailer), its footprints, the derived quantities a
bound may name (the hitch angles ``hitch_i = θ_{i−1} − θ_i``) and the bounds a
driver accepts by default (steering ``|φ| ≤ 0.6`` rad, hitch ``|hitch_i| ≤ 1``
rad).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import jax.numpy as jnp
import numpy as np

from ..common.errors import InputError
from ..common.validate import finite_number as _number
from .geometry import Discs, Rectangle

DEFAULT_STEERING_LIMIT = 0.6
"""Default steering bound ``|φ| ≤ 0.6`` rad (about 34°, a passenger car's)."""

DEFAULT_HITCH_LIMIT = 1.0
"""Default hitch bound ``|θ_{i−1} − θ_i| ≤ 1`` rad (about 57°, short of a jackknife)."""

VEHICLES = ("car", "car-trailer", "unicycle")
"""The system names a scene may give."""

PARAMETERS = {
    "car": ("wheelbase",),
    "car-trailer": ("wheelbase", "hitch_length"),
    "unicycle": (),
}
"""The parameters each vehicle accepts in ``[parameters]``."""


@dataclass(frozen=True, eq=False)
class Vehicle:
    """A system with its bodies: what a scene's footprint and bounds refer to,
    and the bounds a driver accepts by default.

    Attributes
    ----------
    name : str
        ``car``, ``car-trailer`` or ``unicycle``.
    system : ControlSystem
    bodies : tuple
        One footprint per rigid body (:class:`Rectangle` or :class:`Discs`).
    parameters : dict
    default_bounds : dict
        ``name -> (low, high)``, applied unless a scene overrides them.
    """

    name: str
    system: object
    bodies: tuple
    parameters: dict
    default_bounds: dict = field(default_factory=dict)

    @property
    def derived_names(self) -> tuple[str, ...]:
        """Names of the derived quantities a bound may name (the hitch angles)."""
        n = len(self.bodies) - 1 if self.name == "car-trailer" else 0
        return tuple(f"hitch{i + 1}" for i in range(n))

    @property
    def motion_names(self) -> tuple[str, ...]:
        """Quantities of the motion a bound may name: ``a = dv/dt`` (the first input's rate)
        and, for cars, the rear-axle speed ``v cos φ`` and its rate ``rear_acceleration``."""
        return ("a",) if self.name == "unicycle" else ("rear_speed", "a", "rear_acceleration")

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

    def motion(self, q, u, h):
        """The :attr:`motion_names` quantities on a uniform grid of spacing ``h``: ``(N, k)``
        from states ``q (N, n)`` and inputs ``u (N, m)`` at the same instants (rates by
        central differences, one-sided at the ends)."""
        xp = jnp if not isinstance(q, np.ndarray) else np
        v = u[:, 0]
        if self.name == "unicycle":
            return xp.gradient(v, h)[:, None]
        rear = v * xp.cos(q[:, 3])
        return xp.stack([rear, xp.gradient(v, h), xp.gradient(rear, h)], axis=1)

    def derived(self, q):
        """The derived quantities of a state (or of states, ``(..., n)``), last axis."""
        if not self.derived_names:
            return q[..., :0]
        headings = [q[..., 2]] + [q[..., 4 + i] for i in range(len(self.derived_names))]
        return jnp.stack([a - b for a, b in zip(headings[:-1], headings[1:], strict=True)], axis=-1)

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

    def poses(self, q):
        """The pose ``(x, y, θ)`` of each body, ``(bodies, 3)``; NumPy in, NumPy out."""
        xp = jnp if not isinstance(q, np.ndarray) else np
        poses = [xp.stack([q[0], q[1], q[2]])]
        if self.name == "car-trailer":
            p = xp.stack([q[0], q[1]])
            for i, d in enumerate(self.parameters["hitch_lengths"]):
                th = q[4 + i]
                p = p - d * xp.stack([xp.cos(th), xp.sin(th)])
                poses.append(xp.stack([p[0], p[1], th]))
        return xp.stack(poses)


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


def make_vehicle(name: str, parameters: dict, footprint: dict | None) -> Vehicle:
    """Build a built-in vehicle from a scene's ``system``, ``[parameters]`` and ``[footprint]``."""
    from ..robots.car import car
    from ..robots.trailers import car_trailers
    from ..robots.unicycle import unicycle

    if name not in VEHICLES:
        raise InputError("system", f"one of {', '.join(VEHICLES)}", repr(name))
    allowed = PARAMETERS[name]
    for key in parameters:
        if key not in allowed:
            raise InputError(
                f"parameters.{key}",
                f"a parameter of {name} ({', '.join(allowed) or 'none'})",
                repr(key),
            )
    footprint = dict(footprint or {})
    if name == "unicycle":
        radius = _positive(footprint.pop("radius", 0.3), "footprint.radius")
        _no_more(footprint, "footprint", ("radius",))
        return Vehicle(name, unicycle(), (Discs(radius),), {})
    wheelbase = _positive(parameters.get("wheelbase", 2.7), "parameters.wheelbase")
    trailer_prints = footprint.pop("trailers", None)
    body = _rectangle(footprint, "footprint", wheelbase)
    bounds = {"phi": (-DEFAULT_STEERING_LIMIT, DEFAULT_STEERING_LIMIT)}
    if name == "car":
        if trailer_prints is not None:
            raise InputError(
                "footprint.trailers", "no trailer for system = 'car' (use 'car-trailer')"
            )
        return Vehicle(name, car(wheelbase), (body,), {"wheelbase": wheelbase}, bounds)
    d = _positive(parameters.get("hitch_length", 3.0), "parameters.hitch_length")
    trailer_prints = trailer_prints if trailer_prints is not None else [{}]
    if not isinstance(trailer_prints, list) or len(trailer_prints) != 1:
        raise InputError("footprint.trailers", "one [[footprint.trailers]] table")
    trailer = _rectangle(dict(trailer_prints[0]), "footprint.trailers", d, trailer=True)
    bounds["hitch1"] = (-DEFAULT_HITCH_LIMIT, DEFAULT_HITCH_LIMIT)
    params = {"wheelbase": wheelbase, "hitch_length": d, "hitch_lengths": (d,)}
    return Vehicle(name, car_trailers(1, wheelbase, d), (body, trailer), params, bounds)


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
