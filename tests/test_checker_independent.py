"""The independent checker: it imports nothing of the planner, its own vehicle models agree
with the planner's, and it checks a scene's margin at the samples and between them."""

from __future__ import annotations

import ast
import json
from pathlib import Path

import numpy as np
import pytest

from endoik.model.bases import FourierBasis
from endoik.planning import checker
from endoik.planning.scene import Scene

SRC = Path(__file__).resolve().parents[1] / "src"
CHECKER = SRC / "endoik" / "planning" / "checker.py"


def _endoik_imports(path: Path, package: str) -> set[str]:
    """The endoik modules a source imports anywhere (function-local ones included), each as
    the module named in the statement (``from a.b import c`` gives ``a.b`` and ``a.b.c``)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(parts + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            found.add(base)
            if base == "endoik" or base in ("endoik.planning", "endoik.solving"):
                found.update(f"{base}.{a.name}" for a in node.names)  # from .. import planning
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.Name) and node.id == "__import__":
            found.add("__import__")
        elif isinstance(node, ast.Attribute) and node.attr == "import_module":
            found.add("importlib.import_module")
    return {m for m in found if m.split(".")[0] in ("endoik", "__import__", "importlib")}


def test_the_checker_imports_no_module_of_the_planner():
    found = _endoik_imports(CHECKER, "endoik.planning")
    allowed = {m for m in found if m.startswith("endoik.common.") or m == "endoik.solving.status"}
    assert found - allowed == set()
    assert "endoik.solving.status" in found  # the one status vocabulary


def test_the_import_reader_sees_relative_and_local_imports(tmp_path):
    path = tmp_path / "m.py"
    path.write_text("def f():\n    from .geometry import box\n    from .. import robots\n")
    assert _endoik_imports(path, "endoik.planning") == {
        "endoik.planning.geometry",
        "endoik",
        "endoik.robots",
    }


# -- the checker's own models against the planner's --------------------------------------

SCENES = {
    "car": dict(
        system="car", start=[0.0, 0.0, 0.0, 0.0], goal=[5.0, 0.0, 0.0, 0.0], T=4.0,
        parameters={"wheelbase": 2.3},
    ),
    "car-trailer": dict(
        system="car-trailer", start=[0.0, 0.0, 0.0, 0.0, 0.0], goal=[5.0, 0.0, 0.0, 0.0, 0.0],
        T=4.0, parameters={"wheelbase": 2.3, "hitch_length": 3.1},
    ),
    "car-2-trailers": dict(
        system="car-trailer", start=[0.0] * 6, goal=[5.0] + [0.0] * 5, T=4.0,
        parameters={"wheelbase": 2.3, "hitch_length": [3.1, 1.7]},
        footprint={"trailers": [{}, {"length": 2.0}]},
    ),
    "unicycle": dict(system="unicycle", start=[0.0, 0.0, 0.0], goal=[5.0, 0.0, 0.0], T=4.0),
}  # fmt: skip


@pytest.mark.parametrize("kind", sorted(SCENES))
def test_the_checker_models_agree_with_the_planner_vehicles(kind):
    scene = Scene.from_dict(SCENES[kind])
    veh = scene.vehicle
    own = checker.vehicle_of(json.loads(json.dumps(scene.describe()["vehicle"])))
    model = own.model
    assert model.state_names == tuple(veh.system.state_names)
    assert model.input_names == tuple(veh.system.input_names)
    assert own.bound_names == veh.bound_names
    rng = np.random.default_rng(7)
    n = len(model.state_names)
    qs = rng.uniform(-3.0, 3.0, size=(20, n))
    qs[:, 3 % n] = rng.uniform(-1.4, 1.4, 20)  # steering within ±80°
    for q in qs:
        expected = np.asarray(veh.system.vector_fields(q))
        np.testing.assert_allclose(model.fields(q), expected, rtol=1e-13, atol=1e-13)
    # poses of every body, hitch angles and the motion quantities, as the planner's
    np.testing.assert_allclose(
        model.poses(qs), np.stack([np.asarray(veh.poses(q)) for q in qs]), atol=1e-12
    )
    np.testing.assert_allclose(model.derived(qs), np.asarray(veh.derived(qs)), atol=1e-12)
    u = rng.normal(size=(20, 2))
    np.testing.assert_allclose(model.motion(qs, u, 0.1), veh.motion(qs, u, 0.1), atol=1e-12)


def test_the_car_model_has_its_closed_form_turn():
    # v, φ constant: a circle of radius L / tan φ about the rear axle (front-wheel speed v,
    # rear-axle speed v cos φ): after time t the heading is v sin φ t / L.
    L, phi, v, T = 2.0, 0.3, 1.5, 3.0
    basis = FourierBasis((0, 0), T)
    t, q, _ = checker.integrate(
        checker.CarModel(L).fields, basis, [0.0, 0.0, 0.0, phi], [v, 0.0], 1001
    )
    theta = v * np.sin(phi) * t / L
    R = L / np.tan(phi)
    np.testing.assert_allclose(q[:, 2], theta, atol=1e-9)
    np.testing.assert_allclose(q[:, 0], R * np.sin(theta), atol=1e-9)
    np.testing.assert_allclose(q[:, 1], R * (1.0 - np.cos(theta)), atol=1e-9)


# -- the margin -------------------------------------------------------------------------

WIDTH = 1.6
"""The car's width: its body spans ``|y| ≤ 0.8`` while it drives along ``y = 0``."""


