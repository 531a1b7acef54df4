"""The planner for scenes nobody tuned: polygons, the front end, the segment basis and its
time scaling, the swept-footprint check, TPCAP cases, and plans re-checked independently."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import jax.numpy as jnp
import numpy as np
import pytest
import shapely
from helpers import run_cli as run
from hypothesis import given, settings
from hypothesis import strategies as st
from replay import replay

from endoik.common.errors import InputError
from endoik.common.x64 import enable_x64
from endoik.model.bases import SegmentBasis
from endoik.planning import geometry as geo
from endoik.planning.collision import Collider
from endoik.planning.polygons import convex_pieces, simple_polygon
from endoik.planning.scene import Scene
from endoik.planning.tpcap import read_tpcap

DATA = Path(__file__).parent / "data" / "tpcap"

# -- polygons as users have them --------------------------------------------------------------


@settings(max_examples=40)
@given(st.integers(5, 12), st.integers(0, 10_000), st.booleans())
def test_a_star_polygon_splits_into_convex_pieces_that_cover_it(k, seed, clockwise):
    rng = np.random.default_rng(seed)
    angles = np.sort(rng.uniform(0, 2 * np.pi, k))
    radii = rng.uniform(0.3, 2.0, k)  # a star-shaped polygon: simple, often not convex
    pts = np.stack([radii * np.cos(angles), radii * np.sin(angles)], 1)
    if clockwise:
        pts = pts[::-1]
    poly = shapely.Polygon(pts)
    if not poly.is_valid or poly.area < 1e-6:
        return
    pieces = convex_pieces(simple_polygon(pts.tolist(), "p"))
    shapes = [shapely.Polygon(p) for p in pieces]
    for s in shapes:
        assert s.exterior.is_ccw
        assert s.convex_hull.area <= s.area * (1 + 1e-9)
    assert sum(s.area for s in shapes) == pytest.approx(poly.area, rel=1e-9)
    assert shapely.union_all(shapes).symmetric_difference(poly).area < 1e-9 * poly.area


def test_collider_agrees_with_shapely_on_random_poses():
    rng = np.random.default_rng(5)
    rect = geo.Rectangle(4.5, 1.8, 1.0)
    obstacles = [
        geo.box((3.0, 0.5), (2.0, 1.0), 0.3),
        geo.Circle((-3.0, 2.0), 0.7),
        geo.HalfPlane((0.0, 1.0), -4.0),
    ]
    collider = Collider(rect, obstacles, margin=0.0)
    poses = np.column_stack([rng.uniform(-6, 6, (400, 2)), rng.uniform(-np.pi, np.pi, 400)])
    free = collider.free(poses)
    for pose, ok in zip(poses, free, strict=True):
        c, s = np.cos(pose[2]), np.sin(pose[2])
        body = shapely.Polygon(pose[:2] + rect.corners_local() @ np.array([[c, s], [-s, c]]))
        hit = body.intersects(shapely.Polygon(obstacles[0].points))
        hit |= body.distance(shapely.Point(obstacles[1].center)) < obstacles[1].radius
        hit |= np.min(np.asarray(body.exterior.coords)[:, 1]) < -4.0
        assert ok == (not hit)


def test_packed_clearances_equal_the_clearances_one_by_one():
    enable_x64()  # as the planner runs them (alone, this test would be the first JAX call)
    rng = np.random.default_rng(2)
    obstacles = [
        geo.box(rng.uniform(-5, 5, 2), rng.uniform(0.5, 3, 2), rng.uniform(-1, 1)) for _ in range(4)
    ] + [geo.Circle((1.0, 2.0), 0.5), geo.HalfPlane((0.6, 0.8), -3.0)]
    packed = geo.PackedObstacles.of(obstacles)
    for body in (geo.Rectangle(4.5, 1.8, 1.0), geo.Discs(0.4, ((0.0, 0.0), (1.0, 0.0)))):
        for _ in range(10):
            pose = jnp.asarray(rng.uniform([-6, -6, -3], [6, 6, 3]))
            polys = [o for o in obstacles if isinstance(o, geo.Polygon)]
            other = [o for o in obstacles if not isinstance(o, geo.Polygon)]
            one = [geo.clearance(body, pose, o) for o in polys + other]
            if isinstance(body, geo.Discs):  # packed: per kind, disc by disc
                one = (
                    [jnp.stack([c[i] for c in one[:4]]) for i in range(2)]
                    + [jnp.stack([c[i] for c in one[4:5]]) for i in range(2)]
                    + [jnp.stack([c[i] for c in one[5:]]) for i in range(2)]
                )
            np.testing.assert_allclose(
                geo.packed_clearances(body, pose, packed), jnp.concatenate(one), atol=1e-12
            )


# -- the segment basis and exact time scaling ---------------------------------------------------


def test_segment_basis_is_orthogonal_and_rests_at_every_joint():
    basis = SegmentBasis((2.0, 0.5, 3.0), (3, 5))
    t = np.linspace(0.0, basis.T, 200_001)
    P = basis.matrix(t)  # (N, m, p)
    w = np.full(t.size, t[1] - t[0])
    w[[0, -1]] *= 0.5
    gram = np.einsum("n,nmp,nmq->pq", w, P, P)
    np.testing.assert_allclose(gram, basis.gram(), atol=1e-9)
    joints = basis.edges
    assert np.abs(basis.matrix(joints)).max() < 1e-12
    lam = np.random.default_rng(0).normal(size=basis.size)
    for s in np.random.default_rng(1).uniform(0, basis.T, 20):
        np.testing.assert_allclose(basis.controls_at(s, lam), basis.matrix(np.array(s)) @ lam)


def test_time_scaling_part_by_part_drives_the_same_path():
    from endoik.planning.checker import CarModel, integrate

    fields = CarModel(2.7).fields  # the checker's own car, G(q)
    basis = SegmentBasis((4.0, 3.0), (3, 4))
    lam = np.random.default_rng(4).normal(0.0, 0.4, basis.size)
    alpha = np.array([1.7, 0.6])
    fast = basis.scaled(alpha)
    lam_fast = basis.scale_coefficients(lam, alpha)
    q0 = np.array([0.0, 0.0, 0.3, 0.0])
    _, q, u = integrate(fields, basis, q0, lam, 2001)
    _, qf, uf = integrate(fields, fast, q0, lam_fast, 2001)
    assert fast.T == pytest.approx(4.0 / 1.7 + 3.0 / 0.6)
    np.testing.assert_allclose(qf[-1], q[-1], atol=1e-8)  # the same end point
    assert np.max(np.abs(uf[:, 1])) > np.max(np.abs(u[:, 1]))  # faster: larger rates


# -- the swept-footprint check ------------------------------------------------------------------


def _wall_scene(tmp_path):
    text = """
