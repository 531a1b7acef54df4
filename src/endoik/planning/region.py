"""Where the front end searches and with what: the region around a scene and the sharpest
arcs it drives (its candidates are :class:`~endoik.planning.settings.FrontEndSettings`)."""

from __future__ import annotations

import numpy as np

from .search import SearchSettings


def search_settings(scene, settings=None) -> tuple[SearchSettings, float]:
    """The front end's settings for ``scene`` and the largest curvature its arcs use: the
    ``search`` of ``settings`` (a :class:`~endoik.planning.settings.PlannerSettings`) if it
    gives one, else derived from the scene's scale (:meth:`SearchSettings.for_scene`,
    keeping the scene's margin and ``front_end.margin_extra`` more) with its
    ``search_overrides`` applied."""
    from dataclasses import replace

    from .settings import PlannerSettings

    settings = PlannerSettings() if settings is None else settings
    size, length = scene.vehicle.scale()
    curvature = arc_curvature(scene, settings.front_end.candidates[0].lock)
    if settings.search is not None:
        return settings.search, curvature
    lo, hi = search_box(scene, search_pad(scene, curvature))
    extent = float(np.max(hi - lo))
    margin = scene.margin + settings.front_end.margin_extra
    S = SearchSettings.for_scene(size, length, 1.0 / curvature, extent, margin=margin)
    return replace(S, **dict(settings.search_overrides)), curvature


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
