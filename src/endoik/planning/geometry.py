"""Footprints and obstacles in the plane, and their clearances in JAX.

Obstacles are convex: discs (:class:`Circle`), convex counter-clockwise
polygons (:class:`Polygon`; a box is a polygon with four corners) and
half-planes (:class:`HalfPlane`, the free side ``n·p ≥ offset``).  A body of
the robot is a rectangle about a reference point (a car's rear-axle midpoint)
or a set of discs.

:func:`clearance` returns, for one body at one pose and one obstacle, a
number that is positive when they are apart and negative when they overlap:

* rectangle–polygon: the separating-axis value ``−min_axes overlap``.  When the
  two overlap it is minus the penetration depth (the shortest translation that
  separates them); when they are apart it is the widest gap along an edge
  normal, a lower bound of the distance, so ``clearance ≥ margin`` is
  conservative;
* rectangle–disc: the exact signed distance of the disc's centre to the
  rectangle, minus the radius;
* rectangle–half-plane: the signed distance of the deepest corner (exact);
* disc–polygon: the largest signed distance to an edge line, minus the
  radius (exact inside and along edges, a lower bound near corners);
* disc–disc and disc–half-plane: exact.

The functions are piecewise smooth (``min``/``max`` of smooth functions); the
planner takes their derivatives with ``jax.jacfwd``.

This module is the one home of the planner's plane geometry.  The primitives
below take an array module ``xp`` (``numpy`` or ``jax.numpy``; by default
:func:`~endoik.common.arrays.array_module` of the first argument), so the NumPy
:class:`~endoik.planning.collision.Collider` (the search's batched test), the JAX
constraints (:func:`clearance`, :func:`packed_clearances`) and the plots share
them:

* :func:`edge_normals`: the outward unit edge normals of counter-clockwise polygons
  (and :func:`polygon_halfplanes`, with the offsets);
* :func:`extents` and :func:`separating_gap`: the separating-axis test (projections
  along axes and the widest gap between them); :func:`sat_clearance` combines them
  over the edge normals of two polygons;
* :func:`rect_sdf`: the signed distance of points to an axis-aligned rectangle;
* :func:`clip_halfplane` and :func:`halfplane_in_box`: a half-plane cut to a box,
  as a polygon (for drawing);
* :class:`PackedObstacles`: a scene's obstacles as arrays by kind, the one packing
  that the constraints and the collider both read.

The independent check of a plan (:mod:`~endoik.planning.checker`) keeps its own
geometry on purpose and uses none of this.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import jax.numpy as jnp
import numpy as np

from ..common.arrays import array_module

SMOOTH_EPS = 1e-18
"""Added under the square roots of the JAX clearances, so that their derivatives stay finite
where a distance is 0 (it shifts a value by at most ``1e-9``)."""

# ---------------------------------------------------------------- obstacles


@dataclass(frozen=True)
class Circle:
    """A disc obstacle."""

    center: tuple[float, float]
    radius: float
    name: str = "circle"

    def describe(self) -> dict:
        """Plain data: ``type``, ``name``, ``center``, ``radius``."""
        return dict(
            type="circle",
            name=self.name,
            center=[float(c) for c in self.center],
            radius=float(self.radius),
        )


@dataclass(frozen=True)
class Polygon:
    """A convex polygon with counter-clockwise vertices ``points`` (k, 2)."""

    points: tuple[tuple[float, float], ...]
    name: str = "polygon"

    @property
    def array(self) -> np.ndarray:
        return np.asarray(self.points, dtype=float)

    def describe(self) -> dict:
        """Plain data: ``type``, ``name``, ``points`` (counter-clockwise vertices)."""
        return dict(type="polygon", name=self.name, points=self.array.tolist())


@dataclass(frozen=True)
class HalfPlane:
    """The obstacle ``n·p < offset``; the free side is ``n·p ≥ offset`` (``n`` unit)."""

    normal: tuple[float, float]
    offset: float
    name: str = "halfplane"

    def describe(self) -> dict:
        """Plain data: ``type``, ``name``, ``normal``, ``offset``."""
        return dict(
            type="halfplane",
            name=self.name,
            normal=[float(c) for c in self.normal],
            offset=float(self.offset),
        )


def box(center, size, angle: float = 0.0, name: str = "box") -> Polygon:
    """The rectangle of ``size = (length, width)`` about ``center``, turned by ``angle``."""
    c, s = np.cos(angle), np.sin(angle)
    hl, hw = 0.5 * size[0], 0.5 * size[1]
    local = np.array([[-hl, -hw], [hl, -hw], [hl, hw], [-hl, hw]])
    pts = np.asarray(center, dtype=float) + local @ np.array([[c, s], [-s, c]])
    return Polygon(tuple(map(tuple, pts.tolist())), name)


# ---------------------------------------------------------------- shared primitives (NumPy or JAX)


def edge_normals(points, xp=None):
    """Outward unit normals ``(..., k, 2)`` of the edges ``points[i] → points[i + 1]`` of
    counter-clockwise polygons ``points (..., k, 2)`` (the right of a CCW edge is outside)."""
    xp = xp or array_module(points)
    E = xp.roll(points, -1, axis=-2) - points
    N = xp.stack([E[..., 1], -E[..., 0]], axis=-1)
    return N / xp.linalg.norm(N, axis=-1, keepdims=True)


def polygon_halfplanes(points: np.ndarray, xp=None):
    """Outward unit normals ``N`` (k, 2) and offsets ``b`` (k,): inside is ``N p < b``."""
    xp = xp or array_module(points)
    normals = edge_normals(points, xp)
    return normals, xp.sum(normals * points, axis=-1)


def extents(points, axes, xp=None):
    """``(lo, hi)``, each ``(..., a)``: the extent of the vertex sets ``points (..., k, 2)``
    along the ``axes (..., a, 2)`` (leading dimensions broadcast)."""
    xp = xp or array_module(points)
    p = points @ xp.swapaxes(axes, -1, -2)  # (..., k, a)
    return p.min(-2), p.max(-2)


def separating_gap(lo_a, hi_a, lo_b, hi_b, xp=None):
    """The separating-axis value of two convex sets from their extents along the same axes
    (the last dimension): the widest gap ``max_axes max(lo_b − hi_a, lo_a − hi_b)``.

    Positive when an axis separates them (then a lower bound of their distance); when the
    axes are the edge normals of two polygons and they overlap, minus the penetration
    depth (``−min_axes overlap``)."""
    xp = xp or array_module(lo_a)
    return xp.max(xp.maximum(lo_b - hi_a, lo_a - hi_b), axis=-1)


def sat_clearance(A, B, xp=None, normals_a=None, normals_b=None):
    """``−min overlap`` over the edge normals of the convex polygons ``A (..., ka, 2)`` and
    ``B (..., kb, 2)`` (vertex arrays; leading dimensions broadcast): minus the shortest
    separating translation when they overlap.  ``normals_a``/``normals_b`` are their
    :func:`edge_normals` where known (a padded polygon's repeat its last normal)."""
    xp = xp or array_module(A)
    na = edge_normals(A, xp) if normals_a is None else xp.asarray(normals_a)
    nb = edge_normals(B, xp) if normals_b is None else xp.asarray(normals_b)
    batch = np.broadcast_shapes(na.shape[:-2], nb.shape[:-2])
    axes = xp.concatenate(
        [xp.broadcast_to(na, batch + na.shape[-2:]), xp.broadcast_to(nb, batch + nb.shape[-2:])],
        axis=-2,
    )
    return separating_gap(*extents(A, axes, xp), *extents(B, axes, xp), xp)


def rect_sdf(p, half, xp=None, eps: float = 0.0):
    """Signed distance of points ``p (..., 2)`` to the rectangle ``[−half, half]`` (``half``
    broadcasts against ``p``; ``p`` in the rectangle's frame, about its centre): exact,
    negative inside.  ``eps`` is added under the square root (:data:`SMOOTH_EPS` in JAX,
    for finite derivatives on the boundary)."""
    xp = xp or array_module(p)
    d = xp.abs(p) - half
    outside = xp.sqrt(xp.sum(xp.maximum(d, 0.0) ** 2, axis=-1) + eps)
    return outside + xp.minimum(xp.max(d, axis=-1), 0.0)


def clip_halfplane(points, normal, offset, xp=None):
    """The part ``n·p ≤ offset`` of the convex counter-clockwise polygon ``points (k, 2)``:
    its counter-clockwise vertices (at most ``k + 1``; none when it misses).  The shape of the
    result depends on the values (JAX: not under ``jit``)."""
    xp = xp or array_module(points)
    normal = xp.asarray(normal)
    s = points @ normal - offset
    nxt, s_nxt = xp.roll(points, -1, axis=0), xp.roll(s, -1)
    crossing = ((s < 0) & (s_nxt > 0)) | ((s > 0) & (s_nxt < 0))
    t = s / xp.where(crossing, s - s_nxt, 1.0)
    cut = points + t[:, None] * (nxt - points)
    cand = xp.stack([points, cut], axis=1).reshape(-1, 2)
    keep = xp.stack([s <= 0, crossing], axis=1).reshape(-1)
    return cand[keep]


def halfplane_in_box(normal, offset, lo, hi, xp=None):
    """The blocked side ``n·p ≤ offset`` of a :class:`HalfPlane` within the box ``[lo, hi]``,
    as counter-clockwise vertices (none when the box is all free); the free side is
    ``halfplane_in_box(−n, −offset, …)``."""
    xp = xp or array_module(lo)
    lo, hi = xp.asarray(lo, dtype=float), xp.asarray(hi, dtype=float)
    corners = xp.stack([lo, xp.stack([hi[0], lo[1]]), hi, xp.stack([lo[0], hi[1]])], axis=0)
    return clip_halfplane(corners, normal, offset, xp)


# ---------------------------------------------------------------- footprints


@dataclass(frozen=True)
class Rectangle:
    """A rectangle about the body's reference point, along its heading.

    ``length`` and ``width``; ``rear_overhang`` is how far it reaches behind
    the reference point (a car's rear axle), so it spans
    ``[−rear_overhang, length − rear_overhang] × [−width/2, width/2]``.
    """

    length: float
    width: float
    rear_overhang: float

    def corners_local(self) -> np.ndarray:
        b, f, w = -self.rear_overhang, self.length - self.rear_overhang, 0.5 * self.width
        return np.array([[b, -w], [f, -w], [f, w], [b, w]])

    def describe(self) -> dict:
        """Plain data: ``shape``, ``length``, ``width``, ``rear_overhang``."""
        return dict(
            shape="rectangle",
            length=float(self.length),
            width=float(self.width),
            rear_overhang=float(self.rear_overhang),
        )


@dataclass(frozen=True)
class Discs:
    """Discs of one ``radius`` at ``centers`` (local coordinates, default the reference point)."""

    radius: float
    centers: tuple[tuple[float, float], ...] = ((0.0, 0.0),)

    def describe(self) -> dict:
        """Plain data: ``shape``, ``radius``, ``centers`` (local coordinates)."""
        centers = np.asarray(self.centers, dtype=float).tolist()
        return dict(shape="discs", radius=float(self.radius), centers=centers)


def rotation(theta):
    c, s = jnp.cos(theta), jnp.sin(theta)
    return jnp.array([[c, -s], [s, c]])


def _rect_corners(rect: Rectangle, pose):
    R = rotation(pose[2])
    return jnp.asarray(pose[:2]) + jnp.asarray(rect.corners_local()) @ R.T


def _disc_centers(discs: Discs, pose):
    R = rotation(pose[2])
    return jnp.asarray(pose[:2]) + jnp.asarray(np.asarray(discs.centers, dtype=float)) @ R.T


def _point_rect_sdf(p_local, rect: Rectangle):
    """Signed distance of points ``(..., 2)`` (body frame) to the rectangle (:func:`rect_sdf`)."""
    center = jnp.array([0.5 * rect.length - rect.rear_overhang, 0.0])
    half = jnp.array([0.5 * rect.length, 0.5 * rect.width])
    return rect_sdf(p_local - center, half, jnp, SMOOTH_EPS)


def clearance(body, pose, obstacle):
    """Signed clearance of ``body`` (Rectangle or Discs) at ``pose = (x, y, θ)`` from ``obstacle``.

    Returns an array: one value for a rectangle, one per disc for discs.
    """
    if isinstance(body, Rectangle):
        if isinstance(obstacle, Polygon):
            corners = _rect_corners(body, pose)
            return sat_clearance(corners, jnp.asarray(obstacle.array), jnp)[None]
        if isinstance(obstacle, Circle):
            R = rotation(pose[2])
            local = R.T @ (jnp.asarray(obstacle.center) - pose[:2])
            return (_point_rect_sdf(local, body) - obstacle.radius)[None]
        if isinstance(obstacle, HalfPlane):
            corners = _rect_corners(body, pose)
            return jnp.min(corners @ jnp.asarray(obstacle.normal) - obstacle.offset)[None]
    if isinstance(body, Discs):
        c = _disc_centers(body, pose)
        if isinstance(obstacle, Polygon):
            N, b = polygon_halfplanes(obstacle.array, np)
            return jnp.max(c @ jnp.asarray(N).T - b, axis=1) - body.radius
        if isinstance(obstacle, Circle):
            gap = jnp.sqrt(jnp.sum((c - jnp.asarray(obstacle.center)) ** 2, axis=1) + SMOOTH_EPS)
            return gap - obstacle.radius - body.radius
        if isinstance(obstacle, HalfPlane):
            return c @ jnp.asarray(obstacle.normal) - obstacle.offset - body.radius
    raise TypeError(f"no clearance for {type(body).__name__} and {type(obstacle).__name__}")


# ---------------------------------------------------------------- packed obstacles


@dataclass(frozen=True, eq=False)
class PackedObstacles:
    """A scene's obstacles as arrays by kind, so that one vectorised clearance serves any
    number of them (the compiled program does not grow with the scene).

    Polygons are padded to the most corners by repeating their last corner and edge
    normal (a repeated corner or normal changes no projection's extent).  The one packing
    of the planner: :func:`packed_clearances` (JAX) and
    :class:`~endoik.planning.collision.Collider` (NumPy) both read it.
    """

    verts: np.ndarray  # (P, V, 2)
    normals: np.ndarray  # (P, V, 2) outward unit normals
    offsets: np.ndarray  # (P, V): inside is N·p < offset
    circles: np.ndarray  # (C, 3): centre, radius
    planes: np.ndarray  # (H, 3): normal, offset

    @classmethod
    def of(cls, obstacles) -> PackedObstacles:
        polys = [o.array for o in obstacles if isinstance(o, Polygon)]
        V = max((len(p) for p in polys), default=3)
        verts, normals = np.zeros((len(polys), V, 2)), np.zeros((len(polys), V, 2))
        for i, p in enumerate(polys):
            N = edge_normals(p, np)
            verts[i] = np.concatenate([p, np.repeat(p[-1:], V - len(p), 0)])
            normals[i] = np.concatenate([N, np.repeat(N[-1:], V - len(p), 0)])
        circles = [(*o.center, o.radius) for o in obstacles if isinstance(o, Circle)]
        planes = [(*o.normal, o.offset) for o in obstacles if isinstance(o, HalfPlane)]
        return cls(
            verts,
            normals,
            np.einsum("pvk,pvk->pv", verts, normals),
            np.array(circles, dtype=float).reshape(-1, 3),
            np.array(planes, dtype=float).reshape(-1, 3),
        )


MIN_BUCKET = 16
"""The fewest pieces of a kind an instant of the broad phase holds (then 64, 256, …)."""


class NearPieces(NamedTuple):
    """The pieces each instant of a trajectory sees (the refinement's broad phase): per
    instant ``N``, ``K`` polygons (``verts``, ``normals``, ``offsets`` as in
    :class:`PackedObstacles`) and ``C`` discs ``(N, C, 3)``, padded with a copy of a piece
    moved ``far`` metres away (clear of everything, so its rows are zero)."""

    verts: np.ndarray
    normals: np.ndarray
    offsets: np.ndarray
    circles: np.ndarray

    def packed(self, planes) -> PackedObstacles:
        """One instant's pieces as a packing, with the scene's half-planes."""
        return PackedObstacles(self.verts, self.normals, self.offsets, self.circles, planes)


def near_pieces(packed: PackedObstacles, lo, hi, reach: float, far: float = 1e6) -> NearPieces:
    """For each instant, every piece whose box meets the body's box ``[lo, hi]`` ``(N, 2)``
    widened by ``reach``: a piece left out is more than ``reach`` from the body.

    ``K`` and ``C`` are the most pieces of each kind an instant sees, rounded up to 16, 64,
    256, …, so that a compiled program serves every trajectory whose counts fall in the
    same bucket.
    """
    lo, hi = np.asarray(lo, dtype=float) - reach, np.asarray(hi, dtype=float) + reach
    n = len(lo)
    boxes = np.concatenate([packed.verts.min(1), packed.verts.max(1)], axis=1)
    k, j = BoxIndex(boxes).pairs(lo, hi)
    K = _bucket(np.bincount(k, minlength=n).max(initial=0))
    V = packed.verts.shape[1]
    verts, normals, offsets = np.zeros((n, K, V, 2)), np.zeros((n, K, V, 2)), np.zeros((n, K, V))
    if len(packed.verts):
        shift = np.array([far, far])
        verts[:] = packed.verts[0] + shift
        normals[:] = packed.normals[0]
        offsets[:] = packed.offsets[0] + packed.normals[0] @ shift
        r = _ranks(k)
        verts[k, r], normals[k, r], offsets[k, r] = (
            packed.verts[j],
            packed.normals[j],
            packed.offsets[j],
        )
    c = packed.circles
    cbox = np.concatenate([c[:, :2] - c[:, 2:], c[:, :2] + c[:, 2:]], axis=1)
    kc, jc = BoxIndex(cbox).pairs(lo, hi)
    C = _bucket(np.bincount(kc, minlength=n).max(initial=0))
    circles = np.zeros((n, C, 3))
    circles[:, :, :2] = far
    if len(kc):
        circles[kc, _ranks(kc)] = c[jc]
    return NearPieces(verts, normals, offsets, circles)


class BoxIndex:
    """The broad phase over axis-aligned boxes ``(M, 4)`` (``xmin, ymin, xmax, ymax``): the
    pairs of query boxes and boxes that meet.  A shapely ``STRtree`` holds them, or, when
    there are so few (:data:`MIN_BUCKET`) that testing every one costs less than a query,
    the boxes themselves.  A box with a non-finite entry (a half-plane's) meets nothing.
    Disjoint boxes hold disjoint shapes, so the pairs left out need no test.  The front
    end, the refinement and a scene's overlap test share it.
    """

    def __init__(self, boxes):
        import shapely

        boxes = np.asarray(boxes, dtype=float).reshape(-1, 4)
        self.index = np.flatnonzero(np.all(np.isfinite(boxes), axis=1))
        self.boxes = boxes[self.index]
        self.tree = None
        if len(self.boxes) > MIN_BUCKET:
            self.tree = shapely.STRtree(shapely.box(*self.boxes.T))

    def __len__(self) -> int:
        return len(self.boxes)

    @classmethod
    def of_obstacles(cls, obstacles) -> BoxIndex:
        """The bounding boxes of a scene's pieces, in their order (a half-plane's meets
        nothing: it is tested on its own)."""
        rows = []
        for o in obstacles:
            if isinstance(o, Circle):
                (x, y), r = o.center, o.radius
                rows.append((x - r, y - r, x + r, y + r))
            elif isinstance(o, HalfPlane):
                rows.append((np.nan,) * 4)
            else:
                a = np.asarray(o.array, dtype=float)
                rows.append((*a.min(0), *a.max(0)))
        return cls(np.array(rows, dtype=float).reshape(-1, 4))

    def pairs(self, lo, hi) -> tuple[np.ndarray, np.ndarray]:
        """``(query, box)`` index pairs, sorted by query, of the query boxes ``[lo, hi]``
        ``(N, 2)`` that meet the boxes (points when ``lo is hi``); ``box`` indexes the boxes
        as given."""
        import shapely

        lo, hi_ = np.asarray(lo, dtype=float).reshape(-1, 2), np.asarray(hi, dtype=float)
        hi_ = lo if hi is lo else hi_.reshape(-1, 2)
        if not len(self.boxes) or not len(lo):
            return np.zeros(0, dtype=int), np.zeros(0, dtype=int)
        if self.tree is None:
            b = self.boxes
            meet = (b[None, :, 0] <= hi_[:, None, 0]) & (b[None, :, 2] >= lo[:, None, 0])
            meet &= (b[None, :, 1] <= hi_[:, None, 1]) & (b[None, :, 3] >= lo[:, None, 1])
            k, j = np.nonzero(meet)
        elif hi is lo:
            k, j = self.tree.query(shapely.points(lo))
        else:
            k, j = self.tree.query(shapely.box(lo[:, 0], lo[:, 1], hi_[:, 0], hi_[:, 1]))
        order = np.argsort(k, kind="stable")
        return k[order], self.index[j[order]]


def _ranks(k):
    """The place of each entry among those of its query (``k`` sorted)."""
    start = np.searchsorted(k, k, side="left")
    return np.arange(len(k)) - start


def _bucket(count: int) -> int:
    """``count`` rounded up to 16, 64, 256, … (0 stays 0): few shapes, few compilations."""
    if count == 0:
        return 0
    size = MIN_BUCKET
    while size < count:
        size *= 4
    return size


def packed_clearances(body, pose, packed: PackedObstacles):
    """:func:`clearance` of ``body`` at ``pose`` from every packed obstacle at once: one array
    (polygons, then circles, then half-planes; per disc for discs)."""
    out = []
    P = packed
    if isinstance(body, Rectangle):
        corners = _rect_corners(body, pose)  # (4, 2)
        if len(P.verts):
            out.append(
                sat_clearance(corners, jnp.asarray(P.verts), jnp, normals_b=jnp.asarray(P.normals))
            )
        if len(P.circles):
            R = rotation(pose[2])
            local = (jnp.asarray(P.circles[:, :2]) - pose[:2]) @ R
            out.append(_point_rect_sdf(local, body) - jnp.asarray(P.circles[:, 2]))
        if len(P.planes):
            d = corners @ jnp.asarray(P.planes[:, :2]).T - jnp.asarray(P.planes[:, 2])
            out.append(jnp.min(d, axis=0))
    else:
        c = _disc_centers(body, pose)  # (k, 2)
        if len(P.verts):
            b = jnp.asarray(P.offsets)
            sd = jnp.einsum("ck,pvk->cpv", c, jnp.asarray(P.normals)) - b
            out.append((jnp.max(sd, axis=2) - body.radius).ravel())
        if len(P.circles):
            rel = c[:, None] - jnp.asarray(P.circles[:, :2])
            gap = jnp.sqrt(jnp.sum(rel**2, -1) + SMOOTH_EPS)
            out.append((gap - jnp.asarray(P.circles[:, 2]) - body.radius).ravel())
        if len(P.planes):
            d = c @ jnp.asarray(P.planes[:, :2]).T - jnp.asarray(P.planes[:, 2]) - body.radius
            out.append(d.ravel())
    return jnp.concatenate(out) if out else jnp.zeros(0)


# ---------------------------------------------------------------- exact clearances (shapely)


def obstacle_clearance(body, obstacle) -> float:
    """Signed clearance of a body drawn by :func:`~endoik.planning.vehicles.body_polygons` (a
    shapely polygon, or ``(centre, r)`` for a disc) from ``obstacle``: the distance when apart,
    minus the penetration depth when overlapping (exact; the planner's scene checks use it)."""
    import shapely

    if isinstance(obstacle, HalfPlane):
        n = np.asarray(obstacle.normal)
        if isinstance(body, tuple):
            return float(body[0] @ n - obstacle.offset - body[1])
        pts = np.asarray(body.exterior.coords)[:-1]
        return float(np.min(pts @ n - obstacle.offset))
    if isinstance(obstacle, Circle):
        center, r = shapely.Point(obstacle.center), obstacle.radius
        if isinstance(body, tuple):
            return float(np.linalg.norm(body[0] - np.asarray(obstacle.center)) - r - body[1])
        if body.contains(center):
            return -(r + body.exterior.distance(center))
        return float(body.distance(center) - r)
    poly = shapely.Polygon(obstacle.points)
    if isinstance(body, tuple):
        point, r = shapely.Point(body[0]), body[1]
        if poly.contains(point):
            return -(r + poly.exterior.distance(point))
        return float(poly.distance(point) - r)
    gap = body.distance(poly)
    if gap > 0:
        return float(gap)
    return float(sat_clearance(np.asarray(body.exterior.coords)[:-1], obstacle.array, np))
