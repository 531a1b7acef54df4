"""The broad phases, against brute force on random scenes of many pieces.

* the front end's :class:`~endoik.planning.collision.Collider`: ``free`` against shapely
  (the margin-inflated rectangle disjoint from every polygon, the rectangle at least
  ``r + margin`` from every disc centre, every corner on the free side of every
  half-plane) and ``points_free`` against the edge-line test over every piece, written
  here with NumPy;
* the checker's ``sample_clearances`` against the same measure taken for every
  (sample, obstacle) pair;
* the refinement's :func:`~endoik.planning.geometry.near_pieces`: every piece whose box is
  within ``reach`` of an instant's footprint box is in that instant's list, and the stacked
  residual with the lists equals the residual with every piece.

The scenes are drawn as a sensor gives them: thin boxes along polylines, discs for
points, a few rotated boxes and a wall.
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
import pytest
import shapely

import endoik as ek
from endoik.planning import checker
from endoik.planning.collision import Collider
from endoik.planning.geometry import Circle, HalfPlane, Polygon, near_pieces
from endoik.planning.local import constraints_of, make_problem
from endoik.planning.refine import footprint_boxes

CAR = dict(wheelbase=2.7)
FOOTPRINT = dict(length=4.5, width=1.8, rear_overhang=1.0)


def random_table(seed: int) -> dict:
    """A car among ~300 pieces: three noisy polylines, a point cloud, rotated boxes, a wall."""
    rng = np.random.default_rng(seed)
    obstacles = []
    for _k in range(3):
        a = rng.uniform(-12, 12, 2)
        heading = rng.uniform(-np.pi, np.pi)
        steps = rng.normal(0.0, 0.3, 80).cumsum() * 0.1 + heading
        pts = a + np.cumsum(0.15 * np.stack([np.cos(steps), np.sin(steps)], 1), 0)
        obstacles.append(
            dict(type="polyline", points=pts.tolist(), thickness=float(rng.uniform(0, 0.1)))
        )
    cloud = rng.uniform(-12, 12, (40, 2))
    obstacles.append(dict(type="points", points=cloud.tolist(), radius=0.1))
    for _k in range(5):
        obstacles.append(
            dict(
                type="box",
                center=rng.uniform(-12, 12, 2).tolist(),
                size=rng.uniform(0.5, 4, 2).tolist(),
                angle=float(rng.uniform(-np.pi, np.pi)),
            )
        )
    obstacles.append(dict(type="halfplane", normal=[0.0, 1.0], offset=-14.0))
    return dict(
        system="car",
        start=[-30.0, 0.0, 0.0, 0.0],  # far from the pieces: the scene is valid
        goal=[-30.0, 5.0, 0.0, 0.0],
        parameters=CAR,
        footprint=FOOTPRINT,
        obstacles=obstacles,
        margin=0.1,
    )


def random_poses(rng, n: int) -> np.ndarray:
    return np.column_stack(
        [rng.uniform(-14, 14, n), rng.uniform(-14, 14, n), rng.uniform(-np.pi, np.pi, n)]
    )


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("margin", [0.0, 0.25])
def test_the_colliders_broad_phase_answers_as_a_test_of_every_piece(seed, margin):
    scene = ek.Scene.from_dict(random_table(seed))
    assert len(scene.obstacles) > 250
    body = scene.vehicle.bodies[0]
    poses = random_poses(np.random.default_rng(seed + 10), 3000)
    got = Collider(body, scene.obstacles, margin).free(poses)

    polys = [shapely.Polygon(o.points) for o in scene.obstacles if isinstance(o, Polygon)]
    discs = [o for o in scene.obstacles if isinstance(o, Circle)]
    planes = [o for o in scene.obstacles if isinstance(o, HalfPlane)]
    polygon_tree = shapely.STRtree(polys)
    expected = np.ones(len(poses), dtype=bool)
    for i, (x, y, th) in enumerate(poses):
        u, n = np.array([np.cos(th), np.sin(th)]), np.array([-np.sin(th), np.cos(th)])
        centre = np.array([x, y]) + (0.5 * body.length - body.rear_overhang) * u

        def rectangle(hl, hw, centre=centre, u=u, n=n):
            s = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]])
            return centre + s[:, :1] * hl * u + s[:, 1:] * hw * n

        inflated = rectangle(0.5 * body.length + margin, 0.5 * body.width + margin)
        plain = shapely.Polygon(rectangle(0.5 * body.length, 0.5 * body.width))
        hit = polygon_tree.query(shapely.Polygon(inflated), predicate="intersects")
        near_disc = any(plain.distance(shapely.Point(d.center)) < d.radius + margin for d in discs)
        behind = any(np.min(inflated @ np.asarray(h.normal) - h.offset) < 0 for h in planes)
        expected[i] = not (len(hit) or near_disc or behind)
    assert 0.05 < expected.mean() < 0.95  # both answers occur
    np.testing.assert_array_equal(got, expected)


@pytest.mark.parametrize("seed", [0, 3])
def test_points_free_answers_as_the_edge_line_test_of_every_piece(seed):
    scene = ek.Scene.from_dict(random_table(seed))
    collider = Collider(scene.vehicle.bodies[0], scene.obstacles, 0.0)
    pts = random_poses(np.random.default_rng(seed), 20000)[:, :2]
    for radius in (0.0, 0.4, 1.3):
        got = collider.points_free(pts, radius)
        ok = np.ones(len(pts), dtype=bool)
        for o in scene.obstacles:
            if isinstance(o, Polygon):
                p = o.array
                edge = np.roll(p, -1, 0) - p
                normal = np.stack([edge[:, 1], -edge[:, 0]], 1)
                normal /= np.linalg.norm(normal, axis=1, keepdims=True)
                sd = pts @ normal.T - np.sum(normal * p, 1)
                ok &= sd.max(1) >= radius
            elif isinstance(o, Circle):
                ok &= np.linalg.norm(pts - o.center, axis=1) >= o.radius + radius
            else:
                ok &= pts @ np.asarray(o.normal) - o.offset >= radius
        assert radius == 0.0 or 0.05 < ok.mean() < 0.999  # both answers occur
        np.testing.assert_array_equal(got, ok)


@pytest.mark.parametrize("seed", [0, 4])
def test_the_checkers_broad_phase_measures_what_every_pair_measures(seed):
    scene = ek.Scene.from_dict(random_table(seed))
    d = scene.describe()
    vehicle = checker.vehicle_of(d["vehicle"])
    obstacles = [checker.obstacle_of(o) for o in d["obstacles"]]
    rng = np.random.default_rng(seed)
    q = np.column_stack([random_poses(rng, 1500), rng.uniform(-0.5, 0.5, 1500)])
    for reach in (0.05, 1.0, 50.0):
        got, which = checker.sample_clearances(vehicle, q, obstacles, reach=reach)
        best = np.full(len(q), np.inf)
        for _j, obs in enumerate(obstacles):
            c = checker._clearance_column(checker._body_column(vehicle, q, 0), obs)
            best = np.minimum(best, c)
        np.testing.assert_array_equal(got, best)
        idx = np.arange(len(q))
        again = [
            checker._clearance_column(checker._body_column(vehicle, q[i : i + 1], 0), obstacles[j])
            for i, j in zip(idx[:50], which[:50], strict=True)
        ]
        np.testing.assert_array_equal(np.concatenate(again), got[:50])  # the obstacle named


def test_each_instant_sees_every_piece_within_reach_and_the_residual_is_unchanged():
    table = random_table(5)
    table["start"], table["goal"] = [-6.0, -6.0, 0.3, 0.0], [6.0, 6.0, 0.3, 0.0]
    table["obstacles"] = [
        o for o in table["obstacles"] if o["type"] != "points"
    ]  # a start clear of every piece below
    rng = np.random.default_rng(5)
    for o in table["obstacles"]:
        if o["type"] == "polyline":
            o["points"] = (np.asarray(o["points"]) * 1.6).tolist()
    scene = ek.Scene.from_dict(table | {"drop_overlapping": True})
    basis = ek.FourierBasis((2, 2), 10.0)
    problem = make_problem(scene, basis, 200)
    cons = constraints_of(scene)
    lam = np.zeros(basis.size)
    lam[basis.offset(0)] = 1.7  # a drive across the pieces, through some of them
    lam[basis.offset(1)] = 0.05
    lam += rng.normal(0, 0.05, basis.size)
    from endoik.planning.constraints import packed_of

    _, q, _ = problem.integrator.trajectory(problem.system, basis, problem.q0, jnp.asarray(lam))
    lo, hi = footprint_boxes(scene.vehicle, np.asarray(q))
    packed = packed_of(cons.obstacles)
    reach = cons.margin + 0.05
    near = near_pieces(packed, lo, hi, reach)
    assert near.verts.shape[1] < len(packed.verts)  # pieces were left out
    boxes = np.concatenate([packed.verts.min(1), packed.verts.max(1)], 1)
    for i in range(0, len(q), 7):
        gap = np.maximum(boxes[:, :2] - hi[i], lo[i] - boxes[:, 2:]).max(1)
        within = np.flatnonzero(gap <= reach)
        listed = {tuple(v.ravel()) for v in near.verts[i]}
        assert all(tuple(packed.verts[j].ravel()) in listed for j in within)
    with_lists = cons.stacked_error(problem, jnp.asarray(lam), near=near)
    every = cons.stacked_error(problem, jnp.asarray(lam))
    assert float(jnp.sum(every[problem.system.n_outputs :] ** 2)) > 0  # it does collide
    np.testing.assert_allclose(np.asarray(with_lists), np.asarray(every), rtol=0, atol=1e-12)


@pytest.mark.parametrize("count", [5, 300])  # the dense test and the tree
def test_box_index_pairs_are_the_boxes_that_meet(count):
    from endoik.planning.geometry import BoxIndex

    rng = np.random.default_rng(count)
    lo = rng.uniform(-10, 10, (count, 2))
    boxes = np.concatenate([lo, lo + rng.uniform(0, 2, (count, 2))], axis=1)
    boxes[::7] = np.nan  # a half-plane's box: never met
    qlo = rng.uniform(-11, 11, (50, 2))
    qhi = qlo + rng.uniform(0, 3, (50, 2))
    index = BoxIndex(boxes)
    ok = np.all(np.isfinite(boxes), axis=1)
    for a, b in ((qlo, qhi), (qlo, qlo)):
        k, j = index.pairs(a, a if b is a else b)
        assert np.all(np.diff(k) >= 0)
        got = set(zip(k.tolist(), j.tolist(), strict=True))
        meet = (
            ok[None, :]
            & (boxes[None, :, 0] <= b[:, None, 0])
            & (boxes[None, :, 2] >= a[:, None, 0])
            & (boxes[None, :, 1] <= b[:, None, 1])
            & (boxes[None, :, 3] >= a[:, None, 1])
        )
        assert got == set(zip(*map(np.ndarray.tolist, np.nonzero(meet)), strict=True))
