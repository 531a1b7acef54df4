"""endoik: Jacobian inverse kinematics of mobile robots in the endogenous configuration space.

A mobile robot ``q' = G(q)u, y = k(q)`` is treated like a manipulator whose
configuration is the control function ``u(·)``, here its coefficients ``λ`` in a
truncated orthogonal basis.  The kinematics is the end-point map
``K(λ) = k(q(T))``; inverse kinematics follows the continuation method with a
right inverse of the Jacobian chosen by the user.

Importing endoik has no side effects and does not import JAX: each public name
is imported on first use (so that ``endoik --version`` answers at once);
float64 is switched on in JAX by the first call that needs it.
"""

from typing import TYPE_CHECKING

from .common.errors import EndoikError, InputError, SolveError, SystemDefinitionError
from .common.lazy import lazy_names
from .common.version import __version__ as __version__

if TYPE_CHECKING:
    from .inverses.augmenting import AugmentingMap, CoefficientScaling, FunctionMap
    from .inverses.right import (
        ClosedFormExtendedInverse,
        DampedPseudoinverse,
        ExtendedInverse,
        ExtendedRightInverse,
        InverseResult,
        Pseudoinverse,
        RightInverse,
    )
    from .manipulators.arm import Arm
    from .manipulators.basis import ManipulatorBasis
    from .manipulators.system import MobileManipulator
    from .model.bases import Basis, FourierBasis, LegendreBasis, OrthogonalBasis, RestBasis
    from .model.exact import Exact
    from .model.integrators import RK4, Adaptive, Integrator
    from .model.kinematics import endpoint, endpoint_and_jacobian, jacobian, trajectory
    from .model.systems import ControlSystem, chained_form, power_form
    from .planning import Plan, PlannerSettings, PlanningError, Scene, plan
    from .robots.manipulators import manipulator
    from .solving.implicit import NoDerivativeError
    from .solving.problem import Problem
    from .solving.solution import Solution
    from .solving.solver import JacobianIK, solve
    from .solving.status import Status
    from .solving.stepping import AdaptiveStep, FixedStep, StepResult, StepRule

_HOMES = {
    "Plan": ".planning",
    "PlannerSettings": ".planning",
    "PlanningError": ".planning",
    "Scene": ".planning",
    "plan": ".planning",
    "Arm": ".manipulators.arm",
    "ManipulatorBasis": ".manipulators.basis",
    "MobileManipulator": ".manipulators.system",
    "manipulator": ".robots.manipulators",
    "AugmentingMap": ".inverses.augmenting",
    "CoefficientScaling": ".inverses.augmenting",
    "FunctionMap": ".inverses.augmenting",
    "ClosedFormExtendedInverse": ".inverses.right",
    "DampedPseudoinverse": ".inverses.right",
    "ExtendedInverse": ".inverses.right",
    "ExtendedRightInverse": ".inverses.right",
    "InverseResult": ".inverses.right",
    "Pseudoinverse": ".inverses.right",
    "RightInverse": ".inverses.right",
    "Basis": ".model.bases",
    "FourierBasis": ".model.bases",
    "LegendreBasis": ".model.bases",
    "OrthogonalBasis": ".model.bases",
    "RestBasis": ".model.bases",
    "Exact": ".model.exact",
    "RK4": ".model.integrators",
    "Adaptive": ".model.integrators",
    "Integrator": ".model.integrators",
    "endpoint": ".model.kinematics",
    "endpoint_and_jacobian": ".model.kinematics",
    "jacobian": ".model.kinematics",
    "trajectory": ".model.kinematics",
    "ControlSystem": ".model.systems",
    "chained_form": ".model.systems",
    "power_form": ".model.systems",
    "NoDerivativeError": ".solving.implicit",
    "Problem": ".solving.problem",
    "Solution": ".solving.solution",
    "JacobianIK": ".solving.solver",
    "solve": ".solving.solver",
    "Status": ".solving.status",
    "AdaptiveStep": ".solving.stepping",
    "FixedStep": ".solving.stepping",
    "StepResult": ".solving.stepping",
    "StepRule": ".solving.stepping",
}
"""The module each public name is imported from, on first use."""


__all__ = [
    "RK4",
    "Adaptive",
    "AdaptiveStep",
    "Arm",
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
    "ManipulatorBasis",
    "MobileManipulator",
    "OrthogonalBasis",
    "RestBasis",
    "NoDerivativeError",
    "Plan",
    "PlannerSettings",
    "PlanningError",
    "Problem",
    "Pseudoinverse",
    "RightInverse",
    "Scene",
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
    "manipulator",
    "plan",
    "power_form",
    "solve",
    "trajectory",
]

__getattr__, __dir__ = lazy_names(__name__, _HOMES, __all__)