system = "unicycle"
T = 10.0
start = [0.0, 0.0, 0.0]
goal = [100.0, 0.0, 0.0]

[footprint]
radius = 0.01

[[obstacles]]
type = "box"
center = [47.23, 0.0]
size = [0.01, 1000.0]

[[obstacles]]
type = "box"
center = [47.23, 500.0]
size = [200.0, 0.01]

[[obstacles]]
type = "box"
center = [47.23, -500.0]
size = [200.0, 0.01]

[[obstacles]]
type = "box"
center = [147.23, 0.0]
size = [0.01, 1000.0]
"""
    path = tmp_path / "wall.toml"
    path.write_text(text)
    return path


def test_a_thin_wall_crossed_between_samples_is_a_collision(tmp_path):
    from endoik.model.bases import FourierBasis
    from endoik.planning.checker import check

    scene = Scene.from_toml(_wall_scene(tmp_path))
    basis = FourierBasis((0, 0), 10.0)  # constant speed 10 m/s straight through the wall
    c = check(scene, basis, np.array([10.0, 0.0]), 99)  # 1000 samples: 0.1 m apart
    assert c.max_violation["collision"] == 0.0  # no sample is inside the 1 cm wall
    assert c.max_violation["swept_collision"] > 0.0
    assert c.verdict == "infeasible" and "between samples" in c.worst


def test_every_disc_of_a_body_sweeps_its_own_capsule():
    from endoik.planning.checker import obstacle_of, swept_collisions, vehicle_of

    body = geo.Discs(0.05, ((0.0, 0.0), (0.0, 1.0)))
    vehicle = vehicle_of(dict(model="unicycle", bodies=[body.describe()]))
    q = np.stack([np.linspace(0.0, 10.0, 11), np.zeros(11), np.zeros(11)], axis=1)
    wall = geo.box((4.5, 1.0), (0.02, 0.3))  # met by the second disc only, between samples
    area, name = swept_collisions(vehicle, q, [obstacle_of(wall.describe())])
    assert area == pytest.approx(0.02 * 0.1, rel=1e-6) and name == wall.name


def test_the_wall_and_a_blocked_goal_end_at_once_with_exit_1(tmp_path, capsys):
    code, out, err = run(["plan", str(_wall_scene(tmp_path)), "--json"], capsys)
    report = json.loads(out)
    assert code == 1 and report["status"] in ("no_path", "infeasible")
    assert err.count("\n") == 1 and report["status"] in err
    blocked = """
