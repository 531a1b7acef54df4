"""Where the front end searches and with what: the region around a scene, the sharpest
arcs it drives, and the candidates it tries in turn."""

from __future__ import annotations

import numpy as np

from .search import SearchSettings

CANDIDATES = (
    dict(margin=1.0),
    dict(margin=3.0),
    dict(margin=0.4, steering=(-1.0, -0.5, 0.0, 0.5, 1.0)),
    dict(margin=0.4, lock=1.0, reversals=40),
)
"""The front end's settings for each candidate: its clearance in multiples of the default
margin, finer steering for the third, and for the last the whole steering range and
the many short moves that a slot barely longer than the car takes (``lock``: the
fraction of the steering bound its sharpest arcs use, :data:`LOCK` unless given;
``reversals``: the most changes of gear, :data:`MAX_REVERSALS` unless given).  A
candidate is skipped when one with no more clearance and at least its steering
found no path."""

MAX_REVERSALS = 12
"""A front-end path with more changes of gear is no manoeuvre a driver makes: the next
candidate is tried instead."""

LOCK = 0.9
"""Fraction of the steering bound the front end's sharpest arcs use (room for the refinement)."""


def search_settings(scene, given: SearchSettings | None = None) -> tuple[SearchSettings, float]:
    """The front end's settings for ``scene`` (``given``, else derived from the scene) and
    the largest curvature its arcs use."""
    size, length = scene.vehicle.scale()
    curvature = arc_curvature(scene, LOCK)
    if given is not None:
        return given, curvature
    lo, hi = search_box(scene, search_pad(scene, curvature))
    extent = float(np.max(hi - lo))
    S = SearchSettings.for_scene(size, length, 1.0 / curvature, extent, margin=scene.margin + 0.03)
    return S, curvature


def arc_curvature(scene, lock: float) -> float:
    """The largest curvature of the front end's arcs (``lock``: the fraction of the
    steering bound they use): the vehicle's own."""
    return scene.vehicle.arc_curvature(scene.bounds, lock)


def search_pad(scene, curvature: float) -> float:
    """Room around the start, the goal and the obstacles: two body lengths and a turning
    diameter, or a tenth of the start–goal distance if more."""
    size = scene.vehicle.scale()[1]
    far = float(np.linalg.norm(scene.goal[:2] - scene.start[:2]))
    return max(2.0 * size + 2.0 / curvature, 0.1 * far)


def scene_region(scene, pad: float):
    """``(lo, hi)``: the box around the start, the goal and the obstacles, padded by ``pad``
    and cut by the axis-aligned half-planes (walls)."""
    from .geometry import Circle, HalfPlane

    pts = [scene.start[:2], scene.goal[:2]]
    for o in scene.obstacles:
        if isinstance(o, Circle):
            pts += [np.asarray(o.center) - o.radius, np.asarray(o.center) + o.radius]
        elif not isinstance(o, HalfPlane):
            pts += list(o.array)
    pts = np.asarray(pts, dtype=float)
    lo, hi = pts.min(0) - pad, pts.max(0) + pad
    for o in scene.obstacles:
        if isinstance(o, HalfPlane):
            for i in range(2):
                if abs(o.normal[i]) == 1.0 and o.normal[1 - i] == 0.0:
                    if o.normal[i] > 0:
                        lo[i] = max(lo[i], o.offset)
                    else:
                        hi[i] = min(hi[i], -o.offset)
    return lo, hi


def search_box(scene, pad: float):
    """The region the front end searches: :func:`scene_region`, no farther than ``4 pad``
    beyond the start and the goal (far-off obstacles do not widen the search)."""
    lo, hi = scene_region(scene, pad)
    ends = np.stack([scene.start[:2], scene.goal[:2]])
    return np.maximum(lo, ends.min(0) - 4 * pad), np.minimum(hi, ends.max(0) + 4 * pad)
