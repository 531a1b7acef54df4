"""Constrained planning: scene validation and bad input, geometry, rest to rest, the checker."""

from __future__ import annotations

import dataclasses
import json

import jax.numpy as jnp
import numpy as np
import pytest
import shapely
from helpers import run_cli as run

import endoik as ek
from endoik.common.errors import InputError
from endoik.model.bases import FourierBasis, LegendreBasis, OrthogonalBasis, RestBasis
from endoik.planning import geometry as geo
from endoik.planning.checker import check
from endoik.planning.constraints import Constraints
from endoik.planning.geometry import obstacle_clearance
from endoik.planning.scene import load_scene

SCENE = """
system = "car"
T = 8.0
start = [0.0, 1.2, 0.0, 0.0]
goal = [3.2, 0.0, 0.0, 0.0]

[parameters]
wheelbase = 2.7

[footprint]
length = 4.5
width = 1.8
rear_overhang = 1.0

[bounds]
v = [-2.0, 2.0]
w = [-0.8, 0.8]
phi = [-0.6, 0.6]

[[obstacles]]
type = "box"
center = [-3.0, 0.0]
size = [4.5, 1.8]

[[obstacles]]
type = "circle"
center = [8.0, 2.0]
radius = 0.5

[[obstacles]]
type = "polygon"
points = [[-10.0, -1.0], [15.0, -1.0], [15.0, -3.0], [-10.0, -3.0]]

[[obstacles]]
type = "halfplane"
normal = [0.0, 1.0]
offset = -1.0
"""


