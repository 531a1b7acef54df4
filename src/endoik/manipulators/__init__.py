"""Mobile manipulators: a nonholonomic platform carrying a serial arm.

* :mod:`.arm` — serial arms (planar, Denavit–Hartenberg, URDF) and their kinematics;
* :mod:`.basis` — the product space ``L² × Rᵖ`` and its metric;
* :mod:`.system` — the platform with its arm as one system for the solver;
* :mod:`.augmenting` — the extended inverse's map on the product space;
* :mod:`.integration` — the platform integrated, the joints in closed form;
* :mod:`.measures` — manipulability and conditioning;
* :mod:`.check` — an independent check of a solution (SciPy and pinocchio).

The built-in mobile manipulators and manipulator files are robots
(:mod:`endoik.robots.manipulators`, :mod:`endoik.robots.manipulator_files`).
"""
