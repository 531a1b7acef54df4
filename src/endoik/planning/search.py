"""The front end: hybrid A* over ``(x, y, θ)`` with Reeds–Shepp shots to the goal.

Dolgov, Thrun, Montemerlo & Diebel's hybrid A*: nodes are continuous poses of
the rear-axle midpoint, binned on a grid of ``(x, y, θ)`` cells for the closed
set; a node expands by arcs of constant curvature (steering at a few fractions
of the bound, forward and in reverse) that keep the scene's footprint clear of
every obstacle (:class:`~endoik.planning.collision.Collider`).  The cost
charges length (reverse dearer), each change of gear and each change of
steering.  The heuristic is the larger of the Reeds–Shepp distance without
obstacles (OMPL's ``ReedsSheppStateSpace``) and the length of the shortest
8-connected grid path of the reference point around the obstacles.  From a node
whose heuristic is short, OMPL's Reeds–Shepp curve to the exact goal is tried
(the analytic expansion) and taken when it is collision-free.

A vehicle that tows trailers is searched over ``(x, y, θ, θ_1, …, θ_N)`` (its
:attr:`~endoik.planning.vehicles.Vehicle.pose_states`): along every arc and shot the
trailers' headings are integrated with the vehicle's own model
(:meth:`~endoik.planning.vehicles.Vehicle.pose_rates`, :func:`propagate`), every body and
the hitch bounds are tested (:class:`~endoik.planning.collision.BodyChain`), the closed
set bins the hitch angles too, and a shot is taken only when the trailers end within
:attr:`SearchSettings.goal_heading_tol` of the goal's headings.  The trailers' headings
are a function of the car's path (an equation in its travel, not in time), so a path
searched from the goal and turned around is as valid as one searched from the start.

The grid is a heuristic, not a proof: it is built with the search's margin and
a conservative free test, so when the goal's cell is not connected to the
start's the search ends :attr:`SearchEnd.DISCONNECTED`, which says nothing about
the world.  ``no_path`` is proven by :mod:`~endoik.planning.proof` alone.
"""

from __future__ import annotations

import enum
import heapq
import math
import time
from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np

from ..solving.status import Status
from .collision import Collider
from .proof import reference_disc


