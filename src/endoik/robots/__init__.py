"""Wheeled robots: the unicycle, the kinematic car, and the car with trailers.

Each is a :class:`~endoik.model.systems.ControlSystem` in physical coordinates with a
default basis and initial configuration ``λ0``.  The car's feedback
transformation to the chained form (16) is :class:`CarChainedForm`.  The
parallel-parking task is :func:`endoik.apps.parking.parallel_parking`.
"""

from .car import car
from .chained_car import CarChainedForm, CarMotion
from .trailers import car_trailers
from .unicycle import unicycle

__all__ = [
    "CarChainedForm",
    "CarMotion",
    "car",
    "car_trailers",
    "unicycle",
]
