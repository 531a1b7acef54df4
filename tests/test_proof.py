"""``no_path`` is a claim about the world: it is said only when it is proven.

The proof (:mod:`endoik.planning.proof`) is checked both ways: scenes built around a
path that is known to exist (a car drives random arcs; obstacles are then placed away
from the swept body) never get one, and scenes that are closed off in the whole plane
(rings, walls that meet half-planes, gaps narrower than the disc inside the body) do.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

import endoik as ek
from endoik.planning.geometry import Discs, HalfPlane, Polygon, Rectangle, box
from endoik.planning.proof import prove_no_path, reference_disc
from endoik.planning.scene import scene_from_dict
from endoik.solving.status import Status

CAR = Rectangle(4.0, 1.8, 0.8)  # the reference disc: radius 0.8


def _drive(start, moves, wheelbase=2.5, step=0.05):
    """Poses of a kinematic car driving ``moves`` ``(length, curvature)`` arcs (exact)."""
    x, y, th = start
    out = [(x, y, th)]
    for length, kappa in moves:
        n = max(1, int(abs(length) / step))
        ds = length / n
        for _ in range(n):
            if abs(kappa) < 1e-12:
                x, y = x + ds * math.cos(th), y + ds * math.sin(th)
            else:
                th1 = th + kappa * ds
                x += (math.sin(th1) - math.sin(th)) / kappa
                y -= (math.cos(th1) - math.cos(th)) / kappa
                th = th1
            out.append((x, y, th))
    return np.asarray(out)


def _swept(poses, body: Rectangle):
    """The union of the body at the poses (sampled every 5 cm: each sample's body is
    buffered by 5 cm, which covers what it sweeps to the next)."""
    c = body.corners_local()
    shapes = []
    for x, y, th in poses:
        R = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
        shapes.append(shapely.Polygon(c @ R.T + (x, y)))
    return shapely.union_all(shapes).buffer(0.05)


def _tube_walls(swept, gap: float, ends):
    """Convex pieces that fill a box round ``swept`` but for ``swept`` widened by ``gap``
    and a room of 3 m about each of the ``ends``: the free space is a tube as narrow as
    the body plus ``gap`` between two rooms, and nothing else."""
    rooms = [shapely.Point(p).buffer(3.0) for p in ends]
    tube = shapely.union_all([swept.buffer(gap), *rooms]).simplify(0.2 * gap)
    x0, y0, x1, y1 = tube.bounds
    walls = shapely.box(x0 - 2.0, y0 - 2.0, x1 + 2.0, y1 + 2.0).difference(tube)
    pieces = shapely.get_parts(shapely.constrained_delaunay_triangles(walls))
    return [Polygon(tuple(map(tuple, np.asarray(t.exterior.coords)[:-1]))) for t in pieces]


@settings(max_examples=25)
@given(
    moves=st.lists(
        st.tuples(
            st.floats(-6.0, 6.0).filter(lambda v: abs(v) > 0.5), st.sampled_from([-0.3, 0.0, 0.3])
        ),
        min_size=1,
        max_size=4,
    ),
    gap=st.floats(0.02, 0.3),
)
def test_a_scene_with_a_known_path_is_never_proven_closed(moves, gap):
    """A car drives random arcs; everything but its swept body widened by ``gap`` (2 to
    30 cm) and a room round each end is then walled off.  A path exists, so no proof may
    say otherwise; and the tube is so narrow that a relaxation widening the walls by more
    than the disc inside the body plus ``gap`` would shut it (the test fails for a proof
    1.6 r wide)."""
    poses = _drive((0.0, 0.0, 0.0), moves)
    walls = _tube_walls(_swept(poses, CAR), gap, (poses[0, :2], poses[-1, :2]))
    assert prove_no_path(poses[0, :2], poses[-1, :2], CAR, walls) is None


def _ring(cx, cy, half, thick=0.05):
    """Four walls round ``(cx, cy)``, closed."""
    return [
        box((cx, cy + half), (2 * half + thick, thick)),
        box((cx, cy - half), (2 * half + thick, thick)),
        box((cx + half, cy), (thick, 2 * half + thick)),
        box((cx - half, cy), (thick, 2 * half + thick)),
    ]


def test_a_goal_walled_in_is_proven_closed_and_a_gap_opens_it():
    walls = _ring(20.0, 0.0, 5.0)
    proof = prove_no_path((0.0, 0.0), (20.0, 0.0), CAR, walls)
    assert proof is not None and proof.radius == pytest.approx(0.8)
    assert "no path exists" in proof.message
    # a door wider than the disc inside the body (1.6 m): no proof
    door = [
        box((20.0, 5.0), (10.05, 0.05)),
        box((20.0, -5.0), (10.05, 0.05)),
        box((25.0, 0.0), (0.05, 10.05)),
        box((15.0, 3.0), (0.05, 4.05)),  # the west wall from y = 1 to 5
        box((15.0, -3.0), (0.05, 4.05)),  # and from -5 to -1: a 2 m door less the walls
    ]
    assert prove_no_path((0.0, 0.0), (20.0, 0.0), CAR, door) is None


def test_the_gap_between_two_corners_is_measured_exactly():
    """Two 10 m squares in a closed room, corner to corner across a diagonal gap ``g``:
    the only way from one free quarter of the room to the other.  The disc of radius
    ``r`` passes when ``g > 2r``.  The earlier grid, with its lower bound of the distance
    near a corner, called such a gap shut."""
    r = reference_disc(CAR)
    for gap, closed in ((2 * r - 0.01, True), (2 * r + 0.01, False)):
        h = gap / math.sqrt(2.0) / 2  # the corners at (-h, -h) and (h, h)
        lower = box((-h - 5.0, -h - 5.0), (10.0, 10.0))
        upper = box((h + 5.0, h + 5.0), (10.0, 10.0))
        e = h + 10.0  # the room's walls, outside [-e, e]^2
        walls = [
            box((-e - 0.05, 0.0), (0.1, 2 * e + 0.2)),
            box((e + 0.05, 0.0), (0.1, 2 * e + 0.2)),
            box((0.0, -e - 0.05), (2 * e + 0.2, 0.1)),
            box((0.0, e + 0.05), (2 * e + 0.2, 0.1)),
        ]
        proof = prove_no_path((-5.0, 5.0), (5.0, -5.0), CAR, [lower, upper, *walls])
        assert (proof is not None) == closed, gap


def test_walls_that_meet_half_planes_close_the_whole_plane():
    floor = HalfPlane((0.0, 1.0), -3.0)  # free: y >= -3
    ceiling = HalfPlane((0.0, -1.0), -3.0)  # free: y <= 3
    wall = box((10.0, 0.0), (0.2, 6.0))
    assert prove_no_path((0.0, 0.0), (20.0, 0.0), CAR, [floor, ceiling, wall]) is not None
    short = box((10.0, 0.5), (0.2, 5.0))  # leaves 1 m: less than the disc's 1.6 m
    assert prove_no_path((0.0, 0.0), (20.0, 0.0), CAR, [floor, ceiling, short]) is not None
    shorter = box((10.0, 1.5), (0.2, 3.0))  # leaves 3 m below it
    assert prove_no_path((0.0, 0.0), (20.0, 0.0), CAR, [floor, ceiling, shorter]) is None
    # a wall far longer than the scene but finite: the way round it counts
    long = box((10.0, 0.0), (0.2, 1000.0))
    assert prove_no_path((0.0, 0.0), (20.0, 0.0), CAR, [long]) is None


def test_no_proof_without_a_disc_inside_the_body():
    outside = Rectangle(4.0, 1.8, -0.5)  # the reference point is behind the body
    walls = _ring(20.0, 0.0, 5.0)
    assert reference_disc(outside) is None
    assert prove_no_path((0.0, 0.0), (20.0, 0.0), outside, walls) is None
    assert reference_disc(Discs(0.5, ((0.2, 0.0),))) == pytest.approx(0.3)


def test_the_planner_says_no_path_only_with_a_proof():
    """A street between two half-planes, crossed by a wall with a door 1.9 m wide for a
    body 1.8 m wide: a path exists, and whatever the plan's end, it is not ``no_path``.
    The same door shut is ``no_path`` at once."""
    base = {
        "system": "car",
        "start": [0.0, 0.0, 0.0, 0.0],
        "goal": [12.0, 0.0, 0.0, 0.0],
        "footprint": {"length": 4.0, "width": 1.8, "rear_overhang": 0.8},
        "parameters": {"wheelbase": 2.5},
    }
    street = [
        {"type": "halfplane", "normal": [0.0, 1.0], "offset": -5.0},
        {"type": "halfplane", "normal": [0.0, -1.0], "offset": -5.0},
        {"type": "box", "center": [6.0, 3.225], "size": [0.5, 4.55]},  # y from 0.95 to 5.5
        {"type": "box", "center": [6.0, -3.225], "size": [0.5, 4.55]},
    ]
    result = ek.plan(
        scene_from_dict(base | {"obstacles": street}), ek.PlannerSettings(time_limit=8.0)
    )
    assert result.status != Status.NO_PATH
    shut = street + [{"type": "box", "center": [6.0, 0.0], "size": [0.5, 2.0]}]
    result = ek.plan(scene_from_dict(base | {"obstacles": shut}))
    assert result.status == Status.NO_PATH and result.wall_seconds < 5.0


def test_the_proof_comes_before_any_planner():
    """A walled-in goal is ``no_path`` whichever planner the scene would go to: the local
    planner (asked for, or first for a car with a trailer on a scene with ``T``) is never
    run on it."""
    ring = [
        {"type": "box", "center": [20.0, 5.0], "size": [10.05, 0.05]},
        {"type": "box", "center": [20.0, -5.0], "size": [10.05, 0.05]},
        {"type": "box", "center": [25.0, 0.0], "size": [0.05, 10.05]},
        {"type": "box", "center": [15.0, 0.0], "size": [0.05, 10.05]},
    ]
    car = {
        "system": "car",
        "start": [0.0, 0.0, 0.0, 0.0],
        "goal": [20.0, 0.0, 0.0, 0.0],
        "T": 10.0,
        "obstacles": ring,
    }
    local = ek.plan(scene_from_dict(car), ek.PlannerSettings(method="local"))
    assert local.status == Status.NO_PATH and local.iterations == 0
    trailer = car | {
        "system": "car-trailer",
        "start": [0.0, 0.0, 0.0, 0.0, 0.0],
        "goal": [20.0, 0.0, 0.0, 0.0, 0.0],
    }
    scene = scene_from_dict(trailer)
    assert scene.vehicle.local_first and scene.T is not None
    result = ek.plan(scene)
    assert result.status == Status.NO_PATH and result.iterations == 0
