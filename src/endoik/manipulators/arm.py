"""Serial arms: chains of revolute and prismatic joints, their forward kinematics in JAX.

Every arm, however it was given, is one chain of :class:`Joint`: a fixed
placement in the frame of the joint before it (a 4 × 4 homogeneous
transform), then a motion along or about a unit axis of the joint's own
frame.  The tool frame is a last fixed placement.  So the pose of joint
``i``'s frame in the arm's base frame is::

    T_i(x) = Π_{j ≤ i} origin_j · motion_j(x_j),        tool = T_p(x) · tip.

A planar arm (:meth:`Arm.planar`), a Denavit–Hartenberg table
(:meth:`Arm.denavit_hartenberg`) and a URDF file (:meth:`Arm.from_urdf`, read by
pinocchio) all become this one chain.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import jax.numpy as jnp
import numpy as np

from ..common.errors import InputError
from ..common.x64 import enable_x64

JOINT_KINDS = ("revolute", "prismatic")


@dataclass(frozen=True)
class Joint:
    """One joint: a fixed placement, then a motion along or about ``axis``.

    Attributes
    ----------
    kind : str
        ``"revolute"`` or ``"prismatic"``.
    origin : tuple
        The 4 × 4 placement of the joint's frame in the previous joint's frame
        (row-major, 16 numbers), at ``x = 0``.
    axis : tuple of 3 floats
        The unit axis in the joint's frame.
    lower, upper : float
        Joint limits (radians or metres); ``±inf`` where there are none.
    name : str
    """

    kind: str
    origin: tuple[float, ...]
    axis: tuple[float, float, float]
    lower: float = -np.inf
    upper: float = np.inf
    name: str = ""


@dataclass(frozen=True, eq=False)
class Arm:
    """A serial arm: its joints from the base outwards and the tool's placement.

    Build one with :meth:`planar`, :meth:`denavit_hartenberg` or :meth:`from_urdf`.
    Instances are immutable and hash by identity (one arm compiles once).

    Attributes
    ----------
    joints : tuple of Joint
    tip : tuple
        The tool frame's 4 × 4 placement in the last joint's frame (16 numbers).
    planar : bool
        Whether every joint moves in the base's ``xy`` plane (revolute about ``z``,
        prismatic along ``x`` or ``y``, no placement out of the plane): the arm's
        task space is then planar.
    name : str
    source, tool_frame : str or None
        The URDF file the arm was read from and its tool frame (for an independent check).
    """

    joints: tuple[Joint, ...]
    tip: tuple[float, ...]
    planar: bool = False
    name: str = "arm"
    source: str | None = None
    tool_frame: str | None = None

    @property
    def n_joints(self) -> int:
        return len(self.joints)

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.name or f"x{i + 1}" for i, j in enumerate(self.joints))

    @property
    def lower(self) -> np.ndarray:
        return np.array([j.lower for j in self.joints])

    @property
    def upper(self) -> np.ndarray:
        return np.array([j.upper for j in self.joints])

    # -- constructors ---------------------------------------------------------------

    @classmethod
    def planar_chain(
        cls,
        lengths: Sequence[float],
        kinds: Sequence[str] | None = None,
        limits: Sequence[Sequence[float]] | None = None,
        name: str = "planar arm",
    ) -> Arm:
        """A planar arm in the base's ``xy`` plane: joint ``i`` then a link of ``lengths[i]``.

        A revolute joint turns about ``z``; a prismatic one slides along its link (``x``).
        The first joint sits at the base's origin; the tool at the end of the last link.
        """
        lengths = _floats(lengths, "lengths")
        p = len(lengths)
        if p < 1 or any(v < 0 for v in lengths):
            raise InputError("lengths", "one or more link lengths >= 0", lengths)
        kinds = _kinds(kinds, p)
        lows, highs = _limits(limits, p)
        joints = []
        for i in range(p):
            origin = _translation(lengths[i - 1], 0.0, 0.0) if i > 0 else np.eye(4)
            axis = (0.0, 0.0, 1.0) if kinds[i] == "revolute" else (1.0, 0.0, 0.0)
            joints.append(Joint(kinds[i], _flat(origin), axis, lows[i], highs[i], f"x{i + 1}"))
        tip = _flat(_translation(lengths[-1], 0.0, 0.0))
        return cls(tuple(joints), tip, planar=True, name=name)

    @classmethod
    def denavit_hartenberg(
        cls,
        rows: Sequence[Sequence[float]],
        kinds: Sequence[str] | None = None,
        limits: Sequence[Sequence[float]] | None = None,
        name: str = "DH arm",
    ) -> Arm:
        """An arm from its standard Denavit–Hartenberg table, one row ``(a, α, d, θ)`` per
        joint: ``ᶦ⁻¹Tᵢ = Rz(θ + x_i) Tz(d) Tx(a) Rx(α)`` for a revolute joint,
        ``Rz(θ) Tz(d + x_i) Tx(a) Rx(α)`` for a prismatic one (the motion about or along
        the previous ``z``)."""
        table = np.asarray(rows, dtype=float)
        if (
            table.ndim != 2
            or table.shape[1] != 4
            or table.shape[0] < 1
            or not np.isfinite(table).all()
        ):
            raise InputError("dh", "rows of four finite numbers (a, alpha, d, theta)", rows)
        p = table.shape[0]
        kinds = _kinds(kinds, p)
        lows, highs = _limits(limits, p)
        fixed = [_dh(*row) for row in table]
        joints = []
        for i in range(p):
            origin = np.eye(4) if i == 0 else fixed[i - 1]
            joints.append(
                Joint(kinds[i], _flat(origin), (0.0, 0.0, 1.0), lows[i], highs[i], f"x{i + 1}")
            )
        planar = bool(
            np.allclose(table[:, 1], 0.0)
            and np.allclose(table[:, 2], 0.0)
            and all(k == "revolute" for k in kinds)
        )
        return cls(tuple(joints), _flat(fixed[-1]), planar=planar, name=name)

    @classmethod
    def from_urdf(cls, path, tip_frame: str | None = None, name: str | None = None) -> Arm:
        """The serial chain of a URDF file, read by pinocchio (PyPI ``pin``) in a process
        of its own (:mod:`~endoik.manipulators.pinocchio_process`).

        Every joint must be revolute, continuous or prismatic on one chain.  The tool is
        the frame ``tip_frame`` (default: the last frame of the file), placed on the
        last joint.  Joint limits are the file's.
        """
        from .pinocchio_process import call

        path = Path(path)
        if not path.is_file():
            raise InputError("urdf", "an existing URDF file", str(path))
        got = call({"do": "urdf", "path": str(path), "tip": tip_frame})
        if "error" in got:
            raise InputError("urdf", got["error"], str(path))
        joints = tuple(
            Joint(
                j["kind"], tuple(j["origin"]), tuple(j["axis"]), j["lower"], j["upper"], j["name"]
            )
            for j in got["joints"]
        )
        return cls(
            joints,
            tuple(got["tip"]),
            planar=False,
            name=name or got["name"],
            source=str(path),
            tool_frame=got["tool_frame"],
        )

    def describe(self) -> dict:
        """The arm as plain data: its URDF file, or its joints and tool placement."""
        return {
            "source": self.source,
            "tool_frame": self.tool_frame,
            "joints": [
                {"kind": j.kind, "origin": list(j.origin), "axis": list(j.axis), "name": j.name}
                for j in self.joints
            ],
            "tip": list(self.tip),
        }

    # -- kinematics ------------------------------------------------------------------

    def frames(self, x):
        """The poses of the joint frames and of the tool in the base frame, ``(p + 1, 4, 4)``.

        JAX, differentiable in ``x`` (shape ``(p,)``).
        """
        enable_x64()
        x = jnp.asarray(x)
        T = jnp.eye(4)
        out = []
        for i, joint in enumerate(self.joints):
            T = T @ jnp.asarray(_matrix(joint.origin)) @ _motion(joint, x[i])
            out.append(T)
        out.append(T @ jnp.asarray(_matrix(self.tip)))
        return jnp.stack(out)

    def tool(self, x):
        """The tool's pose in the base frame, ``(4, 4)``."""
        return self.frames(x)[-1]


