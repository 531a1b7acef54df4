"""The paper's experiment as data: points A–H, λ0, ε, γ and the tolerance (Section V).

A leaf: it imports nothing of endoik; only the paper's own modules use it
(the model and the solver know nothing of the paper).  The numbers here are
the experiment's *inputs*.  The paper's reported iterations and errors are
read by :func:`paper_reported` only to be printed beside ours; nothing is
tuned to them.
"""

from __future__ import annotations

import math

PAPER_HARMONICS = (1, 2)
"""Harmonics per input of the band-limited controls (27)."""
PAPER_T = 1.0
PAPER_LAM0 = (-5.2, -0.08, -0.01, 0.0024, 0.005, -0.007, -0.005, 0.0004)
"""``λ0 = (λ10, λ11, λ12, λ20, λ21, λ22, λ23, λ24)``."""
PAPER_EPS = 1e-6
PAPER_GAMMA = 0.2
PAPER_TOL = 1e-6
PAPER_RADIUS = 10.0
POINTS = "ABCDEFGH"
"""Initial points, counter-clockwise from A at 0° in steps of 45° (C = 90°, G = 270°)."""


def paper_reported() -> dict[str, tuple[int | None, float | None]]:
    """The paper's (iterations, final error) per point, from Figs. 2–7 (None: no convergence).

    Read from the package data file ``paper_reported.json``; printed beside our
    results, never used as an expected value.
    """
    import json
    from importlib.resources import files

    data = json.loads(files("endoik").joinpath("data/paper_reported.json").read_text())
    return {k: (v["iterations"], v["error"]) for k, v in data["points"].items()}


def angle_deg(point: str) -> float:
    return 45.0 * POINTS.index(point)


def initial_state(point: str, radius: float = PAPER_RADIUS) -> tuple[float, float, float, float]:
    """``q0 = (r cos a, 0, 0, r sin a)`` of a point A–H."""
    a = math.radians(angle_deg(point))
    return (radius * math.cos(a), 0.0, 0.0, radius * math.sin(a))


PAPER_STEPS = 100
"""RK4 steps on [0, T]; the paper does not say how it integrated (16)."""
