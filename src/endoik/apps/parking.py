"""Parallel parking: move the car sideways into a parking space.

The car starts at ``(0, 0)`` heading along the kerb (``θ = 0``, wheels
straight) and must end ``offset`` to its right, at the same ``x``, with the same
heading and straight wheels: ``target = (0, −offset, 0, 0)``.  The car cannot
move sideways, so a solution combines forward and backward driving with
steering both ways: the controls change sign.

In chained-form coordinates (16) this task is a pure displacement of ``q4``,
the situation of the paper's points C and G: it needs a mean forward speed
``λ10`` near zero, where the extended Jacobian inverse with the augmenting map
(19) is singular (``det E`` has the factor ``λ10``, eq. 30), and
``endoik solve --system car-chained`` indeed ends ``singular`` there.  On the
physical car the same inverse converges only to a motion with a large mean
speed (the car drives loops, its steering turns through several revolutions).
The example therefore uses the L² pseudoinverse: the car reverses, pulls
forward and reverses again, its heading and steering angle staying inside
``(−π/2, π/2)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..common.validate import positive
from ..inverses.right import Pseudoinverse
from ..model.bases import FourierBasis
from ..model.integrators import RK4
from ..robots.car import CAR_HARMONICS, CAR_LAM0, car
from ..solving.problem import Problem
from ..solving.solver import JacobianIK, solve


@dataclass(frozen=True)
class ParkingTask:
    """A ready-to-solve parallel-parking problem: ``problem``, ``solver`` and ``lam0``."""

    problem: Problem
    solver: JacobianIK
    lam0: tuple[float, ...]

    def solve(self):
        """Solve it; returns a :class:`~endoik.solving.solution.Solution`."""
        return solve(self.problem, self.solver, self.lam0)


def parallel_parking(
    offset: float = 0.5,
    wheelbase: float = 1.0,
    *,
    T: float = 1.0,
    steps: int = 100,
    gamma: float = 0.2,
    tol: float = 1e-6,
    max_iter: int = 1000,
    system=None,
) -> ParkingTask:
    """The parallel-parking task for the car of :func:`~endoik.robots.car`.

    Parameters
    ----------
    offset : float
        Sideways distance to the parking space (to the right), ``> 0``; the
        default is half a wheelbase.
    wheelbase : float
        The car's ``l``.
    T, steps, gamma, tol, max_iter :
        Horizon, RK4 steps, and the solver's settings.
    system : ControlSystem, optional
        The car model to use (default ``car(wheelbase)``).
    """
    offset = positive(offset, "offset")
    system = system or car(wheelbase)
    q0 = np.zeros(4)
    target = np.array([0.0, -offset, 0.0, 0.0])
    problem = Problem.create(
        system, q0, target, basis=FourierBasis(CAR_HARMONICS, T), integrator=RK4(steps)
    )
    solver = JacobianIK(Pseudoinverse(), gamma=gamma, tol=tol, max_iter=max_iter)
    return ParkingTask(problem, solver, CAR_LAM0)
