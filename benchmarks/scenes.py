"""Scenes for the scale benchmark, made by rule: car parks of any size and "sensor" scenes.

* :func:`car_park`: one aisle between two rows of perpendicular bays, every bay taken but
  the last of the lower row, the car entering the aisle and reversing into that bay.
* :func:`sensor_scene`: a bay or a parallel slot between parked cars, every obstacle as a
  perception stack gives it: the sides of the cars it sees as polylines of short,
  noisy segments, the kerb or the wall as another.

Both use the TPCAP vehicle and limits (``endoik.planning.tpcap``).  The tables are plain
dicts in the scene vocabulary (``ek.Scene.from_dict``); :func:`toml_text` writes one as
a scene file.
"""

from __future__ import annotations

import json
import math

import numpy as np

from endoik.planning.tpcap import LIMITS, VEHICLE

BAY_WIDTH, BAY_DEPTH, AISLE = 2.7, 5.5, 7.0
"""A bay's width and depth and the aisle's width (metres), as car parks are drawn."""

CAR_LENGTH, CAR_WIDTH = 4.7, 1.9
"""The parked cars."""


def _vehicle() -> dict:
    L = VEHICLE["wheelbase"]
    return dict(
        system="car",
        rest=True,
        parameters={"wheelbase": L},
        footprint={
            "length": VEHICLE["front_overhang"] + L + VEHICLE["rear_overhang"],
            "width": VEHICLE["width"],
            "rear_overhang": VEHICLE["rear_overhang"],
        },
        bounds={k: [-v, v] for k, v in LIMITS.items()},
    )


def car_park(bays: int) -> dict:
    """A car park of ``bays`` bays a side (``2 bays − 1`` parked cars)."""
    length = bays * BAY_WIDTH
    obstacles = []
    for row, y in (
        ("lower", -0.5 * AISLE - 0.5 * BAY_DEPTH),
        ("upper", 0.5 * AISLE + 0.5 * BAY_DEPTH),
    ):
        for i in range(bays):
            if row == "lower" and i == bays - 1:
                continue  # the free bay
            x = (i + 0.5) * BAY_WIDTH
            obstacles.append(
                dict(
                    type="box",
                    name=f"{row} car {i + 1}",
                    center=[x, y],
                    size=[CAR_WIDTH, CAR_LENGTH],
                )
            )
    wall = 0.5 * AISLE + BAY_DEPTH + 0.3
    obstacles += [
        dict(type="halfplane", name="wall south", normal=[0.0, 1.0], offset=-wall),
        dict(type="halfplane", name="wall north", normal=[0.0, -1.0], offset=-wall),
        dict(type="halfplane", name="end wall", normal=[-1.0, 0.0], offset=-(length + 4.0)),
    ]
    goal_x = (bays - 0.5) * BAY_WIDTH
    goal_y = -0.5 * AISLE - BAY_DEPTH + VEHICLE["rear_overhang"] + 0.4
    return dict(
        name=f"car-park-{bays}",
        description=f"Reversing into the last free bay of a car park of {bays} bays a side.",
        start=[-6.0, 0.0, 0.0, 0.0],
        goal=[goal_x, goal_y, math.pi / 2, 0.0],
        obstacles=obstacles,
        **_vehicle(),
    )


def _chain(points, step: float, noise: float, rng) -> list:
    """The polyline through ``points`` resampled every ``step`` metres, with noise."""
    pts = np.asarray(points, dtype=float)
    out = [pts[0]]
    for a, b in zip(pts[:-1], pts[1:], strict=True):
        n = max(1, int(np.linalg.norm(b - a) / step))
        out += [a + (b - a) * k / n for k in range(1, n + 1)]
    out = np.asarray(out)
    return (out + rng.normal(0.0, noise, out.shape)).tolist()


def _car_seen(center, length, width, heading, facing, step, noise, rng) -> list:
    """The sides of a parked car a sensor at ``facing`` (a unit vector from the car to the
    sensor) sees: one polyline over the corners whose sides face it."""
    c, s = math.cos(heading), math.sin(heading)
    u, n = np.array([c, s]), np.array([-s, c])
    corners = [
        center + a * 0.5 * length * u + b * 0.5 * width * n
        for a, b in ((1, -1), (1, 1), (-1, 1), (-1, -1))
    ]
    normals = [u, n, -u, -n]  # of the sides corners[i] -> corners[i + 1]
    seen = [i for i in range(4) if normals[i] @ facing > 1e-9]
    if not seen:
        return []
    # the visible sides form one chain around the car
    start = next(i for i in seen if (i - 1) % 4 not in seen)
    chain = [corners[start]]
    i = start
    while i in seen:
        chain.append(corners[(i + 1) % 4])
        i = (i + 1) % 4
    return _chain(chain, step, noise, rng)


