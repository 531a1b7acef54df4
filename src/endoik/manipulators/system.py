"""A mobile manipulator: a driftless platform ``q' = G(q)u`` carrying a serial arm.

The kinematics of Tchoń & Jakubiak's mobile manipulators is
``K(u, x) = k(q(T), x)``: the tool's pose at ``T``, from the platform's state
at ``T`` and the joint positions ``x``.  Its Jacobian is
``[D_q k · ∂q(T)/∂u, ∂k/∂x]``.  :class:`MobileManipulator` writes this as one
:class:`~endoik.model.systems.ControlSystem` on the states ``(q, x)`` with the
inputs ``(u, ẋ)``::

    q' = G(q) u,   x' = ẋ,   y = k(q, x),

and :class:`~endoik.manipulators.basis.ManipulatorBasis` gives each joint
the single function ``1/T``, so its coefficient is ``x(T)`` and the metric is
the product one.  Every solver and inverse of endoik then applies as it is,
and the sensitivity pass gives both blocks of the Jacobian at once.

The world frame: the platform's pose is ``(x, y, θ)`` in the plane (its states
of those names, else its first three); the arm's base is mounted at
``mount = (x, y, z, yaw)`` in the platform's frame.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from ..common.errors import InputError
from ..model.bases import Basis, FourierBasis
from ..model.systems import ControlSystem
from .arm import Arm
from .basis import ManipulatorBasis

TASKS = ("position", "pose")
"""The tool's outputs: its ``position`` (2-D for a planar arm, 3-D otherwise) or its
``pose`` (planar: ``x, y`` and heading; spatial: ``x, y, z`` and the rotation vector)."""


@dataclass(frozen=True, eq=False)
class MobileManipulator:
    """A platform carrying an arm, and the task its tool is to reach.

    Attributes
    ----------
    platform : ControlSystem
        Any driftless system with a planar pose among its states (unicycle, car, ...).
    arm : Arm
    mount : tuple of 4 floats
        The arm's base in the platform's frame: ``(x, y, z, yaw)``.
    task : str
        ``"position"`` or ``"pose"`` (:data:`TASKS`).
    platform_outputs : tuple of str
        Platform states appended to the task (for instance ``("theta",)``).
    name : str
    rest_posture : tuple of float or None
        The joints' starting posture (drawing, and the default of ``x`` in ``λ0``).
    input_weights, joint_weights : tuple of float or None
        The default weights ``R`` and ``W`` of the product metric (:meth:`basis`).
    joint_limits : bool
        Keep every joint with finite limits within them by construction (default): the
        configuration holds the coordinate ``z`` of each such joint, with
        ``x = c + h sin z`` (``c`` the middle of its range, ``h`` half its width), so no
        step of any inverse can leave the range.  ``W`` is scaled by ``h²`` for ``z``, so
        that at the middle of the range the metric is the one on ``x``.  Off, the
        configuration holds ``x`` itself and limits are only checked.
    """

    platform: ControlSystem
    arm: Arm
    mount: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    task: str = "position"
    platform_outputs: tuple[str, ...] = ()
    name: str = "mobile manipulator"
    rest_posture: tuple[float, ...] | None = None
    input_weights: tuple[float, ...] | None = None
    joint_weights: tuple[float, ...] | None = None
    joint_limits: bool = True

    def __post_init__(self):
        if not isinstance(self.platform, ControlSystem):
            raise InputError("platform", "a ControlSystem", type(self.platform).__name__)
        if not isinstance(self.arm, Arm):
            raise InputError("arm", "an Arm", type(self.arm).__name__)
        mount = np.asarray(self.mount, dtype=float).reshape(-1)
        if mount.shape != (4,) or not np.isfinite(mount).all():
            raise InputError("mount", "four finite numbers (x, y, z, yaw)", self.mount)
        object.__setattr__(self, "mount", tuple(float(v) for v in mount))
        if self.task not in TASKS:
            raise InputError("task", f"one of {', '.join(TASKS)}", repr(self.task))
        names = self.platform.state_names
        for s in self.platform_outputs:
            if s not in names:
                raise InputError("platform_outputs", f"states of the platform ({names})", s)
        object.__setattr__(self, "platform_outputs", tuple(self.platform_outputs))
        if self.platform.n_states < 3:
            raise InputError("platform", "a platform with a planar pose (x, y, θ)", names)
        for key in ("input_weights", "joint_weights"):
            value = getattr(self, key)
            if value is not None:
                try:
                    value = tuple(float(v) for v in value)
                except (TypeError, ValueError):
                    raise InputError(key, "a list of positive numbers", value) from None
                object.__setattr__(self, key, value)
        if self.rest_posture is not None:
            x = np.asarray(self.rest_posture, dtype=float).reshape(-1)
            if x.shape != (self.arm.n_joints,) or not np.isfinite(x).all():
                raise InputError(
                    "rest_posture", f"{self.arm.n_joints} finite numbers", self.rest_posture
                )
            object.__setattr__(self, "rest_posture", tuple(float(v) for v in x))

    # -- sizes and names ---------------------------------------------------------

    @property
    def n_joints(self) -> int:
        return self.arm.n_joints

    @functools.cached_property
    def pose_indices(self) -> tuple[int, int, int]:
        """Where the platform's ``x, y, θ`` are among its states."""
        names = self.platform.state_names
        if all(s in names for s in ("x", "y", "theta")):
            return names.index("x"), names.index("y"), names.index("theta")
        return 0, 1, 2

    @functools.cached_property
    def task_names(self) -> tuple[str, ...]:
        if self.arm.planar:
            tool = ("ee_x", "ee_y") + (("ee_heading",) if self.task == "pose" else ())
        else:
            tool = ("ee_x", "ee_y", "ee_z")
            tool += ("ee_rx", "ee_ry", "ee_rz") if self.task == "pose" else ()
        return tool + tuple(self.platform_outputs)

    @functools.cached_property
    def mount_matrix(self) -> np.ndarray:
        """The arm's base in the platform's frame, 4 × 4 (NumPy): :attr:`mount`."""
        x, y, z, yaw = self.mount
        c, s = np.cos(yaw), np.sin(yaw)
        return np.array([[c, -s, 0.0, x], [s, c, 0.0, y], [0.0, 0.0, 1.0, z], [0.0, 0.0, 0.0, 1.0]])

    @property
    def posture(self) -> np.ndarray:
        """The joints' rest posture (zeros unless given)."""
        if self.rest_posture is None:
            return np.zeros(self.n_joints)
        return np.asarray(self.rest_posture)

    # -- joint coordinates -----------------------------------------------------

    @functools.cached_property
    def _ranges(self):
        """``(c, h, bounded)``: the middle and half width of each joint's range, and which
        joints the coordinates ``x = c + h sin z`` keep within theirs."""
        lo, hi = self.arm.lower, self.arm.upper
        bounded = np.isfinite(lo) & np.isfinite(hi) & bool(self.joint_limits)
        lo, hi = np.where(bounded, lo, -1.0), np.where(bounded, hi, 1.0)
        c = np.where(bounded, 0.5 * (lo + hi), 0.0)
        h = np.where(bounded, 0.5 * (hi - lo), 1.0)
        return c, h, bounded

    def joint_positions(self, z):
        """The joint positions ``x`` of the configuration's joint coordinates ``z``."""
        c, h, bounded = self._ranges
        xp = jnp if not isinstance(z, np.ndarray) else np
        return xp.where(bounded, c + h * xp.sin(z), z)

    def joint_coordinates(self, x) -> np.ndarray:
        """``z`` of the joint positions ``x`` (NumPy): ``arcsin((x − c)/h)``, within the range."""
        c, h, bounded = self._ranges
        x = np.asarray(x, dtype=float)
        inside = np.arcsin(np.clip((x - c) / h, -1.0, 1.0))
        if np.any(bounded & ((x < self.arm.lower) | (x > self.arm.upper))):
            raise InputError("joints", "joint positions within the arm's limits", x.tolist())
        return np.where(bounded, inside, x)

    # -- kinematics (JAX) --------------------------------------------------------

    def tool_pose(self, q_platform, x):
        """The tool's 4 × 4 pose in the world frame."""
        return self._mounted(q_platform) @ self.arm.tool(x)

    def _mounted(self, q_platform):
        """The arm's base in the world frame: the platform's planar pose, then the mount."""
        i, j, k = self.pose_indices
        th = q_platform[k]
        c, s = jnp.cos(th), jnp.sin(th)
        base = jnp.array(
            [[c, -s, 0.0, 0.0], [s, c, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
        )
        base = base.at[0, 3].set(q_platform[i]).at[1, 3].set(q_platform[j])
        return base @ jnp.asarray(self.mount_matrix)

    def end_effector(self, q_platform, x):
        """The task-space point ``k(q, x)``: shape ``(r,)`` in :attr:`task_names`' order."""
        P = self.tool_pose(q_platform, x)
        if self.arm.planar:
            out = [P[0, 3], P[1, 3]]
            if self.task == "pose":
                out.append(self._planar_heading(q_platform, x))
        else:
            out = [P[0, 3], P[1, 3], P[2, 3]]
            if self.task == "pose":
                out.extend(list(rotation_vector(P[:3, :3])))
        names = self.platform.state_names
        out.extend(q_platform[names.index(s)] for s in self.platform_outputs)
        return jnp.stack(out)

    def arm_points(self, q_platform, x):
        """The arm in the world frame as a polyline, ``(p + 2, 3)``: its mount, its joints
        and the tool."""
        mounted = self._mounted(q_platform)
        frames = mounted @ self.arm.frames(x)
        return jnp.concatenate([mounted[None, :3, 3], frames[:, :3, 3]], axis=0)

    def _planar_heading(self, q_platform, x):
        """The tool's heading in the plane, unwrapped: ``θ + yaw + Σ x_revolute + fixed``."""
        with jax.ensure_compile_time_eval():  # a constant, also while k is traced
            tool = np.asarray(self.arm.tool(np.zeros(self.n_joints)))
        fixed = float(np.arctan2(tool[1, 0], tool[0, 0]))
        turning = np.array([j.kind == "revolute" for j in self.arm.joints], dtype=float)
        signs = np.array([j.axis[2] for j in self.arm.joints]) * turning
        return q_platform[self.pose_indices[2]] + self.mount[3] + fixed + jnp.dot(signs, x)

    # -- the solver's system, basis and configuration ----------------------------

    @functools.cached_property
    def system(self) -> ControlSystem:
        """The system on ``(q, x)`` with inputs ``(u, ẋ)`` and output ``k(q, x)`` (one object)."""
        n, m, p = self.platform.n_states, self.platform.n_inputs, self.n_joints
        G_platform = self.platform.vector_fields

        def G(state):
            top = jnp.concatenate([G_platform(state[:n]), jnp.zeros((n, p))], axis=1)
            bottom = jnp.concatenate([jnp.zeros((p, m)), jnp.eye(p)], axis=1)
            return jnp.concatenate([top, bottom], axis=0)

        def k(state):
            return self.end_effector(state[:n], self.joint_positions(state[n:]))

        joints = self.arm.joint_names
        return ControlSystem.from_functions(
            G,
            k,
            n_states=n + p,
            name=self.name,
            state_names=tuple(self.platform.state_names) + joints,
            input_names=tuple(self.platform.input_names) + tuple(f"{j}_rate" for j in joints),
            output_names=self.task_names,
            description=f"{self.platform.description or self.platform.name} carrying "
            f"{self.arm.name} ({p} joints)",
            extras={
                "manipulator": self,
                "fused": self._fused_kernel,
                "default_inverse": "pseudo",
                "drawing": dict(self.platform.extras.get("drawing", {})),
            },
        )

    def _fused_kernel(self, problem, solver):
        """The fused CPU loop of :mod:`~endoik.manipulators.fused`, where it applies."""
        from .fused import kernel

        return kernel(self, problem, solver)

    def basis(
        self,
        platform_basis: Basis | None = None,
        input_weights: Sequence[float] | None = None,
        joint_weights: Sequence[float] | None = None,
    ) -> ManipulatorBasis:
        """The product space's basis: ``platform_basis`` (default: the platform's Fourier
        basis on ``T = 1``) and one coefficient per joint, with the metric weights (default:
        the manipulator's own, else ones)."""
        input_weights = self.input_weights if input_weights is None else input_weights
        joint_weights = self.joint_weights if joint_weights is None else joint_weights
        w = np.ones(self.n_joints) if joint_weights is None else np.asarray(joint_weights, float)
        joint_weights = w * self._ranges[1] ** 2  # the metric on z: W h²
        if platform_basis is None:
            platform_basis = FourierBasis(
                self.platform.default_harmonics or (1,) * self.platform.n_inputs
            )
        return ManipulatorBasis(platform_basis, self.n_joints, input_weights, joint_weights)

    def initial_state(self, q_platform) -> np.ndarray:
        """The solver's ``q0``: the platform's state, then the joint integrators at 0."""
        from ..common.validate import coordinates

        q = coordinates(q_platform, "q0", self.platform.n_states, batch=True)
        return np.concatenate([q, np.zeros(q.shape[:-1] + (self.n_joints,))], axis=-1)

    def initial_configuration(self, basis: ManipulatorBasis, joints=None) -> np.ndarray:
        """``λ0``: the platform's default coefficients, then the joint coordinates of
        ``joints`` (joint positions; default: the rest posture)."""
        from ..model.configuration import initial_configuration

        x = self.posture if joints is None else np.asarray(joints, dtype=float)
        if x.shape != (self.n_joints,):
            raise InputError("joints", f"{self.n_joints} joint positions", x.shape)
        z = self.joint_coordinates(x)
        return np.concatenate([initial_configuration(self.platform, basis.platform), z])

    def problem(self, q_platform, target, basis: ManipulatorBasis | None = None, integrator=None):
        """The inverse kinematics problem: reach ``target`` with the tool at ``T``."""
        from ..solving.problem import Problem

        basis = self.basis() if basis is None else basis
        if not isinstance(basis, ManipulatorBasis) or basis.n_joints != self.n_joints:
            raise InputError("basis", f"a ManipulatorBasis with {self.n_joints} joints", basis)
        return Problem.create(
            self.system, self.initial_state(q_platform), target, basis, integrator
        )

    def __repr__(self):
        return (
            f"MobileManipulator(name={self.name!r}, platform={self.platform.name!r}, "
            f"arm={self.arm.name!r}, joints={self.n_joints}, task={self.task!r})"
        )


def rotation_vector(R):
    """The rotation vector ``θ a`` of a rotation matrix (the log map of SO(3)), ``θ < π``.

    Smooth at the identity (``θ/(2 sin θ) → 1/2``); a chart of orientations for the
    task space, singular only at half turns.
    """
    cos = jnp.clip((jnp.trace(R) - 1.0) / 2.0, -1.0, 1.0)
    w = jnp.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    small = cos > 1.0 - 1e-8  # θ below about 1.4e-4: the series, so that gradients stay finite
    c = jnp.where(small, 0.0, cos)
    theta = jnp.arccos(c)
    big = theta / (2.0 * jnp.sqrt(1.0 - c * c))
    factor = jnp.where(small, 0.5 + (1.0 - cos) / 6.0, big)
    return factor * w
