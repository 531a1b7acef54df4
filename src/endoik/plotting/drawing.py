"""Pictures of a solution: the path in the plane with the vehicle, the controls, the error.

:func:`plot_motion` writes a three-panel figure (``--plot FILE``);
:func:`animate_motion` writes a GIF of the vehicle driving its path
(``--animate FILE.gif``, matplotlib's Pillow writer).  Both take a
:class:`Motion`.  How the vehicle is drawn comes from the system's
``extras["drawing"]`` (``unicycle``, ``car``, ``trailers``); the chained form
is drawn as the car it is feedback equivalent to; any other system as a point
moving in the plane of its first two states.

Only matplotlib's object-oriented API is used (no pyplot), so drawing changes
no global state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..common.errors import InputError
from ..common.output import check_writable, save_figure, written_whole

PLOT_SUFFIXES = (".png", ".pdf", ".svg", ".jpg", ".jpeg")


@dataclass(frozen=True)
class Motion:
    """What is drawn: a trajectory with its controls and the solver's error history.

    Attributes
    ----------
    time : (N,)
    states : (N, n)
    inputs : (N, m)
    state_names, input_names : tuple of str
    vehicle : dict
        ``{"kind": "unicycle" | "car" | "trailers" | "chained-car" | "point", ...}``
        with the vehicle's dimensions (``wheelbase``, ``lengths``).
    error_history : (K,)
        ``‖e‖`` per iteration (may be empty).
    target : (n,) or None
        The desired final state, when the task is the whole state.
    title : str
    arm : (N, j, 2) or None
        A carried arm as a polyline in the plane at every instant (mount, joints, tool).
    arm_target : (2,) or None
        The tool's target in the plane.
    """

    time: np.ndarray
    states: np.ndarray
    inputs: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    vehicle: dict = field(default_factory=lambda: {"kind": "point"})
    error_history: np.ndarray = field(default_factory=lambda: np.zeros(0))
    target: np.ndarray | None = None
    title: str = ""
    arm: np.ndarray | None = None
    arm_target: np.ndarray | None = None

    @classmethod
    def from_solution(cls, solution, system, target=None, title: str | None = None) -> Motion:
        """The motion of a (single-run) :class:`~endoik.solving.solution.Solution` of ``system``."""
        vehicle = dict(system.extras.get("drawing") or {})
        names = tuple(system.state_names)
        if not vehicle:
            if system.name == "chained" and system.n_states == 4:
                vehicle = {"kind": "chained-car", "wheelbase": 1.0}
            elif names[:3] in (("x", "y", "theta"), ("x", "y", "θ")):
                vehicle = {"kind": "unicycle"}
            else:
                vehicle = {"kind": "point"}
        tgt = None
        if target is not None:
            target = np.asarray(target, dtype=float).ravel()
            if target.size == system.n_states and system.output_names == names:
                tgt = target
            elif set(system.output_names) <= set(names):  # a task on some of the states
                tgt = np.full(system.n_states, np.nan)
                for value, name in zip(target, system.output_names, strict=True):
                    tgt[names.index(name)] = value
        return cls(
            time=np.asarray(solution.time),
            states=np.asarray(solution.states),
            inputs=np.asarray(solution.inputs),
            state_names=tuple(system.state_names),
            input_names=tuple(system.input_names),
            vehicle=vehicle,
            error_history=np.asarray(solution.error_history),
            target=tgt,
            title=title
            or f"{system.name}: {solution.status.label}, {int(solution.iterations)} iterations",
        )


def check_output_path(path, argument: str, suffixes=PLOT_SUFFIXES) -> Path:
    """Refuse an output file with an unsupported suffix, or one that cannot be written."""
    path = Path(path).expanduser()
    if path.suffix.lower() not in suffixes:
        raise InputError(argument, f"a file name ending in {', '.join(suffixes)}", str(path))
    return check_writable(path, argument)


# -- poses ----------------------------------------------------------------------------


def _poses(motion: Motion) -> np.ndarray:
    """States in the vehicle's physical coordinates (chained form → car)."""
    if motion.vehicle.get("kind") == "chained-car":
        from ..robots.chained_car import from_chained_unchecked

        wheelbase = motion.vehicle.get("wheelbase", 1.0)
        return np.asarray(from_chained_unchecked(np.asarray(motion.states), wheelbase))
    return np.asarray(motion.states)


def _plane(motion: Motion, poses: np.ndarray):
    """``(xy, labels)``: the path's plane coordinates and their axis labels."""
    kind = motion.vehicle.get("kind", "point")
    if kind in ("unicycle", "car", "trailers", "chained-car"):
        return poses[:, :2], ("x", "y")
    if poses.shape[1] >= 2:
        return poses[:, :2], motion.state_names[:2]
    return np.stack([motion.time, poses[:, 0]], axis=1), ("t", motion.state_names[0])