def sensor_scene(
    kind: str = "parallel", seed: int = 0, step: float = 0.2, noise: float = 0.01
) -> dict:
    """A ``parallel`` slot or a perpendicular ``bay`` drawn as a sensor gives it."""
    rng = np.random.default_rng(seed)
    length = VEHICLE["front_overhang"] + VEHICLE["wheelbase"] + VEHICLE["rear_overhang"]
    obstacles = []
    sensor = np.array([0.0, 3.0])  # the lane the car drives along
    if kind == "parallel":
        gap = length * 1.4 + rng.uniform(0.0, 0.4)
        xs = [
            -2 * CAR_LENGTH - 1.0,
            -CAR_LENGTH - 0.5,
            0.0,
            gap + CAR_LENGTH,
            gap + 2 * CAR_LENGTH + 0.6,
        ]
        for i, x in enumerate(xs):
            center = np.array([x + 0.5 * CAR_LENGTH, -1.2]) + rng.normal(0, 0.05, 2)
            facing = (sensor - center) / np.linalg.norm(sensor - center)
            pts = _car_seen(
                center, CAR_LENGTH, CAR_WIDTH, rng.normal(0, 0.02), facing, step, noise, rng
            )
            obstacles.append(dict(type="polyline", name=f"car {i + 1}", points=pts))
        kerb = _chain([[-12.0, -2.4], [gap + 14.0, -2.4]], step, noise, rng)
        obstacles.append(dict(type="polyline", name="kerb", points=kerb))
        rear = VEHICLE["rear_overhang"]
        goal = [CAR_LENGTH + 0.5 * (gap - length) + rear, -1.2, 0.0, 0.0]
        start = [-6.0, 2.5, 0.0, 0.0]
    else:
        for i, x in enumerate((-2 * BAY_WIDTH, -BAY_WIDTH, BAY_WIDTH, 2 * BAY_WIDTH)):
            center = np.array([x, -0.5 * AISLE - 0.5 * BAY_DEPTH]) + rng.normal(0, 0.05, 2)
            facing = (sensor - center) / np.linalg.norm(sensor - center)
            pts = _car_seen(
                center,
                CAR_LENGTH,
                CAR_WIDTH,
                0.5 * math.pi + rng.normal(0, 0.02),
                facing,
                step,
                noise,
                rng,
            )
            obstacles.append(dict(type="polyline", name=f"car {i + 1}", points=pts))
        wall_y = -0.5 * AISLE - BAY_DEPTH - 0.3
        obstacles.append(
            dict(
                type="polyline",
                name="wall",
                points=_chain([[-14.0, wall_y], [14.0, wall_y]], step, noise, rng),
            )
        )
        far_y = 0.5 * AISLE + 1.0
        obstacles.append(
            dict(
                type="polyline",
                name="far side",
                points=_chain([[-14.0, far_y], [14.0, far_y]], step, noise, rng),
            )
        )
        goal = [0.0, wall_y + VEHICLE["rear_overhang"] + 0.7, 0.5 * math.pi, 0.0]
        start = [-9.0, 0.5, 0.0, 0.0]
    return dict(
        name=f"sensor-{kind}-{seed}",
        description=f"A {kind} slot, its obstacles as a sensor's polylines ({step} m segments).",
        start=start,
        goal=goal,
        drop_overlapping=True,
        obstacles=obstacles,
        **_vehicle(),
    )


def as_boxes(table: dict, width: float = 1e-3) -> dict:
    """The table with each polyline written as one thin ``box`` per segment (the pieces
    the scene reader makes of it, for readers that know no polylines; without
    ``drop_overlapping``, which they do not know either)."""
    out = []
    for o in table["obstacles"]:
        if o["type"] != "polyline":
            out.append(o)
            continue
        pts = np.asarray(o["points"], dtype=float)
        for j, (a, b) in enumerate(zip(pts[:-1], pts[1:], strict=True)):
            d = b - a
            length = float(np.hypot(*d))
            if length == 0.0:
                continue
            out.append(
                dict(
                    type="box",
                    name=f"{o['name']} segment {j + 1}",
                    center=(0.5 * (a + b)).tolist(),
                    size=[length, width],
                    angle=float(np.arctan2(d[1], d[0])),
                )
            )
    out = dict(table, obstacles=out)
    out.pop("drop_overlapping", None)  # none of these scenes has a piece on the car
    return out


def segments(table: dict) -> int:
    """The polyline segments of a scene table."""
    return sum(len(o["points"]) - 1 for o in table["obstacles"] if o["type"] == "polyline")


def toml_text(table: dict) -> str:
    """A scene table as TOML (numbers, strings, booleans, arrays and tables of them)."""
    lines, tables = [], []
    for k, v in table.items():
        if isinstance(v, dict) or (isinstance(v, list) and v and isinstance(v[0], dict)):
            tables.append((k, v))
        else:
            lines.append(f"{k} = {json.dumps(v)}")
    for k, v in tables:
        for entry in [v] if isinstance(v, dict) else v:
            lines.append(f"\n[{k}]" if isinstance(v, dict) else f"\n[[{k}]]")
            lines += [f"{a} = {json.dumps(b)}" for a, b in entry.items()]
    return "\n".join(lines) + "\n"
