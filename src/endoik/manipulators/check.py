"""An independent check of a mobile manipulator's solution.

It shares with the solver only the model's definition (the platform's ``G`` and the
arm's joint placements), none of its numerics:

* the platform's state at ``T`` is integrated again by SciPy's DOP853 (an adaptive
  8th-order method, tolerances 1e-11), from the controls evaluated in NumPy;
* the tool's pose is computed by pinocchio's forward kinematics, in a process of its own
  (:mod:`~endoik.manipulators.pinocchio_process`), from the URDF file itself for an arm
  read from one, else from a pinocchio model built joint by joint; the rotation vector
  of a pose task by SciPy;
* the joint limits are compared with the joint positions (``x`` of the configuration's
  joint coordinates, :meth:`~endoik.manipulators.system.MobileManipulator.joint_positions`).

``holds`` is ``True`` when the tool is within ``tol`` of the target (the Euclidean
norm of the task-space error, as the solver measures it) and every limit holds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .system import MobileManipulator


@dataclass(frozen=True)
class Check:
    """The outcome of :func:`check_solution`.

    Attributes
    ----------
    end_effector : ndarray (r,)
        The task-space point, recomputed.
    error : float
        ``‖end_effector − target‖₂``.
    tool_position : ndarray (3,)
        The tool's position in the world frame.
    platform_final : ndarray (n,)
        The platform's state at ``T``, re-integrated.
    limits_hold : bool
    holds : bool
        ``error < tol`` and ``limits_hold``.
    tol : float
    """

    end_effector: np.ndarray
    error: float
    tool_position: np.ndarray
    platform_final: np.ndarray
    limits_hold: bool
    holds: bool
    tol: float

    def to_dict(self) -> dict:
        return {
            "end_effector": self.end_effector.tolist(),
            "error": self.error,
            "tool_position": self.tool_position.tolist(),
            "platform_final": self.platform_final.tolist(),
            "limits_hold": self.limits_hold,
            "holds": self.holds,
            "tol": self.tol,
            "method": "platform by SciPy DOP853 (rtol 1e-11), tool by pinocchio",
        }


def check_solution(mm: MobileManipulator, basis, q_platform0, lam, target, tol: float) -> Check:
    """Re-integrate, recompute the tool by pinocchio and compare with ``target``."""
    return check_solutions(mm, basis, q_platform0, [lam], [target], tol)[0]


def check_solutions(mm: MobileManipulator, basis, q_platform0, lams, targets, tol: float):
    """:func:`check_solution` for many configurations (one pinocchio process for all)."""
    lams = np.asarray(lams, dtype=float).reshape(-1, basis.size)
    targets = np.asarray(targets, dtype=float).reshape(len(lams), -1)
    q0 = np.asarray(q_platform0, dtype=float)
    xs = np.asarray(mm.joint_positions(lams[:, basis.platform_size :]))
    G = _compiled_fields(mm)
    ends = [
        platform_endpoint(mm, basis.platform, q0, lam[: basis.platform_size], G) for lam in lams
    ]
    tools = arm_tools(mm.arm, xs)
    out = []
    for qT, x, arm_tool, y_d in zip(ends, xs, tools, targets, strict=True):
        tool = world_pose(mm, qT) @ arm_tool
        y = task_point(mm, qT, x, tool)
        error = float(np.linalg.norm(y - y_d))
        limits = bool(np.all(x >= mm.arm.lower - 1e-12) and np.all(x <= mm.arm.upper + 1e-12))
        out.append(
            Check(y, error, tool[:3, 3].copy(), qT, limits, bool(error < tol and limits), tol)
        )
    return out


def _compiled_fields(mm):
    import jax

    return jax.jit(mm.platform.vector_fields)


def platform_endpoint(mm, platform_basis, q0, coefficients, G=None) -> np.ndarray:
    """The platform's state at ``T`` by DOP853 (``G``: the platform's fields, compiled once
    for many calls)."""
    from scipy.integrate import solve_ivp

    G = _compiled_fields(mm) if G is None else G

    def rhs(t, q):
        u = platform_basis.matrix(np.asarray(t, dtype=float)) @ coefficients
        return np.asarray(G(q)) @ u

    edges = [0.0, *getattr(platform_basis, "breakpoints", ()), platform_basis.T]
    q = q0
    for a, b in zip(edges[:-1], edges[1:], strict=True):  # across the joints of segments
        out = solve_ivp(rhs, (a, b), q, method="DOP853", rtol=1e-11, atol=1e-12)
        q = out.y[:, -1]
    return q


def arm_tools(arm, xs) -> np.ndarray:
    """The tool's pose in the arm's base frame for each joint vector, by pinocchio."""
    from .pinocchio_process import call

    got = call({"do": "tools", "arm": arm.describe(), "xs": np.asarray(xs).tolist()})
    return np.asarray(got["tools"], dtype=float)


def world_pose(mm, q_platform) -> np.ndarray:
    """The arm's base in the world (NumPy): the platform's planar pose, then the mount."""
    i, j, k = mm.pose_indices

    def planar(x, y, z, yaw):
        c, s = np.cos(yaw), np.sin(yaw)
        return np.array([[c, -s, 0.0, x], [s, c, 0.0, y], [0.0, 0.0, 1.0, z], [0.0, 0.0, 0.0, 1.0]])

    return planar(q_platform[i], q_platform[j], 0.0, q_platform[k]) @ planar(*mm.mount)


def task_point(mm, q_platform, x, tool) -> np.ndarray:
    """The task-space point of :meth:`MobileManipulator.end_effector`, from ``tool``."""
    from scipy.spatial.transform import Rotation

    if mm.arm.planar:
        out = [tool[0, 3], tool[1, 3]]
        if mm.task == "pose":  # the heading unwrapped near the solver's own value
            heading = np.arctan2(tool[1, 0], tool[0, 0])
            guess = float(np.asarray(mm._planar_heading(q_platform, np.asarray(x))))
            out.append(heading + 2 * np.pi * np.round((guess - heading) / (2 * np.pi)))
    else:
        out = [tool[0, 3], tool[1, 3], tool[2, 3]]
        if mm.task == "pose":
            out.extend(Rotation.from_matrix(tool[:3, :3]).as_rotvec())
    names = mm.platform.state_names
    out.extend(q_platform[names.index(s)] for s in mm.platform_outputs)
    return np.asarray(out, dtype=float)
