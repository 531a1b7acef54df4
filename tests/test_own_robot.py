"""A robot of one's own: a system file (TOML or Python) with a footprint on named states,
planned among obstacles and checked by the independent checker's own model of it."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

import endoik as ek
from endoik.common.errors import InputError
from endoik.planning.checker import vehicle_of
from endoik.planning.scene import builtin_text, scene_from_dict
from endoik.planning.vehicles import SystemVehicle

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


def _scene(system: str, **extra) -> dict:
    return {
        "system": system,
        "start": [0.0, 0.0, 0.0],
        "goal": [2.0, 0.5, 0.0],
        "T": 8.0,
        "footprint": {"length": 0.6, "width": 0.5, "rear_overhang": 0.3},
        "bounds": {"omega_left": [-10.0, 10.0], "omega_right": [-10.0, 10.0]},
    } | extra


@pytest.mark.parametrize("name", ["differential_drive.toml", "differential_drive.py"])
def test_the_checkers_own_model_is_the_system_file(name):
    """The checker's model (SymPy from the TOML file's text, or the Python file's G in
    NumPy) equals the planner's compiled system, and both are the differential drive's
    closed form ``r(ωL + ωR)/2 (cos θ, sin θ)``, ``θ' = r(ωR − ωL)/b``."""
    inputs = ("wl", "wr") if name.endswith(".toml") else ("omega_left", "omega_right")
    data = _scene(str(EXAMPLES / name), bounds={k: [-10.0, 10.0] for k in inputs})
    scene = scene_from_dict(data)
    assert isinstance(scene.vehicle, SystemVehicle)
    model = vehicle_of(scene.vehicle.describe()).model
    r, b = 0.1, 0.5
    rng = np.random.default_rng(3)
    for q in rng.uniform(-4.0, 4.0, size=(10, 3)):
        c, s = math.cos(q[2]), math.sin(q[2])
        exact = np.array([[r / 2 * c, r / 2 * c], [r / 2 * s, r / 2 * s], [-r / b, r / b]])
        np.testing.assert_allclose(model.fields(q), exact, atol=1e-14)
        np.testing.assert_allclose(np.asarray(scene.vehicle.system.vector_fields(q)), exact)


def test_the_doorway_is_searched_planned_and_checked_without_a_horizon():
    scene = ek.Scene.from_toml("doorway")
    assert isinstance(scene.vehicle, SystemVehicle) and scene.vehicle.source is not None
    assert scene.T is None and scene.vehicle.searchable  # a differential drive drives arcs
    result = ek.plan(scene)
    assert result.status == ek.Status.CONVERGED, result.message
    assert result.path is not None and result.T > 0  # the front end's path, the shortest T
    c = result.check
    assert c.goal_error < scene.tol and c.min_clearance > 0.0
    assert c.max_violation["swept_collision"] == 0.0
    wheels = np.abs(c.u).max(axis=0)
    assert np.all(wheels <= 10.0 + 1e-6)  # the wheel-speed bounds, by the system's own names
    end = c.q[-1]
    assert abs(end[0] - 3.4) < 1e-3 and abs(end[1] - 1.4) < 1e-3  # beyond the door, in the corner
    assert np.any(c.q[:, 0] > 2.05) and np.all(np.abs(c.q[c.q[:, 0] > 1.9, 1]) < 2.0)


def test_a_scene_names_a_system_file_beside_it(tmp_path):
    (tmp_path / "robot.toml").write_text((EXAMPLES / "differential_drive.toml").read_text())
    text = builtin_text("doorway").replace('"systems/differential_drive.toml"', '"robot.toml"')
    (tmp_path / "scene.toml").write_text(text)
    scene = ek.Scene.from_toml(str(tmp_path / "scene.toml"))
    assert scene.vehicle.system.name == "differential-drive"


@pytest.mark.parametrize(
    "extra, key",
    [
        ({"pose": ["x", "y", "psi"]}, "pose"),
        ({"pose": ["y", "x", "theta"]}, "pose"),
        ({"parameters": {"r": 0.2}}, "parameters"),
        ({"system": "no-such-file.toml"}, "system"),
        ({"bounds": {"v": [-1.0, 1.0]}}, "bounds.v"),
    ],
)
def test_a_bad_robot_scene_names_the_key(extra, key):
    data = _scene(str(EXAMPLES / "differential_drive.toml"), bounds={"wl": [-10.0, 10.0]})
    with pytest.raises(InputError) as info:
        scene_from_dict(data | extra)
    assert info.value.argument.startswith(key), info.value


def test_a_built_in_vehicle_takes_no_pose():
    data = tomllib.loads(builtin_text("bay-parking")) | {"pose": ["x", "y", "theta"]}
    with pytest.raises(InputError) as info:
        scene_from_dict(data)
    assert info.value.argument == "pose"


def test_a_system_that_cannot_turn_on_the_spot_is_not_searched(tmp_path):
    """A cart that only rolls straight (one input) drives no arc: no search, and without
    ``T`` the local planner asks for one."""
    (tmp_path / "cart.toml").write_text(
        'states = ["x", "y", "theta"]\ninputs = ["v"]\nG = [["cos(theta)"], ["sin(theta)"], [0]]\n'
    )
    data = _scene(str(tmp_path / "cart.toml"), bounds={"v": [-1.0, 1.0]}) | {"goal": [2, 0, 0]}
    del data["T"]
    scene = scene_from_dict(data)
    assert not scene.vehicle.searchable
    with pytest.raises(InputError) as info:
        ek.plan(scene)
    assert info.value.argument == "T"
    assert scene_from_dict(
        _scene(str(EXAMPLES / "differential_drive.toml"), bounds={})
    ).vehicle.searchable
