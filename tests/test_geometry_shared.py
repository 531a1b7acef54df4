"""The planner's shared plane geometry (:mod:`endoik.planning.geometry`): its NumPy and JAX
paths agree, the collider and the JAX clearances read the same packing and agree on the same
poses, and the point–rectangle distance and the clipped half-plane match shapely."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import shapely

from endoik.common.x64 import enable_x64
from endoik.planning import geometry as geo
from endoik.planning.collision import Collider

TOL = 1e-12


@pytest.fixture(autouse=True)
def _x64():
    enable_x64()


def _convex(rng, k=None):
    """A random convex counter-clockwise polygon (the hull of random points)."""
    k = k or int(rng.integers(3, 8))
    pts = rng.uniform(-1, 1, (k + 4, 2)) * rng.uniform(0.5, 2.5, 2) + rng.uniform(-4, 4, 2)
    hull = shapely.MultiPoint(pts).convex_hull
    hull = shapely.geometry.polygon.orient(hull, 1.0)
    return np.asarray(hull.exterior.coords)[:-1]


def _obstacles(rng, polygons=8, circles=3):
    obs = [geo.Polygon(tuple(map(tuple, _convex(rng)))) for _ in range(polygons)]
    obs += [
        geo.Circle(tuple(rng.uniform(-5, 5, 2)), float(rng.uniform(0.2, 1.0)))
        for _ in range(circles)
    ]
    n = rng.normal(size=2)
    obs.append(geo.HalfPlane(tuple(n / np.linalg.norm(n)), -6.0))
    return obs


def _agree(a, b):
    np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=0, atol=TOL)


# -- NumPy and JAX paths of each shared function ---------------------------------------------


def test_edge_normals_numpy_and_jax_agree_and_are_outward_unit():
    rng = np.random.default_rng(0)
    for _ in range(20):
        P = _convex(rng)
        N = geo.edge_normals(P)
        _agree(N, geo.edge_normals(jnp.asarray(P)))
        _agree(np.linalg.norm(N, axis=1), np.ones(len(P)))
        inside = P.mean(0)
        assert np.all(np.sum(N * (P - inside), axis=1) > 0)  # outward
        Nn, b = geo.polygon_halfplanes(P)
        Nj, bj = geo.polygon_halfplanes(jnp.asarray(P))
        _agree(Nn, Nj)
        _agree(b, bj)
        assert np.all(inside @ Nn.T < b)
    batch = np.stack([geo.box(rng.uniform(-3, 3, 2), (2, 1), a).array for a in (0.1, 0.7, 2.0)])
    _agree(geo.edge_normals(batch), np.stack([geo.edge_normals(p) for p in batch]))


def test_separating_axis_numpy_and_jax_agree_and_match_shapely():
    rng = np.random.default_rng(1)
    for _ in range(60):
        A, B = _convex(rng), _convex(rng)
        s = geo.sat_clearance(A, B)
        _agree(s, geo.sat_clearance(jnp.asarray(A), jnp.asarray(B)))
        axes = np.concatenate([geo.edge_normals(A), geo.edge_normals(B)])
        lo_a, hi_a = geo.extents(A, axes)
        lo_b, hi_b = geo.extents(B, axes)
        jl_a, jh_a = geo.extents(jnp.asarray(A), jnp.asarray(axes))
        _agree(lo_a, jl_a)
        _agree(hi_a, jh_a)
        _agree(s, geo.separating_gap(*map(jnp.asarray, (lo_a, hi_a, lo_b, hi_b))))
        pa, pb = shapely.Polygon(A), shapely.Polygon(B)
        d = pa.distance(pb)
        if d > 1e-9:
            assert 0 < s <= d + 1e-12  # apart: a lower bound of the distance
        elif pa.intersection(pb).area > 1e-9:
            assert s < 0
    # broadcast: one rectangle against padded packed polygons, as packed_clearances does
    obs = _obstacles(rng, circles=0)[:-1]
    packed = geo.PackedObstacles.of(obs)
    R = geo.box((0.3, -0.2), (4.0, 1.6), 0.4).array
    many = geo.sat_clearance(R, packed.verts, np, normals_b=packed.normals)
    _agree(many, [geo.sat_clearance(R, o.array) for o in obs])
    _agree(
        many,
        geo.sat_clearance(jnp.asarray(R), jnp.asarray(packed.verts), jnp, None, packed.normals),
    )


def test_point_rect_distance_numpy_and_jax_agree_and_match_shapely():
    rng = np.random.default_rng(2)
    half = np.array([1.7, 0.6])
    rect = shapely.box(-half[0], -half[1], half[0], half[1])
    p = rng.uniform(-4, 4, (500, 2))
    p[:100] = rng.uniform(-1, 1, (100, 2)) * half  # inside
    d = geo.rect_sdf(p, half)
    _agree(d, geo.rect_sdf(jnp.asarray(p), jnp.asarray(half)))
    _agree(d, [geo.rect_sdf(q, half) for q in p])  # one point or many
    for q, v in zip(p, d, strict=True):
        pt = shapely.Point(q)
        want = -rect.exterior.distance(pt) if rect.contains(pt) else rect.distance(pt)
        assert v == pytest.approx(want, abs=TOL)
    # the JAX clearances' smoothed form moves a value by at most 1e-9
    assert np.max(np.abs(geo.rect_sdf(p, half, eps=geo.SMOOTH_EPS) - d)) <= 1.01e-9
    # and in the body frame of a car (about its rear axle), as the JAX clearances call it
    body = geo.Rectangle(4.5, 1.8, 1.0)
    car = shapely.Polygon(body.corners_local())
    for q in p[:50] * 2:
        v = float(geo._point_rect_sdf(jnp.asarray(q), body))
        pt = shapely.Point(q)
        want = -car.exterior.distance(pt) if car.contains(pt) else car.distance(pt)
        assert v == pytest.approx(want, abs=2e-9)


def test_halfplane_clipped_to_a_box_numpy_and_jax_agree_and_match_shapely():
    rng = np.random.default_rng(3)
    lo, hi = np.array([-3.0, -2.0]), np.array([4.0, 5.0])
    box = shapely.box(*lo, *hi)
    for _ in range(100):
        n = rng.normal(size=2)
        n /= np.linalg.norm(n)
        offset = float(rng.uniform(-7, 7))
        P = geo.halfplane_in_box(n, offset, lo, hi)
        _agree(P, geo.halfplane_in_box(jnp.asarray(n), offset, jnp.asarray(lo), jnp.asarray(hi)))
        t = np.array([-n[1], n[0]])
        far = 100.0  # the reference: the blocked side as a big polygon, cut by shapely
        ref = shapely.Polygon(
            [
                n * offset + far * t,
                n * offset - far * t,
                n * offset - far * (t + n),
                n * offset + far * (t - n),
            ]
        ).intersection(box)
        if len(P) < 3:
            assert ref.area < 1e-9
            continue
        got = shapely.Polygon(P)
        assert got.exterior.is_ccw
        assert got.area == pytest.approx(ref.area, abs=1e-9)
        assert got.symmetric_difference(ref).area < 1e-9
        free = geo.halfplane_in_box(-n, -offset, lo, hi)
        area = shapely.Polygon(free).area if len(free) >= 3 else 0.0
        assert area + got.area == pytest.approx(box.area, rel=1e-12)


# -- one packing, and the collider against the JAX clearances ---------------------------------


def test_the_collider_reads_the_one_packing():
    rng = np.random.default_rng(4)
    obs = _obstacles(rng)
    col, packed = Collider(geo.Rectangle(4.5, 1.8, 1.0), obs, 0.1), geo.PackedObstacles.of(obs)
    for name in ("verts", "normals", "offsets", "circles", "planes"):
        np.testing.assert_array_equal(getattr(col, name), getattr(packed, name))
        np.testing.assert_array_equal(getattr(col.packed, name), getattr(packed, name))


def _clearances(body, poses, packed):
    return np.asarray(
        jax.vmap(lambda p: geo.packed_clearances(body, p, packed))(jnp.asarray(poses))
    )


@pytest.mark.parametrize("margin", [0.0, 0.15])
def test_collider_agrees_with_the_packed_clearances(margin):
    rng = np.random.default_rng(5)
    obs = _obstacles(rng)
    packed = geo.PackedObstacles.of(obs)
    poses = np.column_stack([rng.uniform(-7, 7, (3000, 2)), rng.uniform(-np.pi, np.pi, 3000)])
    for body in (geo.Rectangle(4.5, 1.8, 1.0), geo.Discs(0.4, ((0.0, 0.0), (1.2, 0.0)))):
        col = Collider(body, obs, margin)
        free = col.free(poses)
        c = _clearances(body, poses, packed)
        if isinstance(body, geo.Discs):  # exact: disc by disc, the same bound at corners
            worst = c.min(1)
            sure = np.abs(worst - margin) > 1e-9
            assert np.array_equal(free[sure], worst[sure] >= margin)
            continue
        P, C = len(packed.verts), len(packed.circles)
        poly, circ, plane = c[:, :P].min(1), c[:, P : P + C].min(1), c[:, P + C :].min(1)
        if margin == 0.0:  # the same test: a polygon must be strictly apart
            want = (poly > 0) & (circ >= 0) & (plane >= 0)
            sure = np.min(np.abs(c), axis=1) > 1e-9
            assert np.array_equal(free[sure], want[sure])
        else:
            # the inflated rectangle is conservative: free implies every clearance is at least
            # the margin, and a clearance beyond √2·margin implies free
            assert np.all(poly[free] > margin - 1e-9)
            assert np.all(circ[free] >= margin - 1e-9) and np.all(plane[free] >= margin - 1e-9)
            assert np.all(free[c.min(1) > np.sqrt(2) * margin + 1e-9])
        assert 0.1 < free.mean() < 0.9  # both kinds of pose are tested


def test_the_jax_clearances_keep_finite_derivatives():
    rng = np.random.default_rng(6)
    packed = geo.PackedObstacles.of(_obstacles(rng))
    for body in (geo.Rectangle(4.5, 1.8, 1.0), geo.Discs(0.4, ((0.0, 0.0), (1.2, 0.0)))):
        for pose in rng.uniform([-5, -5, -3], [5, 5, 3], (5, 3)):
            J = jax.jacfwd(lambda p, b=body: geo.packed_clearances(b, p, packed))(jnp.asarray(pose))
            assert np.all(np.isfinite(np.asarray(J)))