def _box(ax, center, heading, length, width, **style):
    from matplotlib.patches import Polygon

    c, s = math.cos(heading), math.sin(heading)
    hl, hw = length / 2.0, width / 2.0
    corners = [(-hl, -hw), (hl, -hw), (hl, hw), (-hl, hw)]
    pts = [(center[0] + c * a - s * b, center[1] + s * a + c * b) for a, b in corners]
    return ax.add_patch(Polygon(pts, closed=True, **style))


def _draw_vehicle(ax, motion: Motion, pose, size: float, alpha: float, color: str):
    """Add the vehicle at ``pose`` to ``ax``; returns the artists added."""
    kind = motion.vehicle.get("kind", "point")
    out = []
    if kind == "unicycle":
        from matplotlib.patches import Circle

        x, y, th = pose[0], pose[1], pose[2]
        r = 0.5 * size
        out.append(ax.add_patch(Circle((x, y), r, fc=color, ec="k", alpha=alpha, lw=0.8)))
        (line,) = ax.plot([x, x + r * math.cos(th)], [y, y + r * math.sin(th)], "k-", lw=1.2)
        line.set_alpha(alpha)
        out.append(line)
        return out
    if kind in ("car", "chained-car", "trailers"):
        wheelbase = float(motion.vehicle.get("wheelbase", 1.0))
        x, y, th, ph = (float(v) for v in pose[:4])
        c, s = math.cos(th), math.sin(th)
        from matplotlib.colors import to_rgba

        body = dict(fc=to_rgba(color, 0.45 * alpha), ec=to_rgba("k", alpha), lw=0.8)
        wheel = dict(fc=to_rgba("k", alpha), ec=to_rgba("k", alpha), lw=0.5)
        mid = (x + 0.5 * wheelbase * c, y + 0.5 * wheelbase * s)
        out.append(_box(ax, mid, th, 1.5 * wheelbase, 0.6 * wheelbase, **body))
        for side in (-1.0, 1.0):
            nx, ny = -s * side * 0.3 * wheelbase, c * side * 0.3 * wheelbase
            out.append(_box(ax, (x + nx, y + ny), th, 0.3 * wheelbase, 0.08 * wheelbase, **wheel))
            front = (x + wheelbase * c + nx, y + wheelbase * s + ny)
            out.append(_box(ax, front, th + ph, 0.3 * wheelbase, 0.08 * wheelbase, **wheel))
        if kind == "trailers":
            hitch = (x, y)
            for i, d in enumerate(motion.vehicle.get("lengths", ())):
                ti = float(pose[4 + i])
                ct, st = math.cos(ti), math.sin(ti)
                axle = (hitch[0] - d * ct, hitch[1] - d * st)
                (bar,) = ax.plot([hitch[0], axle[0]], [hitch[1], axle[1]], "k-", lw=1.0)
                bar.set_alpha(alpha)
                out.append(bar)
                centre = (axle[0] + 0.25 * d * ct, axle[1] + 0.25 * d * st)
                out.append(_box(ax, centre, ti, 0.8 * d, 0.55 * wheelbase, **body))
                hitch = axle
        return out
    (dot,) = ax.plot([pose[0]], [pose[1]], "o", color=color, alpha=alpha, ms=7, mec="k")
    return [dot]


def _vehicle_size(xy: np.ndarray) -> float:
    extent = float(np.max(np.ptp(xy, axis=0))) if len(xy) else 1.0
    return max(0.06 * extent, 1e-3)


def _draw_arm(ax, motion: Motion, k: int, alpha: float) -> list:
    """The carried arm at sample ``k``: links as a polyline, joints as dots."""
    if motion.arm is None:
        return []
    pts = motion.arm[k]
    return ax.plot(pts[:, 0], pts[:, 1], "o-", color="tab:purple", lw=2.0, ms=3, alpha=alpha)


