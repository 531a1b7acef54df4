"""Planning with an arm (endoik.planning.reach): placements, the plan, its checks, the CLI.

The tool and the footprint are recomputed here from the plan's JSON alone: the planar
arm's forward kinematics written out in NumPy, and the footprint's clearance by shapely.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import shapely
from helpers import run_cli
from hypothesis import given, settings
from hypothesis import strategies as st

from endoik.common.errors import InputError
from endoik.planning import load_scene, plan
from endoik.planning.reach import ReachScene, placements
from endoik.planning.scene import scene_from_dict
from endoik.planning.settings import PlannerSettings
from endoik.robots.manipulators import manipulator

SHELF = Path(__file__).resolve().parents[1] / "examples" / "shelf-reach.toml"

THREE_LINK = (0.5, 0.4, 0.3)
"""unicycle-3link's links (its mount 0.2 m ahead of the axle), as written in its docs."""


def planar_points(pose, joints, lengths=THREE_LINK, mount=0.2) -> np.ndarray:
    """The mount, joints and tool of a planar revolute chain on a platform at ``pose``
    (NumPy, written here), ``(p + 1, 2)``."""
    x, y, th = pose[:3]
    angle = th + np.cumsum(joints)
    steps = np.stack([np.asarray(lengths) * np.cos(angle), np.asarray(lengths) * np.sin(angle)])
    start = np.array([x + mount * np.cos(th), y + mount * np.sin(th)])
    return np.vstack([start, start + np.cumsum(steps.T, axis=0)])


def planar_tool(pose, joints, lengths=THREE_LINK, mount=0.2) -> np.ndarray:
    """The tool of :func:`planar_points`."""
    return planar_points(pose, joints, lengths, mount)[-1]


def clearance(obstacles: list, pose, radius: float) -> float:
    """The disc's distance to the scene's boxes (shapely), minus its radius."""
    disc = shapely.Point(pose[0], pose[1])
    gaps = []
    for o in obstacles:
        if o["type"] == "box":
            (cx, cy), (w, h) = o["center"], o["size"]
            gaps.append(shapely.box(cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2).distance(disc))
    return min(gaps) - radius


def _scene(goal, obstacles=(), **more) -> ReachScene:
    data = dict(system="unicycle-3link", start=[0.0, 0.0, 0.0], goal=list(goal), rest=True)
    return scene_from_dict(data | dict(obstacles=list(obstacles)) | more)


CRATE = dict(type="box", name="crate", center=[2.0, 0.5], size=[1.0, 1.0])


@settings(max_examples=10, deadline=None)
@given(x=st.floats(-4.0, 4.0), y=st.floats(-4.0, 4.0))
def test_every_placement_puts_the_tool_on_the_target_and_the_footprint_clear(x, y):
    reach = _scene([x, y], [CRATE])
    found = placements(reach, PlannerSettings())
    assert found, "a target in open floor has placements"
    mm = reach.manipulator
    for goal, z in found:
        joints = np.asarray(mm.joint_positions(z))
        np.testing.assert_allclose(planar_tool(goal, joints), [x, y], atol=1e-9)
        assert np.all(np.abs(joints) <= 2.8)
        assert clearance([CRATE], goal, 0.3) >= 0.02  # the scene's margin at least


