"""The fused CPU solve of a mobile manipulator: the whole loop in one compiled function.

A mobile manipulator's iteration is small: RK4 on a three- or four-state platform with
its sensitivities, a chain of 4 × 4 matrices for the arm, and an ``r × r`` solve.  XLA's
CPU runtime runs such a program kernel by kernel and spends most of a solve launching
them (as for the chained form, :mod:`endoik.solving.fused`).  This module gives the
solver the same iteration as one numba function
(:mod:`~endoik.manipulators.fused_kernel`) that releases the GIL, so a batch is split
over threads.

It applies (:func:`kernel`) to a unicycle or a kinematic car carrying any serial arm
(revolute and prismatic joints, planar or spatial) with the ``position`` task and no
platform outputs, RK4 (alone, or wrapped in
:class:`~endoik.manipulators.integration.ArmIntegrator`), the L² pseudoinverse of the
product space, the fixed Euler step and no histories (``record=False``).  Anything else
runs in XLA.  The iteration is that of :func:`endoik.solving.loop.run`: the same
stopping tests in the same order, the same statuses, measures, evaluation counts and
verification by the refined integrator.  ``tests/test_manipulators_fused.py`` checks
them against the XLA program.
"""

from __future__ import annotations

import functools

import numpy as np

PLATFORMS = {"unicycle": 0, "car": 1}
"""The platforms the kernel integrates (the ``kind`` of their drawing), and its codes."""


_KERNELS: dict = {}
"""Kernels by the identities of the solver, basis and integrator they were built for."""


def kernel(mm, problem, solver):
    """A :class:`~endoik.solving.fused.Kernel` for ``problem`` and ``solver``, or ``None``
    where the fused loop does not solve them as the XLA program would (kept while the
    three objects live: a single solve then costs no more building)."""
    import weakref

    objects = (solver, problem.basis, problem.integrator, mm)
    key = tuple(id(o) for o in objects)
    hit = _KERNELS.get(key)
    if hit is not None and all(ref() is o for ref, o in zip(hit[0], objects, strict=True)):
        return hit[1]
    if len(_KERNELS) > 256:
        _KERNELS.clear()
    built = _build(mm, problem, solver)
    _KERNELS[key] = (tuple(weakref.ref(o) for o in objects), built)
    return built


def _build(mm, problem, solver):
    from ..inverses.right import Pseudoinverse
    from ..model.integrators import RK4
    from ..solving.fused import Kernel
    from ..solving.stepping import FixedStep
    from .basis import ManipulatorBasis
    from .integration import ArmIntegrator

    basis, integrator = problem.basis, problem.integrator
    if isinstance(integrator, ArmIntegrator):
        integrator = integrator.platform
    drawing = mm.platform.extras.get("drawing", {})
    if not (
        type(integrator) is RK4
        and isinstance(basis, ManipulatorBasis)
        and basis.n_joints == mm.n_joints
        and type(solver.inverse) is Pseudoinverse
        and type(solver.step_rule) is FixedStep
        and mm.task == "position"
        and not mm.platform_outputs
        and drawing.get("kind") in PLATFORMS
        and problem.q0.shape[-1] == mm.system.n_states
    ):
        return None
    P, dims, arm, Minv = _parts(mm, basis, integrator.steps)
    dims = dims.copy()
    dims[7] = solver.max_iter
    drawing = mm.platform.extras["drawing"]
    params = np.array(
        [basis.T, float(drawing.get("wheelbase", 1.0)), float(solver.step_rule.gamma),
         float(solver.tol), float(solver.singular_rcond), float(solver.divergence),
         float(integrator.refinement_gain)],
        dtype=np.float64,
    )  # fmt: skip
    from .fused_kernel import solve_batch

    def run(q0, target, lam, out):
        solve_batch(q0, target, lam, P, dims, params, arm, Minv, out)

    n, r = mm.system.n_states, len(mm.task_names)
    return Kernel(run, n, r, basis.size + r + n)


@functools.lru_cache(maxsize=32)
def _parts(mm, basis, steps: int):
    """The kernel's arrays for this manipulator, basis and step count."""
    drawing = mm.platform.extras["drawing"]
    model = PLATFORMS[drawing["kind"]]
    N = int(steps)
    t = np.arange(4 * N + 1) * (basis.T / (4 * N))
    P = np.ascontiguousarray(np.asarray(basis.platform.matrix(t), dtype=np.float64))
    arm = mm.arm
    c, h, bounded = mm._ranges
    origins = np.array([np.reshape(j.origin, (4, 4)) for j in arm.joints], dtype=np.float64)
    arm_arrays = (
        origins,
        np.reshape(np.asarray(arm.tip, dtype=np.float64), (4, 4)),
        np.asarray(mm.mount_matrix, dtype=np.float64),
        np.array([j.axis for j in arm.joints], dtype=np.float64),
        np.array([j.kind == "prismatic" for j in arm.joints]),
        np.asarray(c, dtype=np.float64),
        np.asarray(h, dtype=np.float64),
        np.asarray(bounded, dtype=np.bool_),
    )
    dims = np.array(
        [model, mm.platform.n_states, mm.platform.n_inputs, basis.platform_size, mm.n_joints,
         len(mm.task_names), N, 0],
        dtype=np.int64,
    )  # fmt: skip
    Minv = np.ascontiguousarray(np.linalg.inv(basis.gram()))
    return P, dims, arm_arrays, Minv
