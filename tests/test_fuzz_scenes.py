"""A fuzzer of scene files and of the public constructors.

Random TOML trees (valid and invalid keys, extreme numbers, wrong types, deep
nesting) and random constructor arguments.  The invariant: each input ends
quickly, in a typed :class:`InputError` that names an argument, or in an object
that was checked; a scene that is accepted and planned ends with a status that
the independent checker confirms.  Derandomized in CI (``make test``); at random,
with many more examples, under ``make fuzz``.
"""

from __future__ import annotations

import time
import tomllib
from pathlib import Path

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from test_scenes import check_plan_independently

import endoik as ek
from endoik.common.errors import InputError
from endoik.planning.reach import ReachScene
from endoik.planning.scene import OPTIONAL, REQUIRED, scene_from_dict

SECONDS = 5.0
"""Time an accepted or refused input may take, planning excluded."""

numbers = st.one_of(
    st.integers(min_value=-(10**30), max_value=10**30),
    st.sampled_from([0, 1, -1, 2**63 - 1, 10**400, 5e-324, 1e308, -1e308]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=-50, max_value=50),
)
OWN = str(Path(__file__).resolve().parents[1] / "examples" / "differential_drive.toml")
"""A system file of one's own: a scene may name it instead of a built-in vehicle."""

leaves = st.one_of(numbers, st.booleans(), st.text(max_size=12))
trees = st.recursive(
    leaves,
    lambda inner: st.one_of(
        st.lists(inner, max_size=5), st.dictionaries(st.text(max_size=8), inner, max_size=4)
    ),
    max_leaves=30,
)
states = st.lists(st.floats(min_value=-30, max_value=30), min_size=3, max_size=5)
obstacle = st.one_of(
    st.fixed_dictionaries(
        {"type": st.just("circle"), "center": st.lists(numbers, min_size=2, max_size=2)},
        optional={"radius": numbers},
    ),
    st.fixed_dictionaries(
        {"type": st.just("box"), "center": states, "size": st.lists(numbers, max_size=3)},
        optional={"angle": numbers},
    ),
    st.fixed_dictionaries(
        {"type": st.just("polygon"), "points": st.lists(st.lists(numbers, max_size=3), max_size=6)}
    ),
    st.fixed_dictionaries(
        {"type": st.sampled_from(["halfplane", "wall"]), "normal": st.lists(numbers, max_size=3)},
        optional={"offset": numbers},
    ),
    trees,
)
arm_obstacle = st.one_of(
    st.fixed_dictionaries(
        {"type": st.sampled_from(["halfplane", "box", "cone"])},
        optional={
            "normal": st.lists(numbers, max_size=4),
            "offset": numbers,
            "center": st.lists(numbers, max_size=4),
            "size": st.lists(numbers, max_size=4),
            "name": leaves,
        },
    ),
    trees,
)
scene_values = {
    "system": st.sampled_from(
        ["car", "unicycle", "car-trailer", "boat", 3, OWN, OWN + "x", "unicycle-3link", "car-2link"]
    ),  # fmt: skip
    "arm_radius": numbers,
    "arm_obstacles": st.one_of(st.lists(arm_obstacle, max_size=3), trees),
    "pose": st.one_of(
        st.lists(st.sampled_from(["x", "y", "theta", "phi", "z"]), max_size=4), trees
    ),
    "start": st.one_of(states, trees),
    "goal": st.one_of(states, trees),
    "T": numbers,
    "tol": numbers,
    "margin": numbers,
    "rest": st.one_of(st.booleans(), leaves),
    "drop_overlapping": st.one_of(st.booleans(), leaves),
    "harmonics": st.one_of(st.lists(numbers, max_size=3), trees),
    "steps": numbers,
    "weight": numbers,
    "starts": numbers,
    "name": st.text(max_size=30),
    "description": st.text(max_size=30),
    "lam0": st.lists(numbers, max_size=4),
    "parameters": st.dictionaries(st.sampled_from(["wheelbase", "hitch_length", "mass"]), numbers),
    "footprint": st.dictionaries(
        st.sampled_from(["length", "width", "rear_overhang", "radius", "trailers"]), leaves
    ),
    "bounds": st.dictionaries(
        st.sampled_from(["v", "w", "phi", "a", "rear_speed", "x", "hitch1", "speed"]),
        st.lists(numbers, max_size=3),
    ),
    "obstacles": st.one_of(st.lists(obstacle, max_size=4), trees),
    "planner": st.one_of(
        st.dictionaries(
            st.sampled_from(["weight", "time_limit", "local", "seed", "search", "speed"]),
            st.one_of(
                numbers,
                st.dictionaries(
                    st.sampled_from(["steps", "harmonics", "nominal_speed", "resolution"]),
                    st.one_of(numbers, st.lists(numbers, max_size=3)),
                ),
            ),
        ),
        trees,
    ),
}


