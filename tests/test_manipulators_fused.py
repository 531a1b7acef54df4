"""The fused CPU loop of a mobile manipulator (endoik.manipulators.fused) against XLA's.

The same iteration, two implementations: the numba loop and the XLA program of
``endoik.solving.loop.run``.  They must agree on every status, iteration and evaluation
count, and on every number to round-off, for each built-in manipulator, one run or a batch.
"""

from __future__ import annotations

import numpy as np
import pytest

import endoik as ek
from endoik.model import kinematics
from endoik.model.integrators import RK4
from endoik.robots.manipulators import manipulator
from endoik.solving import fused

NAMES = ("unicycle-3link", "car-2link", "unicycle-6dof")


def _solvers(**options):
    common = dict(tol=1e-6, max_iter=60, record=False) | options
    return (
        ek.JacobianIK(ek.Pseudoinverse(), **common),
        ek.JacobianIK(ek.Pseudoinverse(), fused=False, **common),
    )


def _reachable(mm, basis, count, seed, steps):
    """Targets that configurations near λ0 reach (so that most runs converge)."""
    rng = np.random.default_rng(seed)
    lam0 = mm.initial_configuration(basis)
    lams = lam0 + rng.normal(scale=0.5, size=(count, basis.size))
    q0 = np.zeros(mm.platform.n_states)
    one = mm.problem(q0, mm.end_effector(q0, mm.posture), basis, RK4(steps))
    targets = np.array([kinematics.endpoint(one, lam) for lam in lams])
    return one, lam0, targets


def _agree(a, b):
    """Equal statuses and counts everywhere; equal numbers to round-off on converged runs
    (a run that does not converge, tens of iterations far from any solution, amplifies
    the round-off of the two programs' different orders of summation)."""
    np.testing.assert_array_equal(a.status_code, b.status_code)
    np.testing.assert_array_equal(a.iterations, b.iterations)
    np.testing.assert_array_equal(a.function_evaluations, b.function_evaluations)
    ok = np.asarray(b.success)
    if not ok.any():
        return
    pick = (lambda x: np.asarray(x)[ok]) if ok.ndim else np.asarray
    scale = max(1.0, float(np.max(np.abs(pick(b.lam)))))
    np.testing.assert_allclose(pick(a.lam), pick(b.lam), rtol=0, atol=1e-9 * scale)
    for name in ("error", "verified_error", "integration_error"):
        x, y = pick(getattr(a, name)), pick(getattr(b, name))
        np.testing.assert_allclose(x, y, rtol=1e-6, atol=1e-12)
    for name in ("measure", "min_rcond", "min_measure"):
        x, y = pick(getattr(a, name)), pick(getattr(b, name))
        np.testing.assert_allclose(x, y, rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(pick(a.endpoint), pick(b.endpoint), rtol=0, atol=1e-10)
    np.testing.assert_allclose(pick(a.states), pick(b.states), rtol=0, atol=1e-9 * scale)


@pytest.mark.parametrize("name", NAMES)
def test_the_fused_loop_is_the_xla_loop(name):
    mm = manipulator(name)
    basis = mm.basis()
    one, lam0, targets = _reachable(mm, basis, 24, seed=3, steps=40)
    fast, slow = _solvers()
    assert fused.kernel_parts(one, fast) is not None
    for y in targets[:4]:  # one run at a time
        _agree(ek.solve(one.replace(target=y), fast, lam0),
               ek.solve(one.replace(target=y), slow, lam0))  # fmt: skip
    batch = mm.problem(np.zeros(mm.platform.n_states), targets, basis, RK4(40))
    a, b = ek.solve(batch, fast, lam0), ek.solve(batch, slow, lam0)
    _agree(a, b)
    assert np.any(a.success)


def test_the_other_statuses_agree_too():
    mm = manipulator("unicycle-3link")
    basis = mm.basis()
    one, lam0, targets = _reachable(mm, basis, 12, seed=5, steps=40)
    far = targets.copy()
    far[:4] *= 40.0  # beyond the arm's and the step's reach: the iteration limit, or worse
    batch = mm.problem(np.zeros(3), far, basis, RK4(40))
    for options in (dict(max_iter=3), dict(divergence=1.5), dict(gamma=0.3)):
        a, b = (ek.solve(batch, s, lam0) for s in _solvers(**options))
        _agree(a, b)
    statuses = {int(s) for s in ek.solve(batch, _solvers(max_iter=3)[0], lam0).status_code}
    assert int(ek.Status.MAX_ITERATIONS) in statuses
    assert ek.solve(batch, _solvers()[0], lam0).success.any()


def test_a_coarse_integration_is_refined_as_in_xla():
    """Three RK4 steps leave the check's error above tol: ``inaccurate``, then refined."""
    mm = manipulator("unicycle-3link")
    basis = mm.basis()
    one, lam0, targets = _reachable(mm, basis, 6, seed=7, steps=3)
    fast, slow = _solvers(refinements=2)
    batch = mm.problem(np.zeros(3), targets, basis, RK4(3))
    a, b = ek.solve(batch, fast, lam0), ek.solve(batch, slow, lam0)
    _agree(a, b)
    np.testing.assert_array_equal(a.refinements, b.refinements)
    assert np.any(a.refinements > 0)
    one_a = ek.solve(one.replace(target=targets[0]), fast, lam0)
    one_b = ek.solve(one.replace(target=targets[0]), slow, lam0)
    _agree(one_a, one_b)
    assert int(one_a.refinements) == int(one_b.refinements)


def test_the_fused_loop_is_used_only_where_it_is_the_same_iteration():
    mm = manipulator("unicycle-3link")
    basis = mm.basis()
    one = mm.problem(np.zeros(3), [1.0, 1.0], basis, RK4(20))
    fast, _ = _solvers()
    assert fused.kernel_parts(one, fast) is not None
    recorded = ek.JacobianIK(ek.Pseudoinverse(), tol=1e-6, record=True)
    damped = ek.JacobianIK(ek.DampedPseudoinverse(1e-3), tol=1e-6, record=False)
    assert fused.kernel_parts(one, recorded) is None
    assert fused.kernel_parts(one, damped) is None
    pose = ek.MobileManipulator(mm.platform, mm.arm, mm.mount, task="pose")
    posed = pose.problem(np.zeros(3), [1.0, 1.0, 0.3], pose.basis(), RK4(20))
    assert fused.kernel_parts(posed, fast) is None
    from endoik.model.integrators import Adaptive

    adaptive = mm.problem(np.zeros(3), [1.0, 1.0], basis, Adaptive())
    assert fused.kernel_parts(adaptive, fast) is None