@dataclass(frozen=True)
class SearchSettings:
    """The front end's settings; :meth:`for_scene` derives them from the scene's scale.

    Attributes
    ----------
    resolution : float
        Side of an ``(x, y)`` cell (metres).
    heading_bins : int
        Cells of the heading.
    step : float
        Arc length of one expansion (metres).
    steering : tuple of float
        Fractions of the largest curvature the arcs use.
    reverse_cost, switch_cost, steer_cost, steer_change_cost : float
        Factor on reverse length; metres charged per change of gear, per unit
        of curvature fraction and metre, and per change of curvature fraction.
    margin : float
        Clearance the searched path keeps (metres).
    heuristic_weight : float
        Factor on the heuristic (weighted A*: paths within this factor of the
        cheapest, found with far fewer expansions).
    short_steps : int
        Where a full step hits something, the longest free part of it is taken, if it is
        at least the step halved this many times; poses reached by a step ``2^j`` times
        shorter are binned on a grid ``2^j`` times finer.
    max_nodes : int
        Expansions before the search gives up.
    goal_heading_tol : float
        How near the goal's (radians) the headings a search state carries beyond the first
        body's (the trailers') must end; the refinement reaches the exact goal.
        Constant-curvature shots seldom end two trailers nearer: at 0.25 rad a 3 m side
        step of a car with two trailers found no path in 5 s, at 0.3 rad one in 0.7 s.
    propagation_step : float
        Longest RK4 step (metres of the first body's travel) of :func:`propagate` (RK4's
        error per step goes as ``(h/d)^5``: about 1e-5 rad for a trailer of ``d = 2`` m).
    hitch_bin : float
        Cells of the hitch angles in the closed set, in heading cells.
    derived_share : float
        Fraction of their bounds the derived quantities (the hitch angles) of a searched
        state keep (room for the refinement).
    other_root : float
        Once the search rooted at one end finds a path, it is rooted at the other end too,
        for at most this many times the first one's time; the path with fewer changes of
        gear, then the shorter, is kept.  The two seldom agree: in a car park of 80 bays a
        side, rooted at the bay the path had 2 changes of gear and the refinement did not
        reach in 60 s; rooted at the entrance it had 1 and was refined in 6 s.
    parking_moves : int
        At an end that no first arc leaves (a slot barely longer than the car), the most
        parking moves (:mod:`~endoik.planning.parking`) tried to get out before the search
        plans the rest; 0 (the default): none, the search alone.
    parking_reach : float
        Metres a parking move must run free for the car to count as out of the slot (the
        body's length).
    parking_beam : int
        Sequences of parking moves kept after each move (those that turned and moved the
        body farthest).
    """

    resolution: float = 0.5
    heading_bins: int = 72
    step: float = 1.0
    steering: tuple[float, ...] = (-1.0, 0.0, 1.0)
    reverse_cost: float = 1.5
    switch_cost: float = 4.0
    steer_cost: float = 0.2
    steer_change_cost: float = 0.5
    margin: float = 0.05
    heuristic_weight: float = 1.5
    short_steps: int = 5
    max_nodes: int = 60_000
    goal_heading_tol: float = 0.3
    propagation_step: float = 0.5
    hitch_bin: float = 2.0
    derived_share: float = 0.9
    other_root: float = 3.0
    parking_moves: int = 0
    parking_reach: float = 4.0
    parking_beam: int = 32

    @classmethod
    def for_scene(
        cls, body_width: float, length: float, turning_radius: float, extent: float = 0.0, **over
    ):
        """Settings scaled to the body and the region: cells a quarter of the body's width
        (at least 1/400 of the region's extent), steps about a sixth of the turning radius,
        gear changes charged one body length."""
        res = max(0.02, extent / 400.0, min(0.5, body_width / 4.0))
        step = max(1.5 * res * math.sqrt(2.0), min(turning_radius / 6.0, 2.0 * res * 2))
        base = dict(resolution=res, step=step, switch_cost=length, parking_reach=length)
        return cls(**(base | over))


@dataclass(frozen=True)
class SearchPath:
    """A collision-free path of the reference point.

    Attributes
    ----------
    poses : ndarray (N, 3 + E)
        ``(x, y, θ)`` samples, ``θ`` unwrapped along the path, then the other
        :attr:`~endoik.planning.vehicles.Vehicle.pose_states` (the trailers' headings,
        ``E`` of them; none for a car or a unicycle).
    directions : ndarray (N - 1,)
        ``+1`` forward, ``−1`` reverse between consecutive samples.
    curvatures : ndarray (N - 1,)
        The signed curvature between consecutive samples.
    expansions : int
    seconds : float
    """

    poses: np.ndarray
    directions: np.ndarray
    curvatures: np.ndarray
    expansions: int
    seconds: float

    @property
    def length(self) -> float:
        return float(np.sum(np.linalg.norm(np.diff(self.poses[:, :2], axis=0), axis=1)))

    @property
    def reversals(self) -> int:
        d = self.directions
        return int(np.sum(d[1:] != d[:-1]))

    def reversed(self) -> SearchPath:
        """The path driven backwards in time: the same poses in the other order, the gears
        flipped, the curvatures kept."""
        return SearchPath(
            self.poses[::-1].copy(),
            -self.directions[::-1],
            self.curvatures[::-1].copy(),
            self.expansions,
            self.seconds,
        )

    def segments(self) -> list[slice]:
        """Sample ranges of constant direction: ``poses[s]`` of each forward or reverse part."""
        cuts = [0] + [
            i + 1
            for i in range(len(self.directions) - 1)
            if self.directions[i + 1] != self.directions[i]
        ]
        cuts.append(len(self.directions))
        return [slice(a, b + 1) for a, b in zip(cuts[:-1], cuts[1:], strict=True)]