def _plot_path(ax, motion: Motion, poses, xy, labels, instants: int = 5):
    ax.plot(xy[:, 0], xy[:, 1], "-", color="tab:blue", lw=1.5, label="path")
    ax.plot(*xy[0], "o", color="tab:green", label="start")
    ax.plot(*xy[-1], "s", color="tab:red", label="end")
    if motion.target is not None and labels != ("t", motion.state_names[0]):
        target = np.asarray(motion.target, dtype=float)
        if motion.vehicle.get("kind") == "chained-car":
            from ..robots.chained_car import from_chained_unchecked

            wheelbase = motion.vehicle.get("wheelbase", 1.0)
            target = np.asarray(from_chained_unchecked(target, wheelbase))
        if np.all(np.isfinite(target[:2])):
            ax.plot(*target[:2], "x", color="k", ms=10, label="target")
    size = _vehicle_size(xy)
    idx = np.linspace(0, len(poses) - 1, instants).round().astype(int)
    for j, k in enumerate(idx):
        alpha = 0.25 + 0.6 * j / max(instants - 1, 1)
        _draw_vehicle(ax, motion, poses[k], size, alpha, "tab:orange")
        _draw_arm(ax, motion, k, alpha)
    if motion.arm is not None:
        ax.plot(
            motion.arm[:, -1, 0],
            motion.arm[:, -1, 1],
            "--",
            color="tab:purple",
            lw=1.0,
            label="tool",
        )
    if motion.arm_target is not None:
        ax.plot(*motion.arm_target[:2], "x", color="k", ms=10, label="tool target")
    ax.set_xlabel(labels[0])
    ax.set_ylabel(labels[1])
    if labels != ("t", motion.state_names[0]):
        ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title("path")


def plot_motion(motion: Motion, path) -> Path:
    """Write the path (with the vehicle at a few instants), the controls and the error."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    path = Path(path)
    poses = _poses(motion)
    xy, labels = _plane(motion, poses)
    fig = Figure(figsize=(14, 4.4), layout="constrained")
    FigureCanvasAgg(fig)
    ax_path, ax_u, ax_e = fig.subplots(1, 3, width_ratios=(1.3, 1, 1))
    _plot_path(ax_path, motion, poses, xy, labels)
    for j, name in enumerate(motion.input_names):
        ax_u.plot(motion.time, motion.inputs[:, j], label=name)
    ax_u.axhline(0.0, color="k", lw=0.6)
    ax_u.set_xlabel("t")
    ax_u.set_title("controls u(t)")
    ax_u.legend(fontsize=8)
    ax_u.grid(True, alpha=0.3)
    err = np.asarray(motion.error_history, dtype=float)
    err = err[np.isfinite(err)]
    if err.size:
        ax_e.semilogy(np.arange(err.size), np.maximum(err, 1e-300), ".-")
    ax_e.set_xlabel("iteration")
    ax_e.set_title("task-space error ‖e‖")
    ax_e.grid(True, which="both", alpha=0.3)
    if motion.title:
        fig.suptitle(motion.title)
    save_figure(fig, path, dpi=110)
    return path


def animate_motion(motion: Motion, path, frames: int = 60, fps: int = 15, progress=None) -> Path:
    """Write a GIF of the vehicle driving its path (matplotlib animation, Pillow writer).

    ``progress(i, n)`` is called after each frame is rendered.
    """
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    path = Path(path)
    poses = _poses(motion)
    xy, labels = _plane(motion, poses)
    fig = Figure(figsize=(6.4, 5.2), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    ax.plot(xy[:, 0], xy[:, 1], ":", color="0.6", lw=1.0)
    (trace,) = ax.plot([], [], "-", color="tab:blue", lw=1.8)
    size = _vehicle_size(xy)
    pad = 1.5 * max(size, float(motion.vehicle.get("wheelbase", 0.0)))
    if motion.arm is not None:  # the arm's reach inside the frame
        pad = max(pad, float(np.max(np.linalg.norm(motion.arm[:, :, :2] - xy[:, None], axis=-1))))
        if motion.arm_target is not None:
            ax.plot(*motion.arm_target[:2], "x", color="k", ms=10)
    ax.set_xlim(xy[:, 0].min() - pad, xy[:, 0].max() + pad)
    ax.set_ylim(xy[:, 1].min() - pad, xy[:, 1].max() + pad)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel(labels[0])
    ax.set_ylabel(labels[1])
    ax.grid(True, alpha=0.3)
    title = ax.set_title(motion.title)
    idx = np.linspace(0, len(poses) - 1, max(int(frames), 2)).round().astype(int)
    drawn = []

    def update(j):
        for artist in drawn:
            artist.remove()
        drawn.clear()
        k = idx[j]
        trace.set_data(xy[: k + 1, 0], xy[: k + 1, 1])
        drawn.extend(_draw_vehicle(ax, motion, poses[k], size, 0.9, "tab:orange"))
        drawn.extend(_draw_arm(ax, motion, k, 0.9))
        title.set_text(f"{motion.title}   t = {motion.time[k]:.2f}")
        return [trace, title, *drawn]

    anim = FuncAnimation(fig, update, frames=len(idx), blit=False)
    with written_whole(path) as tmp:
        anim.save(str(tmp), writer=PillowWriter(fps=fps), progress_callback=progress)
    return path
