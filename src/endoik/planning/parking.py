"""Parking moves: how a car leaves a slot barely longer than itself, as a driver does.

Vorobieva, Glaser, Minoiu-Enache and Mammar (IEEE T-ITS 16(3), 2015) plan a parallel
parking manoeuvre backwards, from the parked pose: the car drives out at full lock
until it nearly touches the car ahead, reverses at the opposite lock until it nearly
touches the car behind, and so on, each move turning it further out, until one move
runs its whole length free: the car has left the slot.  Driven the other way in time,
the same moves park it.

Here the moves know nothing of a slot: from a pose that no first arc of the search
leaves (:func:`~endoik.planning.search.room` is 0), :func:`leave` drives the search's
arcs (full lock either way and straight, in either gear), each until it nearly touches
(the search's own longest free part of an arc, to a few centimetres), until one runs
``reach`` metres free.  Which arc comes next is searched, fewest moves first: a curb
beside the slot stops the textbook's alternation of locks after a few moves (the rear
corner swings towards it), where a straight move along the slot first, or another
lock, still gets out.  The search then plans to the pose where the sequence ends, and the
sequence joins its path as one macro-move (:func:`search_with_parking_moves`); the
refinement smooths the joined path like any other.
"""

from __future__ import annotations

import math
import time

import numpy as np


def leave(pose, collider, box, curvature: float, settings, reach: float, deadline=None):
    """The parking moves that take the body from ``pose`` out of a tight spot, as a
    :class:`~endoik.planning.search.SearchPath` from ``pose`` (forward in time: read
    backwards, it drives into ``pose``); ``None`` when no sequence of at most
    ``settings.parking_moves`` moves gets out (or ``deadline`` passes).

    Each move is an arc of the search's (``settings.steering`` times ``curvature``), in
    either gear, driven until it nearly touches; the car is out when a move runs ``reach``
    metres free, and that move ends the sequence.  The sequences are searched breadth
    first, fewest moves first, the poses binned on a grid sixteen times finer than the
    search's (one pose a cell) and at most ``settings.parking_beam`` kept after each
    move: those whose body has turned and moved farthest from where it was at ``pose``.
    """
    from .search import SearchPath, _longest_free_steps

    pose = np.asarray(pose, dtype=float)
    fractions = np.asarray(settings.steering, dtype=float)
    dirs = np.repeat([1.0, -1.0], len(fractions))
    kappas = np.tile(fractions, 2) * curvature
    lo, hi = np.asarray(box[0], dtype=float), np.asarray(box[1], dtype=float)
    samples = max(2, int(math.ceil(reach / (0.5 * settings.resolution))))
    shortest = settings.step / 2.0**settings.short_steps
    cell = settings.resolution / 16.0, 2.0 * math.pi / (16 * settings.heading_bins)
    centre0 = _centre(collider.body, pose)
    frontier = [(pose, ())]  # (pose, the moves that reached it: (arc, gear, curvature))
    seen = {_key(pose, cell)}
    for _ in range(settings.parking_moves):
        grown = []
        for p, moves in frontier:
            if deadline is not None and time.perf_counter() > deadline:
                return None
            found = _longest_free_steps(
                p, dirs, kappas, reach, samples, collider, lo, hi, shortest,
                settings.propagation_step,
            )  # fmt: skip
            out = [c for c, (length, _) in found.items() if length >= reach]
            if out:  # a move runs free: out of the spot (the first such, forward first)
                c = out[0]
                path = moves + ((found[c][1], dirs[c], kappas[c]),)
                return SearchPath(*_moves_path(pose, path), expansions=0, seconds=0.0)
            for c, (_length, arc) in found.items():
                k = _key(arc[-1], cell)
                if k not in seen:
                    seen.add(k)
                    grown.append((arc[-1], moves + ((arc, dirs[c], kappas[c]),)))
        if not grown:
            return None
        far = [_progress(collider.body, q, pose, centre0) for q, _ in grown]
        order = np.argsort(far)[::-1][: settings.parking_beam]
        frontier = [grown[i] for i in order]
    return None


def _key(pose, cell) -> tuple:
    return (round(pose[0] / cell[0]), round(pose[1] / cell[0]), round(pose[2] / cell[1]))


def _progress(body, q, pose, centre0) -> float:
    """How far out the body at ``q`` is from where it was at ``pose``: its heading turned,
    in metres at its half length, plus how far its centre moved."""
    half = 0.5 * getattr(body, "length", 0.0)
    turned = abs(q[2] - pose[2]) * half
    return float(turned + np.linalg.norm(_centre(body, q) - centre0))


def _centre(body, pose) -> np.ndarray:
    """The centre of the first body at ``pose`` (a rectangle's middle; a disc body's
    reference point)."""
    ahead = 0.5 * getattr(body, "length", 0.0) - getattr(body, "rear_overhang", 0.0)
    return pose[:2] + ahead * np.array([math.cos(pose[2]), math.sin(pose[2])])


def _moves_path(pose, moves):
    """``(poses, directions, curvatures)`` of moves from ``pose``."""
    poses = [pose[None]] + [arc for arc, _, _ in moves]
    dirs = [np.full(len(arc), int(d)) for arc, d, _ in moves]
    curv = [np.full(len(arc), float(k)) for arc, _, k in moves]
    return np.concatenate(poses), np.concatenate(dirs), np.concatenate(curv)


def joined(first, second):
    """One :class:`~endoik.planning.search.SearchPath` driving ``first`` then ``second``
    (which starts where ``first`` ends; its headings shifted by whole turns to follow)."""
    from .search import SearchPath

    b = second.poses.copy()
    b[:, 2:] += 2 * math.pi * np.round((first.poses[-1, 2:] - b[0, 2:]) / (2 * math.pi))
    return SearchPath(
        np.concatenate([first.poses, b[1:]]),
        np.concatenate([first.directions, second.directions]),
        np.concatenate([first.curvatures, second.curvatures]),
        first.expansions + second.expansions,
        first.seconds + second.seconds,
    )


def search_with_parking_moves(start, goal, collider, box, curvature, settings, deadline):
    """A path from ``start`` to ``goal``: with ``settings.parking_moves``, at an end that no
    first arc leaves (:func:`~.search.room` is 0), the parking moves out of it
    (:func:`leave`), joined as a macro-move to the path :func:`~.search.search` plans
    between the other end and where they end, in at most half the time; else, or when
    that fails, :func:`~.search.search` alone."""
    from dataclasses import replace

    from .search import room, search

    start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    if settings.parking_moves:
        t0 = time.perf_counter()
        until = t0 + 0.5 * (deadline - t0)
        ends = [
            leave(end, collider, box, curvature, settings, settings.parking_reach, until)
            if room(end, collider, box, curvature, settings) == 0
            else None
            for end in (start, goal)
        ]
        head, tail = ends
        if head is not None or tail is not None:
            a = start if head is None else head.poses[-1]
            b = goal if tail is None else tail.poses[-1]
            out = search(a, b, collider, box, curvature, settings, until)
            if out.path is not None:
                path = out.path if head is None else joined(head, out.path)
                path = path if tail is None else joined(path, tail.reversed())
                poses = path.poses.copy()
                poses[0], poses[-1, :2] = start, goal[:2]
                seconds = time.perf_counter() - t0
                path = replace(path, poses=poses, seconds=seconds)
                return replace(out, path=path, seconds=seconds)
    return search(start, goal, collider, box, curvature, settings, deadline)
