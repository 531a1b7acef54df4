"""The paper's figures, drawn from a :class:`~endoik.paper.reproduce.compute.Reproduction`.

* ``fig1.png`` — the initial points A–H in the (q1, q4) plane (Fig. 1);
* ``fig2.png`` … ``fig7.png`` — one solution per point that converges in the
  paper (A, B, D, E, F, H; Figs. 2–7): the path in the (q1, q4) plane,
  ``q(t)``, ``u(t)`` and the error against the iteration;
* ``figC.png``, ``figG.png`` — the points that do not converge: ``λ10``,
  ``|det E|`` and the error along the run;
* ``fig8.png``, ``fig9.png`` — ``det E`` against ``λ10`` on the H-invariant
  family (Figs. 8–9), the derived formula with ``det(J F)`` from the solver.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...common.output import save_figure
from ..experiment import PAPER_TOL

CAPTION = (
    "Solution to the inverse kinematic problem: point {point}, number of iterations {n}, "
    "final taskspace error {e:g}"
)


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def solution_files(rows) -> dict[str, str]:
    """File name of each point's figure: fig2–7 for the paper's converging points, figC/figG."""
    names, k = {}, 2
    for row in rows:
        if row["paper_iterations"] is not None:
            names[row["point"]] = f"fig{k}.png"
            k += 1
        else:
            names[row["point"]] = f"fig{row['point']}.png"
    return names


def draw_all(r, out: Path) -> list[str]:
    """Write every figure into ``out``; return the file names."""
    plt = _plt()
    written = []
    out = Path(out)
    _save(plt, fig1(plt, r), out / "fig1.png", written)
    for row in r.rows:
        name = solution_files(r.rows)[row["point"]]
        draw = solution_figure if row["paper_iterations"] is not None else failing_figure
        _save(plt, draw(plt, row), out / name, written)
    _save(plt, fig8(plt, r), out / "fig8.png", written)
    _save(plt, fig9(plt, r), out / "fig9.png", written)
    return written


def _save(plt, fig, path: Path, written: list[str]) -> None:
    save_figure(fig, path, dpi=110)
    plt.close(fig)
    written.append(path.name)


def fig1(plt, r):
    fig, ax = plt.subplots(figsize=(5.2, 5.2))
    a = np.linspace(0, 2 * np.pi, 361)
    ax.plot(10 * np.cos(a), 10 * np.sin(a), color="0.8", lw=1)
    for row in r.rows:
        q1, q4 = row["q0"][0], row["q0"][3]
        ok = row["status"] == "converged"
        ax.plot(q1, q4, "o" if ok else "x", color="C0" if ok else "C3", ms=8, mew=2)
        ax.annotate(row["point"], (q1, q4), textcoords="offset points", xytext=(8, 6), fontsize=12)
    ax.plot(0, 0, "k+", ms=12)
    ax.annotate("target y_d = 0", (0, 0), textcoords="offset points", xytext=(6, -14))
    ax.set(
        xlabel="q1", ylabel="q4", title="Fig. 1: initial points (x: no convergence)", aspect="equal"
    )
    ax.set_xlim(-13, 13)
    ax.set_ylim(-13, 13)
    fig.tight_layout()
    return fig


def solution_figure(plt, row):
    s = row["solution"]
    fig, axes = plt.subplots(2, 2, figsize=(10, 7.5))
    ax = axes[0, 0]
    q = s.states
    ax.plot(q[:, 0], q[:, 3], color="C0")
    ax.plot(q[0, 0], q[0, 3], "o", color="C2", label="q0")
    ax.plot(q[-1, 0], q[-1, 3], "s", color="C3", label="q(T)")
    ax.set(xlabel="q1", ylabel="q4", title="path in the (q1, q4) plane")
    ax.legend()
    ax = axes[0, 1]
    for i in range(q.shape[1]):
        ax.plot(s.time, q[:, i], label=f"q{i + 1}")
    ax.set(xlabel="t", title="q(t)")
    ax.legend()
    ax = axes[1, 0]
    for i in range(s.inputs.shape[1]):
        ax.plot(s.time, s.inputs[:, i], label=f"u{i + 1}")
    ax.set(xlabel="t", title="u(t)")
    ax.legend()
    ax = axes[1, 1]
    ax.semilogy(np.arange(len(s.error_history)), s.error_history, ".-", ms=3)
    ax.axhline(PAPER_TOL, color="0.5", ls="--", lw=1, label="tolerance")
    ax.set(xlabel="iteration", ylabel="‖e‖₂", title="task-space error")
    ax.legend()
    title = CAPTION.format(point=row["point"], n=row["iterations"], e=row["error"])
    if row["status"] != "converged":
        title += f" ({row['status']})"
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def failing_figure(plt, row):
    s = row["solution"]
    k = np.arange(len(s.error_history))
    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    axes[0].semilogy(k, np.abs(s.lam_history[:, 0]), ".-", ms=3)
    axes[0].axhline(0.05, color="C3", ls="--", lw=1, label="|λ10| = 0.05")
    axes[0].set(xlabel="iteration", ylabel="|λ10|", title="|λ10| (the solution needs λ10 = 0)")
    axes[0].legend()
    axes[1].semilogy(k, np.abs(s.measure_history), ".-", ms=3)
    axes[1].set(xlabel="iteration", ylabel="|det E|", title="|det E|")
    axes[2].semilogy(k, s.error_history, ".-", ms=3)
    axes[2].axhline(PAPER_TOL, color="0.5", ls="--", lw=1)
    axes[2].set(xlabel="iteration", ylabel="‖e‖₂", title="task-space error")
    fig.suptitle(
        f"Point {row['point']}: {row['status']} after {row['iterations']} iterations, "
        f"final taskspace error {row['error']:g}, λ10 = {row['lam'][0]:.3g}",
        fontsize=10,
    )
    fig.tight_layout()
    return fig


def _family_panel(ax, curve, title, symlog=None):
    ax.plot(curve["lam10"], curve["formula"], color="C0", label="derived det E (eq. 31)")
    ax.plot(
        curve["lam10_numerical"],
        curve["numerical"],
        "o",
        ms=3.5,
        mfc="none",
        color="C1",
        label="det(J F) from the solver",
    )
    if symlog:
        ax.set_yscale("symlog", linthresh=symlog)
    ax.axhline(0, color="0.5", lw=0.8)
    ax.set(xlabel="λ10", ylabel="det E", title=title)


def fig8(plt, r):
    fam = r.family
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    _family_panel(axes[0], fam["wide"], "det E along the H-invariant family", symlog=1e-6)
    axes[0].legend()
    ax = axes[1]
    _family_panel(ax, fam["medium"], "|λ10| ≤ 0.1")
    ax.axvspan(-0.05, 0.05, color="C3", alpha=0.08, label="|λ10| ≤ 0.05")
    for v in (-1e-6, 1e-6):
        ax.axhline(v, color="C3", ls="--", lw=1)
    lo, hi = r.small_interval
    ax.axvline(lo, color="C2", ls=":", lw=1)
    ax.axvline(hi, color="C2", ls=":", lw=1, label=f"|det E| = 1e-6 at {lo:.4f}, {hi:.4f}")
    ax.legend(fontsize=8)
    fig.suptitle("Fig. 8: det E against λ10 (λ0 and ε of the paper)", fontsize=10)
    fig.tight_layout()
    return fig


def fig9(plt, r):
    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    _family_panel(ax, r.family["close"], "close vicinity of λ10 = 0")
    for root in r.singular_formula.roots:
        ax.axvline(root, color="C3", ls="--", lw=1)
        ax.annotate(
            f"{root:.4g}",
            (root, 0),
            textcoords="offset points",
            xytext=(4, 8),
            rotation=90,
            fontsize=8,
            color="C3",
        )
    ax.plot(
        r.singular_formula.roots,
        np.zeros_like(r.singular_formula.roots),
        "x",
        color="C3",
        ms=9,
        mew=2,
        label="zeros found",
    )
    ax.legend(fontsize=8)
    fig.suptitle("Fig. 9: det E near λ10 = 0, with the singularities", fontsize=10)
    fig.tight_layout()
    return fig
