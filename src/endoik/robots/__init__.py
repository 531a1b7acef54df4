"""Wheeled robots: the unicycle, the kinematic car, and the car with trailers.

Each is a :class:`~endoik.model.systems.ControlSystem` in physical coordinates with a
default basis and initial configuration ``λ0``.  The car's feedback
transformation to the chained form (16) is :class:`CarChainedForm`;
:func:`parallel_parking` sets up the classic manoeuvre.
"""

from .car import car
from .chained_car import CarChainedForm, CarMotion
from .parking import ParkingTask, parallel_parking
from .trailers import car_trailers
from .unicycle import unicycle

__all__ = [
    "CarChainedForm",
    "CarMotion",
    "ParkingTask",
    "car",
    "car_trailers",
    "parallel_parking",
    "unicycle",
]
