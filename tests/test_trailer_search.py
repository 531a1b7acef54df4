"""The front end of the car with trailers: arcs that carry the trailers' headings (integrated
as the system does), a hybrid A* over ``(x, y, θ, θ1, …)`` that keeps every body clear and
the hitch within its bound, and ``trailer-bay`` planned without ``T``."""

from __future__ import annotations

import math
import time
import tomllib
from importlib import resources

import jax
import numpy as np
import pytest

import endoik as ek
from endoik.planning.collision import BodyChain, Collider, search_collider
from endoik.planning.region import search_box, search_pad, search_settings
from endoik.planning.scene import Scene
from endoik.planning.search import SearchSettings, _arc_states, search
from endoik.planning.vehicles import make_vehicle


def _vehicle(trailers=2):
    foot = {"length": 4.0, "width": 1.8, "rear_overhang": 0.8}
    foot["trailers"] = [{"length": 2.5, "width": 1.6, "rear_overhang": 0.8}] * trailers
    lengths = [3.0, 2.2][:trailers]
    return make_vehicle("car-trailer", {"wheelbase": 2.5, "hitch_length": lengths}, foot)


def _rk4(f, q, h, n):
    for _ in range(n):
        k1 = f(q)
        k2 = f(q + 0.5 * h * k1)
        k3 = f(q + 0.5 * h * k2)
        k4 = f(q + h * k3)
        q = q + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return q


@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_an_arc_carries_the_trailer_headings_the_system_integrates(direction):
    vehicle = _vehicle(2)
    chain = BodyChain(vehicle, ())
    L, kappa, length = 2.5, 0.25, 4.0
    state = np.array([1.0, -2.0, 0.3, 0.1, 0.5])  # x, y, θ, θ1, θ2
    s = np.array([[length / 2, length]])
    arc = _arc_states(state, [direction], [kappa], s, chain, SearchSettings().propagation_step)[0]

    # The system's own vector field at constant steering, driven so the rear axle travels
    # `direction` metres a second: v cos φ = direction.
    phi = math.atan(L * kappa)
    u = np.array([direction / math.cos(phi), 0.0])
    G = jax.jit(vehicle.system.vector_fields)

    def f(q):
        return np.asarray(G(q)) @ u

    q = np.array([1.0, -2.0, 0.3, phi, 0.1, 0.5])
    for k, t in enumerate((length / 2, length)):
        qt = _rk4(f, q, t / 400, 400)
        assert np.allclose(arc[k, :3], qt[:3], atol=1e-6)
        assert np.allclose(arc[k, 3:], qt[4:], atol=1e-4), (arc[k], qt)


def test_a_car_searches_over_its_pose_alone():
    car = make_vehicle("car", {}, {})
    assert car.pose_states == (0, 1, 2)
    assert isinstance(search_collider(car, (), 0.1), Collider)
    assert _vehicle(2).pose_states == (0, 1, 2, 4, 5)


def _simple_scene():
    return Scene.from_dict(
        {
            "name": "trailer-simple",
            "system": "car-trailer",
            "start": [0.0, 0.0, 0.0, 0.0, 0.0],
            "goal": [10.0, 4.0, 0.0, 0.0, 0.0],
            "parameters": {"wheelbase": 2.7, "hitch_length": 3.0},
            "footprint": {
                "length": 4.5,
                "width": 1.8,
                "rear_overhang": 1.0,
                "trailers": [{"length": 3.0, "width": 1.8, "rear_overhang": 1.0}],
            },
            "obstacles": [{"type": "box", "name": "block", "center": [5.0, -2.5], "size": [3, 2]}],
        }
    )


def test_the_search_keeps_the_hitch_bound_and_every_body_clear():
    scene = _simple_scene()
    vehicle = scene.vehicle
    S, kappa = search_settings(scene)
    box = search_box(scene, search_pad(scene, kappa))
    chain = search_collider(vehicle, scene.obstacles, S.margin, scene.bounds, S.derived_share)
    idx = list(vehicle.pose_states)
    until = time.perf_counter() + 20
    found = search(scene.start[idx], scene.goal[idx], chain, box, kappa, S, until)
    assert found.path is not None, found.end
    P = found.path.poses
    assert P.shape[1] == 4
    hitch = P[:, 2] - P[:, 3]
    lo, hi = scene.bounds["hitch1"]
    assert np.all((hitch >= lo) & (hitch <= hi))
    wrap = (P[-1, 3] - scene.goal[4] + math.pi) % (2 * math.pi) - math.pi
    assert abs(wrap) <= 0.3 + 1e-9
    exact = [Collider(b, scene.obstacles, 0.0) for b in vehicle.bodies]
    for row in P:
        q = chain.states(row)[0]
        for body, pose in zip(exact, np.asarray(vehicle.poses(q)), strict=True):
            assert body.free(pose[None])[0]


def _bay_without_T(tmp_path):
    text = resources.files("endoik.planning").joinpath("scenes", "trailer-bay.toml").read_text()
    data = tomllib.loads(text)
    assert "T" in data
    lines = [ln for ln in text.splitlines() if not ln.startswith("T = ")]
    path = tmp_path / "trailer-bay-free.toml"
    path.write_text("\n".join(lines) + "\n")
    return Scene.from_toml(path)


@pytest.mark.slow
def test_trailer_bay_without_T_is_planned_by_the_front_end(tmp_path):
    scene = _bay_without_T(tmp_path)
    assert scene.T is None and scene.vehicle.searchable
    result = ek.plan(scene)
    assert result.status == ek.Status.CONVERGED, result.message
    assert result.path is not None and result.path.poses.shape[1] == 4


@pytest.mark.slow
def test_two_trailers_side_step_without_T_is_planned_by_the_front_end():
    scene = Scene.from_dict(
        dict(
            system="car-trailer",
            start=[0.0] * 6,
            goal=[8.0, 3.0] + [0.0] * 4,
            parameters={"wheelbase": 2.3, "hitch_length": [3.1, 1.7]},
            footprint={"trailers": [{}, {"length": 2.0}]},
            obstacles=[{"type": "circle", "center": [3.0, 5.5], "radius": 1.0}],
        )
    )
    result = ek.plan(scene)
    assert result.status == ek.Status.CONVERGED, result.message
    assert result.method != "local" and result.path.poses.shape[1] == 5


def test_a_trailer_scene_with_T_goes_to_the_local_planner_first():
    """With a horizon given, the car with a trailer is planned as one smooth motion on that
    horizon (the local planner); the front end serves the scenes that plan cannot."""
    scene = Scene.from_toml(
        resources.files("endoik.planning").joinpath("scenes", "trailer-bay.toml")
    )
    assert scene.T is not None and scene.vehicle.local_first
    result = ek.plan(scene)
    assert result.method == "local" and result.status == ek.Status.CONVERGED, result.message
    assert result.T == pytest.approx(scene.T) and result.check.reversals <= 1
    assert not make_vehicle("car", {}, {}).local_first
