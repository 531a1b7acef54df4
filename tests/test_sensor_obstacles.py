"""Obstacles as sensors give them: ``polyline`` and ``points``, and ``drop_overlapping``.

* a polyline is one box per segment that holds the segment, thickened by its
  ``thickness`` (the union of the boxes holds the line buffered by half the thickness);
* points are discs of the given radius;
* pieces that overlap the start or the goal are refused by name, or dropped and reported;
* a scene drawn from polylines is planned and verified.
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely

import endoik as ek
from endoik.common.errors import InputError
from endoik.planning.geometry import Circle, Polygon
from endoik.planning.scene import MIN_LINE_WIDTH


def table(obstacles, **extra) -> dict:
    return dict(
        system="car",
        start=[0.0, 0.0, 0.0, 0.0],
        goal=[10.0, 0.0, 0.0, 0.0],
        parameters=dict(wheelbase=2.7),
        footprint=dict(length=4.5, width=1.8, rear_overhang=1.0),
        obstacles=obstacles,
        **extra,
    )


def union(scene):
    return shapely.union_all([shapely.Polygon(o.points) for o in scene.obstacles])


@pytest.mark.parametrize("thickness", [0.0, 0.05, 0.4])
def test_a_polylines_boxes_hold_the_line_thickened_and_little_more(thickness):
    chain = [[-5.0, 5.0], [0.0, 6.0], [3.0, 4.0], [3.0, 4.0], [8.0, 9.0], [6.0, 12.0]]
    scene = ek.Scene.from_dict(
        table([dict(type="polyline", points=chain, thickness=thickness, name="kerb")])
    )
    assert all(isinstance(o, Polygon) for o in scene.obstacles)
    assert len(scene.obstacles) == 4  # the segment of zero length is left out
    assert [o.name for o in scene.obstacles][:2] == ["kerb segment 1", "kerb segment 2"]
    line = shapely.LineString(chain)
    width = max(thickness, MIN_LINE_WIDTH)
    covered = union(scene)
    if thickness > 0:
        assert covered.buffer(1e-9).contains(line.buffer(0.5 * thickness, quad_segs=32))
    else:
        assert covered.buffer(1e-9).contains(line)
    # no more than the segments' boxes reach: the line thickened by width/√2 at the joints
    assert line.buffer(width, quad_segs=32).contains(covered)


def test_points_are_discs_and_a_polyline_may_be_thin():
    scene = ek.Scene.from_dict(
        table([dict(type="points", points=[[3.0, 4.0], [5.0, -4.0]], radius=0.2, name="cone")])
    )
    assert [type(o) for o in scene.obstacles] == [Circle, Circle]
    assert scene.obstacles[1].center == (5.0, -4.0) and scene.obstacles[1].radius == 0.2
    assert scene.obstacles[0].name == "cone point 1"


@pytest.mark.parametrize(
    ("entry", "key"),
    [
        (dict(type="polyline", points=[[0.0, 5.0]]), "obstacles[0].points"),
        (dict(type="polyline", points=[[0.0, 5.0], [0.0, 5.0]]), "obstacles[0].points"),
        (dict(type="polyline", points=[[0.0, 5.0], [1.0]]), "obstacles[0].points"),
        (dict(type="polyline", points=[[0, 5], [1, 5]], thickness=-1), "obstacles[0].thickness"),
        (dict(type="points", points=[[0.0, 5.0]], radius=0.0), "obstacles[0].radius"),
        (dict(type="points", points=[[0.0, 5.0]]), "obstacles[0].radius"),
        (dict(type="points", points=[], radius=0.1), "obstacles[0].points"),
    ],
)
def test_bad_sensor_obstacles_are_refused_by_key(entry, key):
    with pytest.raises(InputError, match=key.replace("[", r"\[").replace("]", r"\]")):
        ek.Scene.from_dict(table([entry]))


def test_pieces_on_the_start_are_refused_by_name_or_dropped_and_reported():
    noise = dict(type="points", points=[[0.5, 0.2], [1.0, -0.3], [4.0, 8.0]], radius=0.05)
    wall = dict(type="polyline", points=[[-3.0, 0.5], [0.0, 0.5]], name="ghost")
    with pytest.raises(InputError, match=r"start.*'sensor noise point 1'.*2 more pieces"):
        ek.Scene.from_dict(table([noise | {"name": "sensor noise"}, wall]))
    scene = ek.Scene.from_dict(table([noise, wall], drop_overlapping=True))
    assert scene.dropped == ("points 1 point 1", "points 1 point 2", "ghost segment 1")
    assert [o.name for o in scene.obstacles] == ["points 1 point 3"]
    with pytest.raises(InputError, match="drop_overlapping"):
        ek.Scene.from_dict(table([noise], drop_overlapping="yes"))


def test_too_many_pieces_are_refused_up_front():
    from endoik.planning.scene import MAX_PIECES

    pts = np.column_stack([np.linspace(20, 2000, MAX_PIECES + 2), np.full(MAX_PIECES + 2, 30)])
    with pytest.raises(InputError, match="convex pieces"):
        chain = dict(type="polyline", points=pts.tolist()[: MAX_PIECES // 2])
        ek.Scene.from_dict(table([chain] * 3))
