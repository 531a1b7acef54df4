"""A picture sheet of many plans: one small picture per plan JSON (``endoik plan DIR``).

Each shows the scene's obstacles (read again from the plan's ``source``), the path of the
checked trajectory, the footprint at the start and at the end, and the scene's name and
status.  At most :data:`MAX_SHEET` plans are drawn (the first by name): a sheet of more is
no longer a picture one can read.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..common.output import save_figure

MAX_SHEET = 100
"""Most plans on one sheet."""

COLORS = {"converged": "C2", "bad_input": "0.5"}
"""Path colours by status (any other status: red)."""


def draw_sheet(results, path, columns: int = 5) -> Path:
    """Write the sheet of ``results`` (plan JSON dicts) to ``path`` (PNG); returns it."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    shown = sorted(results, key=lambda r: str(r.get("scene")))[:MAX_SHEET]
    columns = max(1, min(columns, len(shown)))
    rows = max(1, math.ceil(len(shown) / columns))
    fig = Figure(figsize=(3.2 * columns, 3.0 * rows))
    for i, result in enumerate(shown):
        ax = fig.add_subplot(rows, columns, i + 1)
        _draw_one(ax, result)
    if not shown:
        fig.add_subplot(1, 1, 1).text(0.5, 0.5, "no results", ha="center")
    fig.tight_layout()
    save_figure(fig, Path(path), dpi=80)
    return Path(path)


def _draw_one(ax, result: dict) -> None:
    from ..common.errors import InputError
    from ..planning import load_scene
    from .plans import draw_obstacles, draw_vehicle

    status = str(result.get("status"))
    ax.set_title(f"{result.get('scene')}: {status}", fontsize=8)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    trajectory = result.get("trajectory")
    if status == "bad_input" or not trajectory:
        ax.text(0.5, 0.5, str(result.get("message", ""))[:80], ha="center", wrap=True, fontsize=6)
        return
    origin = np.asarray(result.get("origin", (0.0, 0.0)), dtype=float)
    q = np.array(trajectory["q"], dtype=float)
    q = q[np.all(np.isfinite(q), axis=1)]
    q[:, :2] -= origin  # the scene's local frame
    pts = q[:, :2]
    lo, hi = pts.min(0) - 6.0, pts.max(0) + 6.0
    try:
        scene = load_scene(result["source"])
    except (InputError, KeyError):
        scene = None
    if scene is not None:
        draw_obstacles(ax, scene, lo, hi)
        draw_vehicle(ax, scene, q[0], color="C0")
        draw_vehicle(ax, scene, q[-1], color=COLORS.get(status, "C3"))
    ax.plot(pts[:, 0], pts[:, 1], color=COLORS.get(status, "C3"), lw=1)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
