"""Batched collision tests of a footprint at many poses (NumPy): the front end's geometry.

:class:`Collider` answers "is the body at each of these poses at least
``margin`` clear of every obstacle?" for thousands of poses at once.  Convex
polygons use the separating-axis test of the (margin-inflated) rectangle
against each piece; discs and half-planes use exact distances.  It is the
search's model of the scene, not the checker's: the independent check of a
plan uses shapely (:mod:`~endoik.planning.checker`).

The geometry is :mod:`~endoik.planning.geometry`'s, run with NumPy: the packing
(:class:`~endoik.planning.geometry.PackedObstacles`, shared with the JAX
constraints), the separating-axis gap
(:func:`~endoik.planning.geometry.separating_gap`) and the point–rectangle
distance (:func:`~endoik.planning.geometry.rect_sdf`).  This module adds only
what the batched test needs on top: the pieces' bounding boxes and their
extents along their own normals, computed once from the packed arrays.

Inflating the rectangle by ``margin`` makes the test conservative against
``packed_clearances(...) ≥ margin``: along the pieces' normals the inflated
rectangle reaches up to ``√2·margin`` beyond the rectangle, so a pose is free
whenever every clearance exceeds ``√2·margin``, and a free pose is at least
``margin`` from every obstacle.
"""

from __future__ import annotations

import numpy as np

from .geometry import (
    BoxIndex,
    Discs,
    PackedObstacles,
    Polygon,
    Rectangle,
    rect_sdf,
    separating_gap,
)


