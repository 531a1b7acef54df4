"""The built-in systems and right inverses, by name.

>>> from endoik.robots import registry
>>> registry.available()
('chained', 'chained-5', 'unicycle', 'car', 'car-chained', 'car-trailer', ...)
>>> car = registry.get_system("car")            # a ControlSystem
>>> entry = registry.resolve("my_robot.toml")   # a name or a system file

Names with a number are families: ``chained-N`` is the chained form with
``3 ≤ N ≤ 1000`` states and ``car-trailers-N`` the car with ``1 ≤ N ≤ 20``
trailers (:data:`FAMILY_LIMITS`).
``car-chained`` is the car solved in chained-form coordinates: its entry
carries the :class:`~endoik.robots.CarChainedForm` that maps car states to
the chained form (16) and chained-form motions back to the car.

Systems are built once per name and cached, so repeated solves in one process
reuse the compiled code.
"""

from __future__ import annotations

import functools
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..common.errors import InputError, SystemDefinitionError
from ..common.resources import MAX_STATES
from ..inverses.augmenting import DEFAULT_EPS
from ..inverses.right import INVERSE_NAMES
from ..model.configuration import initial_configuration  # noqa: F401 (its home is model)
from ..model.systems import ControlSystem, chained_form
from .trailers import MAX_TRAILERS

INVERSES = INVERSE_NAMES
"""Names of the right inverses: ``extended`` (eq. 26), ``pseudo`` (L²), ``damped``."""


@dataclass(frozen=True, eq=False)
class SystemEntry:
    """A system as the command line sees it: what ``--system`` names or loads.

    Attributes
    ----------
    name : str
    system : ControlSystem
        What the solver integrates.
    transform : CarChainedForm or None
        For ``car-chained``: ``q0`` and ``target`` are car states, mapped to
        ``system``'s coordinates by ``transform.to_chained`` and back by
        ``transform.car_motion``.
    source : str
        ``"built-in"`` or the path of the system file.
    """

    name: str
    system: ControlSystem
    transform: object | None = None
    source: str = "built-in"

    @property
    def state_names(self) -> tuple[str, ...]:
        """Names of the coordinates ``q0`` is given in."""
        return self.transform.car.state_names if self.transform else self.system.state_names

    @property
    def output_names(self) -> tuple[str, ...]:
        """Names of the coordinates ``target`` is given in."""
        return self.transform.car.output_names if self.transform else self.system.output_names

    @property
    def default_inverse(self) -> str:
        return default_inverse(self.system)

    @property
    def description(self) -> str:
        return self.system.description if not self.transform else _CAR_CHAINED


_CAR_CHAINED = (
    "kinematic car (x, y, θ, φ) solved in chained-form coordinates (16) and mapped back; "
    "needs |θ|, |φ| < π/2"
)

SUMMARIES = {
    "chained": "chained form (16)",
    "chained-5": "chained form, 5 states",
    "unicycle": "unicycle (x, y, θ)",
    "car": "car (x, y, θ, φ)",
    "car-chained": "car via the chained form",
    "car-trailer": "car + 1 trailer",
    "car-trailers-2": "car + 2 trailers",
    "car-trailers-3": "car + 3 trailers",
    "unicycle-3link": "unicycle + planar 3-link arm",
    "car-2link": "car + planar 2-link arm",
    "unicycle-6dof": "unicycle + spatial 6-joint arm (URDF)",
}
"""One-line summaries for ``endoik systems``."""

_FIXED: dict[str, Callable[[], SystemEntry]] = {}
_FAMILIES: dict[str, tuple[Callable[[int], SystemEntry], int]] = {}


def _fixed(name):
    def wrap(fn):
        _FIXED[name] = fn
        return fn

    return wrap


@_fixed("chained")
def _chained():
    return SystemEntry("chained", chained_form(4))


@_fixed("unicycle")
def _unicycle():
    from . import unicycle

    return SystemEntry("unicycle", unicycle())


@_fixed("car")
def _car():
    from . import car

    return SystemEntry("car", car())


@_fixed("car-chained")
def _car_chained():
    from . import CarChainedForm

    return SystemEntry("car-chained", get_system("chained"), transform=CarChainedForm(1.0))


@_fixed("car-trailer")
def _car_trailer():
    return get_entry("car-trailers-1")


def _chained_n(n):
    return SystemEntry(f"chained-{n}", chained_form(n))


def _trailers_n(n):
    from . import car_trailers

    system = car_trailers(n)
    return SystemEntry(system.name, system)


def _manipulator(name):
    from .manipulators import manipulator

    return SystemEntry(name, manipulator(name).system)


for _name in ("unicycle-3link", "car-2link", "unicycle-6dof"):
    _FIXED[_name] = functools.partial(_manipulator, _name)

_FAMILIES["chained"] = (_chained_n, 3)
_FAMILIES["car-trailers"] = (_trailers_n, 1)

FAMILY_LIMITS = {"chained": MAX_STATES, "car-trailers": MAX_TRAILERS}
"""Largest ``N`` of each family.

``chained-N`` has ``p = 2N`` default coefficients, so its fused state grows
as ``N²``: ``chained-1000`` solves in seconds, ``chained-2000`` takes 16 s
for five iterations and 1.3 GB.  ``car-trailers-N`` unrolls one trailer per
term of ``G(q)``, so its compiled program grows with ``N``: 3 s at ``N = 10``
and 12 s at ``N = 20`` for a short solve; at ``N = 100`` compilation did not
finish in a minute.
"""

