"""The planner's settings are one typed tree: every knob a field, set by dotted name from
Python, the command line or a scene's ``[planner]`` table, and checked by name."""

from __future__ import annotations

import ast
import math
from pathlib import Path

import pytest
from helpers import run_cli as run

import endoik as ek
from endoik.common.errors import InputError
from endoik.planning.seeding import nominal_timing
from endoik.planning.settings import PlannerSettings, SeedSettings

PLANNING = Path(__file__).resolve().parents[1] / "src" / "endoik" / "planning"

ALLOWED = ("MAX_", "MIN_", "DEFAULT_STEERING_LIMIT", "DEFAULT_HITCH_LIMIT", "LIMITS")
"""Module constants that are limits of the input or the machine, not tuning: the largest
sizes, the defaults of a vehicle's own bounds, the settings' own bounds.  Tolerances of
the check (``*_TOL``) and numerical guards (``*_EPS``, a square root kept smooth) are
no tuning either."""


def _tuning_constants(path: Path) -> list[str]:
    """Module-level names bound to a number or a tuple of numbers in ``path``."""
    found = []
    for node in ast.parse(path.read_text()).body:
        if not isinstance(node, ast.Assign) or len(node.targets) != 1:
            continue
        target = node.targets[0]
        if not isinstance(target, ast.Name):
            continue
        try:
            value = ast.literal_eval(node.value)
        except ValueError:
            continue
        numbers = value if isinstance(value, tuple) else (value,)
        if numbers and all(isinstance(v, int | float) and not isinstance(v, bool) for v in numbers):
            found.append(target.id)
    return found


def test_no_tuning_constant_lives_in_a_planning_module():
    stray = {}
    for path in sorted(PLANNING.glob("*.py")):
        if path.name in ("settings.py", "checker.py", "proof.py", "tpcap.py"):
            continue  # the tree itself; the check's and the proof's tolerances; TPCAP's rules
        names = [
            n
            for n in _tuning_constants(path)
            if not n.startswith(ALLOWED) and "TOL" not in n and "EPS" not in n
        ]
        if names:
            stray[path.name] = names
    assert stray == {}


def test_a_setting_is_set_by_its_dotted_name_and_nothing_else_changes():
    base = PlannerSettings()
    new = base.with_overrides({"seed.nominal_speed": 2.0, "refine.near": 3, "time_limit": 5})
    assert new.seed.nominal_speed == 2.0 and new.refine.near == 3.0 and new.time_limit == 5.0
    assert new.seed.min_duration == base.seed.min_duration and new.local == base.local
    assert isinstance(new.refine.near, float)  # the kind of the default
    same = base.with_overrides({"search.resolution": 0.2})
    assert dict(same.search_overrides) == {"resolution": 0.2} and same.search is None


@pytest.mark.parametrize(
    "name, value",
    [
        ("seed.speed", 1.0),  # no such field
        ("seed", 1.0),  # a part, not a value
        ("seed.nominal_speed", -1.0),  # positive where the default is
        ("seed.nominal_speed", math.inf),
        ("local.steps", 2.5),  # an integer
        ("local.steps", 10**9),  # beyond what the machine plans in bounded time
        ("local.harmonics", [3, 10**6]),
        ("search.no_such", 1),
        ("method", 3),
    ],
)
def test_a_bad_setting_is_refused_by_name(name, value):
    with pytest.raises(InputError) as info:
        PlannerSettings().with_overrides({name: value}, "planner")
    assert info.value.argument == f"planner.{name}"


def test_the_seed_timing_follows_its_settings():
    """A part of length L at the nominal speed v lasts π L / (2 v) (the sine profile's peak
    is v), unless that is shorter than the shortest duration."""
    L = 10.0
    for speed in (1.0, 2.0, 4.0):
        S = SeedSettings(nominal_speed=speed, min_duration=0.1)
        (duration,), _ = nominal_timing([L], 3, S)
        assert duration == pytest.approx(math.pi * L / (2 * speed), rel=0.02)  # on the grid
    (duration,), _ = nominal_timing([L], 3, SeedSettings(min_duration=40.0))
    assert duration >= 40.0


def test_a_scene_table_and_the_command_line_set_the_planner(tmp_path, capsys):
    text = ek.planning.scene.builtin_text("bay-parking")
    path = tmp_path / "bay.toml"
    path.write_text(text + "\n[planner.search]\nresolution = 0.25\n")
    code, out, err = run(["plan", str(path), "--json"], capsys)
    import json

    report = json.loads(out)
    assert code == 0 and report["front_end"]["resolution"] == 0.25
    code, out, err = run(["plan", str(path), "--set", "search.resolution=0.3", "--json"], capsys)
    assert code == 0 and json.loads(out)["front_end"]["resolution"] == 0.3  # over the table
    local = tmp_path / "local.toml"  # a table that asks for the local planner
    local.write_text(text + '\n[planner]\nmethod = "local"\n')
    code, out, err = run(["plan", str(local), "--json"], capsys)
    assert json.loads(out)["method"] == "local"
    code, out, err = run(["plan", str(local), "--inverse", "stacked", "--json"], capsys)
    assert json.loads(out)["method"] == "stacked"  # an option given goes over the table
    code, out, err = run(["plan", str(path), "--set", "seed.speed=2"], capsys)
    assert code == 2 and err.count("\n") == 1 and "--set seed.speed" in err