class Collider:
    """The obstacles of a scene, packed for batched tests of one body.

    Parameters
    ----------
    body : Rectangle or Discs
    obstacles : sequence of Circle, Polygon, HalfPlane
    margin : float
        Clearance a pose must keep (metres).
    """

    def __init__(self, body, obstacles, margin: float = 0.0):
        self.body, self.margin = body, float(margin)
        self.polygons = [o.array for o in obstacles if isinstance(o, Polygon)]
        self.packed = packed = PackedObstacles.of(obstacles)
        self.verts, self.normals, self.offsets = packed.verts, packed.normals, packed.offsets
        self.circles, self.planes = packed.circles, packed.planes
        verts, normals = self.verts, self.normals
        self.piece_box = np.concatenate([verts.min(1), verts.max(1)], axis=1).reshape(-1, 4)
        reach = np.max(np.linalg.norm(_body_points(body), axis=1)) + body_radius(body)
        self.reach = reach + self.margin
        proj = np.einsum("mvk,mek->mev", verts, normals)
        self.piece_lo, self.piece_hi = proj.min(-1), proj.max(-1)
        # sin(α/2) of each piece's sharpest corner α: the edge-line test of points_free is at
        # least this fraction of the distance (1/√2 for a box)
        turn = np.einsum("mvk,mvk->mv", normals, np.roll(normals, 1, axis=1))
        self.corner_sine = np.sqrt(np.clip(0.5 * (1.0 + turn), 0.0, 1.0)).min(1, initial=1.0)
        self.tree = BoxIndex(self.piece_box)
        self.circle_box = np.concatenate(
            [self.circles[:, :2] - self.circles[:, 2:], self.circles[:, :2] + self.circles[:, 2:]],
            axis=1,
        )
        self.circle_tree = BoxIndex(self.circle_box)

    def free(self, poses) -> np.ndarray:
        """``(N,)`` booleans: the body at each pose ``(N, 3)`` keeps the margin from everything."""
        poses = np.asarray(poses, dtype=float).reshape(-1, 3)
        if isinstance(self.body, Rectangle):
            return self._rect_free(poses)
        return self._discs_free(poses)

    def _rect_free(self, poses):
        b, m = self.body, self.margin
        c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
        u = np.stack([c, s], axis=1)
        n = np.stack([-s, c], axis=1)
        hl, hw = 0.5 * b.length + m, 0.5 * b.width + m
        center = poses[:, :2] + (0.5 * b.length - b.rear_overhang) * u
        corners = (
            center[:, None, :]
            + np.array([-1, 1, 1, -1])[None, :, None] * hl * u[:, None, :]
            + np.array([-1, -1, 1, 1])[None, :, None] * hw * n[:, None, :]
        )  # (N, 4, 2)
        ok = np.ones(len(poses), dtype=bool)
        lo, hi = corners.min(1), corners.max(1)  # the inflated rectangle's boxes
        if len(self.tree):
            # the pairs whose boxes meet: disjoint boxes are disjoint shapes, whose gap the
            # separating axes (all edge normals of both) find positive anyway
            k, j = self.tree.pairs(lo, hi)
            verts, normals = self.verts[j], self.normals[j]
            axes = np.stack([u[k], n[k]], axis=1)  # (P, 2, 2)
            # along the rectangle's axes (u, n) its extent is its centre's projection ± half
            pv = np.einsum("pvk,pak->pva", verts, axes)
            pc = np.einsum("pk,pak->pa", center[k], axes)
            half = np.array([hl, hw])
            gap = separating_gap(pc - half, pc + half, pv.min(1), pv.max(1))
            # along the pieces' normals, whose extents the pieces keep
            pr = np.einsum("pck,pvk->pcv", corners[k], normals)
            gap = np.maximum(
                gap, separating_gap(pr.min(1), pr.max(1), self.piece_lo[j], self.piece_hi[j])
            )
            ok[k[gap <= 0.0]] = False
        if len(self.planes):
            d = np.einsum("nck,pk->ncp", corners, self.planes[:, :2]) - self.planes[:, 2]
            ok &= np.all(d.min(1) >= 0.0, axis=1)
        if len(self.circle_tree):
            k, j = self.circle_tree.pairs(lo, hi)  # a disc off the box is clear of it
            rel = self.circles[j, :2] - center[k]
            local = np.stack([np.sum(rel * u[k], -1), np.sum(rel * n[k], -1)], -1)
            out = rect_sdf(local, np.array([hl - m, hw - m]), np)
            ok[k[out < self.circles[j, 2] + m]] = False
        return ok

    def _discs_free(self, poses):
        b, m = self.body, self.margin
        c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
        local = np.asarray(b.centers, dtype=float)
        pts = poses[:, None, :2] + np.stack(
            [
                c[:, None] * local[:, 0] - s[:, None] * local[:, 1],
                s[:, None] * local[:, 0] + c[:, None] * local[:, 1],
            ],
            axis=-1,
        )
        pts = pts.reshape(-1, 2)
        return self.points_free(pts, b.radius + m).reshape(len(poses), -1).all(1)

    def points_free(self, pts, radius: float) -> np.ndarray:
        """Points ``(N, 2)`` whose disc of ``radius`` keeps clear of every obstacle (a lower
        bound of the distance to a polygon near its corners: conservative)."""

        pts = np.asarray(pts, dtype=float).reshape(-1, 2)
        ok = np.ones(len(pts), dtype=bool)
        if len(self.tree):
            # a point farther than radius / sin(α/2) from a piece's box passes its edge-line
            # test (see corner_sine): only the pieces whose box so widened holds it are tested
            reach = (radius / self.corner_sine)[:, None] * (1.0 + 1e-9) + 1e-12
            box = self.piece_box + np.concatenate([-reach, -reach, reach, reach], axis=1)
            k, j = BoxIndex(box).pairs(pts, pts)
            sd = np.einsum("pk,pvk->pv", pts[k], self.normals[j]) - self.offsets[j]
            ok[k[sd.max(-1) < radius]] = False
        if len(self.planes):
            ok &= np.all(pts @ self.planes[:, :2].T - self.planes[:, 2] >= radius, axis=1)
        if len(self.circle_tree):
            k, j = self.circle_tree.pairs(pts - radius, pts + radius)
            d = np.linalg.norm(pts[k] - self.circles[j, :2], axis=-1)
            ok[k[d < self.circles[j, 2] + radius]] = False
        return ok