_LISTED = (
    "chained",
    "chained-5",
    "unicycle",
    "car",
    "car-chained",
    "car-trailer",
    "car-trailers-2",
    "car-trailers-3",
    "unicycle-3link",
    "car-2link",
    "unicycle-6dof",
)


def available() -> tuple[str, ...]:
    """The names ``endoik systems`` lists; the families chained-N, car-trailers-N take any N."""
    return _LISTED


@functools.lru_cache(maxsize=64)
def get_entry(name: str) -> SystemEntry:
    """The :class:`SystemEntry` of a built-in name; :class:`InputError` for an unknown one."""
    if not isinstance(name, str):
        raise InputError("system", "a system name", repr(name))
    key = name.strip().lower()
    if key in _FIXED:
        return _FIXED[key]()
    found = _family(key)
    if found is not None:
        family, n = found
        build, low = _FAMILIES[family]
        high = FAMILY_LIMITS[family]
        if not low <= n <= high:
            why = " (larger N do not solve in reasonable time and memory)" if n > high else ""
            raise InputError("system", f"{family}-N with {low} <= N <= {high}{why}", repr(name))
        if key == "chained-4":
            return get_entry("chained")
        return build(n)
    raise InputError(
        "system", f"one of {', '.join(available())} (or chained-N, car-trailers-N)", repr(name)
    )


def _family(text: str) -> tuple[str, int] | None:
    """``("chained", 30)`` for ``"chained-30"``; ``None`` when ``text`` names no family."""
    match = re.fullmatch(r"([a-z-]+?)-(\d+)", text.strip().lower())
    if match and match.group(1) in _FAMILIES:
        return match.group(1), int(match.group(2))
    return None


def get_system(name: str) -> ControlSystem:
    """The built-in :class:`~endoik.model.systems.ControlSystem` called ``name`` (cached)."""
    return get_entry(name).system


def resolve(spec: str, argument: str = "system") -> SystemEntry:
    """A built-in name, or the path of a ``.toml`` or ``.py`` system file (a ``.toml`` file
    with an ``[arm]`` table is a mobile manipulator, :mod:`endoik.robots.manipulator_files`).

    Raises :class:`~endoik.common.errors.InputError` naming ``argument`` when the
    name is unknown or the file is missing or malformed.
    """
    from . import sysfile
    from .manipulator_files import load_if_manipulator

    text = str(spec).strip()
    path = Path(text).expanduser()
    mm = load_if_manipulator(path, resolve)
    if mm is not None:
        return SystemEntry(mm.name, mm.system, source=str(path))
    if path.suffix.lower() in sysfile.SUFFIXES or (path.exists() and not _is_name(text)):
        system = sysfile.load(path, argument=argument)
        return SystemEntry(system.name, system, source=str(path))
    try:
        return get_entry(text)
    except InputError as exc:
        if _family(text) is not None:  # a known family with N out of range: say which range
            raise InputError(argument, exc.expected, exc.got) from None
        raise InputError(
            argument,
            f"a built-in system ({', '.join(available())}, chained-N, car-trailers-N) "
            "or a .toml / .py system file",
            repr(text),
        ) from exc


def _is_name(text: str) -> bool:
    try:
        get_entry(text)
    except InputError:
        return False
    return True


def default_inverse(system: ControlSystem) -> str:
    """The inverse a system solves best with by default (``extras["default_inverse"]``).

    ``extended`` (the paper's algorithm) unless the system says otherwise.
    """
    name = system.extras.get("default_inverse", "extended")
    if name not in INVERSES:
        raise SystemDefinitionError(
            f"system {system.name!r}: default inverse {name!r} is not one of {', '.join(INVERSES)}"
        )
    return name


def default_harmonics(system: ControlSystem) -> tuple[int, ...]:
    """The system's default Fourier harmonics, else one harmonic per input."""
    return tuple(system.default_harmonics or (1,) * system.n_inputs)


def make_inverse(
    name: str, basis, n_outputs: int, eps: float = DEFAULT_EPS, argument: str = "inverse"
):
    """The right inverse called ``name`` for a basis and task dimension.

    ``extended``: the closed form ``F E⁻¹`` (26) of the coefficient-scaling
    map (19) with regularisation ``ε = eps``, coordinating coefficients by
    :func:`coordinating_coefficients`.  ``pseudo``: the L² pseudoinverse.
    ``damped``: the damped pseudoinverse with ``δ² = eps``.
    """
    from ..common.validate import regularisation
    from ..inverses.augmenting import CoefficientScaling, coordinating_coefficients
    from ..inverses.right import ClosedFormExtendedInverse, DampedPseudoinverse, Pseudoinverse

    key = str(name).strip().lower()
    eps = regularisation(eps, "eps", strict=key == "damped")
    if key == "extended":
        coord = coordinating_coefficients(basis, n_outputs)
        return ClosedFormExtendedInverse(CoefficientScaling.create(basis, coord, eps))
    if key == "pseudo":
        return Pseudoinverse()
    if key == "damped":
        return DampedPseudoinverse(float(np.sqrt(eps)))
    raise InputError(argument, f"one of {', '.join(INVERSES)}", repr(name))
