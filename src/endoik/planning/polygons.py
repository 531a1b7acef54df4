"""Simple polygons as users have them: either orientation, convex or not.

A scene's polygon is checked to be simple (no self-intersection, at least
three distinct corners, a positive area), oriented counter-clockwise and, when
it is not convex, split into convex pieces: shapely's constrained Delaunay
triangulation, then neighbouring pieces merged while their union stays convex
(Hertel & Mehlhorn's idea).  The pieces cover the polygon exactly, so a body
overlaps the polygon exactly when it overlaps one of them, and the planner's
clearance (a minimum over the pieces) is negative exactly then.
"""

from __future__ import annotations

import numpy as np
import shapely

from ..common.errors import InputError

AREA_RTOL = 1e-9
"""Two pieces merge when the hull of their union exceeds its area by at most this fraction."""


def simple_polygon(points, where: str) -> shapely.Polygon:
    """The polygon of ``points`` ``(k, 2)``, counter-clockwise, or :class:`InputError`."""
    pts = _points(points, where)
    poly = shapely.Polygon(pts)
    if not poly.is_valid or poly.area <= 0.0:
        raise InputError(where, "a simple polygon (no self-intersection, a positive area)")
    return shapely.geometry.polygon.orient(poly, 1.0)


def _points(points, where: str) -> np.ndarray:
    if not isinstance(points, list | tuple | np.ndarray) or any(
        not isinstance(p, list | tuple | np.ndarray) or len(p) != 2 for p in points
    ):
        raise InputError(where, "a list of points [x, y]", repr(points)[:80])
    flat = [v for p in points for v in p]
    if any(isinstance(v, bool) or not isinstance(v, int | float | np.floating) for v in flat):
        raise InputError(where, "numbers as coordinates", repr(points)[:80])
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if not np.all(np.isfinite(pts)):
        raise InputError(where, "finite coordinates", repr(points)[:80])
    keep = np.ones(len(pts), dtype=bool)
    keep[1:] = np.any(np.diff(pts, axis=0) != 0.0, axis=1)  # repeated corners
    pts = pts[keep]
    if len(pts) > 1 and np.all(pts[0] == pts[-1]):
        pts = pts[:-1]  # a closed ring
    if len(pts) < 3:
        raise InputError(where, "at least 3 distinct points [x, y]", len(pts))
    return pts


def is_convex(poly: shapely.Polygon) -> bool:
    return poly.convex_hull.area <= poly.area * (1.0 + AREA_RTOL)


def convex_pieces(poly: shapely.Polygon) -> list[np.ndarray]:
    """Convex counter-clockwise pieces whose union is ``poly``: vertex arrays ``(k, 2)``."""
    if is_convex(poly):
        pieces = [poly]
    else:
        pieces = list(shapely.get_parts(shapely.constrained_delaunay_triangles(poly)))
        pieces = _merge(pieces)
    out = []
    for piece in pieces:
        ring = shapely.geometry.polygon.orient(piece.simplify(0.0), 1.0)
        out.append(np.asarray(ring.exterior.coords, dtype=float)[:-1])
    return out


def _merge(pieces: list) -> list:
    """Merge neighbours sharing an edge while the union stays convex."""
    merged = True
    while merged:
        merged = False
        for i in range(len(pieces)):
            for j in range(i + 1, len(pieces)):
                shared = pieces[i].boundary.intersection(pieces[j].boundary).length
                if shared <= 0.0:
                    continue
                union = shapely.union(pieces[i], pieces[j])
                if union.geom_type == "Polygon" and is_convex(union):
                    pieces[i] = union
                    del pieces[j]
                    merged = True
                    break
            if merged:
                break
    return pieces