def _body_points(body) -> np.ndarray:
    if isinstance(body, Rectangle):
        return body.corners_local()
    return np.asarray(body.centers, dtype=float)


def body_radius(body) -> float:
    """Radius of the discs of a body (0 for a rectangle)."""
    return body.radius if isinstance(body, Discs) else 0.0


class BodyChain:
    """The bodies of a vehicle that tows others, packed for batched tests of its search states.

    A search state is the vehicle's :attr:`~endoik.planning.vehicles.Vehicle.pose_states`:
    the first body's ``(x, y, θ)`` and the states its path drives (the trailers'
    headings).  A state is free when every body (:meth:`Vehicle.poses
    <endoik.planning.vehicles.Vehicle.poses>`) keeps ``margin`` from every obstacle (one
    :class:`Collider` per body) and every derived quantity (the hitch angles) lies within
    ``share`` of its bound.

    Parameters
    ----------
    vehicle : Vehicle
    obstacles : sequence of Circle, Polygon, HalfPlane
    margin : float
    bounds : dict
        ``name -> (low, high)``; the vehicle's defaults where a derived name is absent.
    share : float
        Fraction of each derived bound the search uses (room for the refinement).
    """

    def __init__(self, vehicle, obstacles, margin: float = 0.0, bounds=None, share: float = 1.0):
        bounds = dict(vehicle.default_bounds) | dict(bounds or {})
        self.vehicle, self.margin = vehicle, float(margin)
        self.colliders = [Collider(b, obstacles, margin) for b in vehicle.bodies]
        self.body = vehicle.bodies[0]
        self.index = np.asarray(vehicle.pose_states, dtype=int)
        self.n = len(vehicle.system.state_names)
        lim = [bounds.get(name, (-np.inf, np.inf)) for name in vehicle.derived_names]
        self.limits = share * np.asarray(lim, dtype=float).reshape(-1, 2)

    def states(self, poses) -> np.ndarray:
        """Full states ``(N, n)`` of search states ``(N, 3 + E)`` (the other states 0)."""
        poses = np.asarray(poses, dtype=float).reshape(-1, len(self.index))
        q = np.zeros((len(poses), self.n))
        q[:, self.index] = poses
        return q

    def within(self, poses) -> np.ndarray:
        """``(N,)`` booleans: every derived quantity within its (shared) bound."""
        return self._within(self.states(poses))

    def _within(self, q) -> np.ndarray:
        der = np.asarray(self.vehicle.derived(q)).reshape(len(q), -1)
        return np.all((der >= self.limits[:, 0]) & (der <= self.limits[:, 1]), axis=1)

    def free(self, poses) -> np.ndarray:
        """``(N,)`` booleans: within the derived bounds and every body clear."""
        q = self.states(poses)
        ok = self._within(q)
        if not ok.any():
            return ok
        body_poses = np.asarray(self.vehicle.poses(q[ok].T))  # (bodies, 3, M)
        good = np.ones(int(ok.sum()), dtype=bool)
        for b, col in enumerate(self.colliders):
            good[good] = col.free(body_poses[b].T[good])
            if not good.any():
                break
        ok[ok] = good
        return ok

    def points_free(self, pts, radius: float) -> np.ndarray:
        """The first body's :meth:`Collider.points_free` (the search's grid heuristic)."""
        return self.colliders[0].points_free(pts, radius)


def search_collider(vehicle, obstacles, margin: float, bounds=None, share: float = 1.0):
    """What the front end tests its states with: a :class:`Collider` of the one body of a
    vehicle whose search state is ``(x, y, θ)``, else a :class:`BodyChain` (its derived
    quantities within ``share`` of their bounds)."""
    if len(vehicle.pose_states) == 3 and len(vehicle.bodies) == 1:
        return Collider(vehicle.bodies[0], obstacles, margin)
    return BodyChain(vehicle, obstacles, margin, bounds, share)