class SearchEnd(enum.Enum):
    """How a search ended; none of them is a claim about the world."""

    FOUND = "found"
    DISCONNECTED = "disconnected"
    TIME_LIMIT = "time_limit"
    NODE_LIMIT = "node_limit"
    EXHAUSTED = "exhausted"

    @property
    def label(self) -> str:
        return self.value

    @property
    def message(self) -> str:
        return _SEARCH_MESSAGES[self]

    @property
    def status(self) -> Status:
        """The plan's status when the front end gave no path."""
        return Status.TIME_LIMIT if self is SearchEnd.TIME_LIMIT else Status.NOT_REACHED


_SEARCH_MESSAGES = {
    SearchEnd.FOUND: "a path was found",
    SearchEnd.DISCONNECTED: "the start and the goal are apart on the search's grid, which "
    "keeps the search's margin (not a proof that no path exists)",
    SearchEnd.TIME_LIMIT: "the search ran out of time",
    SearchEnd.NODE_LIMIT: "the search reached its limit of expansions",
    SearchEnd.EXHAUSTED: "the search explored every lattice cell it could reach",
}


@dataclass(frozen=True)
class SearchOutcome:
    """The path, or how the search ended without one."""

    path: SearchPath | None
    end: SearchEnd
    expansions: int
    seconds: float


def free_poses(poses, collider: Collider, lo, hi) -> np.ndarray:
    """Booleans of ``poses (..., 3)``: the body clear of every obstacle (with the collider's
    margin) and the reference point inside ``[lo, hi]``."""
    poses = np.asarray(poses, dtype=float)
    inside = np.all((poses[..., :2] >= lo) & (poses[..., :2] <= hi), axis=-1)
    free = collider.free(poses.reshape(-1, poses.shape[-1]))
    return free.reshape(poses.shape[:-1]) & inside


def propagate(rates, extra0, headings, sigma, hmax: float) -> np.ndarray:
    """The search states beyond ``(x, y, θ)`` (the trailers' headings) along paths of the
    first body: ``headings (k, M)`` at signed travel ``sigma (k, M)`` (the heading linear in
    travel between samples, exact on an arc), from ``extra0 (k, E)`` at the first sample;
    RK4 of ``rates(heading, extra)`` (:meth:`Vehicle.pose_rates`), ``(k, M, E)``."""
    headings, sigma = np.asarray(headings, dtype=float), np.asarray(sigma, dtype=float)
    e = np.array(extra0, dtype=float).reshape(len(headings), -1)
    out = np.empty(headings.shape + (e.shape[1],))
    out[:, 0] = e
    for j in range(headings.shape[1] - 1):
        ds = sigma[:, j + 1] - sigma[:, j]
        n = max(1, int(math.ceil(float(np.max(np.abs(ds), initial=0.0)) / hmax)))
        h, dth = (ds / n)[:, None], (headings[:, j + 1] - headings[:, j]) / n
        for m in range(n):
            a = headings[:, j] + m * dth
            k1 = rates(a, e)
            k2 = rates(a + 0.5 * dth, e + 0.5 * h * k1)
            k3 = rates(a + 0.5 * dth, e + 0.5 * h * k2)
            k4 = rates(a + dth, e + h * k3)
            e = e + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        out[:, j + 1] = e
    return out


def _arc_states(state, direction, curvature, s, collider, hmax: float) -> np.ndarray:
    """Search states at arc lengths ``s (k, count)`` along the arcs ``(direction,
    curvature)`` from ``state``: :func:`_arc_points`, with the states beyond ``(x, y, θ)``
    propagated along each arc (:func:`propagate`)."""
    state = np.asarray(state, dtype=float)
    xyth = _arc_points(state, direction, curvature, s)
    if len(state) == 3:
        return xyth
    d = np.asarray(direction, dtype=float)
    k = len(d)
    sig = np.concatenate([np.zeros((k, 1)), d[:, None] * np.asarray(s, dtype=float)], axis=1)
    heads = np.concatenate([np.full((k, 1), state[2]), xyth[..., 2]], axis=1)
    extra = propagate(collider.vehicle.pose_rates, np.tile(state[3:], (k, 1)), heads, sig, hmax)
    return np.concatenate([xyth, extra[:, 1:]], axis=-1)


