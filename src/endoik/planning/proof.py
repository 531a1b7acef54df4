"""The one place where ``no_path`` is said: a sound proof that no path exists.

**The relaxation.**  Along any path of the vehicle its first body (the car, the
tractor of a train, the robot) stays clear of every obstacle.  A disc of radius
``r`` about the reference point lies inside that body
(:func:`reference_disc`), so along any path the reference point keeps a
distance of at least ``r`` from every obstacle: the reference point moves in
``F = R² ∖ (obstacles widened by r)``.  ``F`` contains every place the reference
point can be on any path, whatever the heading, the trailers or the steering,
so if the start's and the goal's reference points lie in different connected
parts of ``F``, no path exists.

**Exact and over the whole plane.**  ``F`` is computed with shapely, exactly
up to round-off and always on the side of more free space: the widened discs
and polygons are buffers whose arcs are polygons inscribed in the true arcs, so
they lie inside the exact widened sets, and the widening is ``r`` less a
round-off guard.  It is computed in ``Q = B ∩ C``, where ``C`` is the free side of
every widened half-plane and ``B`` is a box that holds the start, the goal and
every other widened obstacle strictly inside.  If two points of ``Q`` are joined
by a free path anywhere in the plane, they are joined in ``Q``: the nearest-point
projection onto the convex ``Q`` is continuous, fixes ``Q``, and sends every point
of ``C`` outside ``B`` to the boundary of ``B``, where no obstacle is.  So a
separation in ``Q`` is a separation in the plane.

Nothing else is assumed: no search margin, no grid, no heuristic.  The scene's
own ``margin`` is not used either (it can only shrink ``F``), so a scene whose
only obstacle to a path is its margin ends ``not_reached``, never ``no_path``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from .geometry import Circle, Discs, HalfPlane, Polygon, Rectangle, halfplane_in_box

ROUND_OFF = 1e-9
"""Relative guard subtracted from the widening (metres per metre of the region's size):
the computed free set errs on the side of more free space."""


@dataclass(frozen=True)
class Proof:
    """A proof that no path joins the start to the goal.

    Attributes
    ----------
    radius : float
        The widening ``r``: the disc about the reference point inside the first body.
    region : tuple
        ``((x0, y0), (x1, y1))``, the box ``B`` of the proof (local frame).
    parts : int
        Connected parts of the relaxed free space in ``B``.
    """

    radius: float
    region: tuple
    parts: int

    @property
    def message(self) -> str:
        (x0, y0), (x1, y1) = self.region
        return (
            "no path exists: the obstacles, widened by the disc of radius "
            f"{self.radius:.4g} m about the reference point that lies inside the body, "
            f"cut the start off from the goal ({self.parts} separate free parts; proven for "
            f"the whole plane on the box x in [{x0:.4g}, {x1:.4g}], y in [{y0:.4g}, {y1:.4g}])"
        )


def reference_disc(body) -> float | None:
    """The radius of the largest disc about the reference point inside ``body``, or ``None``
    when the reference point is not inside the body (then no proof is made)."""
    if isinstance(body, Discs):
        c = np.asarray(body.centers, dtype=float).reshape(-1, 2)
        r = float(np.max(body.radius - np.linalg.norm(c, axis=1)))
    elif isinstance(body, Rectangle):
        r = min(body.rear_overhang, body.length - body.rear_overhang, 0.5 * body.width)
    else:
        return None
    return r if r >= 0.0 else None


def prove_no_path(start_xy, goal_xy, body, obstacles) -> Proof | None:
    """A :class:`Proof` that no path of a vehicle whose first body is ``body`` joins the
    reference points ``start_xy`` and ``goal_xy`` among ``obstacles``, or ``None`` when the
    relaxation cannot show it (which proves nothing: a path may or may not exist)."""
    r = reference_disc(body)
    if r is None or not obstacles:
        return None
    start_xy, goal_xy = (np.asarray(p, dtype=float)[:2] for p in (start_xy, goal_xy))
    region = _region(start_xy, goal_xy, obstacles, r)
    (x0, y0), (x1, y1) = region
    size = max(x1 - x0, y1 - y0)
    w = max(0.0, r - ROUND_OFF * size)
    Q = shapely.box(x0, y0, x1, y1)
    for o in obstacles:
        if isinstance(o, HalfPlane):  # the free side n·p ≥ offset + w within the box
            n = -np.asarray(o.normal, dtype=float)
            side = halfplane_in_box(n, -(o.offset + w), np.array([x0, y0]), np.array([x1, y1]))
            Q = Q.intersection(shapely.Polygon(side)) if len(side) >= 3 else shapely.Polygon()
    if Q.is_empty:
        return None
    shapes = []
    for o in obstacles:
        if isinstance(o, Circle):
            shapes.append(shapely.Point(o.center).buffer(o.radius + w, quad_segs=32))
        elif isinstance(o, Polygon):
            poly = shapely.Polygon(o.array)
            shapes.append(poly.buffer(w, quad_segs=16) if w > 0.0 else poly)
    free = Q.difference(shapely.union_all(shapes)) if shapes else Q
    a, b = shapely.Point(start_xy), shapely.Point(goal_xy)
    parts = list(shapely.get_parts(free))
    home = [p for p in parts if p.covers(a)]
    if not home or not any(p.covers(b) for p in parts):
        return None  # the start or the goal is not free even in the relaxation: no claim
    if home[0].covers(b):
        return None
    return Proof(r, ((x0, y0), (x1, y1)), len(parts))


def _region(start_xy, goal_xy, obstacles, r: float):
    """A box ``B`` holding the start, the goal and every widened obstacle but the half-planes
    strictly inside (a metre and a widening of room)."""
    pts = [start_xy, goal_xy]
    for o in obstacles:
        if isinstance(o, Circle):
            c = np.asarray(o.center, dtype=float)
            pts += [c - o.radius, c + o.radius]
        elif isinstance(o, Polygon):
            pts += list(o.array)
    pts = np.asarray(pts, dtype=float)
    pad = 2.0 * r + 1.0
    lo, hi = pts.min(0) - pad, pts.max(0) + pad
    return (float(lo[0]), float(lo[1])), (float(hi[0]), float(hi[1]))
