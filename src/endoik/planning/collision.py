"""Batched collision tests of a footprint at many poses (NumPy): the front end's geometry.

:class:`Collider` answers "is the body at each of these poses at least
``margin`` clear of every obstacle?" for thousands of poses at once.  Convex
polygons use the separating-axis test of the (margin-inflated) rectangle
against each piece; discs and half-planes use exact distances.  It is the
search's model of the scene, not the checker's: the independent check of a
plan uses shapely (:mod:`~endoik.planning.checker`).
"""

from __future__ import annotations

import numpy as np

from .geometry import Circle, Discs, HalfPlane, Polygon, Rectangle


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
        polys = [o.array for o in obstacles if isinstance(o, Polygon)]
        self.polygons = polys
        V = max((len(p) for p in polys), default=3)
        verts = np.zeros((len(polys), V, 2))
        normals = np.zeros((len(polys), V, 2))
        for i, p in enumerate(polys):
            e = np.roll(p, -1, axis=0) - p
            n = np.stack([e[:, 1], -e[:, 0]], axis=1)
            n /= np.linalg.norm(n, axis=1, keepdims=True)
            verts[i] = np.concatenate([p, np.repeat(p[-1:], V - len(p), 0)])
            normals[i] = np.concatenate([n, np.repeat(n[-1:], V - len(p), 0)])
        self.verts, self.normals = verts, normals
        self.piece_box = np.concatenate([verts.min(1), verts.max(1)], axis=1).reshape(-1, 4)
        reach = np.max(np.linalg.norm(_body_points(body), axis=1)) + body_radius(body)
        self.reach = reach + self.margin
        proj = np.einsum("mvk,mek->mev", verts, normals)
        self.piece_lo, self.piece_hi = proj.min(-1), proj.max(-1)
        self.offsets = np.einsum("mvk,mvk->mv", verts, normals)  # inside: n·p < offset
        self.planes = np.array(
            [(*o.normal, o.offset) for o in obstacles if isinstance(o, HalfPlane)]
        ).reshape(-1, 3)
        self.circles = np.array(
            [(*o.center, o.radius) for o in obstacles if isinstance(o, Circle)]
        ).reshape(-1, 3)

    def free(self, poses) -> np.ndarray:
        """``(N,)`` booleans: the body at each pose ``(N, 3)`` keeps the margin from everything."""
        poses = np.asarray(poses, dtype=float).reshape(-1, 3)
        if isinstance(self.body, Rectangle):
            return self._rect_free(poses)
        return self._discs_free(poses)

    def _near(self, poses):
        """Indices of the pieces whose box meets the poses' box widened by the body's reach."""
        lo = poses[:, :2].min(0) - self.reach
        hi = poses[:, :2].max(0) + self.reach
        B = self.piece_box
        return np.flatnonzero(np.all(B[:, :2] <= hi, axis=1) & np.all(B[:, 2:] >= lo, axis=1))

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
        near = self._near(poses) if len(self.verts) else ()
        if len(near):
            verts, normals = self.verts[near], self.normals[near]
            plo, phi = self.piece_lo[near], self.piece_hi[near]
            gap = np.full((len(poses), len(near)), -np.inf)
            for axis, half in ((u, hl), (n, hw)):
                pv = np.einsum("mvk,nk->nmv", verts, axis)
                pc = np.einsum("nk,nk->n", center, axis)[:, None]
                gap = np.maximum(
                    gap, np.maximum(pv.min(-1) - (pc + half), (pc - half) - pv.max(-1))
                )
            pr = np.einsum("nck,mek->nmec", corners, normals)
            gap = np.maximum(gap, np.max(np.maximum(plo - pr.max(-1), pr.min(-1) - phi), -1))
            ok &= np.all(gap > 0.0, axis=1)
        if len(self.planes):
            d = np.einsum("nck,pk->ncp", corners, self.planes[:, :2]) - self.planes[:, 2]
            ok &= np.all(d.min(1) >= 0.0, axis=1)
        if len(self.circles):
            rel = self.circles[None, :, :2] - center[:, None, :]
            lx = np.abs(np.einsum("nmk,nk->nm", rel, u)) - (hl - m)
            ly = np.abs(np.einsum("nmk,nk->nm", rel, n)) - (hw - m)
            out = np.hypot(np.maximum(lx, 0), np.maximum(ly, 0)) + np.minimum(np.maximum(lx, ly), 0)
            ok &= np.all(out >= self.circles[:, 2] + m, axis=1)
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
        if len(self.verts):
            sd = np.einsum("nk,mvk->nmv", pts, self.normals) - self.offsets
            ok &= np.all(sd.max(-1) >= radius, axis=1)
        if len(self.planes):
            ok &= np.all(pts @ self.planes[:, :2].T - self.planes[:, 2] >= radius, axis=1)
        if len(self.circles):
            d = np.linalg.norm(pts[:, None] - self.circles[None, :, :2], axis=-1)
            ok &= np.all(d >= self.circles[:, 2] + radius, axis=1)
        return ok


def _body_points(body) -> np.ndarray:
    if isinstance(body, Rectangle):
        return body.corners_local()
    return np.asarray(body.centers, dtype=float)


def body_radius(body) -> float:
    """Radius of the discs of a body (0 for a rectangle)."""
    return body.radius if isinstance(body, Discs) else 0.0
