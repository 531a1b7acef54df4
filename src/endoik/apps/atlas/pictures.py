"""Pictures of an atlas: one map per quantity, runs that did not converge in red.

For each setting ``i`` (suffix ``-s{i}`` when a sweep has several):

* ``atlas.png`` — the overview: status, iterations, and the smallest
  ``|det E|`` (or ``σ_min(J)``) met along each run, on a log scale.  For the
  paper's plane the points A–H are marked; the failing column on the y4 axis
  through C and G, and the trough of ``|det E|`` around it, are what the paper
  calls the neighbourhood of C and G.
* ``status.png``, ``iterations.png``, ``error.png``, ``verified_error.png``,
  ``min_measure.png``, ``min_rcond.png``, ``lam.png`` (one panel per coefficient).

With several settings, ``settings.png`` puts their iteration maps side by side.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...common.output import save_figure
from ...solving.status import Status
from .spec import AtlasSpec
from .store import NOT_COMPUTED, open_atlas, read_spec

FAILURE = "#d62728"
STATUS_COLOURS = {
    NOT_COMPUTED: "#ffffff",
    Status.CONVERGED: "#c7e9c0",
    Status.MAX_ITERATIONS: "#ff7f0e",
    Status.SINGULAR: FAILURE,
    Status.DIVERGED: "#9467bd",
    Status.NON_FINITE: "#000000",
    Status.INACCURATE: "#e377c2",
}
_LOG = {"error", "verified_error", "min_measure", "min_rcond"}


def draw_pictures(path, out_dir) -> list[Path]:
    """Draw every picture of the atlas at ``path`` into ``out_dir``; return the files."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    spec = read_spec(path)
    ds = open_atlas(path).load()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    n_set = len(spec.settings)
    files = []
    for i in range(n_set):
        suffix = f"-s{i}" if n_set > 1 else ""
        d = ds.isel(setting=i)
        title = spec.settings[i].label()
        measure = str(d["measure_name"].values)
        fig, axes = plt.subplots(1, 3, figsize=(15, 4.6), constrained_layout=True)
        _status_map(axes[0], spec, d)
        _value_map(axes[1], spec, d, "iterations", "iterations (converged runs)")
        _value_map(axes[2], spec, d, "min_measure", f"log10 min |{measure}| along the run")
        for ax in axes:
            _mark_paper_points(ax, spec)
        fig.suptitle(f"{spec.system}: {title}")
        files.append(_save(fig, out_dir / f"atlas{suffix}.png"))
        for name in ("status", "iterations", "error", "verified_error", "min_measure", "min_rcond"):
            fig, ax = plt.subplots(figsize=(6, 5), constrained_layout=True)
            if name == "status":
                _status_map(ax, spec, d)
            else:
                label = f"min |{measure}|" if name == "min_measure" else name
                _value_map(ax, spec, d, name, ("log10 " if name in _LOG else "") + label)
            ax.set_title(f"{ax.get_title()}\n{title}", fontsize=9)
            files.append(_save(fig, out_dir / f"{name}{suffix}.png"))
        files.append(_lam_picture(plt, spec, d, title, out_dir / f"lam{suffix}.png"))
    if n_set > 1:
        cols = min(4, n_set)
        rows = -(-n_set // cols)
        fig, axes = plt.subplots(
            rows, cols, figsize=(4 * cols, 3.6 * rows), squeeze=False, constrained_layout=True
        )
        for i, ax in enumerate(axes.flat):
            if i < n_set:
                _value_map(ax, spec, ds.isel(setting=i), "iterations", spec.settings[i].label())
                ax.title.set_fontsize(8)
            else:
                ax.axis("off")
        files.append(_save(fig, out_dir / "settings.png"))
    return files


def _save(fig, file: Path) -> Path:
    import matplotlib.pyplot as plt

    save_figure(fig, file, dpi=110)
    plt.close(fig)
    return file


def _extent(spec: AtlasSpec):
    x, y = spec.axis_values(0), spec.axis_values(1)
    dx = (x[1] - x[0]) / 2 if x.size > 1 else spec.grid.extent
    dy = (y[1] - y[0]) / 2 if y.size > 1 else spec.grid.extent
    return (x[0] - dx, x[-1] + dx, y[0] - dy, y[-1] + dy)


def _axes_labels(ax, spec: AtlasSpec):
    form = "{} (target)" if spec.over_targets else "{}(0)"
    ax.set_xlabel(form.format(spec.grid.axes[0]))
    ax.set_ylabel(form.format(spec.grid.axes[1]))


def _failures(d) -> np.ndarray:
    s = np.asarray(d["status"].values)
    return (s != Status.CONVERGED) & (s != NOT_COMPUTED)


def _overlay_failures(ax, spec, d):
    fail = _failures(d)
    rgba = np.zeros(fail.shape + (4,))
    rgba[fail] = (0.84, 0.15, 0.16, 1.0)
    ax.imshow(rgba, origin="lower", extent=_extent(spec), interpolation="nearest", aspect="auto")


def _status_map(ax, spec, d):
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.patches import Patch

    codes = sorted(STATUS_COLOURS)
    cmap = ListedColormap([STATUS_COLOURS[c] for c in codes])
    norm = BoundaryNorm(np.arange(len(codes) + 1) - 0.5, cmap.N)
    index = np.searchsorted(codes, np.asarray(d["status"].values))
    ax.imshow(index, origin="lower", extent=_extent(spec), cmap=cmap, norm=norm,
              interpolation="nearest", aspect="auto")  # fmt: skip
    present = set(np.unique(d["status"].values).tolist())
    handles = [
        Patch(facecolor=STATUS_COLOURS[c], edgecolor="0.5", label=_status_label(c))
        for c in codes
        if c in present
    ]
    ax.legend(handles=handles, loc="upper right", fontsize=7, framealpha=0.85)
    ax.set_title("status")
    _axes_labels(ax, spec)


def _status_label(code: int) -> str:
    return "not computed" if code == NOT_COMPUTED else Status(code).label


def _value_map(ax, spec, d, name: str, title: str):
    import matplotlib.pyplot as plt

    values = np.asarray(d[name].values, dtype=float)
    fail = _failures(d)
    if name in _LOG:
        with np.errstate(divide="ignore", invalid="ignore"):
            values = np.log10(np.abs(values))
        values[~np.isfinite(values)] = np.nan
    shown = values.copy()
    shown[fail] = np.nan  # drawn in red on top
    vmin = vmax = None
    extend = "neither"
    ok = shown[np.isfinite(shown)]
    if name in _LOG and ok.size:
        # A few converged runs end on a (near) singular configuration; let them
        # saturate the scale instead of flattening everything else.
        vmin, vmax = float(np.percentile(ok, 5)), float(np.max(ok))
        extend = "min" if vmin > float(np.min(ok)) else "neither"
    image = ax.imshow(shown, origin="lower", extent=_extent(spec), cmap="viridis", vmin=vmin,
                      vmax=vmax, interpolation="nearest", aspect="auto")  # fmt: skip
    plt.colorbar(image, ax=ax, shrink=0.9, extend=extend)
    _overlay_failures(ax, spec, d)
    ax.set_title(f"{title}; red: not converged")
    _axes_labels(ax, spec)


def _lam_picture(plt, spec, d, title, file: Path) -> Path:
    labels = [str(v) for v in d["coefficient_label"].values if str(v)]
    cols = min(4, len(labels))
    rows = -(-len(labels) // cols)
    fig, axes = plt.subplots(
        rows, cols, figsize=(3.6 * cols, 3.2 * rows), squeeze=False, constrained_layout=True
    )
    fail = _failures(d)
    for k, ax in enumerate(axes.flat):
        if k >= len(labels):
            ax.axis("off")
            continue
        values = np.asarray(d["lam"].values[..., k], dtype=float)
        values[fail] = np.nan
        image = ax.imshow(values, origin="lower", extent=_extent(spec), cmap="viridis",
                          interpolation="nearest", aspect="auto")  # fmt: skip
        plt.colorbar(image, ax=ax, shrink=0.85)
        _overlay_failures(ax, spec, d)
        ax.set_title(f"final {labels[k]}", fontsize=9)
        _axes_labels(ax, spec)
    fig.suptitle(f"final configuration λ; red: not converged\n{title}", fontsize=10)
    return _save(fig, file)


def _mark_paper_points(ax, spec: AtlasSpec):
    """Mark A–H of the paper when the atlas is the paper's (q1, q4) plane."""
    from matplotlib import patheffects

    from ...paper.experiment import POINTS, initial_state

    if spec.system != "chained" or tuple(spec.grid.axes) != ("q1", "q4"):
        return
    x0, x1, y0, y1 = _extent(spec)
    for point in POINTS:
        q = initial_state(point)
        if not (x0 <= q[0] <= x1 and y0 <= q[3] <= y1):
            continue
        if any(abs(q[i] - spec.grid.center[i]) > 1e-12 for i in (1, 2)):
            continue
        halo = [patheffects.withStroke(linewidth=2.5, foreground="white")]
        ax.plot(q[0], q[3], "o", mfc="none", mec="black", mew=1.2, ms=8, path_effects=halo)
        ax.annotate(point, (q[0], q[3]), xytext=(5, 5), textcoords="offset points",
                    color="black", fontsize=9, weight="bold", path_effects=halo)  # fmt: skip
