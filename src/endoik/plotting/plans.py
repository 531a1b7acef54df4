"""Pictures of a plan: obstacles, the footprint at a few instants, the path, the controls.

The front wheels are drawn turned by ``φ``, each with a dot on its front edge:
a wheel turned by more than ``π/2`` (driving with the wheels backwards) shows
its dot at the rear.  The controls and the bounded states are drawn against
their bounds.  Only matplotlib's object-oriented API is used.  A half-plane is
drawn as its blocked side within the view
(:func:`~endoik.planning.geometry.halfplane_in_box`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..common.output import save_figure, written_whole
from ..planning.geometry import Circle, HalfPlane, Rectangle, halfplane_in_box
from ..planning.vehicles import body_polygons

WHEEL_LENGTH, WHEEL_WIDTH = 0.7, 0.25


def _drawable(plan):
    """``(t, q, u, note)``: the part of the checked trajectory that is finite, and what is
    not (no trajectory at all: the start alone, and the goal is drawn too)."""
    scene, c = plan.scene, plan.check
    m = scene.vehicle.system.n_inputs
    if c is None:
        return np.zeros(1), scene.start[None], np.zeros((1, m)), f"no trajectory ({plan.status})"
    ok = np.all(np.isfinite(c.q), axis=1) & np.all(np.isfinite(c.u), axis=1)
    if ok.all():
        return c.t, c.q, c.u, ""
    n = int(np.argmin(ok))  # the first sample that is not finite
    if n == 0:
        return np.zeros(1), scene.start[None], np.zeros((1, m)), "the states are not finite"
    return c.t[:n], c.q[:n], c.u[:n], f"not finite from t = {c.t[n]:.3g} s"


def _limits(plan, q):
    pts = [q[:, :2], plan.scene.goal[None, :2]]
    if plan.reach is not None:  # the tool's target
        pts.append(plan.reach.reach.target[None, :2])
    for k in range(0, len(q), max(1, len(q) // 50)):
        for b in body_polygons(plan.scene.vehicle, q[k]):
            pts.append(np.asarray(b.exterior.coords) if not isinstance(b, tuple) else b[0][None])
    for obs in plan.scene.obstacles:
        if isinstance(obs, Circle):
            pts.append(np.asarray(obs.center)[None])
    pts = np.concatenate(pts)
    lo, hi = pts.min(0) - 1.5, pts.max(0) + 1.5
    return lo, hi


def draw_obstacles(ax, scene, lo, hi):
    from matplotlib.patches import Circle as CirclePatch
    from matplotlib.patches import Polygon as PolygonPatch

    style = dict(facecolor="0.75", edgecolor="0.3", lw=1)
    for obs in scene.obstacles:
        if isinstance(obs, Circle):
            ax.add_patch(CirclePatch(obs.center, obs.radius, **style))
        elif isinstance(obs, HalfPlane):
            lo_, hi_ = np.asarray(lo, dtype=float) - 5, np.asarray(hi, dtype=float) + 5
            blocked = halfplane_in_box(obs.normal, obs.offset, lo_, hi_, np)
            if len(blocked) >= 3:
                ax.add_patch(PolygonPatch(blocked, hatch="//", **style))
        else:
            ax.add_patch(PolygonPatch(obs.array, **style))


def draw_vehicle(ax, scene, q, color="C0", alpha=1.0):
    """The bodies at state ``q``, with the car's front wheels turned by ``φ``."""
    from matplotlib.patches import Circle as CirclePatch
    from matplotlib.patches import Polygon as PolygonPatch

    vehicle = scene.vehicle
    for b in body_polygons(vehicle, q):
        if isinstance(b, tuple):
            ax.add_patch(CirclePatch(b[0], b[1], fc="none", ec=color, alpha=alpha, lw=1.2))
            continue
        ax.add_patch(PolygonPatch(np.asarray(b.exterior.coords), fc="none", ec=color, alpha=alpha))
    if isinstance(vehicle.bodies[0], Rectangle) and "wheelbase" in vehicle.parameters:
        x, y, th, phi = q[0], q[1], q[2], q[3]
        wheelbase, w = vehicle.parameters["wheelbase"], vehicle.bodies[0].width
        R = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
        for side in (-1, 1):
            rear = np.array([x, y]) + R @ np.array([0.0, side * (0.5 * w - 0.2)])
            _wheel(ax, rear, th, color, alpha, front_dot=False)
            front = np.array([x, y]) + R @ np.array([wheelbase, side * (0.5 * w - 0.2)])
            _wheel(ax, front, th + phi, color, alpha, front_dot=True)
    if isinstance(vehicle.bodies[0], Rectangle) or True:
        x, y, th = q[0], q[1], q[2]
        ax.plot([x], [y], "o", ms=2, color=color, alpha=alpha)
        ax.arrow(x, y, 0.6 * np.cos(th), 0.6 * np.sin(th), width=0.02, color=color, alpha=alpha)


def _wheel(ax, center, heading, color, alpha, front_dot):
    from matplotlib.patches import Polygon as PolygonPatch

    R = np.array([[np.cos(heading), -np.sin(heading)], [np.sin(heading), np.cos(heading)]])
    hl, hw = 0.5 * WHEEL_LENGTH, 0.5 * WHEEL_WIDTH
    local = np.array([[-hl, -hw], [hl, -hw], [hl, hw], [-hl, hw]])
    ax.add_patch(PolygonPatch(center + local @ R.T, fc=color, ec=color, alpha=0.6 * alpha))
    if front_dot:
        tip = center + R @ np.array([hl, 0.0])
        ax.plot([tip[0]], [tip[1]], "o", ms=3, color="C3", alpha=alpha)