def _motion(joint: Joint, value):
    """The 4 × 4 motion of one joint by ``value`` (Rodrigues' formula for a revolute one)."""
    a = jnp.asarray(joint.axis)
    if joint.kind == "prismatic":
        return jnp.eye(4).at[:3, 3].set(a * value)
    K = jnp.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    R = jnp.eye(3) + jnp.sin(value) * K + (1.0 - jnp.cos(value)) * (K @ K)
    return jnp.eye(4).at[:3, :3].set(R)


def _dh(a, alpha, d, theta) -> np.ndarray:
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array(
        [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0.0, sa, ca, d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def _translation(x, y, z) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def _flat(T) -> tuple[float, ...]:
    return tuple(float(v) for v in np.asarray(T, dtype=float).reshape(16))


def _matrix(flat) -> np.ndarray:
    return np.asarray(flat, dtype=float).reshape(4, 4)


def _floats(values, name) -> list[float]:
    try:
        out = [float(v) for v in values]
    except (TypeError, ValueError):
        raise InputError(name, "a list of numbers", values) from None
    if not all(np.isfinite(out)):
        raise InputError(name, "finite numbers", values)
    return out


def _kinds(kinds, p) -> list[str]:
    kinds = ["revolute"] * p if kinds is None else [str(k).strip().lower() for k in kinds]
    if len(kinds) != p or any(k not in JOINT_KINDS for k in kinds):
        raise InputError("joints", f"{p} joint kinds, each one of {', '.join(JOINT_KINDS)}", kinds)
    return kinds


def _limits(limits, p) -> tuple[list[float], list[float]]:
    if limits is None:
        return [-np.inf] * p, [np.inf] * p
    arr = np.asarray(limits, dtype=float)
    if arr.shape != (p, 2) or np.isnan(arr).any() or not (arr[:, 0] < arr[:, 1]).all():
        raise InputError("limits", f"{p} pairs [lower, upper] with lower < upper", limits)
    return arr[:, 0].tolist(), arr[:, 1].tolist()


def shipped_urdf(name: str = "arm6.urdf"):
    """The path of a URDF file shipped with endoik (``endoik/manipulators/data``)."""
    from importlib import resources

    return resources.files("endoik.manipulators").joinpath("data", name)
