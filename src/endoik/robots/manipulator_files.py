"""Mobile manipulators from a TOML file: a platform, an arm and the task.

A file with an ``[arm]`` table is a mobile manipulator (``endoik solve --system MM.toml``)::

    name = "my-manipulator"
    platform = "unicycle"             # a built-in system, or a system file (relative path)
    mount = [0.2, 0.0, 0.3, 0.0]      # the arm's base on the platform: x, y, z, yaw
    task = "position"                 # or "pose"
    platform_outputs = ["theta"]      # optional: platform states added to the task
    rest_posture = [0.4, 0.8, 0.6]    # optional: the joints' start (default zeros)

    [arm]
    type = "planar"                   # planar | dh | urdf
    lengths = [0.5, 0.4, 0.3]         # planar: link lengths
    joints = ["revolute", "revolute", "prismatic"]   # optional (default revolute)
    limits = [[-2.8, 2.8], [-2.8, 2.8], [0.0, 0.3]]  # optional
    # dh:   rows = [[a, alpha, d, theta], ...], joints and limits as above
    # urdf: file = "arm.urdf" (relative to this file), tip = "tool0" (optional)

    [metric]                          # optional: R and W of the product metric
    input_weights = [1.0, 1.0]
    joint_weights = [1.0, 1.0, 1.0]

Every mistake is an :class:`~endoik.common.errors.InputError` naming the file and the key.
"""

from __future__ import annotations

from pathlib import Path

from ..common.errors import InputError
from ..manipulators.arm import Arm
from ..manipulators.system import MobileManipulator

_KEYS = {
    "name",
    "description",
    "platform",
    "mount",
    "task",
    "platform_outputs",
    "rest_posture",
    "arm",
    "metric",
}
_ARM_KEYS = {"type", "lengths", "joints", "limits", "rows", "file", "tip"}


def load_if_manipulator(path, resolve):
    """The :class:`MobileManipulator` of a ``.toml`` file with an ``[arm]`` table, else
    ``None`` (the file is a system file, :mod:`endoik.robots.sysfile`).

    ``resolve(spec, argument)`` gives the platform's entry (a built-in or a system file).
    """
    import tomllib

    path = Path(path)
    if path.suffix.lower() != ".toml" or not path.is_file():
        return None
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return None  # the system file's loader says what is wrong
    if not isinstance(data.get("arm"), dict):
        return None
    return manipulator_from_dict(data, path.name, path.parent, path.stem, resolve)


def manipulator_from_dict(data: dict, where: str, folder: Path, default_name: str, resolve):
    """The :class:`MobileManipulator` of a parsed file; its system is what the solver uses."""
    unknown = set(data) - _KEYS
    if unknown:
        raise InputError(where, f"keys among {', '.join(sorted(_KEYS))}", sorted(unknown))
    if "platform" not in data:
        raise InputError(f"{where}: platform", "a built-in system or a system file")
    spec = str(data["platform"])
    path = folder / spec
    platform = resolve(str(path) if path.suffix else spec, f"{where}: platform").system
    arm = _arm(data["arm"], where, folder)
    metric = data.get("metric", {})
    if not isinstance(metric, dict) or set(metric) - {"input_weights", "joint_weights"}:
        raise InputError(f"{where}: metric", "a table of input_weights and joint_weights", metric)
    try:
        mm = MobileManipulator(
            platform,
            arm,
            mount=tuple(data.get("mount", (0.0, 0.0, 0.0, 0.0))),
            task=str(data.get("task", "position")),
            platform_outputs=tuple(data.get("platform_outputs", ())),
            name=str(data.get("name", default_name)),
            rest_posture=data.get("rest_posture"),
            input_weights=metric.get("input_weights"),
            joint_weights=metric.get("joint_weights"),
        )
        mm.basis()  # the weights checked now, against the platform's inputs and the joints
    except InputError as exc:
        raise InputError(f"{where}: {exc.argument}", exc.expected, exc.got) from None
    return mm


def _arm(table: dict, where: str, folder: Path) -> Arm:
    unknown = set(table) - _ARM_KEYS
    if unknown:
        raise InputError(
            f"{where}: arm", f"keys among {', '.join(sorted(_ARM_KEYS))}", sorted(unknown)
        )
    kind = str(table.get("type", "planar")).lower()
    try:
        if kind == "planar":
            return Arm.planar_chain(
                table.get("lengths", ()), table.get("joints"), table.get("limits")
            )
        if kind == "dh":
            return Arm.denavit_hartenberg(
                table.get("rows", ()), table.get("joints"), table.get("limits")
            )
        if kind == "urdf":
            if "file" not in table:
                raise InputError("file", "the URDF file's path, relative to the system file")
            return Arm.from_urdf(folder / str(table["file"]), table.get("tip"))
    except InputError as exc:
        raise InputError(f"{where}: arm: {exc.argument}", exc.expected, exc.got) from None
    raise InputError(f"{where}: arm: type", "planar, dh or urdf", repr(kind))