def _arm(plan, t, q):
    """The carried arm at every sample, ``(N, p + 2, 2)``, or None (no arm)."""
    if plan.reach is None:
        return None
    return plan.reach.arm_motion(t, q, plan.T or 1.0)


def draw_arm(ax, plan, points, alpha=1.0, target=True):
    """The arm's links and joints at one instant (``points``, ``(p + 2, 2)``), and the
    tool's target."""
    ax.plot(points[:, 0], points[:, 1], "o-", color="tab:purple", lw=2.0, ms=3, alpha=alpha)
    if target:
        y = plan.reach.reach.target
        ax.plot(y[0], y[1], "x", color="k", ms=10, mew=2, label="tool target")


def _plane(ax, plan, instants: int, q=None):
    scene = plan.scene
    t, q0 = _drawable(plan)[:2]
    q = q0 if q is None else q
    lo, hi = _limits(plan, q)
    draw_obstacles(ax, scene, lo, hi)
    if len(q) == 1 and len(scene.goal) == len(q[0]):  # no trajectory: where it was to go
        draw_vehicle(ax, scene, scene.goal, color="C3", alpha=0.5)
    ax.plot(q[:, 0], q[:, 1], "-", color="C1", lw=1.2, label="path (reference point)")
    for i, k in enumerate(np.linspace(0, len(q) - 1, instants).astype(int)):
        draw_vehicle(
            ax,
            scene,
            q[k],
            color="C2" if i == instants - 1 else "C0",
            alpha=0.35 + 0.65 * i / max(instants - 1, 1),
        )
    arm = _arm(plan, t, q) if len(t) == len(q) else None
    if arm is not None:
        ax.plot(arm[:, -1, 0], arm[:, -1, 1], ":", color="tab:purple", lw=1, label="tool path")
        for i, k in enumerate(np.linspace(0, len(q) - 1, instants).astype(int)):
            draw_arm(ax, plan, arm[k], 0.35 + 0.65 * i / max(instants - 1, 1), i == 0)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def plot_plan(plan, path, instants: int = 6) -> Path:
    """Write the plan's picture: the plane (left) and the bounded signals (right)."""
    from matplotlib.figure import Figure

    scene, c = plan.scene, plan.check
    t, q, u, note = _drawable(plan)
    s = scene.vehicle.system
    signals = [(n, u[:, i]) for i, n in enumerate(s.input_names)]
    for name in scene.bounds:
        if name in s.state_names:
            signals.append((name, q[:, s.state_names.index(name)]))
        elif name in scene.vehicle.derived_names:
            d = np.asarray(scene.vehicle.derived(q))
            signals.append((name, d[:, scene.vehicle.derived_names.index(name)]))
    fig = Figure(figsize=(13, 6), constrained_layout=True)
    grid = fig.add_gridspec(len(signals), 2, width_ratios=(2.2, 1))
    ax = fig.add_subplot(grid[:, 0])
    _plane(ax, plan, instants, q)
    title = f"{scene.name}: {plan.status}"
    if c is not None and not note:
        title += (
            f", goal error {c.goal_error:.1e}, clearance {c.min_clearance:.3f} m, "
            f"{c.reversals} reversals"
        )
    if plan.reach is not None and plan.reach.check is not None:
        title += f", tool error {plan.reach.check.error:.1e}"
    ax.set_title(title + (f"; {note}" if note else ""))
    for i, (name, x) in enumerate(signals):
        a = fig.add_subplot(grid[i, 1])
        a.plot(t, x, color="C0")
        if name in scene.bounds:
            for b in scene.bounds[name]:
                a.axhline(b, color="C3", ls="--", lw=0.8)
        a.set_ylabel(name)
        if i == len(signals) - 1:
            a.set_xlabel("t (s)")
    path = Path(path)
    save_figure(fig, path, dpi=110)
    return path


def animate_plan(plan, path, frames: int = 60, fps: int = 15) -> Path:
    """Write a GIF of the vehicle driving its plan."""
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.figure import Figure

    scene = plan.scene
    t, q, _, note = _drawable(plan)
    lo, hi = _limits(plan, q)
    fig = Figure(figsize=(8, 6))
    ax = fig.add_subplot()
    index = np.linspace(0, len(q) - 1, frames).astype(int)
    arm = _arm(plan, t, q)

    def frame(j):
        ax.clear()
        draw_obstacles(ax, scene, lo, hi)
        ax.plot(q[: index[j] + 1, 0], q[: index[j] + 1, 1], color="C1")
        draw_vehicle(ax, scene, q[index[j]])
        if arm is not None:
            draw_arm(ax, plan, arm[index[j]])
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_aspect("equal")
        ax.set_title(f"{scene.name}  t = {t[index[j]]:.2f} s" + (f"; {note}" if note else ""))
        return []

    anim = FuncAnimation(fig, frame, frames=frames)
    path = Path(path)
    with written_whole(path) as tmp:
        anim.save(tmp, writer=PillowWriter(fps=fps))
    return path
