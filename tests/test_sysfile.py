"""User-defined systems from TOML and Python files."""

from __future__ import annotations

import math
from pathlib import Path

import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import endoik as ek
from endoik.common.errors import InputError, SystemDefinitionError
from endoik.paper.experiment import PAPER_LAM0, paper_solver
from endoik.robots import registry, sysfile

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"

GOOD = """
name = "unicycle"
states = ["x", "y", "theta"]
inputs = ["v", "omega"]
G = [
  ["cos(theta)", 0],
  ["sin(theta)", 0],
  [0, 1],
]
"""


def write(tmp_path, text, name="system.toml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def chained_from_file():
    return sysfile.load(EXAMPLES / "chained.toml")


@settings(max_examples=30, deadline=None)
@given(q=st.lists(st.floats(-10, 10), min_size=4, max_size=4))
def test_toml_chained_form_has_the_builtin_vector_fields(chained_from_file, q):
    q = jnp.asarray(q)
    expected = ek.chained_form().vector_fields(q)
    np.testing.assert_array_equal(np.asarray(chained_from_file.vector_fields(q)), expected)


def test_toml_chained_form_gives_the_builtin_solution(chained_from_file):
    basis = ek.FourierBasis((1, 2), 1.0)
    results = []
    for system in (chained_from_file, registry.get_system("chained")):
        problem = ek.Problem.create(system, [10.0, 0, 0, 0], basis=basis)
        results.append(ek.solve(problem, paper_solver(), PAPER_LAM0))
    from_file, builtin = results
    assert chained_from_file.default_lam0 == pytest.approx(PAPER_LAM0)
    assert from_file.success and builtin.success
    assert int(from_file.iterations) == int(builtin.iterations)
    np.testing.assert_allclose(from_file.lam, builtin.lam, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(from_file.states, builtin.states, rtol=1e-12, atol=1e-14)


def test_toml_car_with_parameters_matches_the_builtin_car(tmp_path):
    path = write(
        tmp_path,
        """
states = ["x", "y", "theta", "phi"]
inputs = ["v", "w"]
G = [["cos(theta)*cos(phi)", 0], ["sin(theta)*cos(phi)", 0], ["sin(phi)/l", 0], [0, 1]]
[parameters]
l = 1.7
""",
    )
    system = sysfile.load(path)
    assert system.name == "system" and system.state_names == ("x", "y", "theta", "phi")
    from endoik.robots import car

    builtin = car(1.7)
    rng = np.random.default_rng(3)
    for q in rng.uniform(-1.5, 1.5, size=(10, 4)):
        np.testing.assert_allclose(
            np.asarray(system.vector_fields(jnp.asarray(q))),
            np.asarray(builtin.vector_fields(jnp.asarray(q))),
            rtol=1e-14,
            atol=1e-15,
        )


def test_toml_output_map_and_defaults():
    system = sysfile.load(EXAMPLES / "unicycle_position.toml")
    assert (system.n_states, system.n_inputs, system.n_outputs) == (3, 2, 2)
    assert system.output_names == ("x", "y")
    np.testing.assert_allclose(np.asarray(system.output(jnp.array([1.0, 2.0, 3.0]))), [1, 2])
    assert system.extras["default_inverse"] == "pseudo"
    assert registry.default_inverse(system) == "pseudo"


def test_python_system_file():
    system = sysfile.load(EXAMPLES / "differential_drive.py")
    assert isinstance(system, ek.ControlSystem)
    assert (system.n_states, system.n_inputs) == (3, 2)
    q = jnp.array([0.0, 0.0, math.pi / 3])
    qdot = np.asarray(system.velocity(q, jnp.array([2.0, 2.0])))  # equal wheel speeds: straight
    np.testing.assert_allclose(qdot, [0.2 * math.cos(math.pi / 3), 0.2 * math.sin(math.pi / 3), 0])
    qdot = np.asarray(system.velocity(q, jnp.array([-1.0, 1.0])))  # opposite: turn on the spot
    np.testing.assert_allclose(qdot, [0.0, 0.0, 0.4], atol=1e-15)


def test_resolve_finds_names_and_files():
    assert registry.resolve("car").system is registry.get_system("car")
    entry = registry.resolve(str(EXAMPLES / "chained.toml"))
    assert entry.name == "chained-from-file" and entry.source.endswith("chained.toml")


# -- errors ---------------------------------------------------------------------------------

BAD_TOML = [
    # (file text, exception type, words the message must contain)
    ("states = [", InputError, ["valid TOML"]),
    ('states = ["x"]\ninputs = ["u"]', InputError, ["'G'"]),
    (GOOD.replace('inputs = ["v", "omega"]\n', ""), InputError, ["inputs"]),
    (GOOD + "colour = 3\n", InputError, ["colour"]),
    (GOOD.replace('"cos(theta)"', '"cos(theta"'), InputError, ["G[0][0]", "parses"]),
    (GOOD.replace('"cos(theta)"', '"cos(z)"'), InputError, ["G[0][0]", "unknown symbol 'z'"]),
    (GOOD.replace('"sin(theta)"', '"frob(theta)"'), InputError, ["G[1][0]", "'frob'"]),
    (GOOD.replace('"sin(theta)"', '"sin(v)"'), InputError, ["G[1][0]", "'v'"]),
    (GOOD.replace('"cos(theta)"', "\"__import__('os')\""), InputError, ["G[0][0]"]),
    (GOOD.replace('"cos(theta)"', '"theta.real"'), InputError, ["G[0][0]", "arithmetic"]),
    (GOOD.replace('"cos(theta)"', '"sqrt(-1)*theta"'), InputError, ["G[0][0]", "real"]),
    (GOOD.replace('"cos(theta)"', "true"), InputError, ["G[0][0]"]),
    (GOOD.replace("  [0, 1],\n", ""), SystemDefinitionError, ["G", "3 rows", "2 rows"]),
    (GOOD.replace("[0, 1]", "[0, 1, 2]"), SystemDefinitionError, ["G[2]", "3 entries"]),
    (GOOD.replace('["x", "y", "theta"]', '["x", "x", "theta"]'), InputError, ["distinct"]),
    (GOOD.replace('"theta"]', '"the ta"]'), InputError, ["identifiers"]),
    (GOOD.replace('"omega"]', '"theta"]'), InputError, ["inputs", "different"]),
    (GOOD + "k = []\n", SystemDefinitionError, ["k"]),
    (GOOD + "[parameters]\nl = 'long'\n", InputError, ["parameters.l", "number"]),
    (GOOD + "[defaults]\nharmonics = [1]\n", InputError, ["harmonics"]),
    (GOOD + "[defaults]\nharmonics = [1, 1]\nlam0 = [1, 2]\n", InputError, ["lam0", "6"]),
    (GOOD + "[defaults]\ninverse = 'magic'\n", InputError, ["inverse", "extended"]),
]


@pytest.mark.parametrize("text, kind, words", BAD_TOML)
def test_bad_toml_files_raise_typed_errors(tmp_path, text, kind, words):
    path = write(tmp_path, text)
    with pytest.raises(kind) as info:
        sysfile.load(path)
    message = str(info.value)
    assert "system.toml" in message
    for word in words:
        assert word in message, message
    assert "\n" not in message


BAD_PYTHON = [
    ("x = 1\n", ["no `system`"]),
    ("system = 42\n", ["ControlSystem", "int"]),
    ("raise RuntimeError('boom')\n", ["RuntimeError", "boom"]),
    ("def broken(:\n", ["SyntaxError"]),
    (
        "import jax.numpy as jnp\nimport endoik as ek\n"
        "system = ek.ControlSystem.from_functions(lambda q: jnp.ones(3), n_states=2)\n",
        ["G"],
    ),
]


@pytest.mark.parametrize("text, words", BAD_PYTHON)
def test_bad_python_files_raise_typed_errors(tmp_path, text, words):
    path = write(tmp_path, text, "robot.py")
    with pytest.raises(InputError) as info:
        sysfile.load(path)
    message = str(info.value)
    assert "robot.py" in message
    for word in words:
        assert word in message, message


def test_missing_and_unsupported_files(tmp_path):
    with pytest.raises(InputError) as info:
        sysfile.load(tmp_path / "nowhere.toml", argument="--system")
    assert info.value.argument == "--system" and "nowhere.toml" in str(info.value)
    with pytest.raises(InputError) as info:
        sysfile.load(write(tmp_path, GOOD, "system.yaml"), argument="--system")
    assert ".toml or .py" in str(info.value)
    with pytest.raises(InputError) as info:
        registry.resolve("no-such-robot", "--system")
    assert info.value.argument == "--system" and "car" in str(info.value)