class _ReedsShepp:
    """OMPL's Reeds–Shepp curves of one turning radius, sampled."""

    def __init__(self, radius: float):
        from ompl import base as ob

        self.radius = radius
        self.space = ob.ReedsSheppStateSpace(radius)
        self.a, self.b, self.tmp = (self.space.allocState() for _ in range(3))

    def _set(self, s, pose):
        s.setX(float(pose[0]))
        s.setY(float(pose[1]))
        s.setYaw(float(pose[2]))

    def distance(self, p, q) -> float:
        self._set(self.a, p)
        self._set(self.b, q)
        return self.space.distance(self.a, self.b)

    def shot(self, p, q, ds: float, collider, lo, hi):
        """The sampled curve from ``p`` to ``q`` if it is free and inside ``[lo, hi]``, else None
        (checked at a coarse spacing first, which rejects most curves cheaply)."""
        for spacing in (8.0 * ds, ds):
            curve = self.sample(p, q, spacing)
            if not free_poses(curve[0], collider, lo, hi).all():
                return None
        return curve

    def sample(self, p, q, ds: float):
        """``(poses, directions, curvatures)`` along the curve from ``p`` to ``q``."""
        L = self.distance(p, q)
        n = max(2, int(math.ceil(L / ds)) + 1)
        out = np.empty((n, 3))
        for i, f in enumerate(np.linspace(0.0, 1.0, n)):
            self.space.interpolate(self.a, self.b, float(f), self.tmp)
            out[i] = self.tmp.getX(), self.tmp.getY(), self.tmp.getYaw()
        out[0], out[-1, :2] = p, q[:2]
        dth = (np.diff(out[:, 2]) + np.pi) % (2 * np.pi) - np.pi
        out[:, 2] = out[0, 2] + np.concatenate([[0.0], np.cumsum(dth)])
        mid = out[:-1, 2] + 0.5 * dth
        dxy = np.diff(out[:, :2], axis=0)
        fwd = dxy[:, 0] * np.cos(mid) + dxy[:, 1] * np.sin(mid)
        directions = np.where(fwd >= 0.0, 1, -1)
        seg = np.maximum(np.linalg.norm(dxy, axis=1), 1e-12)
        curv = np.clip(dth / (directions * seg), -1.0 / self.radius, 1.0 / self.radius)
        curv = np.round(curv * self.radius) / self.radius  # the curve's three classes
        return out, directions, curv