def _straight_past_a_box(gap: float, margin: float | None) -> Scene:
    """A car driving 10 m along y = 0 past a box whose lower edge is ``gap`` above its side."""
    table = dict(
        system="car",
        T=5.0,
        start=[0.0, 0.0, 0.0, 0.0],
        goal=[10.0, 0.0, 0.0, 0.0],
        parameters={"wheelbase": 2.0},
        footprint={"length": 3.0, "width": WIDTH, "rear_overhang": 0.5},
        obstacles=[
            {"type": "box", "name": "the box", "center": [5.0, 0.5 * WIDTH + gap + 1.0],
             "size": [2.0, 2.0]},
        ],
    )  # fmt: skip
    if margin is not None:
        table["margin"] = margin
    return Scene.from_dict(table)


STRAIGHT = FourierBasis((0, 0), 5.0)
DRIVE = np.array([2.0, 0.0])  # v = 2 m/s, w = 0: x = 2t, y = 0, θ = φ = 0


@pytest.mark.parametrize("gap", [0.2, 0.05])
def test_a_margin_below_the_gap_is_kept_and_above_it_is_not(gap):
    kept = checker.check(_straight_past_a_box(gap, gap - 0.01), STRAIGHT, DRIVE, 100)
    assert kept.status.label == "converged" and kept.verdict == "converged"
    assert kept.min_clearance == pytest.approx(gap, abs=1e-9)  # the box's edge, parallel
    assert kept.margin == pytest.approx(gap - 0.01)
    assert kept.max_violation["margin"] == 0.0 and kept.max_violation["swept_margin"] == 0.0

    short = checker.check(_straight_past_a_box(gap, gap + 0.01), STRAIGHT, DRIVE, 100)
    assert short.status.label == "infeasible"
    assert short.worst.startswith(f"clearance {gap:g} < margin {gap + 0.01:g} to the box")
    assert short.max_violation["margin"] == pytest.approx(0.01, abs=1e-9)
    assert short.max_violation["collision"] == 0.0  # no collision: only the margin

    unset = checker.check(_straight_past_a_box(gap, None), STRAIGHT, DRIVE, 100)
    assert unset.status.label == "converged" and unset.margin is None
    assert "margin" not in unset.max_violation


def test_the_check_reads_the_plain_description_alone():
    scene = _straight_past_a_box(0.2, 0.25)
    plain = json.loads(json.dumps(scene.describe()))  # plain data, through JSON
    assert plain["margin_given"] and plain["obstacles"][0]["type"] == "polygon"
    a = checker.check(scene, STRAIGHT, DRIVE, 100)
    b = checker.check(plain, STRAIGHT, DRIVE, 100)
    assert a.status == b.status and a.worst == b.worst and a.min_clearance == b.min_clearance
    assert not _straight_past_a_box(0.2, None).describe()["margin_given"]


def test_a_margin_kept_at_the_samples_but_not_between_them_is_broken():
    # A disc of radius r drives at 10 m/s along y = 0: the 1000 samples are 100/999 m apart.
    # A small circle (radius ρ) sits at height c midway between two samples: between them the
    # disc passes c − ρ − r from it, at the samples sqrt(δ² + c²) − ρ − r, δ half the spacing.
    r, rho, c = 0.01, 0.001, 0.03
    x = 100.0 * np.arange(1000) / 999
    xc = 0.5 * (x[472] + x[473])
    between = c - rho - r
    at_samples = float(np.min(np.hypot(x - xc, c))) - rho - r
    margin = 0.03
    assert between < margin < at_samples
    table = dict(
        system="unicycle",
        T=10.0,
        start=[0.0, 0.0, 0.0],
        goal=[100.0, 0.0, 0.0],
        margin=margin,
        footprint={"radius": r},
        obstacles=[{"type": "circle", "name": "post", "center": [xc, c], "radius": rho}],
    )
    result = checker.check(Scene.from_dict(table), FourierBasis((0, 0), 10.0), [10.0, 0.0], 99)
    assert result.min_clearance == pytest.approx(at_samples, abs=1e-9)
    assert result.max_violation["margin"] == 0.0  # every sample keeps it
    assert result.max_violation["swept_margin"] == pytest.approx(margin - between, abs=1e-6)
    assert result.status.label == "infeasible"
    assert result.worst.endswith("to post between samples")


def test_the_car_model_with_several_trailers_agrees_with_the_robot():
    from endoik.robots.trailers import car_trailers

    lengths = (1.5, 2.5, 0.8)
    model = checker.CarModel(2.1, lengths)
    system = car_trailers(3, 2.1, lengths)
    assert model.state_names == tuple(system.state_names)
    for q in np.random.default_rng(3).uniform(-1.4, 1.4, size=(10, 7)):
        expected = np.asarray(system.vector_fields(q))
        np.testing.assert_allclose(model.fields(q), expected, rtol=1e-13, atol=1e-13)


def test_the_planner_keeps_a_margin_the_scene_sets():
    """A safety distance a user sets is kept by the plan and confirmed by the check: the
    parallel slot with 15 cm kept from the cars and the curb."""
    import tomllib

    from endoik.planning import plan
    from endoik.planning.scene import builtin_text, scene_from_dict

    data = tomllib.loads(builtin_text("parallel-parking")) | {"margin": 0.15}
    result = plan(scene_from_dict(data))
    assert result.status.label == "converged", result.message
    assert result.check.margin == 0.15 and result.check.min_clearance >= 0.15 - 1e-9
