"""The built-in mobile manipulators, by name (listed by ``endoik systems``).

* ``unicycle-3link`` — a unicycle carrying a planar arm of three revolute joints;
* ``car-2link`` — a kinematic car carrying a planar arm of two revolute joints on its
  front;
* ``unicycle-6dof`` — a unicycle carrying a spatial arm of six revolute joints, read
  from a URDF file that ships with endoik (``endoik/manipulators/data/arm6.urdf``).

Each is built once per process (one compiled program per problem shape).
"""

from __future__ import annotations

import functools

from ..manipulators.arm import Arm, shipped_urdf
from ..manipulators.system import MobileManipulator

NAMES = ("unicycle-3link", "car-2link", "unicycle-6dof")


@functools.cache
def manipulator(name: str) -> MobileManipulator:
    """The built-in mobile manipulator called ``name`` (one of :data:`NAMES`)."""
    from ..common.errors import InputError
    from .car import car
    from .unicycle import unicycle

    if name == "unicycle-3link":
        arm = Arm.planar_chain((0.5, 0.4, 0.3), limits=[(-2.8, 2.8)] * 3, name="planar 3-link arm")
        return MobileManipulator(
            unicycle(), arm, mount=(0.2, 0.0, 0.0, 0.0), name=name, rest_posture=(0.4, 0.8, 0.6)
        )
    if name == "car-2link":
        arm = Arm.planar_chain((0.6, 0.4), limits=[(-2.8, 2.8)] * 2, name="planar 2-link arm")
        return MobileManipulator(
            car(), arm, mount=(0.8, 0.0, 0.0, 0.0), name=name, rest_posture=(0.5, 1.0)
        )
    if name == "unicycle-6dof":
        arm = Arm.from_urdf(str(shipped_urdf()), tip_frame="tool0", name="6-joint arm (URDF)")
        return MobileManipulator(
            unicycle(),
            arm,
            mount=(0.1, 0.0, 0.3, 0.0),
            name=name,
            rest_posture=(0.0, -0.6, 1.2, -0.6, 0.3, 0.0),
        )
    raise InputError("system", f"one of {', '.join(NAMES)}", repr(name))
