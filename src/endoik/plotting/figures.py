"""Figures of the studies beyond the paper: repeatability, adaptive steps, escape from C/G.

Each function draws one PNG with matplotlib (Agg backend) and returns its path.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..common.output import save_figure


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_drift(runs: dict, path) -> Path:
    """Drift ``‖λ − λ_start‖_M`` against the lap, one colour per inverse.

    ``runs[name]`` is a list of :class:`~endoik.apps.tracking.Tracking` at
    increasing step counts (solid, then dashed).
    """
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    styles = ("-o", "--s", ":^")
    for c, (name, tracks) in enumerate(runs.items()):
        for tr, style in zip(tracks, styles, strict=False):
            laps = np.arange(1, len(tr.drift) + 1)
            steps = (tr.lam.shape[0] - 1) // len(tr.drift)
            ax.semilogy(
                laps,
                np.maximum(tr.drift, 1e-16),
                style,
                color=f"C{c}",
                lw=max(3.0 - 0.8 * c, 0.8),
                ms=max(9 - 2 * c, 3),
                label=f"{name}, {steps} steps/lap",
            )
    ax.set_xlabel("lap")
    ax.set_ylabel("‖λ − λ_start‖ (L² metric)")
    ax.set_xticks(np.arange(1, max(len(t[0].drift) for t in runs.values()) + 1))
    ax.set_title("Repeatability on a closed task path")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
    plt.close(fig)
    return Path(path)


def plot_configuration_paths(runs: dict, basis, path) -> Path:
    """The configuration paths ``λ(s)`` (finest step of each inverse), two projections.

    Left: the two coefficients that move most along the paths.  Right: the
    two that drift most between the start and the end of the last lap.
    """
    plt = _pyplot()
    tracks = {name: trs[-1] for name, trs in runs.items()}
    lams = np.concatenate([t.lam for t in tracks.values()])
    spread = np.nanmax(lams, axis=0) - np.nanmin(lams, axis=0)
    end_drift = np.max([np.abs(t.lam[-1] - t.lam[0]) for t in tracks.values()], axis=0)
    first = tuple(np.argsort(spread)[::-1][:2])
    second = tuple(np.argsort(end_drift)[::-1][:2])
    labels = basis.labels
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.4))
    for ax, (i, j), title in zip(
        axes, (first, second), ("largest motion", "largest drift"), strict=True
    ):
        for c, (name, tr) in enumerate(tracks.items()):
            lw = max(2.4 - 0.7 * c, 0.6)
            ax.plot(tr.lam[:, i], tr.lam[:, j], "-", color=f"C{c}", lw=lw, label=name)
            ax.plot(tr.lam[-1, i], tr.lam[-1, j], "x", color=f"C{c}", ms=8)
        ax.plot(tr.lam[0, i], tr.lam[0, j], "ko", ms=5, label="start")
        ax.set_xlabel(labels[i])
        ax.set_ylabel(labels[j])
        ax.set_title(f"configuration paths ({title})")
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
    plt.close(fig)
    return Path(path)


def plot_convergence(histories: dict, points: str, path) -> Path:
    """``‖e‖`` against the iteration, one panel per point, one line per method.

    ``histories[method][point]`` is the error history of that run.
    """
    plt = _pyplot()
    cols = 4
    rows = (len(points) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 2.6 * rows), squeeze=False)
    for k, point in enumerate(points):
        ax = axes[k // cols][k % cols]
        for c, (name, runs) in enumerate(histories.items()):
            h = np.asarray(runs[point])
            ax.semilogy(np.arange(len(h)), h, "-", color=f"C{c}", marker=".", ms=3, label=name)
        ax.set_title(point)
        ax.grid(True, which="both", alpha=0.3)
        ax.set_xlabel("iteration")
    for k in range(len(points), rows * cols):
        axes[k // cols][k % cols].axis("off")
    axes[0][0].set_ylabel("‖e‖")
    axes[0][0].legend(fontsize=7)
    fig.suptitle("Fixed Euler step γ = 0.2 against the adaptive step")
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
    plt.close(fig)
    return Path(path)


def plot_escape(traces: dict, point: str, path) -> Path:
    """Along the runs from one point: ``‖e‖``, ``σ_min(J)``, ``σ_min(J|ker DH)``, ``λ10``, ``‖ũ1‖``.

    ``traces[method]`` is a dict of arrays ``error``, ``sigma_min_J``,
    ``sigma_min_restricted`` (may be absent), ``lam10``, ``amplitude``.
    """
    plt = _pyplot()
    fig, axes = plt.subplots(1, 4, figsize=(16, 3.8))
    for c, (name, t) in enumerate(traces.items()):
        k = np.arange(len(t["error"]))
        axes[0].semilogy(k, t["error"], color=f"C{c}", label=name)
        axes[1].semilogy(k, t["sigma_min_J"], color=f"C{c}", label=f"{name}: σ_min(J)")
        if "sigma_min_restricted" in t:
            axes[1].semilogy(
                k, t["sigma_min_restricted"], "--", color=f"C{c}", label=f"{name}: σ_min(J|ker DH)"
            )
        axes[2].semilogy(k, np.abs(t["lam10"]) + 1e-300, color=f"C{c}", label=name)
        axes[3].semilogy(k, t["amplitude"], color=f"C{c}", label=name)
    titles = ("task-space error ‖e‖", "conditioning (L² metric)", "|λ10|", "‖(λ11, λ12)‖")
    for ax, title in zip(axes, titles, strict=True):
        ax.set_title(title)
        ax.set_xlabel("iteration")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=7)
    axes[1].legend(fontsize=6)
    fig.suptitle(f"From point {point}")
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
    plt.close(fig)
    return Path(path)
