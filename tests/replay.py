"""An independent replay of a plan's JSON: controls rebuilt from the documented basis, the
vehicle's equations written here, integrated by SciPy's LSODA (not the checker's DOP853)."""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp


def controls(report):
    """``u(t)`` of a plan: from the segment basis's formula, else (a Fourier plan on a
    null-space basis) the reported samples, interpolated."""
    b = report["basis"]
    lam = np.asarray(report["lam"], dtype=float)
    if b["kind"] != "segments":
        t = np.asarray(report["trajectory"]["t"])
        U = np.asarray(report["trajectory"]["u"])
        return lambda s: np.array([np.interp(s, t, U[:, i]) for i in range(U.shape[1])]), t[-1]
    d = np.asarray(b["durations"], dtype=float)
    edges = np.concatenate([[0.0], np.cumsum(d)])
    h = b["harmonics"]
    blocks, o = [], 0
    for hi in h:
        blocks.append(lam[o : o + len(d) * hi].reshape(len(d), hi))
        o += len(d) * hi

    def u(s):
        j = int(np.clip(np.searchsorted(edges, s, side="right") - 1, 0, len(d) - 1))
        tau = np.clip((s - edges[j]) / d[j], 0.0, 1.0)
        return np.array(
            [
                np.sin(np.pi * tau * np.arange(1, hi + 1)) @ blk[j]
                for hi, blk in zip(h, blocks, strict=True)
            ]
        )

    return u, edges[-1]


def vector_field(system: str, parameters: dict):
    L = parameters.get("wheelbase", 2.7)
    d = parameters.get("hitch_length", 3.0)
    if system == "unicycle":
        return lambda q, u: [u[0] * np.cos(q[2]), u[0] * np.sin(q[2]), u[1]]

    def car(q, u):
        v = u[0] * np.cos(q[3])  # the rear axle's speed
        out = [v * np.cos(q[2]), v * np.sin(q[2]), u[0] * np.sin(q[3]) / L, u[1]]
        if system == "car-trailer":
            out.append(v * np.sin(q[2] - q[4]) / d)
        return out

    return car


def replay(report, system: str, parameters: dict, samples: int = 4001):
    """``(t, q, u)`` of the plan in world coordinates, integrated piece by piece."""
    u, T = controls(report)
    f = vector_field(system, parameters)
    start = np.asarray(report["start"], dtype=float)
    origin = np.asarray(report["origin"], dtype=float)
    q0 = start.copy()
    q0[:2] -= origin  # integrate in the local frame (no 1e9 m round-off)
    b = report["basis"]
    joints = [0.0, T]
    if b["kind"] == "segments":
        joints = list(np.concatenate([[0.0], np.cumsum(b["durations"])]))
    t = np.linspace(0.0, T, samples)
    rows, q = [], q0
    for a, c in zip(joints[:-1], joints[1:], strict=True):
        inside = t[(t >= a) & ((t < c) | (c == T))]
        sol = solve_ivp(
            lambda s, x, a=a, c=c: f(x, u(min(s, np.nextafter(c, a)))),
            (a, c),
            q,
            method="LSODA",
            rtol=1e-11,
            atol=1e-11,
            t_eval=inside,
            dense_output=True,
        )
        rows.append(sol.y.T)
        q = sol.sol(c)
    Q = np.concatenate(rows)
    Q[:, :2] += origin
    return t, Q, np.stack([u(s) for s in t])
