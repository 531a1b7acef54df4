"""endoik: Jacobian inverse kinematics of mobile robots in the endogenous configuration space.

A mobile robot ``q' = G(q)u, y = k(q)`` is treated like a manipulator whose
configuration is the control function ``u(·)``, here its coefficients ``λ`` in a
truncated orthogonal basis.  The kinematics is the end-point map
``K(λ) = k(q(T))``; inverse kinematics follows the continuation method with a
right inverse of the Jacobian chosen by the user.

Importing endoik has no side effects; float64 is switched on in JAX by the
first call that needs it.
"""

from ._version import __version__ as __version__
from .affinity import pin_to_one_core
from .augmenting import AugmentingMap, CoefficientScaling, FunctionMap
from .bases import Basis, FourierBasis, LegendreBasis
from .errors import EndoikError, InputError, SolveError, SystemDefinitionError
from .exact import Exact
from .implicit import NoDerivativeError
from .integrators import RK4, Adaptive, Integrator
from .inverses import (
    ClosedFormExtendedInverse,
    DampedPseudoinverse,
    ExtendedInverse,
    ExtendedRightInverse,
    InverseResult,
    Pseudoinverse,
    RightInverse,
)
from .kinematics import endpoint, endpoint_and_jacobian, jacobian, trajectory
from .problem import Problem
from .solution import Solution
from .solver import JacobianIK, solve
from .status import Status
from .stepping import AdaptiveStep, FixedStep, StepResult, StepRule
from .systems import ControlSystem, chained_form, power_form

__all__ = [
    "RK4",
    "Adaptive",
    "AdaptiveStep",
    "AugmentingMap",
    "Basis",
    "ClosedFormExtendedInverse",
    "CoefficientScaling",
    "ControlSystem",
    "DampedPseudoinverse",
    "EndoikError",
    "Exact",
    "ExtendedInverse",
    "ExtendedRightInverse",
    "FixedStep",
    "FourierBasis",
    "FunctionMap",
    "InputError",
    "Integrator",
    "InverseResult",
    "JacobianIK",
    "LegendreBasis",
    "NoDerivativeError",
    "Problem",
    "Pseudoinverse",
    "RightInverse",
    "Solution",
    "SolveError",
    "Status",
    "StepResult",
    "StepRule",
    "SystemDefinitionError",
    "chained_form",
    "endpoint",
    "endpoint_and_jacobian",
    "jacobian",
    "pin_to_one_core",
    "power_form",
    "solve",
    "trajectory",
]
