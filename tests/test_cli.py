"""``endoik solve`` and ``endoik systems``: results, exit codes, and bad input."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers import run_cli as run

import endoik as ek
from endoik.common.errors import InputError
from endoik.robots import CarChainedForm, registry

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"

UNICYCLE_TOML = """
states = ["x", "y", "theta"]
inputs = ["v", "omega"]
G = [["cos(theta)", 0], ["sin(theta)", 0], [0, 1]]
"""


def solve_json(argv, capsys):
    code, out, err = run(["solve", *argv, "--json"], capsys)
    assert err == ""
    return code, json.loads(out)


# -- results -------------------------------------------------------------------------------


def test_solve_json_is_the_python_api_result(capsys):
    code, report = solve_json(["--q0", "10,0,0,0"], capsys)
    assert code == 0
    assert {"status", "iterations", "error", "lam", "q_final", "wall_seconds"} <= set(report)

    # The same problem through the Python API, at the library's own defaults: the
    # solver's fields, the basis's T, the system's harmonics and λ0, the map's ε.
    system = ek.chained_form()
    basis = ek.FourierBasis(system.default_harmonics)
    problem = ek.Problem.create(system, [10, 0, 0, 0], basis=basis)
    inverse = ek.ClosedFormExtendedInverse(ek.CoefficientScaling.paper(basis, 4))
    sol = ek.solve(problem, ek.JacobianIK(inverse), system.default_lam0)

    assert report["status"] == sol.status.label == "converged"
    assert report["iterations"] == int(sol.iterations)
    np.testing.assert_allclose(report["lam"], sol.lam, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(report["q_final"], sol.q_final, rtol=1e-12, atol=1e-15)
    assert report["error"] == pytest.approx(float(sol.error), rel=1e-9)
    assert report["error"] < report["tol"]
    assert report["lam0"] == pytest.approx(system.default_lam0)
    assert report["wall_seconds"] > 0


def test_exit_code_one_when_not_converged(capsys):
    code, report = solve_json(["--q0", "0,0,0,10"], capsys)  # the paper's point C
    assert code == 1
    assert report["status"] in ("singular", "max_iterations", "diverged", "non_finite")
    assert report["status"] != "converged"


def test_non_finite_run_is_a_status_with_valid_json(tmp_path, capsys):
    path = tmp_path / "blowup.toml"
    path.write_text('states = ["x"]\ninputs = ["u"]\nG = [["exp(x^2)"]]\n', encoding="utf-8")
    argv = ["--system", str(path), "--q0", "3", "--inverse", "pseudo", "--basis", "1"]
    code, out, err = run(["solve", *argv, "--json", "--plot", str(tmp_path / "p.png")], capsys)
    assert code == 1
    report = json.loads(out)
    assert report["status"] == "non_finite" and report["error"] is None
    assert "warning" in err and not (tmp_path / "p.png").exists()


def test_car_parks_from_the_command_line(capsys):
    code, report = solve_json(
        ["--system", "car", "--q0", "0,0,0,0", "--target", "0,-0.5,0,0"], capsys
    )
    assert code == 0 and report["inverse"] == "pseudo"
    np.testing.assert_allclose(report["q_final"], [0, -0.5, 0, 0], atol=1e-5)
    # The report's λ is a motion that really parks the car (recomputed independently).
    problem = ek.Problem.create(
        registry.get_system("car"),
        [0, 0, 0, 0],
        basis=ek.FourierBasis((1, 2), 1.0),
        integrator=ek.RK4(400),
    )
    np.testing.assert_allclose(
        ek.endpoint(problem, np.array(report["lam"])), [0, -0.5, 0, 0], atol=1e-5
    )


def test_car_via_the_chained_form(capsys):
    q0 = [-4.0, 1.5, 0.3, -0.2]
    code, report = solve_json(["--system", "car-chained", "--q0", ",".join(map(str, q0))], capsys)
    assert code == 0
    np.testing.assert_allclose(report["q_final"], 0.0, atol=1e-5)  # in car coordinates
    assert report["car_error"] < 1e-5
    transform = registry.get_entry("car-chained").transform
    np.testing.assert_allclose(transform.to_chained(report["q_final"]), report["q_final_chained"])


@pytest.mark.parametrize(
    "argv",
    [
        ["--system", "unicycle", "--q0", "0,0,0", "--target", "1,1,1.5"],
        ["--system", "car-trailer", "--q0", "0,0,0,0,0", "--target", "2,1,0,0,0"],
        ["--system", str(EXAMPLES / "differential_drive.py"), "--q0", "0,0,0", "--target", "1,1,0"],
        ["--system", str(EXAMPLES / "unicycle_position.toml"), "--q0", "0,0,0", "--target", "1,1"],
    ],
)
def test_robots_and_files_solve_point_to_point(argv, capsys):
    code, report = solve_json(argv, capsys)
    assert code == 0, report["message"]
    target = [float(v) for v in argv[-1].split(",")]
    np.testing.assert_allclose(report["q_final"][: len(target)], target, atol=1e-5)


def test_plot_and_animation_files(tmp_path, capsys):
    png, gif = tmp_path / "a.png", tmp_path / "a.gif"
    code, out, err = run(
        ["solve", "--q0", "10,0,0,0", "--plot", str(png), "--animate", str(gif)], capsys
    )
    assert code == 0 and err == ""
    assert "converged" in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    from PIL import Image

    with Image.open(gif) as image:
        assert image.format == "GIF" and image.n_frames > 10


def test_systems_lists_dimensions(capsys):
    code, out, _ = run(["systems", "--json"], capsys)
    assert code == 0
    rows = {r["name"]: r for r in json.loads(out)}
    assert set(rows) == set(registry.available())
    for name, row in rows.items():
        system = registry.get_system(name)
        assert (row["inputs"] + row["joints"], row["outputs"]) == (
            system.n_inputs,
            system.n_outputs,
        )
        assert row["states"] == system.n_states
    assert (rows["car"]["states"], rows["car"]["inputs"], rows["car"]["outputs"]) == (4, 2, 4)
    assert rows["car-trailers-3"]["states"] == 7
    code, out, _ = run(["systems"], capsys)
    assert code == 0 and "car-chained" in out


# -- bad input --------------------------------------------------------------------------------

A = ["--q0", "10,0,0,0"]
BAD_INPUT = {
    "nan in q0": (["--q0", "nan,0,0,0"], "--q0"),
    "inf in q0": (["--q0", "10,0,0,inf"], "--q0"),
    "nan in target": (A + ["--target", "0,nan,0,0"], "--target"),
    "inf in lam0": (A + ["--lam0", "1,2,3,4,5,6,7,-inf"], "--lam0"),
    "text in q0": (["--q0", "ten,0,0,0"], "--q0"),
    "text for T": (A + ["--T", "long"], "--T"),
    "text for gamma": (A + ["--gamma", "fast"], "--gamma"),
    "fraction for steps": (A + ["--steps", "1.5"], "--steps"),
    "text in basis": (A + ["--basis", "one,two"], "--basis"),
    "short q0": (["--q0", "10,0,0"], "--q0"),
    "long target": (A + ["--target", "0,0,0,0,0"], "--target"),
    "short lam0": (A + ["--lam0", "1,2"], "--lam0"),
    "short basis": (A + ["--basis", "1"], "--basis"),
    "T zero": (A + ["--T", "0"], "--T"),
    "T negative": (A + ["--T", "-1"], "--T"),
    "gamma zero": (A + ["--gamma", "0"], "--gamma"),
    "gamma negative": (A + ["--gamma", "-0.2"], "--gamma"),
    "gamma nan": (A + ["--gamma", "nan"], "--gamma"),
    "tol zero": (A + ["--tol", "0"], "--tol"),
    "eps negative": (A + ["--eps", "-1e-9"], "--eps"),
    "steps zero": (A + ["--steps", "0"], "--steps"),
    "max-iter negative": (A + ["--max-iter", "-1"], "--max-iter"),
    "unknown system": (A + ["--system", "hovercraft"], "--system"),
    "unknown inverse": (A + ["--inverse", "magic"], "--inverse"),
    "damped without eps": (A + ["--inverse", "damped", "--eps", "0"], "--eps"),
    "missing system file": (A + ["--system", "nowhere.toml"], "--system"),
    "basis too small": (A + ["--basis", "0,0"], "--basis"),
    "unicycle basis too small": (
        ["--system", "unicycle", "--q0", "0,0,0", "--basis", "0,0"],
        "--basis",
    ),
    "car heading outside the domain": (["--system", "car-chained", "--q0", "0,0,2,0"], "--q0"),
    "car steering outside the domain": (
        ["--system", "car-chained", "--q0", "0,0,0,0", "--target", "0,0,0,-1.6"],
        "--target",
    ),
    "plot suffix": (A + ["--plot", "out.txt"], "--plot"),
    "animation suffix": (A + ["--animate", "out.mp4"], "--animate"),
    "missing q0": ([], "--q0"),
    "unknown option": (A + ["--colour", "red"], "--colour"),
}

BAD_FILES = {
    "malformed TOML": ("states = [", "valid TOML"),
    "expression that does not parse": (
        UNICYCLE_TOML.replace('"cos(theta)"', '"cos(theta"'),
        "G[0][0]",
    ),
    "unknown symbol": (UNICYCLE_TOML.replace('"sin(theta)"', '"sin(psi)"'), "'psi'"),
    "G of the wrong shape": (UNICYCLE_TOML.replace("[0, 1]]", "[0, 1, 0]]"), "G[2]"),
    "G with a missing row": (UNICYCLE_TOML.replace(", [0, 1]]", "]"), "3 rows"),
    "no G at all": (UNICYCLE_TOML.split("G =")[0], "'G'"),
}


def assert_one_clean_line(code, out, err, must_contain):
    assert code == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("endoik: error: ")
    assert "Traceback" not in err
    assert must_contain in lines[0], lines[0]


@pytest.mark.parametrize("case", sorted(BAD_INPUT))
def test_bad_input_gives_one_line_and_exit_code_2(case, capsys):
    argv, must_contain = BAD_INPUT[case]
    assert_one_clean_line(*run(["solve", *argv], capsys), must_contain)


@pytest.mark.parametrize("case", sorted(BAD_FILES))
def test_bad_system_files_give_one_line_and_exit_code_2(case, tmp_path, capsys):
    text, must_contain = BAD_FILES[case]
    path = tmp_path / "robot.toml"
    path.write_text(text, encoding="utf-8")
    argv = ["solve", "--system", str(path), "--q0", "0,0,0"]
    code, out, err = run(argv, capsys)
    assert_one_clean_line(code, out, err, must_contain)
    assert "robot.toml" in err


def test_python_file_that_fails_gives_one_line(tmp_path, capsys):
    path = tmp_path / "robot.py"
    path.write_text("import numpy\nraise ValueError('no robot today')\n", encoding="utf-8")
    code, out, err = run(["solve", "--system", str(path), "--q0", "0,0,0"], capsys)
    assert_one_clean_line(code, out, err, "no robot today")


# -- the same checks in the Python API ----------------------------------------------------------


def _chained_problem(**kw):
    return ek.Problem.create(registry.get_system("chained"), **kw)


API_CASES = {
    "nan in q0": lambda: _chained_problem(q0=[math.nan, 0, 0, 0]),
    "short target": lambda: _chained_problem(q0=[1, 0, 0, 0], target=[0, 0]),
    "T zero": lambda: ek.FourierBasis((1, 2), T=0.0),
    "basis too small": lambda: _chained_problem(q0=[1, 0, 0, 0], basis=ek.FourierBasis((0, 0))),
    "gamma zero": lambda: ek.JacobianIK(ek.Pseudoinverse(), gamma=0.0),
    "tol zero": lambda: ek.JacobianIK(ek.Pseudoinverse(), tol=0.0),
    "max_iter negative": lambda: ek.JacobianIK(ek.Pseudoinverse(), max_iter=-1),
    "steps zero": lambda: ek.RK4(steps=0),
    "eps negative": lambda: registry.make_inverse("extended", ek.FourierBasis((1, 2)), 4, -1.0),
    "unknown inverse": lambda: registry.make_inverse("magic", ek.FourierBasis((1, 2)), 4),
    "unknown system": lambda: registry.get_system("hovercraft"),
    "missing file": lambda: registry.resolve("nowhere.py"),
    "car outside the domain": lambda: CarChainedForm().to_chained([0, 0, 0, 2.0]),
    "bad lam0 in solve": lambda: ek.solve(
        _chained_problem(q0=[1, 0, 0, 0]), ek.JacobianIK(ek.Pseudoinverse()), [1.0, 2.0]
    ),
}


@pytest.mark.parametrize("case", sorted(API_CASES))
def test_python_api_raises_typed_errors(case):
    with pytest.raises(InputError) as info:
        API_CASES[case]()
    assert info.value.argument and info.value.expected


# -- a few real processes: the console entry point never prints a traceback ---------------------


def _process(*args, cwd=None):
    env = dict(os.environ, ENDOIK_CACHE_DIR="off")
    code = "import sys; from endoik.cli import main; sys.argv[0] = 'endoik'; main()"
    return subprocess.run(
        [sys.executable, "-c", code, *args],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
        cwd=cwd,
    )


@pytest.mark.parametrize(
    "args, must_contain",
    [
        (["solve", "--q0", "nan,0,0,0"], "--q0"),
        (["solve", "--system", "car-chained", "--q0", "0,0,1.7,0"], "π/2"),
    ],
)
def test_process_bad_input_exit_code_2_without_traceback(args, must_contain):
    proc = _process(*args)
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert "Traceback" not in proc.stderr and must_contain in proc.stderr


def test_process_bad_system_file(tmp_path):
    (tmp_path / "robot.toml").write_text(UNICYCLE_TOML.replace("theta)", "phi)", 1))
    proc = _process("solve", "--system", "robot.toml", "--q0", "0,0,0", cwd=tmp_path)
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1 and "Traceback" not in proc.stderr
    assert "unknown symbol 'phi'" in proc.stderr


def test_process_solve_exit_codes():
    proc = _process("solve", "--q0", "10,0,0,0", "--json", "--max-iter", "5")
    assert proc.returncode == 1, proc.stderr
    report = json.loads(proc.stdout)
    assert report["status"] == "max_iterations" and report["iterations"] == 5
    proc = _process("--version")
    assert proc.returncode == 0 and proc.stdout.startswith("endoik ")


@pytest.mark.parametrize(
    "args", [["--version"], ["--help"], ["plan", "--help"], ["solve", "--bogus"]]
)
def test_commands_that_compute_nothing_do_not_import_jax(args):
    """``--version``, ``--help`` and a refused argument answer without JAX or NumPy."""
    import subprocess
    import sys

    code = (
        "import sys\nfrom endoik.cli import main\n"
        "try:\n    main(sys.argv[1:])\nexcept SystemExit:\n    pass\n"
        "print(sorted(m for m in ('jax', 'numpy', 'scipy') if m in sys.modules))"
    )
    done = subprocess.run(
        [sys.executable, "-c", code, *args], capture_output=True, text=True, timeout=60
    )
    assert done.stdout.strip().splitlines()[-1] == "[]", done.stdout + done.stderr


def test_the_documented_solve_defaults_are_the_library_s():
    """The defaults the guide's option table names are those ``endoik solve`` takes."""
    from pathlib import Path

    from endoik.apps.solve_task import library_defaults

    d = library_defaults()
    page = (Path(__file__).resolve().parents[1] / "docs" / "guides" / "cli.md").read_text()
    row = next(line for line in page.splitlines() if line.startswith("| `--gamma`, `--eps`"))
    documented = [float(v) for v in row.rstrip(" |").rsplit(":", 1)[1].split(",")]
    assert documented == [d["gamma"], d["eps"], d["tol"], d["max_iter"]]
    steps = next(line for line in page.splitlines() if line.startswith("| `--steps` |"))
    assert float(steps.rstrip(" |").rsplit(":", 1)[1]) == d["steps"]
