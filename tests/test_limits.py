"""Bounded resources: every input of the table in issue 10, part 4, gets an answer.

Sizes that cannot run are refused before anything is allocated (checked on the
peak memory of a child process), absurd magnitudes are refused with the range
that makes sense, system files that exit, raise, hang or hold huge powers are
errors of that file, and Ctrl-C ends a running solve with exit code 130.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from helpers import CTRL_C_AT_ITS_DEFAULT

import endoik as ek
from endoik.cli import main
from endoik.common import resources
from endoik.common.errors import InputError
from endoik.robots import car_trailers, registry, sysfile

SRC = str(Path(__file__).resolve().parents[1] / "src")
A = ["solve", "--q0", "10,0,0,0"]
CHILD_PEAK_LIMIT = 1.5 * 1024**3
"""Peak resident memory a refused command may reach: importing JAX and endoik, nothing more."""


def _child_env(**extra):
    env = dict(os.environ, PYTHONPATH=SRC, ENDOIK_CACHE_DIR="off", JAX_PLATFORMS="cpu")
    env.update(extra)
    return env


def _cli_command(args):
    return [sys.executable, "-c", "from endoik.cli import main; main()", *args]


# The child writes its own peak memory at exit: VmHWM of /proc/self/status belongs
# to the program after exec.  (ru_maxrss does not: it keeps the peak of the forked
# copy of this test process, gigabytes late in a full run.)
_PEAK_CHILD = """
import atexit, os

def _peak():
    with open("/proc/self/status") as f:
        kib = next(line.split()[1] for line in f if line.startswith("VmHWM"))
    with open(os.environ["ENDOIK_TEST_PEAK_FILE"], "w") as out:
        out.write(kib)

