"""Every scene and API input is bounded and named; outputs are written whole.

Each test is one input that once ended in a false success, an unbounded run or an
unclear error.  Each must now end, within seconds, in a typed error that names the
argument (or, for the CLI, one line on stderr and exit code 2), or in a result whose
status says what was measured.
"""

from __future__ import annotations

import os
import time

import numpy as np
import pytest
from helpers import run_cli

import endoik as ek
from endoik.common.errors import InputError
from endoik.common.output import discard_partial, written_whole
from endoik.planning import Scene
from endoik.planning.scene import load_scene, scene_from_dict


def car_scene(**extra):
    """A small car scene, free space around the start, as a user writes it."""
    return {
        "system": "car",
        "start": [0.0, 0.0, 0.0, 0.0],
        "goal": [6.0, 0.0, 0.0, 0.0],
        "footprint": {"length": 4.0, "width": 1.8, "rear_overhang": 0.8},
        "parameters": {"wheelbase": 2.5},
    } | extra


def refused(data, key):
    """``scene_from_dict(data)`` raises an InputError whose argument starts with ``key``."""
    with pytest.raises(InputError) as info:
        scene_from_dict(data)
    assert info.value.argument.startswith(key), info.value
    return info.value


# -- false or meaningless success --------------------------------------------------


def test_a_huge_circle_around_the_start_is_refused():
    obstacle = {"type": "circle", "center": [1e300, 1e300], "radius": 1e308}
    refused(car_scene(obstacles=[obstacle]), "obstacles[0]")


def test_a_huge_tolerance_is_refused():
    refused(car_scene(tol=1000), "tol")


def test_a_trailer_footprint_on_a_car_is_refused():
    foot = {"length": 4.0, "width": 1.8, "trailers": [{"length": 2.0, "width": 1.5}]}
    refused(car_scene(footprint=foot), "footprint.trailers")


def test_a_pentagram_is_refused():
    star = [[np.cos(a) * 3 + 20, np.sin(a) * 3] for a in np.arange(5) * 4 * np.pi / 5]
    refused(car_scene(obstacles=[{"type": "polygon", "points": star}]), "obstacles[0].points")


def test_booleans_as_coordinates_are_refused():
    pts = [[True, False], [30.0, 0.0], [30.0, 5.0]]
    refused(car_scene(obstacles=[{"type": "polygon", "points": pts}]), "obstacles[0].points")


def test_a_huge_box_is_refused():
    refused(car_scene(obstacles=[{"type": "box", "center": [20, 0], "size": [1e308, 1]}]), "obs")


# -- unbounded time or memory ------------------------------------------------------


@pytest.mark.parametrize("harmonics", [[2**63 - 1, 3], [10_000, 10_000], [1.5, 2]])
def test_harmonics_beyond_the_cap_are_refused(harmonics):
    refused(car_scene(planner={"local": {"harmonics": harmonics}}), "planner.local.harmonics")


@pytest.mark.parametrize("starts", [1_000_000, 2**63 - 1])
def test_starts_beyond_the_cap_are_refused(starts):
    refused(car_scene(planner={"local": {"starts": starts}}), "planner.local.starts")


@pytest.mark.parametrize("T", [1e308, 5e-324])
def test_a_horizon_out_of_range_is_refused(T):
    refused(car_scene(T=T), "T")


@pytest.mark.parametrize("wheelbase", [1e-300, 1e300])
def test_a_wheelbase_out_of_range_is_refused(wheelbase):
    refused(car_scene(parameters={"wheelbase": wheelbase}), "parameters.wheelbase")


@pytest.mark.parametrize("key", ["length", "width", "rear_overhang"])
def test_footprint_sizes_out_of_range_are_refused(key):
    foot = {"length": 4.0, "width": 1.8, "rear_overhang": 0.8} | {key: 1e9}
    refused(car_scene(footprint=foot), f"footprint.{key}")


@pytest.mark.parametrize("opening", ["x = [" * 1000, "x = {a = " * 1000])
def test_deeply_nested_toml_is_refused(tmp_path, opening):
    path = tmp_path / "deep.toml"
    path.write_text(opening + "1" + ("]" if "[" in opening else "}") * 1000 + "\n")
    with pytest.raises(InputError) as info:
        load_scene(str(path))
    assert info.value.argument == "scene"