@st.composite
def scene_tables(draw):
    keys = draw(st.sets(st.sampled_from(REQUIRED + OPTIONAL), max_size=10))
    keys |= set(draw(st.sets(st.sampled_from(REQUIRED), min_size=2)))
    table = {k: draw(scene_values[k]) for k in keys}
    if draw(st.booleans()):
        table[draw(st.text(min_size=1, max_size=8))] = draw(leaves)
    return table


def _ends_in_a_named_error_or_a_scene(table):
    t0 = time.perf_counter()
    try:
        scene = scene_from_dict(table)
    except InputError as exc:
        assert exc.argument, exc
        scene = None
    assert time.perf_counter() - t0 < SECONDS
    return scene


@settings(max_examples=150)
@given(scene_tables())
def test_random_scene_tables_end_in_a_named_error_or_a_checked_scene(table):
    scene = _ends_in_a_named_error_or_a_scene(table)
    if scene is not None:
        if isinstance(scene, ReachScene):  # a vehicle with an arm: the platform's scene
            assert np.all(np.isfinite(scene.target))
            assert all(np.all(np.isfinite(o.first)) for o in scene.arm_obstacles)
            scene = scene.scene
        assert np.all(np.isfinite(scene.start)) and np.all(np.isfinite(scene.goal))
        for lo, hi in scene.bounds.values():
            assert lo <= hi


@settings(max_examples=60)
@given(trees)
def test_random_trees_as_a_whole_scene_are_refused_by_name(tree):
    _ends_in_a_named_error_or_a_scene(tree)


@settings(max_examples=30)
@given(st.integers(min_value=1, max_value=400), st.sampled_from(["[", "{a = ", "[[", "x = ["]))
def test_nested_toml_texts_parse_or_are_refused(depth, opening):
    text = "x = " + opening * depth
    try:
        data = tomllib.loads(text)
    except (tomllib.TOMLDecodeError, RecursionError):
        return
    _ends_in_a_named_error_or_a_scene(data)


@settings(max_examples=6)
@given(
    st.floats(min_value=-4, max_value=4),
    st.floats(min_value=-2, max_value=2),
    st.floats(min_value=-3.1, max_value=3.1),
    st.lists(st.tuples(st.floats(3, 14), st.floats(-4, 4), st.floats(0.2, 1.5)), max_size=3),
)
def test_accepted_scenes_end_in_a_status_the_checker_confirms(x, y, heading, circles):
    table = {
        "system": "car",
        "start": [0.0, 0.0, 0.0, 0.0],
        "goal": [10.0 + x, y, heading, 0.0],
        "footprint": {"length": 3.0, "width": 1.5, "rear_overhang": 0.6},
        "parameters": {"wheelbase": 2.0},
        "obstacles": [{"type": "circle", "center": [cx, cy], "radius": r} for cx, cy, r in circles],
    }
    scene = _ends_in_a_named_error_or_a_scene(table)
    if scene is None:  # a start or goal on an obstacle
        return
    result = ek.plan(scene, ek.PlannerSettings(time_limit=5.0))
    assert result.status in ek.Status
    if result.status.label == "converged":  # re-integrated apart from the planner's checker
        assert result.check.verdict == "converged"
        check_plan_independently(result.to_dict(), table)


@settings(max_examples=60)
@given(trees, st.one_of(numbers, trees))
def test_constructors_end_in_a_named_error_or_an_object(harmonics, steps):
    for build, name in (
        (lambda: ek.FourierBasis(harmonics=harmonics), "harmonics"),
        (lambda: ek.RK4(steps), "steps"),
        (lambda: ek.PlannerSettings(max_iter=steps), "max_iter"),
        (lambda: ek.PlannerSettings(time_limit=steps), "time_limit"),
    ):
        try:
            build()
        except InputError as exc:
            assert exc.argument == name, exc
