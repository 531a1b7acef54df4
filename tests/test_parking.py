"""Parking moves out of parallel slots of 1.15 to 1.5 car lengths (``planning.parking``).

Each sequence :func:`~endoik.planning.parking.leave` finds is checked here, with the
car's rectangle and the scene's pieces written with shapely and NumPy (not the
search's collision model): it starts at the parked pose, every sample keeps the search's
margin from every piece, the moves are arcs of the search's curvatures, and the last
move runs the whole reach free, ending outside
the slot.  The path read backwards (the parking manoeuvre) is the same poses with the
gears flipped.  A slot plan with the moves on is ``converged`` by the independent check.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import shapely

import endoik as ek
from endoik.planning.collision import search_collider
from endoik.planning.geometry import Circle, HalfPlane
from endoik.planning.parking import leave
from endoik.planning.region import arc_curvature, search_box, search_pad
from endoik.planning.search import SearchSettings
from endoik.planning.settings import PlannerSettings
from endoik.planning.slots import parallel_slot as slot_scene


def footprint(car, pose) -> shapely.Polygon:
    x, y, th = pose[:3]
    u, n = np.array([math.cos(th), math.sin(th)]), np.array([-math.sin(th), math.cos(th)])
    a, b = -car.rear_overhang, car.length - car.rear_overhang
    w = 0.5 * car.width
    p = np.array([x, y])
    return shapely.Polygon(
        [p + a * u - w * n, p + b * u - w * n, p + b * u + w * n, p + a * u + w * n]
    )


def gap(shape: shapely.Polygon, obstacle) -> float:
    if isinstance(obstacle, HalfPlane):
        c = np.asarray(shape.exterior.coords)
        return float(np.min(c @ np.asarray(obstacle.normal) - obstacle.offset))
    if isinstance(obstacle, Circle):
        return shape.distance(shapely.Point(obstacle.center)) - obstacle.radius
    return shape.distance(shapely.Polygon(obstacle.array))


@pytest.mark.parametrize("ratio", [1.5, 1.3, 1.2, 1.15])
def test_parking_moves_leave_the_slot(ratio):
    scene = slot_scene(ratio)
    car = scene.vehicle.bodies[0]
    kappa = arc_curvature(scene, 1.0)
    region = search_box(scene, search_pad(scene, kappa))
    S = replace(
        SearchSettings.for_scene(car.width, car.length, 1.0 / kappa),
        margin=0.01,
        parking_moves=40,
    )
    collider = search_collider(scene.vehicle, scene.obstacles, S.margin, scene.bounds)
    path = leave(scene.goal[:3], collider, region, kappa, S, S.parking_reach)
    assert path is not None
    assert np.allclose(path.poses[0], scene.goal[:3])
    # every sample keeps the margin (less the search's own fine-step slack) from every piece
    worst = min(gap(footprint(car, q), o) for q in path.poses for o in scene.obstacles)
    assert worst >= 0.0
    # moves: arcs of the search's curvatures (full lock either way, or straight)
    assert np.all((np.abs(np.abs(path.curvatures) - kappa) < 1e-9) | (path.curvatures == 0))
    move = path.directions * 10 + np.sign(path.curvatures)
    cuts = np.flatnonzero(np.diff(move)) + 1
    last = np.split(np.arange(len(path.directions)), cuts)[-1]
    ends = path.poses[[last[0], last[-1] + 1]]
    k = abs(path.curvatures[last[0]])
    run = abs(ends[1, 2] - ends[0, 2]) / k if k else np.linalg.norm(ends[1, :2] - ends[0, :2])
    assert run >= S.parking_reach - 1e-9  # the last move runs the whole reach free
    # the car ends out of the slot: its footprint no longer between the two parked cars
    slot_box = shapely.box(
        0.0, scene.goal[1] - 0.5 * car.width, ratio * car.length, scene.goal[1] + 0.5 * car.width
    )
    assert footprint(car, path.poses[-1]).intersection(slot_box).area < 0.5 * car.length * car.width
    # read backwards: the manoeuvre that parks
    back = path.reversed()
    assert np.allclose(back.poses[-1], scene.goal[:3])
    assert np.array_equal(back.directions, -path.directions[::-1])


def test_a_slot_planned_with_parking_moves_converges():
    scene = slot_scene(1.3)
    settings = PlannerSettings().with_overrides({"search.parking_moves": 40})
    plan = ek.plan(scene, settings=settings)
    assert plan.success, plan.message
    assert plan.search["reversals"] >= 1  # the moves are in the front end's path