def _write(tmp_path, text, name="scene.toml"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


# -- the issue's example scene and bad input ------------------------------------------------


def test_the_example_scene_parses_with_the_issue_keys(tmp_path):
    # The issue's polygon is clockwise as printed: reversed here to be counter-clockwise.
    text = SCENE.replace(
        "[[-10.0, -1.0], [15.0, -1.0], [15.0, -3.0], [-10.0, -3.0]]",
        "[[-10.0, -3.0], [15.0, -3.0], [15.0, -1.0], [-10.0, -1.0]]",
    ).replace("center = [-3.0, 0.0]", "center = [-4.0, 0.0]")
    scene = load_scene(_write(tmp_path, text))
    assert scene.vehicle.parameters["wheelbase"] == 2.7
    assert scene.bounds == {"phi": (-0.6, 0.6), "v": (-2.0, 2.0), "w": (-0.8, 0.8)}
    assert [type(o).__name__ for o in scene.obstacles] == [
        "Polygon",
        "Circle",
        "Polygon",
        "HalfPlane",
    ]


def _valid(text):
    return text.replace(
        "[[-10.0, -1.0], [15.0, -1.0], [15.0, -3.0], [-10.0, -3.0]]",
        "[[-10.0, -3.0], [15.0, -3.0], [15.0, -1.0], [-10.0, -1.0]]",
    ).replace("center = [-3.0, 0.0]", "center = [-4.0, 0.0]")


BAD = {
    "start in collision": (
        lambda s: s.replace("start = [0.0, 1.2, 0.0, 0.0]", "start = [7.0, 2.0, 0.0, 0.0]"),
        "circle 2",
    ),
    "goal in collision": (
        lambda s: s.replace("goal = [3.2, 0.0, 0.0, 0.0]", "goal = [-3.0, 0.0, 0.0, 0.0]"),
        "box 1",
    ),
    "start outside a state bound": (
        lambda s: s.replace("start = [0.0, 1.2, 0.0, 0.0]", "start = [0.0, 1.2, 0.0, 0.9]"),
        "phi",
    ),
    "low > high": (lambda s: s.replace("v = [-2.0, 2.0]", "v = [2.0, -2.0]"), "bounds.v"),
    "unknown name": (lambda s: s.replace("v = [-2.0, 2.0]", "speed = [-2.0, 2.0]"), "speed"),
    "self-intersecting polygon": (
        lambda s: s.replace(
            "[[-10.0, -3.0], [15.0, -3.0], [15.0, -1.0], [-10.0, -1.0]]",
            "[[-10.0, -3.0], [15.0, -1.0], [15.0, -3.0], [-10.0, -1.0]]",
        ),
        "simple polygon",
    ),
    "missing key": (lambda s: s.replace("start = [0.0, 1.2, 0.0, 0.0]\n", ""), "'start'"),
    "not TOML": (lambda s: s + "\n[[obstacles\n", "TOML"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_scene_is_one_line_on_stderr_and_exit_2(case, tmp_path, capsys):
    edit, word = BAD[case]
    text = edit(_valid(SCENE))
    assert text != _valid(SCENE)
    code, out, err = run(["plan", _write(tmp_path, text), "--json"], capsys)
    assert code == 2
    assert out == ""
    assert err.count("\n") == 1 and err.startswith("endoik: error:")
    assert word in err


def test_unknown_scene_name_and_bad_options(tmp_path, capsys):
    code, _, err = run(["plan", "no-such-scene"], capsys)
    assert code == 2 and "built-in scenes" in err
    code, _, err = run(["plan", "slalom", "--inverse", "magic"], capsys)
    assert code == 2 and "--inverse" in err
    code, _, err = run(["plan", "slalom", "--max-iter", "0"], capsys)
    assert code == 2 and "--max-iter" in err


def test_a_plan_stopped_early_exits_1_with_its_status(capsys):
    code, out, _ = run(["plan", "slalom", "--json", "--max-iter", "1"], capsys)
    report = json.loads(out)
    assert code == 1
    assert report["status"] != "converged"
    assert {"status", "iterations", "error", "wall_seconds", "max_violation", "min_clearance"} <= (
        set(report)
    )
    assert {"path_length", "reversals", "lam", "trajectory"} <= set(report)
    assert "collision" in report["max_violation"]


# -- geometry ----------------------------------------------------------------------------------


def _shapely_rect(rect, pose):
    c, s = np.cos(pose[2]), np.sin(pose[2])
    return shapely.Polygon(
        np.asarray(pose[:2]) + rect.corners_local() @ np.array([[c, s], [-s, c]])
    )


def test_rectangle_clearances_agree_with_shapely():
    rng = np.random.default_rng(3)
    rect = geo.Rectangle(4.5, 1.8, 1.0)
    for _ in range(60):
        pose = np.array([*rng.uniform(-4, 4, 2), rng.uniform(-np.pi, np.pi)])
        body = _shapely_rect(rect, pose)
        box = geo.box(rng.uniform(-4, 4, 2), rng.uniform(0.5, 3, 2), rng.uniform(-1, 1))
        sat = float(geo.clearance(rect, jnp.asarray(pose), box)[0])
        gap = body.distance(shapely.Polygon(box.points))
        overlap = body.intersection(shapely.Polygon(box.points)).area
        if overlap > 1e-9:
            assert sat < 0  # penetration: minus the separating translation
        else:
            assert 0 <= sat <= gap + 1e-9  # apart: a lower bound of the distance
        circle = geo.Circle(tuple(rng.uniform(-5, 5, 2)), 0.4)
        sd = float(geo.clearance(rect, jnp.asarray(pose), circle)[0])
        center = shapely.Point(circle.center)
        exact = (
            -(body.exterior.distance(center) + 0.4)
            if body.contains(center)
            else body.distance(center) - 0.4
        )
        assert sd == pytest.approx(exact, abs=1e-8)
        half = geo.HalfPlane((0.0, 1.0), rng.uniform(-3, 3))
        hp = float(geo.clearance(rect, jnp.asarray(pose), half)[0])
        assert hp == pytest.approx(min(y for _, y in body.exterior.coords) - half.offset)


def test_separating_axis_depth_is_the_translation_that_separates():
    rect = geo.Rectangle(2.0, 1.0, 0.0)  # spans [0, 2] x [-0.5, 0.5]
    box = geo.box((2.5, 0.0), (2.0, 4.0))  # spans [1.5, 3.5] x [-2, 2]
    depth = -float(geo.clearance(rect, jnp.zeros(3), box)[0])
    assert depth == pytest.approx(0.5)
    body = _shapely_rect(rect, np.array([-depth, 0.0, 0.0]))
    assert body.intersection(shapely.Polygon(box.points)).area == pytest.approx(0.0, abs=1e-12)
    assert obstacle_clearance(_shapely_rect(rect, np.zeros(3)), box) == pytest.approx(-0.5)


def test_polygon_checks():
    from endoik.planning.polygons import convex_pieces, simple_polygon

    with pytest.raises(InputError, match="simple polygon"):
        simple_polygon([[0, 0], [2, 2], [2, 0], [0, 2]], "p")  # a bow tie
    with pytest.raises(InputError, match="3 distinct"):
        simple_polygon([[0, 0], [1, 1], [0, 0]], "p")
    with pytest.raises(InputError, match="numbers"):
        simple_polygon([[0, 0], [True, 1], [1, 0]], "p")
    clockwise = simple_polygon([[0, 0], [0, 1], [1, 0]], "p")
    assert clockwise.exterior.is_ccw and len(convex_pieces(clockwise)) == 1


# -- rest to rest --------------------------------------------------------------------------


@pytest.mark.parametrize("base", [FourierBasis((2, 3), 5.0), LegendreBasis((3, 4), 2.0)])
def test_rest_basis_vanishes_at_both_ends_and_spans_the_null_space(base):
    rest = RestBasis(base)
    assert rest.sizes == tuple(s - (1 if isinstance(base, FourierBasis) else 2) for s in base.sizes)
    lam = np.random.default_rng(0).standard_normal(rest.size)
    ends = rest.matrix(np.array([0.0, base.T])) @ lam
    assert np.allclose(ends, 0.0, atol=1e-12)
    # Every control of the base basis that vanishes at both ends is one of the rest basis.
    t = np.linspace(0.0, base.T, 40)
    P = base.matrix(t).reshape(-1, base.size)
    E = base.matrix(np.array([0.0, base.T])).reshape(-1, base.size)
    null = np.linalg.svd(E)[2][np.linalg.matrix_rank(E) :].T
    Q = rest.matrix(t).reshape(-1, rest.size)
    coef, *_ = np.linalg.lstsq(Q, P @ null, rcond=None)
    assert np.allclose(Q @ coef, P @ null, atol=1e-10)
    g = rest.gram()
    assert np.allclose(g, g.T) and np.all(np.linalg.eigvalsh(g) > 0)


# -- the independent checker -----------------------------------------------------------------


def test_an_unconstrained_plan_is_flagged_infeasible_naming_the_steering(tmp_path):
    import endoik as ek
    from endoik.robots.car import CAR_LAM0

    text = """
system = "car"
T = 1.0
start = [0.0, 0.0, 0.0, 0.0]
goal = [0.0, -0.5, 0.0, 0.0]
[planner.local]
harmonics = [1, 2]
[parameters]
wheelbase = 1.0
"""
    scene = load_scene(_write(tmp_path, text))
    basis = FourierBasis((1, 2), 1.0)
    problem = ek.Problem.create(
        scene.vehicle.system, scene.start, scene.goal, basis=basis, integrator=ek.RK4(400)
    )
    inverse = ek.DampedPseudoinverse(1e-3)
    sol = ek.solve(problem, ek.JacobianIK(inverse, gamma=0.5, tol=1e-9, max_iter=500), CAR_LAM0)
    assert sol.status.label == "converged"
    result = check(scene, basis, sol.lam, 400)
    assert result.goal_error < scene.tol
    assert result.verdict == "infeasible"
    assert result.worst == "phi"
    phi = result.q[:, 3]
    assert result.max_violation["phi"] == pytest.approx(np.abs(phi).max() - 0.6)


# -- endoik solve: the motion at a glance ---------------------------------------------------


def test_solve_json_reports_the_motion_and_writes_csv(tmp_path, capsys):
    csv_path = tmp_path / "motion.csv"
    argv = ["solve", "--system", "car", "--q0", "0,0,0,0", "--target", "0,-0.5,0,0"]
    code, out, err = run([*argv, "--json", "--csv", str(csv_path)], capsys)
    assert code == 0, err
    report = json.loads(out)
    traj = report["trajectory"]
    t, q, u = (np.asarray(traj[k]) for k in ("t", "q", "u"))
    assert t.size >= 1000 and q.shape == (t.size, 4) and u.shape == (t.size, 2)
    assert np.linalg.norm(q[-1] - np.array([0.0, -0.5, 0.0, 0.0])) < 1e-4
    names = report["state_names"] + report["input_names"]
    for i, name in enumerate(names):
        column = q[:, i] if i < 4 else u[:, i - 4]
        assert report["max_abs"][name] == pytest.approx(np.abs(column).max())
    assert report["path_length"] == pytest.approx(
        np.sum(np.linalg.norm(np.diff(q[:, :2], axis=0), axis=1))
    )
    s = np.sign(u[:, 0][np.abs(u[:, 0]) > 1e-9])
    assert report["reversals"] == int(np.sum(s[1:] != s[:-1]))
    rows = np.loadtxt(csv_path, delimiter=",", skiprows=1)
    assert csv_path.read_text().splitlines()[0] == "t,x,y,theta,phi,v,w"
    assert np.allclose(rows, np.column_stack([t, q, u]))


def test_plan_writes_its_picture_and_animation(tmp_path, capsys):
    png, gif = tmp_path / "plan.png", tmp_path / "plan.gif"
    code, out, err = run(["plan", "corridor", "--plot", str(png), "--animate", str(gif)], capsys)
    assert code == 0, err
    assert png.read_bytes()[:4] == b"\x89PNG" and gif.read_bytes()[:3] == b"GIF"
    code, _, err = run(["plan", "corridor", "--plot", str(tmp_path / "plan.txt")], capsys)
    assert code == 2 and "--plot" in err


# -- the planner's numerics ---------------------------------------------------------------


def _problem(tmp_path, text=None):
    from endoik.planning import local as planner

    scene = load_scene(_write(tmp_path, _valid(SCENE) if text is None else text))
    basis = planner.make_basis(scene)
    return scene, basis, planner.make_problem(scene, basis), planner.constraints_of(scene)


class _PlainClearances(Constraints):
    """The same constraints with the clearances differentiated by plain autodiff (no
    custom JVP): a real subclass, so the planner's own class is never altered."""

    def _clearances_jvp(self, q, *args):
        return self._clearances(q, *args)


def test_the_clearance_jacobian_through_the_states_is_plain_autodiff(tmp_path):
    import jax

    scene, basis, problem, cons = _problem(tmp_path)
    values = {f.name: getattr(cons, f.name) for f in dataclasses.fields(cons)}
    plain = _PlainClearances(**values)
    assert type(cons) is Constraints and {n: getattr(plain, n) for n in values} == values
    lam = jnp.asarray(np.random.default_rng(1).normal(0.0, 0.1, basis.size))

    def residual(c):
        return jax.jacfwd(lambda x: c.stacked_error(problem, x, weight=10.0, relax=0.5))(lam)

    fast, slow = residual(cons), residual(plain)
    assert np.any(np.asarray(fast) != 0)
    np.testing.assert_allclose(np.asarray(fast), np.asarray(slow), rtol=1e-12, atol=1e-12)


def test_a_batch_stops_at_the_first_start_that_reaches(tmp_path):
    from endoik.planning import local as planner
    from endoik.planning.methods import REACHED, RUNNING, iterate

    scene, basis, problem, cons = _problem(tmp_path)
    guesses = planner.initial_guesses(scene, basis, 3)
    assert np.array_equal(guesses[0], planner.initial_guess(scene, basis))
    assert np.array_equal(guesses, planner.initial_guesses(scene, basis, 3))  # seeded
    lam, code, k, _, _ = iterate(problem, cons, guesses, "stacked", 1e-4, 300, relax=2.0)
    assert lam.shape == guesses.shape and np.all(code == REACHED)
    lam, code, k, _, _ = iterate(
        problem, cons, guesses, "stacked", 1e-4, 300, relax=2.0, first=True
    )
    assert np.any(code == REACHED) and np.all((code == REACHED) | (code == RUNNING))
    assert np.all(k == k.max())  # one loop: every start made the same number of steps


def test_the_planner_table_of_a_scene(tmp_path):
    """Planner settings are the [planner] table's, checked by name; the scene's own keys
    describe the problem only (a setting at the top is refused, naming its new place)."""
    text = "[planner]\nweight = 2.5\n[planner.local]\nstarts = 4\n"
    scene = load_scene(_write(tmp_path, _valid(SCENE) + "\n" + text))
    assert dict(scene.planner) == {"weight": 2.5, "local.starts": 4}
    settings = ek.PlannerSettings().with_overrides(dict(scene.planner))
    assert (settings.weight, settings.local.starts) == (2.5, 4)
    assert load_scene(_write(tmp_path, _valid(SCENE))).planner == ()
    for bad, key in (
        ("[planner]\nweight = 0.0", "planner.weight"),
        ("[planner.local]\nstarts = 0", "planner.local.starts"),
        ("[planner.local]\nstarts = 1.5", "planner.local.starts"),
        ("[planner]\nspeed = 3", "planner.speed"),
        ("[planner.seed]\nnominal_speed = -1", "planner.seed.nominal_speed"),
    ):
        with pytest.raises(InputError) as info:
            load_scene(_write(tmp_path, _valid(SCENE) + "\n" + bad + "\n"))
        assert info.value.argument == key, bad
    with pytest.raises(InputError) as info:
        load_scene(_write(tmp_path, "weight = 2.5\n" + _valid(SCENE)))
    assert info.value.argument == "weight" and "[planner]" in str(info.value)


# -- the checker on piecewise-constant controls and headings ---------------------------------


@dataclasses.dataclass(frozen=True, init=False)
class _Pieces(OrthogonalBasis):
    """Controls held on intervals of the given durations (as a peer's zero-order hold): a
    real :class:`OrthogonalBasis` subclass with its own constructor, as the built-in bases have."""

    durations: tuple[float, ...] = ()

    def __init__(self, n_inputs, durations):
        d = tuple(float(x) for x in durations)
        object.__setattr__(self, "durations", d)
        object.__setattr__(self, "sizes", (len(d),) * n_inputs)
        object.__setattr__(self, "T", float(sum(d)))
        self.__post_init__()

    @property
    def edges(self) -> np.ndarray:
        return np.concatenate([[0.0], np.cumsum(self.durations)])

    def functions(self, t, count):
        k = np.clip(
            np.searchsorted(self.edges, np.asarray(t, float), side="right") - 1, 0, count - 1
        )
        return (k[..., None] == np.arange(count)).astype(float)

    def function_norms_squared(self, count):
        return np.diff(self.edges)[:count]

    @property
    def breakpoints(self):
        return self.edges[1:-1]


def test_a_short_control_piece_is_not_stepped_over_and_headings_wrap(tmp_path):
    # A unicycle stands still, then drives 2000 m/s for 0.5 ms (between two of the
    # checker's samples): exactly 1 m; then it turns by 2π.
    text = """
system = "unicycle"
T = 2.0
start = [0.0, 0.0, 0.0]
goal = [1.0, 0.0, 0.0]
[footprint]
radius = 0.3
"""
    scene = load_scene(_write(tmp_path, text))
    basis = _Pieces(2, [0.9951, 0.0005, 1.0044])
    assert basis.T == pytest.approx(scene.T, abs=1e-15)
    v, w = [0.0, 2000.0, 0.0], [0.0, 0.0, 2.0 * np.pi / 1.0044]
    result = check(scene, basis, np.array(v + w), 100)
    # Piece by piece the jumps cost nothing (integrated across them: errors near 1e-9).
    assert result.q[-1] == pytest.approx([1.0, 0.0, 2.0 * np.pi], abs=1e-12)
    assert result.goal_error < 1e-12  # the end heading 2π is the goal's, 0, modulo 2π
    assert result.verdict == "converged"
    turned = text.replace("[1.0, 0.0, 0.0]", "[1.0, 0.0, 3.0]")
    moved = load_scene(_write(tmp_path, turned, "b.toml"))
    assert check(moved, basis, np.array(v + w), 100).goal_error == pytest.approx(3.0, rel=1e-8)