def grid_distances(collider: Collider, box, resolution: float, goal_xy, radius: float):
    """Shortest 8-connected path lengths to ``goal_xy`` from every cell of ``box``.

    A cell is free when the disc of ``radius − resolution/√2`` about its centre is
    clear; ``(lengths (nx, ny), origin)`` with ``inf`` where the goal is not reachable.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    (x0, y0), (x1, y1) = box
    nx = max(2, int(math.ceil((x1 - x0) / resolution)) + 1)
    ny = max(2, int(math.ceil((y1 - y0) / resolution)) + 1)
    gx, gy = np.meshgrid(
        x0 + resolution * np.arange(nx), y0 + resolution * np.arange(ny), indexing="ij"
    )
    centers = np.stack([gx.ravel(), gy.ravel()], axis=1)
    free = collider.points_free(centers, max(0.0, radius - resolution / math.sqrt(2.0)))
    idx = np.arange(nx * ny).reshape(nx, ny)
    rows, cols, w = [], [], []
    for di, dj in ((1, 0), (0, 1), (1, 1), (1, -1)):
        a = idx[: nx - di, max(0, -dj) : ny - max(0, dj)]
        b = idx[di:, max(0, dj) : ny - max(0, -dj)]
        a, b = a.ravel(), b.ravel()
        ok = free[a] & free[b]
        rows.append(a[ok])
        cols.append(b[ok])
        w.append(np.full(ok.sum(), resolution * math.hypot(di, dj)))
    r, c, ww = (np.concatenate(v) for v in (rows, cols, w))
    graph = coo_matrix((ww, (r, c)), shape=(nx * ny, nx * ny)).tocsr()
    g = np.clip(
        np.round((np.asarray(goal_xy) - (x0, y0)) / resolution).astype(int), 0, (nx - 1, ny - 1)
    )
    dist = dijkstra(graph, directed=False, indices=int(idx[g[0], g[1]]))
    dist[~free] = np.inf
    return dist.reshape(nx, ny), np.array([x0, y0])


def _longest_free_steps(
    pose, dirs, kappas, step, samples, collider, lo, hi, shortest, hmax
) -> dict:
    """``{move: (length, arc poses)}``: each move's full step where it is free; where none
    is, the longest free part of each (to an eighth of the sample spacing; at least ``shortest``):
    where a full step hits something the car drives until it nearly touches, as a driver
    does in a tight slot.  Two batched tests: the arcs' samples, then a finer look at the
    first piece of each arc that hits."""

    def free(idx, start, lengths, count):  # the arcs from start[k] to lengths[k]
        frac = (np.arange(1, count + 1) / count)[None, :]
        s = start[:, None] + (lengths - start)[:, None] * frac
        ends = _arc_states(pose, dirs[idx], kappas[idx], s, collider, hmax)
        return free_poses(ends, collider, lo, hi), ends

    idx = np.arange(len(dirs))
    ok, ends = free(idx, np.zeros(len(idx)), np.full(len(idx), step), samples)
    full = ok.all(1)
    found = {int(c): (step, arc) for c, arc in zip(idx[full], ends[full], strict=True)}
    todo = idx[~full]
    if not len(todo) or found:  # short steps only where no full step is free (a tight spot)
        return found
    first_bad = np.argmin(ok[~full], axis=1)  # samples before it are free
    h = step / samples
    a = first_bad * h
    fine = 8
    ok2, pts = free(todo, a, a + h, fine)
    extra = np.where(ok2.all(1), fine, np.argmin(ok2, axis=1))
    for i, c in enumerate(todo):
        length = a[i] + extra[i] * h / fine
        if length < shortest:
            continue
        prefix = ends[~full][i][: first_bad[i]]
        arc = np.concatenate([prefix, pts[i][: extra[i]]])
        found[int(c)] = (float(length), arc)
    return found


def _arc_points(pose, direction, curvature, s) -> np.ndarray:
    """Poses at arc lengths ``s (k, count)`` along the arcs ``(direction, curvature)`` (k,)."""
    d = np.asarray(direction, dtype=float)[:, None]
    k = np.asarray(curvature, dtype=float)[:, None]
    s = d * s
    th = pose[2] + k * s
    small = np.abs(k) < 1e-9
    ks = np.where(small, 1.0, k)
    x = np.where(
        small, pose[0] + s * np.cos(pose[2]), pose[0] + (np.sin(th) - math.sin(pose[2])) / ks
    )
    y = np.where(
        small, pose[1] + s * np.sin(pose[2]), pose[1] - (np.cos(th) - math.cos(pose[2])) / ks
    )
    return np.stack([x, y, th], axis=-1)


def _fill_blocked(d, resolution: float, rounds: int = 4):
    """Grid lengths spread a few cells into the blocked cells next to reachable ones (the
    grid's free test is conservative; an exact pose may sit in a cell it calls blocked)."""
    from scipy.ndimage import minimum_filter

    d = d.copy()
    for _ in range(rounds):
        d = np.minimum(d, minimum_filter(d, size=3, mode="nearest") + resolution * math.sqrt(2.0))
    return d


class _Node(NamedTuple):
    """A search node: its pose, cost so far, parent index, gear (±1, 0 at the start),
    steering fraction, the arc that reached it and its grid level (finer in tight spots)."""

    pose: np.ndarray
    g: float
    parent: int
    direction: int
    fraction: float
    arc: np.ndarray
    level: int


class _Space:
    """What hybrid A* needs to know of a scene: the lattice, the heuristic and the moves."""

    def __init__(self, goal, collider: Collider, box, curvature: float, S: SearchSettings):
        self.S, self.goal, self.collider, self.curvature = S, goal, collider, curvature
        self.rs = _ReedsShepp(1.0 / curvature)
        self.lo, self.hi = np.asarray(box[0], dtype=float), np.asarray(box[1], dtype=float)
        hgrid, self.origin = grid_distances(
            collider, box, S.resolution, goal[:2], reference_disc(collider.body) or 0.0
        )
        self.hgrid = _fill_blocked(hgrid, S.resolution)
        self.shape = np.array(self.hgrid.shape) - 1
        self.samples = max(2, int(math.ceil(S.step / (0.5 * S.resolution))))
        fractions = np.asarray(S.steering, dtype=float)
        self.dirs = np.repeat([1.0, -1.0], len(fractions))
        self.fractions = np.tile(fractions, 2)
        self.dth = 2 * math.pi / S.heading_bins

    def h_grid(self, p) -> float:
        """The grid's obstacle-aware distance to the goal (a lower bound of sorts)."""
        cell = np.round((p[:2] - self.origin) / self.S.resolution).astype(int)
        i, j = np.clip(cell, 0, self.shape)
        return self.hgrid[i, j]

    def key(self, p, level: int = 0) -> tuple:
        """The lattice cell of pose ``p`` at ``level`` (each level halves the cells)."""
        r, a = self.S.resolution / 2.0**level, self.dth / 2.0**level
        cell = (
            level,
            int(math.floor((p[0] - self.lo[0]) / r)),
            int(math.floor((p[1] - self.lo[1]) / r)),
            int(round(p[2] / a)) % (self.S.heading_bins * 2**level),
        )
        if len(p) == 3:
            return cell
        hitch = p[2:-1] - p[3:]  # the trailers' headings, binned by their hitch angles
        return cell + tuple(int(round(x / (self.S.hitch_bin * a))) for x in hitch)

    def heuristic(self, p) -> float:
        return self.S.heuristic_weight * max(self.rs.distance(p, self.goal), self.h_grid(p))

    def shot(self, pose):
        """A free Reeds–Shepp path from ``pose`` to the goal, or ``None``; for a state beyond
        ``(x, y, θ)`` (trailers), its other headings propagated along the curve must keep
        every bound and end within :attr:`SearchSettings.goal_heading_tol` of the goal's."""
        ds = 0.5 * self.S.resolution
        if len(pose) == 3:
            return self.rs.shot(pose, self.goal, ds, self.collider, self.lo, self.hi)
        for spacing in (8.0 * ds, ds):
            curve, dirs, curv = self.rs.sample(pose[:3], self.goal[:3], spacing)
            if not free_poses(curve, self.collider.colliders[0], self.lo, self.hi).all():
                return None  # the first body alone hits something: no need of the others
            travel = dirs * np.linalg.norm(np.diff(curve[:, :2], axis=0), axis=1)
            sig = np.concatenate([[0.0], np.cumsum(travel)])
            rates = self.collider.vehicle.pose_rates
            extra = propagate(
                rates, pose[3:][None], curve[None, :, 2], sig[None], self.S.propagation_step
            )[0]
            miss = (extra[-1] - self.goal[3:] + math.pi) % (2 * math.pi) - math.pi
            if np.any(np.abs(miss) > self.S.goal_heading_tol):
                return None
            states = np.concatenate([curve, extra], axis=1)
            if not free_poses(states, self.collider, self.lo, self.hi).all():
                return None
        return states, dirs, curv

    def children(self, node: _Node, index: int, closed) -> list[_Node]:
        """The free moves from ``node``: each steering arc, both gears, shortened where blocked."""
        S = self.S
        found = _longest_free_steps(
            node.pose,
            self.dirs,
            self.fractions * self.curvature,
            S.step,
            self.samples,
            self.collider,
            self.lo,
            self.hi,
            S.step / 2.0**S.short_steps,
            S.propagation_step,
        )
        out = []
        for c, (step, arc) in found.items():
            p, d, fr = arc[-1], self.dirs[c], self.fractions[c]
            j = (
                min(S.short_steps, int(math.floor(math.log2(S.step / step))))
                if step < S.step
                else 0
            )
            level = max(j, node.level) if j else max(0, node.level - 1)
            if self.key(p, level) in closed:
                continue
            cost = step * (1.0 if d > 0 else S.reverse_cost)
            cost += S.switch_cost if (node.direction != 0 and d != node.direction) else 0.0
            cost += S.steer_cost * abs(fr) * step + S.steer_change_cost * abs(fr - node.fraction)
            out.append(_Node(p, node.g + cost, index, int(d), float(fr), arc, level))
        return out


def hybrid_astar(
    start,
    goal,
    collider: Collider,
    box,
    curvature: float,
    settings: SearchSettings,
    deadline: float,
) -> SearchOutcome:
    """Search a path from ``start`` to ``goal`` (poses ``(x, y, θ)``) inside ``box``.

    ``curvature`` is the largest curvature ``1/R`` the arcs use; ``deadline`` a
    :func:`time.perf_counter` instant.
    """
    t0 = time.perf_counter()
    S = settings
    start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    space = _Space(goal, collider, box, curvature, S)
    if not np.isfinite(space.h_grid(start)):  # the grid (with the search's margin) has no way
        return SearchOutcome(None, SearchEnd.DISCONNECTED, 0, time.perf_counter() - t0)
    nodes = [_Node(start, 0.0, -1, 0, 0.0, start[None], 0)]
    heap = [(space.heuristic(start), 0, 0)]
    closed = set()
    pops = 0
    while heap:
        f, _, i = heapq.heappop(heap)
        node = nodes[i]
        k = space.key(node.pose, node.level)
        if k in closed:
            continue
        closed.add(k)
        pops += 1
        if pops % 64 == 0 and time.perf_counter() > deadline:
            return SearchOutcome(None, SearchEnd.TIME_LIMIT, pops, time.perf_counter() - t0)
        if pops > S.max_nodes:
            return SearchOutcome(None, SearchEnd.NODE_LIMIT, pops, time.perf_counter() - t0)
        h = (f - node.g) / S.heuristic_weight  # shots often near the goal, rarely far away
        if h < 4.0 / curvature or pops % max(1, int(h / S.step / 2)) == 0:
            shot = space.shot(node.pose)
            if shot is not None:
                return _finish(nodes, i, shot, pops, t0, goal)
        for child in space.children(node, i, closed):
            nodes.append(child)
            heapq.heappush(
                heap, (child.g + space.heuristic(child.pose), len(nodes) - 1, len(nodes) - 1)
            )
    return SearchOutcome(None, SearchEnd.EXHAUSTED, pops, time.perf_counter() - t0)


def room(pose, collider: Collider, box, curvature: float, settings: SearchSettings) -> int:
    """How many of the first arcs from ``pose`` are free (the narrower end has fewer)."""
    S = settings
    fr = np.tile(np.asarray(S.steering, dtype=float), 2)
    dirs = np.repeat([1.0, -1.0], len(S.steering))
    s = np.full((len(dirs), 1), float(S.step)) * (np.arange(1, 5) / 4)[None, :]
    ends = _arc_states(
        np.asarray(pose, dtype=float), dirs, fr * curvature, s, collider, S.propagation_step
    )
    return int(np.sum(free_poses(ends, collider, np.asarray(box[0]), np.asarray(box[1])).all(1)))


def search(
    start,
    goal,
    collider: Collider,
    box,
    curvature: float,
    settings: SearchSettings,
    deadline: float,
) -> SearchOutcome:
    """:func:`hybrid_astar` rooted at the narrower end (:func:`room`), with half the time,
    then from the other end; the path turned to run from ``start`` to ``goal``: the search
    is finest at its root (an exact pose), so a tight slot is best left from, not entered.
    The reversed path drives the same poses backwards in time: the order and the
    directions flip, the curvatures keep."""
    start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    narrow_goal = room(goal, collider, box, curvature, settings) < room(
        start, collider, box, curvature, settings
    )
    order = (True, False) if narrow_goal else (False, True)
    now = time.perf_counter()
    best, reverse = None, False
    for n, backwards in enumerate(order):
        until = deadline if n else now + 0.5 * (deadline - now)
        if best is not None:  # a second opinion, in a few times the first one's time
            until = min(deadline, time.perf_counter() + settings.other_root * best.seconds)
        a, b = (goal, start) if backwards else (start, goal)
        out = hybrid_astar(a, b, collider, box, curvature, settings, until)
        if out.end is SearchEnd.DISCONNECTED:
            break
        if out.path is not None and (best is None or _better(out.path, best.path)):
            best, reverse = out, backwards
    out = best if best is not None else out
    p = out.path
    if p is not None and reverse:
        p = p.reversed()
    if p is None:
        return out
    poses = p.poses.copy()  # headings unwrapped from the start's own
    poses[:, 2:] += 2 * math.pi * round((start[2] - poses[0, 2]) / (2 * math.pi))
    poses[0], poses[-1, :2] = start, goal[:2]
    seconds = time.perf_counter() - now  # both searches
    return SearchOutcome(replace(p, poses=poses), out.end, out.expansions, seconds)


def _better(p: SearchPath, q: SearchPath) -> bool:
    """Fewer changes of gear, then shorter."""
    return (p.reversals, p.length) < (q.reversals, q.length)


def _finish(nodes, i, shot, pops, t0, goal) -> SearchOutcome:
    chain = []
    while i >= 0:
        chain.append(nodes[i])
        i = nodes[i].parent
    chain.reverse()
    poses, dirs, curv = [chain[0].pose[None]], [], []
    for node in chain[1:]:
        prev, d = poses[-1][-1], node.direction
        pts = node.arc
        dth = np.diff(np.concatenate([[prev[2]], pts[:, 2]]))
        kappa = dth / (
            d
            * np.linalg.norm(
                np.diff(np.concatenate([prev[None, :2], pts[:, :2]]), axis=0), axis=1
            ).clip(1e-12)
        )
        poses.append(pts)
        dirs.append(np.full(len(pts), d))
        curv.append(kappa)
    rs_poses, rs_dirs, rs_curv = shot
    rs_poses = rs_poses.copy()
    rs_poses[:, 2] += poses[-1][-1, 2] - rs_poses[0, 2]
    poses.append(rs_poses[1:])
    dirs.append(rs_dirs)
    curv.append(rs_curv)
    P = np.concatenate(poses)
    D = np.concatenate(dirs).astype(int) if dirs else np.zeros(0, int)
    K = np.concatenate(curv) if curv else np.zeros(0)
    keep = np.concatenate([[True], np.linalg.norm(np.diff(P[:, :2], axis=0), axis=1) > 1e-9])
    P, D, K = P[keep], D[keep[1:]], K[keep[1:]]
    if len(P) < 2:  # start at the goal: a zero-length path
        P = np.stack([P[0], P[0]])
        D, K = np.ones(1, int), np.zeros(1)
    return SearchOutcome(
        SearchPath(P, D, K, pops, time.perf_counter() - t0),
        SearchEnd.FOUND,
        pops,
        time.perf_counter() - t0,
    )
