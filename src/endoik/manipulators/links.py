"""The arm's links as capsules against a floor, walls and boxes (NumPy).

A link is the segment between two consecutive points of the arm (its mount, its joints,
its tool) widened by ``radius``: a capsule.  An obstacle of the arm is

* a **half-space** ``n · p < offset`` (blocked; the free side is ``n · p ≥ offset``), ``n``
  three components, or two for a wall of the plane (a floor is ``n = (0, 0, 1)``);
* an axis-aligned **box** (``center``, ``size``, three components each; two for a box of
  any height, for a planar arm).

The clearance of a capsule from a half-space is exact (its lower end).  From a box it
is a lower bound: the box's signed distance at :data:`SAMPLES` points evenly along the
segment, less half their spacing (the distance is 1-Lipschitz, so no point of the segment
is nearer than that), less the radius.  A clearance ``≥ 0`` is a proof that the capsule
and the obstacle do not overlap.

The arm's points are computed here from the joints' placements and axes in NumPy (not
with the solver's JAX kinematics), so that the check shares only the model's definition.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..common.errors import InputError

SAMPLES = 17
"""Points along each link at which a box's distance is evaluated."""


@dataclass(frozen=True)
class ArmObstacle:
    """A half-space or a box the arm's links must keep clear of.

    Attributes
    ----------
    kind : str
        ``"halfplane"`` or ``"box"``.
    first : tuple of 3 floats
        The unit normal of a half-space; the centre of a box.
    second : tuple of 3 floats
        ``(offset, 0, 0)`` of a half-space; a box's half sizes (``inf`` for a box of any
        height).
    name : str
    """

    kind: str
    first: tuple[float, float, float]
    second: tuple[float, float, float]
    name: str

    @classmethod
    def from_entry(cls, entry, where: str, origin=(0.0, 0.0)) -> ArmObstacle:
        """One ``[[arm_obstacles]]`` table, in the frame whose origin is ``origin``."""
        if not isinstance(entry, dict):
            raise InputError(where, "a table", type(entry).__name__)
        kind = entry.get("type")
        keys = {"halfplane": ("normal", "offset"), "box": ("center", "size")}
        if kind not in keys:
            raise InputError(f"{where}.type", "halfplane or box", repr(kind))
        name = str(entry.get("name", f"{kind} {where}"))
        for key in entry:
            if key not in keys[kind] + ("type", "name"):
                raise InputError(f"{where}.{key}", f"a key of a {kind}", repr(key))
        o = np.array([origin[0], origin[1], 0.0])
        if kind == "halfplane":
            n = _vector3(entry.get("normal"), f"{where}.normal", 0.0)
            length = float(np.linalg.norm(n))
            if not length > 0:
                raise InputError(f"{where}.normal", "a non-zero normal", n.tolist())
            offset = _finite(entry.get("offset"), f"{where}.offset")
            n = n / length
            local = offset / length - float(n @ o)
            return cls("halfplane", tuple(n.tolist()), (local, 0.0, 0.0), name)
        center = _vector3(entry.get("center"), f"{where}.center", 0.0) - o
        size = _vector3(entry.get("size"), f"{where}.size", np.inf)
        if np.any(~(size > 0)):
            raise InputError(f"{where}.size", "positive sizes", size.tolist())
        return cls("box", tuple(center.tolist()), tuple((size / 2).tolist()), name)


def _finite(value, where: str) -> float:
    if isinstance(value, bool):
        raise InputError(where, "a number", repr(value))
    try:
        v = float(value)
    except (TypeError, ValueError, OverflowError):
        raise InputError(where, "a finite number", repr(value)[:40]) from None
    if not np.isfinite(v):
        raise InputError(where, "a finite number", v)
    return v


def _vector3(value, where: str, third: float) -> np.ndarray:
    """Two or three numbers; the third ``third`` when two are given."""
    if not isinstance(value, list | tuple) or len(value) not in (2, 3):
        raise InputError(where, "two or three numbers", repr(value))
    v = [_finite(x, where) for x in value]
    return np.array(v + ([third] if len(v) == 2 else []), dtype=float)


def arm_points(mm, q_platform, joints) -> np.ndarray:
    """The arm's points in the world, ``(N, p + 2, 3)``: its mount, its joints' frames and
    its tool, for platform states ``(N, n)`` and joint positions ``(N, p)`` (NumPy, from
    the joints' placements and axes)."""
    q = np.atleast_2d(np.asarray(q_platform, dtype=float))
    x = np.atleast_2d(np.asarray(joints, dtype=float))
    N = len(q)
    i, j, k = mm.pose_indices
    c, s = np.cos(q[:, k]), np.sin(q[:, k])
    T = np.zeros((N, 4, 4))
    T[:, 0, 0], T[:, 0, 1], T[:, 1, 0], T[:, 1, 1] = c, -s, s, c
    T[:, 2, 2] = T[:, 3, 3] = 1.0
    T[:, 0, 3], T[:, 1, 3] = q[:, i], q[:, j]
    T = T @ np.asarray(mm.mount_matrix)
    points = [T[:, :3, 3]]
    for m, joint in enumerate(mm.arm.joints):
        T = T @ np.reshape(joint.origin, (4, 4)) @ _motion(joint, x[:, m])
        points.append(T[:, :3, 3])
    T = T @ np.reshape(mm.arm.tip, (4, 4))
    points.append(T[:, :3, 3])
    return np.stack(points, axis=1)


def _motion(joint, values) -> np.ndarray:
    """``(N, 4, 4)`` motions of one joint (Rodrigues' formula for a revolute one)."""
    a = np.asarray(joint.axis, dtype=float)
    M = np.tile(np.eye(4), (len(values), 1, 1))
    if joint.kind == "prismatic":
        M[:, :3, 3] = values[:, None] * a
        return M
    K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    s, c1 = np.sin(values)[:, None, None], (1.0 - np.cos(values))[:, None, None]
    M[:, :3, :3] = np.eye(3) + s * K + c1 * (K @ K)
    return M


def clearance(points, radius: float, obstacles) -> tuple[np.ndarray, np.ndarray]:
    """``(clearance, worst)`` at each sample: the smallest clearance of any link capsule
    from any obstacle (a lower bound; ``inf`` without obstacles), and that obstacle's
    index (−1 without)."""
    points = np.asarray(points, dtype=float)
    N = points.shape[0]
    if not obstacles:
        return np.full(N, np.inf), np.full(N, -1)
    a, b = points[:, :-1], points[:, 1:]  # (N, L, 3) link ends
    s = np.linspace(0.0, 1.0, SAMPLES)
    along = a[:, :, None] + s[None, None, :, None] * (b - a)[:, :, None]  # (N, L, S, 3)
    half_spacing = 0.5 * np.linalg.norm(b - a, axis=-1) / (SAMPLES - 1)  # (N, L)
    gaps = []
    for obs in obstacles:
        if obs.kind == "halfplane":
            n = np.asarray(obs.first)
            d = np.minimum(a @ n, b @ n) - obs.second[0]
        else:
            d = along - np.asarray(obs.first)
            over = np.abs(d) - np.asarray(obs.second)
            outside = np.linalg.norm(np.maximum(over, 0.0), axis=-1)
            inside = np.minimum(np.max(over, axis=-1), 0.0)
            d = np.min(outside + inside, axis=-1) - half_spacing
        gaps.append(np.min(d, axis=-1) - radius)
    gaps = np.stack(gaps, axis=1)  # (N, obstacles)
    return gaps.min(axis=1), gaps.argmin(axis=1)