def test_a_thousand_small_circles_end_within_the_time_limit():
    circles = [
        {
            "type": "circle",
            "center": [float(10 + 0.5 * (i % 40)), float(8 + i // 40)],
            "radius": 0.1,
        }
        for i in range(1000)
    ]
    scene = scene_from_dict(car_scene(obstacles=circles))
    limit = 5.0
    t0 = time.perf_counter()
    result = ek.plan(scene, ek.PlannerSettings(time_limit=limit))
    wall = time.perf_counter() - t0
    # compilation of the first refinement chunk is not interruptible: allow for it
    assert wall < limit + result.compile_seconds + 10.0
    assert result.status.label in ("converged", "time_limit", "infeasible", "not_reached")
    if result.status.label == "converged":
        assert result.check.verdict == "converged"


def test_the_checker_answers_for_huge_coefficients_in_bounded_time():
    from endoik.model.bases import FourierBasis
    from endoik.planning import check

    scene = scene_from_dict(car_scene(T=8.0))
    basis = FourierBasis((2, 2), T=8.0)
    t0 = time.perf_counter()
    result = check(scene, basis, np.full(basis.size, 1e6), 100)
    assert time.perf_counter() - t0 < 60.0
    assert result.verdict != "converged"


# -- errors that name the key ------------------------------------------------------


@pytest.mark.parametrize(
    "points", [[["a", "b"], [1, 2], [3, 4]], [[1, 2, 3], [1, 2], [3, 4]], [[1, 2], [3]]]
)
def test_polygons_with_strings_or_ragged_points_name_the_key(points):
    refused(car_scene(obstacles=[{"type": "polygon", "points": points}]), "obstacles[0].points")


@pytest.mark.parametrize("encoding", ["latin-1", "utf-16"])
def test_a_scene_file_not_in_utf8_names_the_file(tmp_path, encoding):
    path = tmp_path / "scene.toml"
    path.write_bytes('system = "car"\nname = "Übung ä"\n'.encode(encoding))
    with pytest.raises(InputError) as info:
        load_scene(str(path))
    assert info.value.argument == "scene" and str(path) in str(info.value)


def test_a_huge_half_plane_normal_is_scaled_not_overflowed():
    wall = {"type": "halfplane", "normal": [1e308, 0.0], "offset": -1.5e308}
    scene = scene_from_dict(car_scene(obstacles=[wall]))
    (plane,) = scene.obstacles
    assert plane.normal == (1.0, 0.0) and plane.offset == pytest.approx(-1.5)


def test_huge_polygons_and_boxes_give_no_runtime_warning():
    import warnings

    far = {"type": "polygon", "points": [[1e9, 1e9], [1e9 + 5, 1e9], [1e9, 1e9 + 5]]}
    huge = {"type": "polygon", "points": [[-1e10, -1e10], [1e10, -1e10], [0.0, 1e10]]}
    big_box = {"type": "box", "center": [1e10, 0.0], "size": [1e5, 1e5]}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        scene_from_dict(car_scene(obstacles=[far, big_box]))  # far away: harmless
        refused(car_scene(obstacles=[huge]), "start")  # around the start


@pytest.mark.parametrize("name", ["bad\x1b[31mred", "a\nb", "x" * 1000, 3])
def test_scene_names_are_printable_text(name):
    refused(car_scene(name=name), "name")


@pytest.mark.parametrize("big", [10**400, -(10**400)])
def test_an_integer_beyond_float64_is_refused_anywhere(big):
    refused(car_scene(T=big), "T")
    refused(car_scene(start=[big, 0, 0, 0]), "start")
    refused(car_scene(obstacles=[{"type": "circle", "center": [big, 0], "radius": 1}]), "obs")


# -- the command line --------------------------------------------------------------


def test_an_unreadable_scene_file_is_an_input_error(tmp_path, capsys):
    path = tmp_path / "scene.toml"
    path.write_text('system = "car"\n')
    os.chmod(path, 0)
    if os.access(path, os.R_OK):  # running as root: nothing is unreadable
        pytest.skip("files are always readable here")
    code, _, err = run_cli(["plan", str(path)], capsys)
    assert code == 2 and str(path) in err and len(err.strip().splitlines()) == 1


def test_an_internal_error_is_one_line_and_exit_1(capsys, monkeypatch):
    import endoik.planning as planning

    def broken(*args, **kwargs):
        raise ValueError("a defect")

    monkeypatch.setattr(planning, "plan", broken)
    code, _, err = run_cli(["plan", "corridor"], capsys)
    assert code == 1
    assert "internal error" in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
    code, _, err = run_cli(["--debug", "plan", "corridor"], capsys)
    assert code == 1 and "Traceback" in err


def test_output_paths_are_checked_before_the_plan(tmp_path, capsys):
    ok = tmp_path / "ok.png"
    code, out, err = run_cli(
        ["plan", "corridor", "--plot", str(ok), "--animate", "/nonexistent/a.gif"], capsys
    )
    assert code == 2 and "--animate" in err
    assert not ok.exists() and "status" not in out


def test_an_output_is_written_whole_or_not_at_all(tmp_path):
    target = tmp_path / "picture.png"
    target.write_bytes(b"old")
    with pytest.raises(KeyboardInterrupt):
        with written_whole(target) as tmp:
            tmp.write_bytes(b"half")
            raise KeyboardInterrupt
    assert target.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["picture.png"]
    with written_whole(target) as tmp:
        tmp.write_bytes(b"new")
        discard_partial_seen = list(tmp_path.iterdir())
    assert target.read_bytes() == b"new" and len(discard_partial_seen) == 2
    discard_partial()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["picture.png"]


def test_a_plan_without_a_trajectory_is_drawn(tmp_path):
    from endoik.plotting.plans import animate_plan, plot_plan

    ring = [  # four thin walls round the goal: no path, proven
        {"type": "box", "center": [6.0, 3.0], "size": [6.0, 0.05]},
        {"type": "box", "center": [6.0, -3.0], "size": [6.0, 0.05]},
        {"type": "box", "center": [3.0, 0.0], "size": [0.05, 6.0]},
        {"type": "box", "center": [9.0, 0.0], "size": [0.05, 6.0]},
    ]
    data = car_scene(
        obstacles=ring,
        footprint={"length": 1.0, "width": 0.5, "rear_overhang": 0.2},
        parameters={"wheelbase": 0.6},
    )
    result = ek.plan(scene_from_dict(data))
    assert result.status.label == "no_path" and result.check is None
    plot_plan(result, tmp_path / "p.png")
    animate_plan(result, tmp_path / "a.gif", frames=2)
    assert (tmp_path / "p.png").stat().st_size > 0 and (tmp_path / "a.gif").stat().st_size > 0


# -- the Python API ----------------------------------------------------------------


@pytest.mark.parametrize(
    "start", [[np.nan, 0, 0, 0], [0, 0], [[0, 0, 0, 0]], "abc", [1e300, 0, 0, 0]]
)
def test_with_start_checks_like_a_scene(start):
    scene = Scene.from_toml("corridor")
    with pytest.raises(InputError) as info:
        scene.with_start(start)
    assert info.value.argument == "start"


@pytest.mark.parametrize("harmonics", [(1.5, 2), (10**30, 2), (True, 2), (), "ab"])
def test_fourier_harmonics_must_be_small_integers(harmonics):
    with pytest.raises(InputError) as info:
        ek.FourierBasis(harmonics=harmonics)
    assert info.value.argument == "harmonics"


def test_rk4_steps_have_a_cap():
    with pytest.raises(InputError) as info:
        ek.RK4(10**12)
    assert info.value.argument == "steps"


@pytest.mark.parametrize("data", [None, [], "system = 'car'"])
def test_scene_from_dict_wants_a_table(data):
    refused(data, "scene")


def test_plan_wants_a_scene_and_settings():
    with pytest.raises(InputError) as info:
        ek.plan(car_scene())
    assert info.value.argument == "scene"
    with pytest.raises(InputError) as info:
        ek.PlannerSettings(max_iter=10**30)
    assert info.value.argument == "max_iter"


def test_problem_replace_checks_shapes():
    system = ek.chained_form(4)
    problem = ek.Problem.create(system, np.zeros(4), np.ones(4))
    with pytest.raises(InputError) as info:
        problem.replace(target=np.ones(3))
    assert info.value.argument == "target"
    with pytest.raises(InputError) as info:
        problem.replace(q0=np.zeros((2, 4)), target=np.ones((3, 4)))
    assert info.value.argument == "target"
    with pytest.raises(InputError):
        problem.replace(speed=3)
    moved = problem.replace(target=np.full(4, 2.0))
    assert np.array_equal(moved.target, np.full(4, 2.0)) and moved.basis == problem.basis


def test_problem_create_names_mismatched_batches():
    system = ek.chained_form(4)
    with pytest.raises(InputError) as info:
        ek.Problem.create(system, np.zeros((2, 4)), np.ones((3, 4)))
    assert info.value.argument == "target"


def test_solve_wants_a_solver():
    system = ek.chained_form(4)
    problem = ek.Problem.create(system, np.zeros(4), np.ones(4))
    lam0 = np.full(problem.basis.size, 0.1)
    with pytest.raises(InputError) as info:
        ek.solve(problem, None, lam0)
    assert info.value.argument == "solver"
    with pytest.raises(InputError) as info:
        ek.solve("problem", ek.JacobianIK(ek.Pseudoinverse()), lam0)
    assert info.value.argument == "problem"


def test_a_status_prints_its_label():
    system = ek.chained_form(4)
    problem = ek.Problem.create(system, np.zeros((2, 4)), np.ones((2, 4)))
    sol = ek.solve(problem, ek.JacobianIK(ek.Pseudoinverse()), np.full(problem.basis.size, 0.1))
    assert str(sol[0].status) == sol[0].status.label and not str(sol[0].status).isdigit()
    assert f"{sol[0].status}" == sol[0].status.label