def test_the_shelf_scene_is_planned_and_checked_independently():
    result = plan(load_scene(str(SHELF)))
    report = result.to_dict()
    assert report["status"] == "converged", report["message"]
    assert report["system"] == "unicycle-3link"
    arm = report["manipulator"]
    assert arm["check"]["holds"] and arm["check"]["limits_hold"]
    q = np.asarray(report["trajectory"]["q"])
    # the tool, from the JSON alone: the platform's last sample and the joints
    tool = planar_tool(q[-1], np.asarray(arm["joints"]))
    np.testing.assert_allclose(tool, arm["target"], atol=1e-6)
    # the joints make up for the platform's own goal error (re-solved at the checked state)
    assert report["error"] > 1e-8 and arm["check"]["error"] < 1e-8
    # the footprint keeps clear of the boxes at every sample
    import tomllib

    obstacles = tomllib.loads(SHELF.read_text())["obstacles"]
    gaps = [clearance(obstacles, p, 0.3) for p in q[:: max(1, len(q) // 400)]]
    assert min(gaps) > 0.0


def test_a_car_carrying_an_arm_reaches_past_a_crate():
    reach = scene_from_dict(
        dict(
            system="car-2link",
            start=[0.0, 0.0, 0.0, 0.0],
            goal=[6.0, 3.0],
            rest=True,
            obstacles=[CRATE, dict(type="box", name="shelf", center=[6.0, 3.6], size=[2.0, 0.6])],
        )
    )
    assert reach.scene.vehicle.describe()["model"] == "car"
    result = plan(reach)
    assert result.success, result.message
    assert result.reach.check.holds
    x = result.reach.joints
    qT = result.check.q[-1]
    tool = planar_tool(qT, x, lengths=(0.6, 0.4), mount=0.8)
    np.testing.assert_allclose(tool, [6.0, 3.0], atol=1e-6)


def test_a_target_no_placement_reaches_is_not_reached_and_no_claim_about_the_world():
    wall = dict(type="box", name="block", center=[6.0, 0.0], size=[6.0, 6.0])
    result = plan(_scene([6.0, 0.0], [wall]))
    assert result.status.label == "not_reached"
    assert "no placement" in result.message and "not a proof" in result.message
    assert result.to_dict()["manipulator"]["placements_found"] == 0


def test_bad_manipulator_scenes_name_the_key():
    with pytest.raises(InputError, match="goal"):
        _scene([1.0, 2.0, 3.0])
    with pytest.raises(InputError, match="parameters"):
        _scene([1.0, 2.0], parameters=dict(wheelbase=2.0))
    with pytest.raises(InputError, match="footprint.length"):
        _scene([1.0, 2.0], footprint=dict(length=2.0))
    with pytest.raises(InputError, match="start"):
        scene_from_dict(dict(system="unicycle-3link", start=[0.0, 0.0], goal=[1.0, 1.0]))


def test_a_manipulator_on_another_platform_is_refused_for_planning(tmp_path):
    (tmp_path / "mm.toml").write_text(
        'platform = "chained-3"\n[arm]\ntype = "planar"\nlengths = [0.5, 0.4]\n'
    )
    with pytest.raises(InputError, match="unicycle or a car"):
        scene_from_dict(
            dict(system="mm.toml", start=[0.0, 0.0, 0.0], goal=[1.0, 1.0]), folder=tmp_path
        )


def test_cli_plans_the_shelf_scene_and_draws_the_arm(tmp_path, capsys):
    png = tmp_path / "reach.png"
    code, out, _ = run_cli(["plan", str(SHELF), "--json", "--plot", str(png)], capsys)
    report = json.loads(out)
    assert code == 0 and report["manipulator"]["check"]["holds"]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    bad = tmp_path / "bad.toml"
    bad.write_text(SHELF.read_text().replace("goal = [4.2, 2.9]", "goal = [4.2]"))
    code, _, err = run_cli(["plan", str(bad)], capsys)
    assert code == 2 and err.count("\n") == 1 and "goal" in err


def test_the_placements_solve_for_every_builtin_planar_manipulator():
    arms = {"unicycle-3link": (THREE_LINK, 0.2), "car-2link": ((0.6, 0.4), 0.8)}
    for name, (lengths, mount) in arms.items():
        n = manipulator(name).platform.n_states
        reach = scene_from_dict(
            dict(system=name, start=[0.0] * n, goal=[3.0, -2.0], obstacles=[CRATE])
        )
        found = placements(reach, PlannerSettings())
        assert len(found) >= 3
        for goal, z in found:
            joints = np.asarray(reach.manipulator.joint_positions(z))
            tool = planar_tool(goal, joints, lengths, mount)
            np.testing.assert_allclose(tool, [3.0, -2.0], atol=1e-9)


def _six(goal, obstacles, **more) -> ReachScene:
    """A scene of the unicycle carrying the URDF arm, from rest at the origin."""
    data = dict(system="unicycle-6dof", start=[0.0, 0.0, 0.0], goal=goal, rest=True)
    return scene_from_dict(data | dict(obstacles=obstacles) | more)


def test_a_spatial_arm_from_urdf_reaches_a_shelf_point_in_3d():
    shelf = dict(type="box", name="shelf", center=[3.0, 2.4], size=[1.6, 0.5])
    reach = _six([3.0, 2.0, 0.9], [CRATE, shelf])
    result = plan(reach)
    assert result.success, result.message
    check = result.reach.check  # the tool by pinocchio from the URDF file itself
    assert check.holds and check.error < 1e-6
    np.testing.assert_allclose(check.tool_position, [3.0, 2.0, 0.9], atol=1e-6)
    # two re-integrations of the platform (the plan's check, the tool's check) agree
    np.testing.assert_allclose(check.platform_final, result.check.q[-1], atol=1e-6)


def test_a_time_limit_spent_on_the_placements_ends_the_plan_as_time_limit(monkeypatch):
    import time
    from dataclasses import replace

    from endoik.planning import reach as module

    found = module.placements

    def slow(*args):  # the placements, then more than the whole time limit
        out = found(*args)
        time.sleep(0.15)
        return out

    monkeypatch.setattr(module, "placements", slow)
    reach = _scene([3.0, 1.0], [CRATE])
    result = plan(reach, replace(PlannerSettings(), time_limit=0.1))
    assert result.status.label == "time_limit"
    assert result.to_dict()["manipulator"]["placements_tried"] == 0


# -- the arm's links against a floor, walls and boxes ------------------------------------


def _box_distance(p, center, half):
    """The signed distance of points ``p (..., 3)`` from an axis-aligned box (exact)."""
    over = np.abs(p - center) - half
    return np.linalg.norm(np.maximum(over, 0.0), axis=-1) + np.minimum(over.max(-1), 0.0)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_the_links_clearance_is_a_lower_bound_and_exact_for_half_spaces(seed):
    from endoik.manipulators.links import SAMPLES, ArmObstacle, clearance

    rng = np.random.default_rng(seed)
    points = rng.uniform(-1.0, 1.0, size=(1, 4, 3))
    radius = float(rng.uniform(0.0, 0.2))
    box = ArmObstacle.from_entry(
        dict(type="box", center=rng.uniform(-1, 1, 3).tolist(),
             size=rng.uniform(0.1, 1.0, 3).tolist()), "b")  # fmt: skip
    n = rng.normal(size=3)
    wall = ArmObstacle.from_entry(dict(type="halfplane", normal=n.tolist(), offset=0.3), "w")
    # brute force: 4001 points a link
    a, b = points[0, :-1], points[0, 1:]
    s = np.linspace(0.0, 1.0, 4001)[None, :, None]
    dense = a[:, None] + s * (b - a)[:, None]
    true_box = _box_distance(dense, np.asarray(box.first), np.asarray(box.second)).min() - radius
    got, _ = clearance(points, radius, [box])
    spacing = np.linalg.norm(b - a, axis=-1).max() / (SAMPLES - 1)
    assert got[0] <= true_box + 1e-12
    assert got[0] >= true_box - spacing / 2 - 1e-6
    unit = n / np.linalg.norm(n)
    true_wall = (dense @ unit - 0.3 / np.linalg.norm(n)).min() - radius
    got, _ = clearance(points, radius, [wall])
    np.testing.assert_allclose(got[0], true_wall, atol=1e-12)


def test_the_checks_arm_points_equal_the_solvers_kinematics():
    from endoik.manipulators.links import arm_points

    rng = np.random.default_rng(1)
    for name in ("unicycle-3link", "car-2link", "unicycle-6dof"):
        mm = manipulator(name)
        q = rng.normal(size=(5, mm.platform.n_states))
        x = rng.uniform(-1.0, 1.0, size=(5, mm.n_joints))
        ours = arm_points(mm, q, x)
        for k in range(5):
            np.testing.assert_allclose(ours[k], np.asarray(mm.arm_points(q[k], x[k])), atol=1e-12)


def test_a_lamp_in_the_arms_way_moves_the_placement_and_the_links_keep_clear():
    import tomllib

    data = tomllib.loads(SHELF.read_text())
    lamp = dict(type="box", name="lamp", center=[3.9, 2.14], size=[0.1, 0.1])
    plain = placements(scene_from_dict(data), PlannerSettings())
    reach = scene_from_dict(data | dict(arm_obstacles=[lamp], arm_radius=0.05))
    moved = placements(reach, PlannerSettings())
    assert not np.allclose(plain[0][0], moved[0][0])  # the lamp is on the first one's arm
    result = plan(reach)
    report = result.to_dict()
    assert report["status"] == "converged", report["message"]
    assert report["manipulator"]["arm_check"]["holds"]
    # re-checked with shapely: every link, widened by the radius, misses the lamp
    mm = reach.manipulator
    t = np.asarray(report["trajectory"]["t"])
    q = np.asarray(report["trajectory"]["q"])
    rest, x = mm.posture, np.asarray(report["manipulator"]["joints"])
    box = shapely.box(3.85, 2.09, 3.95, 2.19)
    for k in range(0, len(t), 5):
        joints = rest + t[k] / t[-1] * (x - rest)
        links = shapely.LineString(planar_points(q[k], joints))
        assert links.distance(box) >= 0.05 - 1e-9


def test_a_floor_keeps_the_urdf_arm_above_it():
    floor = dict(type="halfplane", name="floor", normal=[0, 0, 1], offset=0.0)
    reach = _six([3.0, 2.0, 0.15], [CRATE], arm_obstacles=[floor], arm_radius=0.04)
    result = plan(reach)
    assert result.success, result.message
    assert result.reach.arm_check["holds"] and result.reach.arm_check["worst"] == "floor"
    mm = reach.manipulator
    c = result.check
    joints = result.reach.joints_at(c.t, result.T)
    lowest = min(
        float(np.min(np.asarray(mm.arm_points(c.q[k], joints[k]))[:, 2]))
        for k in range(0, len(c.t), 10)
    )
    assert lowest >= 0.04 - 1e-9


def test_arm_obstacles_belong_to_a_vehicle_with_an_arm():
    wall = dict(type="halfplane", normal=[1, 0, 0], offset=0.0)
    with pytest.raises(InputError, match="arm_obstacles"):
        scene_from_dict(
            dict(system="car", start=[0, 0, 0, 0], goal=[5, 0, 0, 0], arm_obstacles=[wall])
        )
    with pytest.raises(InputError, match=r"arm_obstacles\[0\]\.type"):
        _scene([1.0, 1.0], arm_obstacles=[dict(type="cone")])
    with pytest.raises(InputError, match=r"arm_obstacles\[0\]\.normal"):
        _scene([1.0, 1.0], arm_obstacles=[dict(type="halfplane", normal=[0, 0], offset=1.0)])
    with pytest.raises(InputError, match="arm_radius"):
        _scene([1.0, 1.0], arm_radius=-1.0)