atexit.register(_peak)
from endoik.cli import main
main()
"""


def _run_child(args, timeout=120):
    """Run the CLI in a child: its exit code, stderr and its own peak resident memory in bytes."""
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        peak_file = Path(tmp) / "peak"
        env = _child_env(ENDOIK_TEST_PEAK_FILE=str(peak_file))
        proc = subprocess.run(
            [sys.executable, "-c", _PEAK_CHILD, *args],
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
            timeout=timeout,
        )
        peak = int(peak_file.read_text()) * 1024 if peak_file.exists() else None
    assert peak is not None, proc.stderr
    return proc.returncode, proc.stderr, peak


def _one_error_line(err: str, *words: str) -> str:
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("endoik: error:"), err
    for word in words:
        assert word in lines[0], (word, lines[0])
    return lines[0]


def _cli(capsys, args):
    """Run the CLI in-process: exit code and stderr."""
    try:
        code = main(args)
    except SystemExit as exc:
        code = exc.code
    return code, capsys.readouterr().err


# -- sizes that cannot run ------------------------------------------------------------

SIZES = {
    "steps 1e7": (A + ["--steps", "10000000"], "--steps", str(resources.MAX_STEPS)),
    "basis 100000,100000": (
        A + ["--basis", "100000,100000"],
        "--basis",
        str(resources.MAX_COEFFICIENTS),
    ),
    "chained-30000": (["solve", "--system", "chained-30000", "--q0", "0"], "--system", "1000"),
    "car-trailers-100": (
        ["solve", "--system", "car-trailers-100", "--q0", "0"],
        "--system",
        "20",
    ),
    "track steps 1e7": (
        ["track", "--steps", "10000000"],
        "--steps",
        str(resources.MAX_TRACKING_STEPS),
    ),
}


@pytest.mark.parametrize("args, flag, limit", SIZES.values(), ids=SIZES.keys())
def test_sizes_beyond_the_machine_are_refused_before_allocating(args, flag, limit):
    code, err, peak = _run_child(args)
    assert code == 2, err
    _one_error_line(err, flag, limit)
    assert peak < CHILD_PEAK_LIMIT, f"peak {peak / 1e9:.2f} GB"


def test_an_atlas_too_large_is_refused_before_its_store_is_written(tmp_path):
    out = tmp_path / "atlas"
    args = ["atlas", "--steps", "10000000", "--resolution", "5", "--out", str(out)]
    code, err, peak = _run_child(args)
    assert code == 2, err
    _one_error_line(err, "--steps", str(resources.MAX_STEPS))
    assert not out.exists()


def test_the_library_refuses_the_same_sizes():
    chained = ek.chained_form()
    with pytest.raises(InputError, match="steps"):
        ek.Problem.create(chained, np.zeros(4), integrator=ek.RK4(10_000_000))
    with pytest.raises(InputError, match="harmonics"):  # refused when the basis is built
        ek.Problem.create(chained, np.zeros(4), basis=ek.FourierBasis((100_000, 100_000)))
    with pytest.raises(InputError, match="1000"):
        registry.get_system("chained-30000")
    with pytest.raises(InputError, match="20"):
        registry.get_system("car-trailers-100")
    with pytest.raises(InputError, match="trailers"):
        car_trailers(registry.FAMILY_LIMITS["car-trailers"] + 1)
    # the largest members of the families are still built (building allocates nothing)
    assert registry.get_system("chained-1000").n_states == 1000
    assert registry.get_system("car-trailers-20").n_states == 24


def test_the_memory_estimate_refuses_what_does_not_fit(capsys, monkeypatch):
    """Below the caps, a solve estimated to need more than the available memory is refused."""
    n, m, p, steps = 4, 2, 8, 900_000
    need = resources.estimate_bytes(n, m, p, steps)
    assert need > resources.estimate_bytes(n, m, p, steps // 2)  # grows with every size
    assert need < resources.estimate_bytes(n, m, p + 1, steps)
    assert need < resources.estimate_bytes(n + 1, m, p, steps)
    monkeypatch.setenv("ENDOIK_MEMORY_LIMIT", str(int(need / resources.MEMORY_FRACTION) - 1))
    with pytest.raises(InputError, match="fits in memory"):
        resources.check_problem(n, m, p, steps)
    monkeypatch.setenv("ENDOIK_MEMORY_LIMIT", str(int(need / resources.MEMORY_FRACTION) + 1))
    resources.check_problem(n, m, p, steps)  # just fits

    monkeypatch.setenv("ENDOIK_MEMORY_LIMIT", "1G")
    code, err = _cli(capsys, A + ["--steps", str(steps)])
    assert code == 2
    _one_error_line(err, "--steps", "fits in memory", "1.0 GiB available")
    code, err = _cli(capsys, A + ["--basis", "2000,2000"])
    assert code == 2
    _one_error_line(err, "--basis", "fits in memory")
    with pytest.raises(InputError, match="fits in memory"):
        ek.Problem.create(ek.chained_form(), np.zeros(4), integrator=ek.RK4(steps))


def test_available_memory_is_read_from_the_machine(monkeypatch):
    monkeypatch.delenv("ENDOIK_MEMORY_LIMIT", raising=False)
    have = resources.available_bytes()
    if have is None:
        pytest.skip("this platform does not say how much memory is available")
    assert have > 0
    monkeypatch.setenv("ENDOIK_MEMORY_LIMIT", "2G")
    assert resources.available_bytes() == 2 * 1024**3
    monkeypatch.setenv("ENDOIK_MEMORY_LIMIT", "lots")
    with pytest.raises(InputError, match="ENDOIK_MEMORY_LIMIT"):
        resources.available_bytes()


# -- absurd magnitudes ----------------------------------------------------------------

MAGNITUDES = {
    "q0 1e308": (["solve", "--q0", "1e308,0,0,0"], "--q0", "1e+06"),
    "target 1e308": (A + ["--target", "1e308,0,0,0"], "--target", "1e+06"),
    "lam0 1e308": (A + ["--lam0", "1e308,0,0,0,0,0,0,0"], "--lam0", "1e+06"),
    "eps 1e308": (A + ["--eps", "1e308"], "--eps", "[0, 1000]"),
    "tol 1e308": (A + ["--tol", "1e308"], "--tol", "[1e-15, 1]"),
    "tol below round-off": (A + ["--tol", "1e-20"], "--tol", "[1e-15, 1]"),
    "gamma 1e308": (A + ["--gamma", "1e308"], "--gamma", "(0, 2]"),
    "max-iter 1e20": (A + ["--max-iter", "1" + "0" * 20], "--max-iter", "1000000000"),
}


@pytest.mark.parametrize("args, flag, range_", MAGNITUDES.values(), ids=MAGNITUDES.keys())
def test_absurd_magnitudes_are_refused_with_the_range(capsys, args, flag, range_):
    code, err = _cli(capsys, args)
    assert code == 2
    _one_error_line(err, flag, range_)


def test_the_library_refuses_absurd_magnitudes():
    chained = ek.chained_form()
    with pytest.raises(InputError, match="q0"):
        ek.Problem.create(chained, [1e308, 0, 0, 0])
    with pytest.raises(InputError, match="target"):
        ek.Problem.create(chained, np.zeros(4), target=[0, 0, 0, -2e6])
    basis = ek.FourierBasis((1, 2))
    for name in registry.INVERSES:
        with pytest.raises(InputError, match="eps"):
            registry.make_inverse(name, basis, 4, eps=1e308)
    with pytest.raises(InputError, match="eps"):
        registry.make_inverse("damped", basis, 4, eps=0.0)
    ek.Problem.create(chained, [1e6, 0, 0, -1e6])  # the edge of the range is accepted
    for bad in (dict(tol=1e308), dict(tol=0.0), dict(max_iter=10**20)):
        with pytest.raises(InputError, match=next(iter(bad))):
            ek.JacobianIK(ek.Pseudoinverse(), **bad)


def test_a_tolerance_at_the_edge_of_its_range_is_an_honest_answer(capsys):
    """tol = 1 is accepted, and its "converged" is true of the end point."""
    code = main(A + ["--tol", "1", "--json"])
    report = json.loads(capsys.readouterr().out)
    assert code == 0 and report["status"] == "converged"
    miss = np.linalg.norm(np.array(report["q_final"]) - np.array(report["target"]))
    assert miss < 1.0 and report["verified_error"] < 1.0


# -- system files ---------------------------------------------------------------------


def _toml(tmp_path, entry, name="power.toml"):
    path = tmp_path / name
    path.write_text(f'states = ["x", "y"]\ninputs = ["u"]\nG = [["{entry}"], [1]]\n')
    return path


@pytest.mark.parametrize("entry", ["9**9**9**9", "9^9^9^9", "2**1000", "1e200*1e200", "x**(10^9)"])
def test_huge_powers_in_a_toml_file_are_refused_without_evaluating(capsys, tmp_path, entry):
    path = _toml(tmp_path, entry)
    with pytest.raises(InputError, match=r"power\.toml: G\[0\]\[0\]"):
        sysfile.load(path)
    code, err = _cli(capsys, ["solve", "--system", str(path), "--q0", "0,0"])
    assert code == 2
    _one_error_line(err, "power.toml", "G[0][0]")


def test_moderate_powers_still_mean_what_they_say(tmp_path):
    path = _toml(tmp_path, "(x + 1)^3 + 2**10 * y**-2 + x**(1/2)")
    system = sysfile.load(path)
    x, y = 0.3, 0.7
    g = np.asarray(system.vector_fields(np.array([x, y])))
    expected = (x + 1) ** 3 + 2**10 * y**-2 + x**0.5
    np.testing.assert_allclose(g[0, 0], expected, rtol=1e-14)


PYTHON_FILES = {
    "sys.exit(0)": ("import sys\nsys.exit(0)\n", "sys.exit(0)"),
    "raise": ("raise RuntimeError('broken on purpose')\n", "RuntimeError"),
    "KeyboardInterrupt": ("raise KeyboardInterrupt\n", "KeyboardInterrupt"),
    "system() exits": ("import sys\ndef system():\n    sys.exit(3)\n", "sys.exit(3)"),
}


@pytest.mark.parametrize("text, says", PYTHON_FILES.values(), ids=PYTHON_FILES.keys())
def test_a_python_file_that_exits_or_raises_is_an_error_of_that_file(capsys, tmp_path, text, says):
    path = tmp_path / "robot.py"
    path.write_text(text)
    code, err = _cli(capsys, ["solve", "--system", str(path), "--q0", "0,0,0"])
    assert code == 2
    _one_error_line(err, "robot.py", says)


def _loading_threads(name):
    return [t for t in threading.enumerate() if t.name == f"loading {name}"]


@pytest.mark.parametrize(
    "name, text",
    [
        ("spins.py", "while True:\n    pass\n"),
        ("spins.toml", None),
    ],
)
def test_a_file_that_does_not_finish_loading_is_an_error_of_that_file(
    capsys, tmp_path, monkeypatch, name, text
):
    monkeypatch.setenv("ENDOIK_LOAD_TIME_LIMIT", "0.5")
    path = tmp_path / name
    if text is None:  # a TOML file whose parsing is held up
        path = _toml(tmp_path, "x", name)
        monkeypatch.setattr(sysfile, "system_from_dict", _spin_forever)
    else:
        path.write_text(text)
    code, err = _cli(capsys, ["solve", "--system", str(path), "--q0", "0,0"])
    assert code == 2
    _one_error_line(err, name, "loads within 0.5 s")
    deadline = time.monotonic() + 30  # the loader was told to stop: wait for it to end
    while _loading_threads(name) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _loading_threads(name)


def _spin_forever(*args, **kwargs):
    while True:
        pass


# -- Ctrl-C ---------------------------------------------------------------------------


def _cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
def test_ctrl_c_stops_a_long_solve_with_exit_code_130():
    args = A + ["--max-iter", "10000000", "--gamma", "1e-9", "--json"]
    code = CTRL_C_AT_ITS_DEFAULT + "from endoik.cli import main; main()"
    proc = subprocess.Popen(
        [sys.executable, "-c", code, *args],
        env=_child_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    try:
        # Busy long enough to be past the imports and compilation, inside the solve.
        deadline = time.monotonic() + 120
        while _cpu_seconds(proc.pid) < 6.0:
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "the solve never got busy"
            time.sleep(0.1)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=30)  # a generous safety limit, not a timing
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 130, err
    assert err.decode().strip().splitlines() == ["endoik: interrupted"]
    assert out == b""