system = "car"
start = [0.0, 0.0, 0.0, 0.0]
goal = [20.0, 0.0, 0.0, 0.0]

[[obstacles]]
type = "polygon"
name = "a U-shaped wall around the goal"
points = [[15, -4], [25, -4], [25, 4], [15, 4], [15, 3], [24, 3], [24, -3], [15, -3]]

[[obstacles]]
type = "box"
center = [15.5, 0.0]
size = [1.0, 6.0]
"""
    path = tmp_path / "blocked.toml"
    path.write_text(blocked)
    code, out, err = run(["plan", str(path), "--json", "--time-limit", "20"], capsys)
    report = json.loads(out)
    assert code == 1 and report["status"] == "no_path"
    assert report["wall_seconds"] < 10


# -- TPCAP cases ----------------------------------------------------------------------------


def test_a_tpcap_case_reads_with_the_competitions_vehicle_and_area():
    data = read_tpcap(DATA / "Case1.csv")
    V = [float(v) for v in (DATA / "Case1.csv").read_text().split(",")]
    n = int(V[6])
    assert sum(o["type"] == "polygon" for o in data["obstacles"]) == n
    assert data["footprint"]["length"] == pytest.approx(0.96 + 2.8 + 0.929)
    assert data["bounds"]["phi"] == [-0.75, 0.75] and data["bounds"]["rear_speed"] == [-2.5, 2.5]
    scene = Scene.from_tpcap(DATA / "Case1.csv")
    assert np.allclose(scene.to_world(scene.start)[:3], V[0:3])
    assert np.allclose(scene.start[:2], 0.0)  # planned in the start's frame
    planes = [o for o in scene.obstacles if isinstance(o, geo.HalfPlane)]
    assert len(planes) == 4  # the planning area: 8 m around the start and the goal


def test_world_coordinates_far_from_the_origin_are_planned_locally(tmp_path):
    V = [float(v) for v in (DATA / "Case17.csv").read_text().split(",")]
    n = int(V[6])
    shifted = list(V)
    offset = np.array([3.0e9, -1.0e9])
    for k in (0, 3):
        shifted[k : k + 2] = list(np.asarray(V[k : k + 2]) + offset)
    i = 7 + n
    while i < len(V):
        shifted[i], shifted[i + 1] = V[i] + offset[0], V[i + 1] + offset[1]
        i += 2
    path = tmp_path / "Far.csv"
    path.write_text(",".join(repr(float(v)) for v in shifted))
    far, near = Scene.from_tpcap(path), Scene.from_tpcap(DATA / "Case17.csv")
    np.testing.assert_allclose(far.goal, near.goal, atol=1e-6)
    for a, b in zip(far.obstacles, near.obstacles, strict=True):
        if isinstance(a, geo.Polygon):
            np.testing.assert_allclose(a.array, b.array, atol=1e-6)


def test_bad_tpcap_files_are_named(tmp_path, capsys):
    cases = (("1,2,3", "7 finite"), ("0,0,0,1,1,0,1,4,0,0", "numbers"), ("a,b", "numbers"))
    for text, word in cases:
        path = tmp_path / "Bad.csv"
        path.write_text(text)
        code, out, err = run(["plan", str(path)], capsys)
        assert code == 2 and out == "" and err.count("\n") == 1 and word in err, err


@pytest.mark.parametrize("case", ["Case1", "Case17"])
def test_a_tpcap_case_is_planned_and_passes_an_independent_check(case, capsys):
    from test_scenes import check_plan_independently

    code, out, _ = run(["plan", str(DATA / f"{case}.csv"), "--json"], capsys)
    report = json.loads(out)
    assert code == 0 and report["status"] == "converged", report["message"]
    assert report["T_requested"] is None and report["T"] > 0  # the free final time
    assert report["wall_seconds"] >= report["compile_seconds"] >= 0
    data = read_tpcap(DATA / f"{case}.csv")
    t, q, u = check_plan_independently(report, data, T=report["T"])
    # The body stays inside the planning area, and the speed stops at every reversal.
    v = u[:, 0]
    assert report["reversals"] >= 1 and np.all(np.abs(v[[0, -1]]) < 1e-9)
    assert report["path_length"] < 2.0 * report["front_end"]["path_length"]  # no loops
    _ = replay  # the re-integration is replay's (LSODA), not the checker's


def test_plan_python_api_and_its_errors():
    import endoik as ek

    with pytest.raises(InputError, match="scene"):
        ek.plan({"system": "car"})
    with pytest.raises(InputError, match="time_limit"):
        ek.PlannerSettings(time_limit=-1)
    with pytest.raises(InputError, match="method"):
        ek.PlannerSettings(method="magic")
    scene = ek.Scene.from_dict(
        {
            "system": "car",
            "start": [0.0, 0.0, 0.0, 0.0],
            "goal": [6.0, 0.0, 0.0, 0.0],
            "rest": True,
            "bounds": {"v": [-2.0, 2.0], "w": [-1.0, 1.0]},
        }
    )
    plan = ek.plan(scene)
    assert plan.status == ek.Status.CONVERGED and str(plan.status) == "converged"
    assert plan.T is not None and plan.path is not None and plan.seed is not None
    assert math.isclose(plan.check.q[-1][0], 6.0, abs_tol=1e-3)


@pytest.mark.parametrize("case", ["Case1", "slalom", "bay-parking", "parallel-parking"])
def test_the_search_keeps_the_better_of_its_two_roots(case):
    """Rooted at each end in turn (given all the time it needs), the search keeps the path
    with fewer changes of gear, then the shorter: the same path as the better of the two
    searches run here one by one (on the slalom the root a search takes first has the
    longer path)."""
    import time

    from endoik.planning.collision import search_collider
    from endoik.planning.planner import PlannerSettings
    from endoik.planning.region import search_box, search_pad, search_settings
    from endoik.planning.scene import load_scene
    from endoik.planning.search import hybrid_astar, search

    path = Path(__file__).parent / "data" / "tpcap" / f"{case}.csv"
    scene = Scene.from_tpcap(path) if path.exists() else load_scene(case)
    S, curvature = search_settings(scene, PlannerSettings())
    S = replace(S, other_root=1e6)  # the second search runs to its end too
    box = search_box(scene, search_pad(scene, curvature))
    col = search_collider(scene.vehicle, scene.obstacles, S.margin, scene.bounds, S.derived_share)
    a, b = scene.start[:3], scene.goal[:3]
    far = time.perf_counter() + 600
    one = hybrid_astar(a, b, col, box, curvature, S, far).path
    other = hybrid_astar(b, a, col, box, curvature, S, far).path
    assert one is not None and other is not None
    best = min((one, other), key=lambda p: (p.reversals, p.length))
    got = search(a, b, col, box, curvature, S, far).path
    assert (got.reversals, got.length) == pytest.approx((best.reversals, best.length))
