"""What a plan asks of its driver (``planning.effort``) and the smoothing that lowers it.

* the effort of inputs given in closed form: ``∫ (b sin 2πt/T)² dt = b² T / 2``, the
  sign changes of a sine, the parts between changes of gear, the floor below which a
  value is zero;
* the smoothing's least-squares rows (``Constraints.effort_rows``): their squared norm
  against the basis's Gram matrix (the sine functions are orthogonal, ``∫ φ² = Δ/2``)
  and against the speed's derivative on a grid twenty times finer;
* a built-in plan smoothed and not: both converged, the smoothed one with no more
  steering effort and no longer path, and the JSON's ``effort`` the measure of its
  checked trajectory.
"""

from __future__ import annotations

import numpy as np
import pytest

import endoik as ek
from endoik.common.errors import InputError
from endoik.model.bases import SegmentBasis
from endoik.planning.effort import effort, parts, plan_effort, sign_changes
from endoik.planning.local import constraints_of, make_problem
from endoik.planning.scene import load_scene
from endoik.planning.settings import PlannerSettings


def test_steering_effort_of_a_sine_is_b_squared_t_over_two():
    T, b = 4.0, 0.7
    t = np.linspace(0.0, T, 4001)
    u = np.stack([np.ones_like(t), b * np.sin(2 * np.pi * t / T)], axis=1)
    e = effort(t, u, {"w": (-1.0, 1.0)}, ("v", "w"))
    assert e.steering == pytest.approx(b * b * T / 2, rel=1e-6)
    assert e.acceleration == pytest.approx(0.0, abs=1e-12)
    assert e.sign_changes == (1,)  # one forward part; the sine changes sign once inside


def test_acceleration_effort_of_a_sine_speed():
    T, c = 3.0, 0.5
    t = np.linspace(0.0, T, 6001)
    v = 1.0 + c * np.sin(2 * np.pi * t / T)
    e = effort(t, np.stack([v, np.zeros_like(t)], axis=1))
    # ∫ (c ω cos ωt)² dt over one period = c² ω² T / 2
    assert e.acceleration == pytest.approx(c * c * (2 * np.pi / T) ** 2 * T / 2, rel=1e-5)
    assert e.steering == 0.0 and e.sign_changes == (0,)


def test_parts_split_at_each_change_of_gear():
    t = np.linspace(0.0, 3.0, 301)
    v = np.sin(np.pi * t)  # forward, reverse, forward
    pieces = parts(v)
    assert len(pieces) == 3
    for p in pieces:
        s = np.sign(v[p][np.abs(v[p]) > 1e-9])
        assert np.all(s == s[0])
    w = np.sin(2 * np.pi * t)  # changes sign once in each part
    e = effort(t, np.stack([v, w], axis=1), {"w": (-1.0, 1.0)}, ("v", "w"))
    assert e.sign_changes == (1, 1, 1)
    assert e.most_sign_changes == 1


def test_values_under_the_floor_are_zero():
    x = np.array([1.0, 0.004, -0.004, 0.003, 1.0, -1.0])
    assert sign_changes(x, 0.01) == 1
    assert sign_changes(x, 0.0) == 3  # + + - + + -


def test_effort_refuses_inputs_of_another_length():
    with pytest.raises(ValueError, match="u must be"):
        effort(np.zeros(3), np.zeros((4, 2)))


@pytest.mark.parametrize("bad", [(1.0, 2.0), (1.0, -1.0, 0.0), (1.0, float("nan"), 0.0)])
def test_smooth_weights_are_checked(bad):
    with pytest.raises(InputError, match="refine.smooth"):
        PlannerSettings().with_overrides({"refine.smooth": list(bad)})


def test_effort_rows_square_to_the_effort():
    scene = load_scene("parallel-parking")
    basis = SegmentBasis((2.0, 3.0), (3, 4))
    problem = make_problem(scene, basis, steps=200)
    cons = constraints_of(scene)
    lam = np.random.default_rng(0).normal(size=basis.size)
    G = basis.gram()
    M = np.asarray(basis.matrix(np.array([0.3, 1.1, 2.6, 4.2])))  # (4, inputs, p)
    steer = np.any(M[:, 1:, :] != 0, axis=(0, 1))  # the steering input's coefficients
    drive = np.any(M[:, 0, :] != 0, axis=0)
    assert not np.any(steer & drive) and np.all(steer | drive)

    def norm2(weights):
        rows = np.asarray(cons.effort_rows(problem, lam, weights))
        return float(rows @ rows)

    ls, lv = np.where(steer, lam, 0.0), np.where(drive, lam, 0.0)
    assert norm2((1.0, 0.0, 0.0)) == pytest.approx(ls @ G @ ls, rel=1e-3)
    assert norm2((0.0, 0.0, 1.0)) == pytest.approx(lv @ G @ lv, rel=1e-3)
    fine = np.linspace(0.0, basis.T, 20 * 4 * 200 + 1)
    v = np.asarray(basis.matrix(fine) @ lam)[:, 0]
    a = np.gradient(v, fine)
    assert norm2((0.0, 1.0, 0.0)) == pytest.approx(np.trapezoid(a * a, fine), rel=1e-2)


def test_smoothing_lowers_the_steering_effort_without_lengthening_the_path():
    scene = load_scene("parallel-parking")
    rough = ek.plan(scene)  # the smoothing is off by default
    on = {"refine.smooth": [1e-3, 1e-4, 5e-4]}
    smooth = ek.plan(scene, settings=PlannerSettings().with_overrides(on))
    assert rough.success and smooth.success
    e0, e1 = plan_effort(rough), plan_effort(smooth)
    assert e1.steering < e0.steering
    assert smooth.check.path_length <= 1.01 * rough.check.path_length + 1e-9
    out = smooth.to_dict(samples=False)["effort"]
    assert out["steering"] == pytest.approx(e1.steering)
    assert out["sign_changes"] == list(e1.sign_changes)
