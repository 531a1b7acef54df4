"""An independent check of a mobile manipulator's solution.

It shares with the solver only the model's definition (the platform's ``G`` and the
arm's joint placements), none of its numerics:

* the platform's state at ``T`` is integrated again by SciPy's DOP853 (an adaptive
  8th-order method, tolerances 1e-11), from the controls evaluated in NumPy;
* the tool's pose is computed by pinocchio's forward kinematics, from the URDF file
  itself for an arm read from one, else from a pinocchio model built joint by joint;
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
    lam = np.asarray(lam, dtype=float)
    u_coef, x = lam[: basis.platform_size], mm.joint_positions(lam[basis.platform_size :])
    qT = platform_endpoint(mm, basis.platform, np.asarray(q_platform0, dtype=float), u_coef)
    tool = tool_pose(mm, qT, x)
    y = task_point(mm, qT, x, tool)
    error = float(np.linalg.norm(y - np.asarray(target, dtype=float)))
    limits = bool(np.all(x >= mm.arm.lower - 1e-12) and np.all(x <= mm.arm.upper + 1e-12))
    return Check(y, error, tool[:3, 3].copy(), qT, limits, bool(error < tol and limits), tol)


def platform_endpoint(mm, platform_basis, q0, coefficients) -> np.ndarray:
    """The platform's state at ``T`` by DOP853."""
    import jax
    from scipy.integrate import solve_ivp

    G = jax.jit(mm.platform.vector_fields)

    def rhs(t, q):
        u = platform_basis.matrix(np.asarray(t, dtype=float)) @ coefficients
        return np.asarray(G(q)) @ u

    edges = [0.0, *getattr(platform_basis, "breakpoints", ()), platform_basis.T]
    q = q0
    for a, b in zip(edges[:-1], edges[1:], strict=True):  # across the joints of segments
        out = solve_ivp(rhs, (a, b), q, method="DOP853", rtol=1e-11, atol=1e-12)
        q = out.y[:, -1]
    return q


def tool_pose(mm, q_platform, x) -> np.ndarray:
    """The tool's world pose by pinocchio, with the platform's pose and the mount."""
    import pinocchio as pin

    model, frame = pinocchio_model(mm.arm)
    data = model.createData()
    pin.framesForwardKinematics(model, data, np.asarray(x, dtype=float))
    i, j, k = mm.pose_indices
    base = pin.SE3(
        pin.utils.rpyToMatrix(0.0, 0.0, q_platform[k]),
        np.array([q_platform[i], q_platform[j], 0.0]),
    )
    mx, my, mz, yaw = mm.mount
    mount = pin.SE3(pin.utils.rpyToMatrix(0.0, 0.0, yaw), np.array([mx, my, mz]))
    return (base * mount * data.oMf[frame]).homogeneous


def task_point(mm, q_platform, x, tool) -> np.ndarray:
    """The task-space point of :meth:`MobileManipulator.end_effector`, from ``tool``."""
    import pinocchio as pin

    if mm.arm.planar:
        out = [tool[0, 3], tool[1, 3]]
        if mm.task == "pose":  # the heading unwrapped near the solver's own value
            heading = np.arctan2(tool[1, 0], tool[0, 0])
            guess = float(np.asarray(mm._planar_heading(q_platform, np.asarray(x))))  # x: positions
            out.append(heading + 2 * np.pi * np.round((guess - heading) / (2 * np.pi)))
    else:
        out = [tool[0, 3], tool[1, 3], tool[2, 3]]
        if mm.task == "pose":
            out.extend(pin.log3(tool[:3, :3]))
    names = mm.platform.state_names
    out.extend(q_platform[names.index(s)] for s in mm.platform_outputs)
    return np.asarray(out, dtype=float)


def pinocchio_model(arm):
    """A pinocchio model of ``arm`` and the tool frame's id: the URDF file itself when the
    arm came from one, else built joint by joint from its placements and axes."""
    import pinocchio as pin

    if arm.source is not None:
        model = pin.buildModelFromUrdf(arm.source)
        return model, model.getFrameId(arm.tool_frame)
    model = pin.Model()
    parent = 0
    for joint in arm.joints:
        axis = np.asarray(joint.axis, dtype=float)
        jm = (
            pin.JointModelRevoluteUnaligned(axis)
            if joint.kind == "revolute"
            else pin.JointModelPrismaticUnaligned(axis)
        )
        placement = pin.SE3(np.asarray(joint.origin, dtype=float).reshape(4, 4))
        parent = model.addJoint(parent, jm, placement, joint.name or f"j{parent + 1}")
    tip = pin.SE3(np.asarray(arm.tip, dtype=float).reshape(4, 4))
    frame = model.addFrame(pin.Frame("tool", parent, 0, tip, pin.FrameType.OP_FRAME))
    return model, frame
