"""Mobile manipulators: a nonholonomic platform carrying a serial arm.

* :mod:`.arm` — serial arms (planar, Denavit–Hartenberg, URDF) and their kinematics;
* :mod:`.basis` — the product space ``L² × Rᵖ`` and its metric;
* :mod:`.system` — the platform with its arm as one system for the solver;
* :mod:`.augmenting` — the extended inverse's map on the product space;
* :mod:`.measures` — manipulability and conditioning;
* :mod:`.builtin` — the built-in mobile manipulators;
* :mod:`.check` — an independent check of a solution (SciPy and pinocchio).
"""
