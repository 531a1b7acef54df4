"""Constrained motion planning in the endogenous configuration space.

Bounds on inputs and states, obstacles and vehicle footprints enter the
end-point map as extra states driven by their violations (Janiak & Tchoń,
2011); the Jacobian iteration drives the extended end point to
``(y_d, 0)``; an independent check re-integrates the plan and measures the
exact geometry.  See ``docs/planning.md``.
"""

from .checker import Check, check
from .planner import Plan, PlannerSettings, PlanningError, plan
from .scene import Scene, builtin_names, load_scene

__all__ = [
    "Check",
    "PlannerSettings",
    "PlanningError",
    "Plan",
    "Scene",
    "builtin_names",
    "check",
    "load_scene",
    "plan",
]
