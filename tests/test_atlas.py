"""The convergence atlas: per-point results, resuming after SIGKILL or Ctrl-C, losing a
worker, damaged tiles.

Grids are tiny; the solves that would be slow are shared through module-scoped
fixtures.  Worker processes and command-line runs share one on-disk
compilation cache, so only the first process that needs a program compiles it.

No outcome depends on the speed of the machine: an interrupted run is held
after a given number of finished tiles (:data:`_GATED_CLI`), and a worker is
killed while it holds a task that waits for it (:data:`_HOLD_ONE_TASK`); the
tests wait on those events, with a generous timeout only as a safety net.
"""

from __future__ import annotations

import json
import os
import select
import shutil
import signal
import subprocess
import sys
import threading
import warnings

import numpy as np
import pytest
from helpers import CTRL_C_AT_ITS_DEFAULT

import endoik as ek
from endoik.apps.atlas import (
    AtlasStore,
    draw_pictures,
    make_spec,
    open_atlas,
    read_spec,
    run_atlas,
    summarize,
)
from endoik.apps.atlas.build import DEFAULTS, basis_from_spec
from endoik.apps.atlas.plugin import CompilationCache
from endoik.apps.atlas.store import DamagedTileWarning
from endoik.common.errors import InputError

distributed = pytest.importorskip("distributed")

VARIABLES = ("status", "iterations", "error", "verified_error", "min_measure", "min_rcond", "lam")

# A sweep slow enough to be interrupted: γ = 0.2 needs ~70 iterations per point,
# one grid row per task.
SLOW = dict(resolution=15, chunk=15, gammas=(0.2,))
SLOW_CLI = ["--resolution", "15", "--chunk", "15", "--gamma", "0.2"]
SLOW_TASKS = 15
# The small atlas: the default settings and the pseudoinverse, 9 × 9 (x = 0 is a column),
# tiles of 3 rows.
SMALL = dict(resolution=9, chunk=27, inverses=("extended", "pseudo"))
QUIET = dict(dashboard_address=None, scheduler_kwargs={"dashboard_address": ":0"})


@pytest.fixture(scope="module")
def cache_dir(tmp_path_factory):
    """A compilation cache for the worker processes and CLI runs of this module."""
    path = tmp_path_factory.mktemp("jax-cache")
    old = os.environ.get("ENDOIK_CACHE_DIR")
    os.environ["ENDOIK_CACHE_DIR"] = str(path)
    yield path
    if old is None:
        os.environ.pop("ENDOIK_CACHE_DIR", None)
    else:
        os.environ["ENDOIK_CACHE_DIR"] = old


@pytest.fixture(scope="module")
def threads_client():
    """A Dask client whose single worker is a thread of this process (shares its JIT cache)."""
    with distributed.Client(processes=False, n_workers=1, threads_per_worker=1, **QUIET) as client:
        yield client


@pytest.fixture(scope="module")
def slow_reference(tmp_path_factory, threads_client):
    """The slow sweep, uninterrupted."""
    path = tmp_path_factory.mktemp("reference") / "atlas.zarr"
    run = run_atlas(make_spec(**SLOW), path, client=threads_client, progress=False)
    assert run.chunks_computed == run.chunks_total == SLOW_TASKS
    return path


@pytest.fixture(scope="module")
def small_atlas(tmp_path_factory, threads_client):
    path = tmp_path_factory.mktemp("small") / "atlas.zarr"
    spec = make_spec(**SMALL)
    assert spec.tile_shape == (3, 9) and spec.n_tasks == 2 * 3
    run = run_atlas(spec, path, client=threads_client, progress=False)
    assert (run.chunks_computed, run.chunks_reused) == (6, 0)
    return path


def _load(path) -> dict:
    ds = open_atlas(path)
    return {name: np.asarray(ds[name].values) for name in VARIABLES + ("completed",)}


def _assert_same_store(a, b):
    da, db = _load(a), _load(b)
    for name in da:
        np.testing.assert_array_equal(da[name], db[name], err_msg=name)


def _completed(path) -> int:
    import zarr

    try:
        return int(np.sum(zarr.open_group(str(path), mode="r")["completed"][...]))
    except Exception:  # not created yet
        return 0


def _cli(args, cache_dir, code="from endoik.cli import main; main()", **kwargs):
    env = dict(os.environ, ENDOIK_CACHE_DIR=str(cache_dir))
    return subprocess.Popen(
        [sys.executable, "-c", code, *args],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kwargs,
    )


SAFETY_NET = 300
"""Seconds after which a wait for an event gives up (the events come far sooner)."""

_GATED_CLI = """
import os, sys, threading
from endoik.apps.atlas.store import AtlasStore
from endoik.cli import main

fd, after = int(sys.argv[1]), int(sys.argv[2])
write, written = AtlasStore.write, []

def gated(self, task, result):
    if len(written) == after:  # hold the run here: `after` tiles are on disk
        os.write(fd, b"held\\n")
        threading.Event().wait()
    write(self, task, result)
    written.append(task)

AtlasStore.write = gated
sys.exit(main(sys.argv[3:]))
"""
"""``endoik`` that writes ``after`` tiles, says so on the pipe ``fd``, and waits to be ended."""


def _gated_cli(args, cache_dir, after: int):
    """Start the gated command; return it once it holds with ``after`` finished tiles."""
    read, write = os.pipe()
    proc = _cli(
        [str(write), str(after), *args],
        cache_dir,
        code=CTRL_C_AT_ITS_DEFAULT + _GATED_CLI,
        pass_fds=(write,),
        start_new_session=True,  # its own process group, as a shell job has
    )
    os.close(write)
    try:
        ready, _, _ = select.select([read], [], [], SAFETY_NET)
        said = os.read(read, 16) if ready else b""
    finally:
        os.close(read)
    if said != b"held\n":
        os.killpg(proc.pid, signal.SIGKILL)
        _, err = proc.communicate()
        pytest.fail(f"the run did not reach {after} finished tiles: {err[-2000:]}")
    return proc


# -- the solver's per-run minimum of the measure ------------------------------------------


def test_min_measure_is_the_minimum_of_the_recorded_measure():
    from endoik.paper.experiment import paper_problem, paper_solver

    problem = paper_problem("AC")
    lam0 = problem.system.default_lam0
    recorded = ek.solve(problem, paper_solver(gamma=1.0, max_iter=20), lam0)
    unrecorded = ek.solve(problem, paper_solver(gamma=1.0, max_iter=20, record=False), lam0)
    for i in range(2):
        expected = np.nanmin(np.abs(recorded[i].measure_history))
        assert recorded[i].min_measure == expected
        np.testing.assert_allclose(unrecorded[i].min_measure, expected, rtol=1e-12)
    # C (on the q4 axis) ends on the singular configuration λ10 = 0, where det E = 0.
    assert recorded[1].min_measure < 1e-12 * recorded[0].min_measure


# -- what an atlas holds -------------------------------------------------------------------


def test_small_atlas_equals_solving_each_point_alone(small_atlas):
    spec = read_spec(small_atlas)
    ds = open_atlas(small_atlas)
    L = DEFAULTS["extent"]
    grid = np.linspace(-L, L, 9)
    np.testing.assert_array_equal(ds["q1"].values, grid)
    np.testing.assert_array_equal(ds["q4"].values, grid)
    assert list(ds["status"].dims) == ["setting", "q4", "q1"]

    system = ek.chained_form()
    basis = ek.FourierBasis((1, 2))
    assert [s.basis for s in spec.settings] == ["fourier:1,2"] * 2
    inverses = (
        ek.ClosedFormExtendedInverse(ek.CoefficientScaling.paper(basis, 4, 1e-6)),
        ek.Pseudoinverse(),
    )
    for s, inverse in enumerate(inverses):
        solver = ek.JacobianIK(inverse, gamma=1.0, tol=1e-6, max_iter=500, record=False)
        for row, y in enumerate(grid):
            for col, x in enumerate(grid):
                problem = ek.Problem.create(system, [x, 0.0, 0.0, y], basis=basis)
                alone = ek.solve(problem, solver, system.default_lam0)
                point = ds.isel(setting=s, q4=row, q1=col)
                assert int(point["status"]) == int(alone.status_code)
                assert int(point["iterations"]) == int(alone.iterations)
                # The batched and the single program are compiled separately, so they
                # agree to round-off, not bit for bit; a diverging run amplifies it.
                rtol = 1e-9 if alone.success else 1e-6
                scale = max(1.0, float(np.max(np.abs(alone.lam))))
                np.testing.assert_allclose(point["lam"].values, alone.lam, 0, rtol * scale)
                for q in ("error", "verified_error"):
                    expected = float(getattr(alone, q))
                    np.testing.assert_allclose(float(point[q]), expected, rtol, 1e-12 * scale)
                if not alone.success:  # the extremes of a diverging run say nothing
                    continue
                for q in ("min_measure", "min_rcond"):  # O(1) when regular, ~0 at C and G
                    expected = float(getattr(alone, q))
                    np.testing.assert_allclose(float(point[q]), expected, rtol, atol=1e-12)
    assert ds["measure_name"].values.tolist() == ["det E", "σ_min(J)"]


def test_default_atlas_fails_on_the_y4_axis_and_converges_away_from_it(small_atlas, tmp_path):
    default = make_spec(resolution=9)
    spec = read_spec(small_atlas)
    assert spec.settings[0] == default.settings[0]  # setting 0 is the default one
    assert spec.settings[0].gamma == 1.0 and spec.settings[0].inverse == "extended"
    path = small_atlas
    ds = open_atlas(path).isel(setting=0)
    status = ds["status"]
    on_axis = status.sel(q1=0.0).where(ds["q4"] != 0.0, drop=True)
    assert on_axis.size == 8
    assert np.all(on_axis.values != ek.Status.CONVERGED)
    # Those runs stop where det E vanishes (λ10 → 0, the singular configuration).
    assert np.all(ds["min_measure"].sel(q1=0.0).where(ds["q4"] != 0.0, drop=True) < 1e-12)
    far = status.where(np.abs(ds["q1"]) >= DEFAULTS["extent"] / 4, drop=True)
    assert far.size == 8 * 9 and np.all(far.values == ek.Status.CONVERGED)
    # Why the band is a band: q1(T) = q01 + λ10 T, and the first row of E = J F is
    # (1, 0, 0, 0), so λ10 follows its own iteration to −q01; det E depends on λ10
    # alone along the run (eq. (31)), so min |det E| is the same all along a column.
    converged = status.values == ek.Status.CONVERGED
    lam10 = ds["lam"].values[..., 0]
    q01 = np.broadcast_to(ds["q1"].values, lam10.shape)
    np.testing.assert_allclose(lam10[converged], -q01[converged], rtol=0, atol=1e-6)
    measure = ds["min_measure"].values
    np.testing.assert_allclose(measure, np.broadcast_to(measure[:1], measure.shape), rtol=1e-9)

    summary = summarize(path)["settings"][0]
    assert summary["points"] == 81
    assert summary["statuses"]["converged"] == int(np.sum(status.values == 0))
    assert summary["converged_fraction"] == pytest.approx(summary["statuses"]["converged"] / 81)
    iterations = ds["iterations"].values[converged]
    assert summary["iterations"]["max"] == iterations.max()
    assert summary["iterations"]["mean"] == pytest.approx(iterations.mean())

    files = draw_pictures(path, tmp_path / "pictures")
    names = {f.name for f in files}
    assert {"atlas-s0.png", "iterations-s1.png", "min_measure-s0.png", "settings.png"} <= names
    assert all(f.stat().st_size > 0 for f in files)


# -- resuming ------------------------------------------------------------------------------


def test_a_tile_with_data_but_no_completion_flag_is_computed_again(tmp_path, threads_client):
    spec = make_spec(**SMALL)  # compiled already for the small atlas
    path = tmp_path / "partial.zarr"
    store = AtlasStore.open(path, spec)
    # What a kill between the data and the flag leaves: data of tile 1, no flag.
    rows, cols = spec.tile_slices(1, 0)
    store._group["status"][0, rows, cols] = 0
    store._group["iterations"][0, rows, cols] = 999
    assert store.missing() == spec.tasks()
    run = run_atlas(spec, path, client=threads_client, progress=False)
    assert run.chunks_computed == spec.n_tasks
    assert np.all(open_atlas(path)["iterations"].values < 999)
    again = run_atlas(spec, path, client=threads_client, progress=False)
    assert (again.chunks_computed, again.chunks_reused) == (0, spec.n_tasks)


def test_sigkill_then_rerun_equals_an_uninterrupted_run(tmp_path, cache_dir, slow_reference):
    path = tmp_path / "killed.zarr"
    args = ["atlas", "--out", str(path), *SLOW_CLI, "--workers", "1", "--no-pictures", "--json"]
    done = 2
    proc = _gated_cli(args, cache_dir, after=done)
    os.killpg(proc.pid, signal.SIGKILL)  # the command, its cluster and its workers
    proc.communicate()
    assert _completed(path) == done
    # Every chunk file of the finished tiles, as the killed run left it.
    finished = _finished_tile_files(path)
    assert len(finished) >= 2 * done  # at least the status and the flag of each
    _resume_equals_reference(path, args, cache_dir, slow_reference, done, finished)


def test_ctrl_c_keeps_the_finished_tiles_and_exits_130(tmp_path, cache_dir, slow_reference):
    path = tmp_path / "interrupted.zarr"
    args = ["atlas", "--out", str(path), *SLOW_CLI, "--workers", "1", "--no-pictures", "--json"]
    proc = _gated_cli(args, cache_dir, after=1)
    os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C sends: the whole process group
    try:
        out, err = proc.communicate(timeout=SAFETY_NET)
    finally:
        if proc.poll() is None:  # never leave the run behind
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, err
    assert "Traceback" not in err, err  # neither the command's nor a worker's
    assert "endoik: interrupted" in err, err
    assert out == ""
    assert _completed(path) == 1
    finished = _finished_tile_files(path)
    _resume_equals_reference(path, args, cache_dir, slow_reference, 1, finished)


def test_the_workers_of_the_embedded_cluster_leave_ctrl_c_to_the_client(cache_dir):
    from endoik.apps.cluster import connect as _connect

    with _connect(None, None, 1) as client:
        handlers = client.run(signal.getsignal, signal.SIGINT)
    assert list(handlers.values()) == [signal.SIG_IGN]


def _resume_equals_reference(path, args, cache_dir, reference, done, finished):
    """Run ``args`` again: it computes what is missing, and the store equals ``reference``."""
    rerun = _cli(args, cache_dir)
    out, err = rerun.communicate(timeout=SAFETY_NET)
    assert rerun.returncode == 0, err
    summary = json.loads(out)
    assert summary["chunks_total"] == SLOW_TASKS
    assert summary["chunks_reused"] == done
    assert summary["chunks_computed"] == SLOW_TASKS - done
    _assert_same_store(path, reference)
    # No finished tile was computed, or written, again: its files are the same files.
    for file, stamp in finished.items():
        assert (file.stat().st_ino, file.stat().st_mtime_ns) == stamp, file


def _finished_tile_files(path) -> dict:
    """``{chunk file: (inode, mtime)}`` of every variable of every finished tile.

    One zarr chunk is one tile, so tile ``(s, r, c)`` lives in ``<variable>/c/s/r/c``.
    """
    import zarr

    done = np.argwhere(zarr.open_group(str(path), mode="r")["completed"][...] == 1)
    files = {}
    for s, r, c in done:
        for name in VARIABLES + ("completed",):
            file = path / name / "c" / str(s) / str(r) / str(c)
            file = file / "0" if name == "lam" else file
            if file.is_file():
                files[file] = (file.stat().st_ino, file.stat().st_mtime_ns)
    return files


# -- losing a worker -----------------------------------------------------------------------


_HOLD_ONE_TASK = """
import os
import distributed
import endoik.apps.atlas.compute as compute

solve_tile = compute.solve_tile

def held_once(spec_json, setting, tile_row, tile_col):
    if [setting, tile_row, tile_col] == list(HELD):
        try:  # the first worker to get this task holds it until it is killed
            os.close(os.open(FLAG, os.O_CREAT | os.O_EXCL))
        except FileExistsError:
            pass
        else:
            distributed.Event(EVENT).set()
            distributed.Event(EVENT + "-never").wait()
    return solve_tile(spec_json, setting, tile_row, tile_col)

compute.solve_tile = held_once  # what a task's function unpickles to on this worker
"""
"""Run in each worker before the sweep: the task ``HELD`` blocks once, on one worker."""


def test_a_worker_killed_mid_sweep_does_not_stop_the_sweep(tmp_path, cache_dir, slow_reference):
    path = tmp_path / "worker.zarr"
    spec = make_spec(**SLOW)
    held, event = (0, 2, 0), "endoik-test-held-task"
    killed = {}

    def kill_the_holding_worker(client):
        if not distributed.Event(event, client=client).wait(timeout=SAFETY_NET):
            return
        pids = client.run(os.getpid)
        for address, keys in client.processing().items():
            if any(str(k).endswith("-{}-{}-{}".format(*held)) for k in keys):
                killed.update(address=address, keys=list(keys))
                os.kill(pids[address], signal.SIGKILL)

    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, **QUIET
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        client.register_plugin(CompilationCache())
        names = dict(HELD=held, FLAG=str(tmp_path / "held"), EVENT=event)
        client.run(exec, _HOLD_ONE_TASK, names)
        killer = threading.Thread(target=kill_the_holding_worker, args=(client,))
        killer.start()
        run = run_atlas(spec, path, client=client, progress=False)
        killer.join()
    assert killed, "the worker holding the task was not found"
    assert run.chunks_computed == SLOW_TASKS
    _assert_same_store(path, slow_reference)


# -- damaged tiles -------------------------------------------------------------------------


def test_damaged_tiles_are_named_and_computed_again(tmp_path, threads_client, small_atlas):
    path = tmp_path / "damaged.zarr"
    shutil.copytree(small_atlas, path)
    spec = read_spec(path)
    # Garbage in a data chunk and in a flag, and a chunk file gone.
    (path / "lam" / "c" / "0" / "1" / "0" / "0").write_bytes(b"\x28\xb5\x2f\xfd garbage")
    (path / "completed" / "c" / "1" / "2" / "0").write_bytes(b"garbage")
    (path / "status" / "c" / "1" / "0" / "0").unlink()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        run = run_atlas(spec, path, client=threads_client, progress=False)
    messages = [str(w.message) for w in caught if issubclass(w.category, DamagedTileWarning)]
    assert len(messages) == 3, messages
    for (s, r, c), why in zip(
        [(0, 1, 0), (1, 0, 0), (1, 2, 0)], ["lam: ", "status: ", "completed: "], strict=True
    ):
        named = [m for m in messages if f"(setting {s}, tile row {r}, tile column {c})" in m]
        assert len(named) == 1 and why in named[0], messages
    assert (run.chunks_computed, run.chunks_reused) == (3, spec.n_tasks - 3)
    _assert_same_store(path, small_atlas)


def test_resuming_a_store_with_a_damaged_chunk_warns_and_recomputes_it(
    tmp_path, cache_dir, slow_reference
):
    path = tmp_path / "garbage.zarr"
    shutil.copytree(slow_reference, path)
    chunk = path / "error" / "c" / "0" / "3" / "0"
    chunk.write_bytes(os.urandom(chunk.stat().st_size))
    args = ["atlas", "--out", str(path), *SLOW_CLI, "--workers", "1", "--no-pictures", "--json"]
    proc = _cli(args, cache_dir)
    out, err = proc.communicate(timeout=SAFETY_NET)
    assert proc.returncode == 0, err
    assert "Traceback" not in err
    warned = [line for line in err.splitlines() if line.startswith("endoik: warning:")]
    assert len(warned) == 1, err
    assert "(setting 0, tile row 3, tile column 0)" in warned[0] and "error" in warned[0]
    summary = json.loads(out)
    assert (summary["chunks_computed"], summary["chunks_reused"]) == (1, SLOW_TASKS - 1)
    _assert_same_store(path, slow_reference)


# -- the command line ----------------------------------------------------------------------


def test_cli_rejects_bad_input_in_one_line(tmp_path, capsys):
    from endoik.cli import main

    cases = [
        (["--resolution", "0"], "resolution"),
        (["--gamma", "fast"], "--gamma"),
        (["--inverse", "magic"], "inverse"),
        (["--basis", "fourier"], "basis"),
        (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], "workers"),
    ]
    for i, (extra, word) in enumerate(cases):
        with pytest.raises(SystemExit) as exc:
            main(["atlas", "--out", str(tmp_path / f"s{i}.zarr"), *extra])
        assert exc.value.code == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and word in err, err


def test_resuming_with_other_settings_is_refused(tmp_path):
    path = tmp_path / "a.zarr"
    AtlasStore.open(path, make_spec(resolution=5))
    with pytest.raises(InputError, match="settings"):
        AtlasStore.open(path, make_spec(resolution=5, gammas=(0.5,)))
    with pytest.raises(InputError, match="atlas"):
        read_spec(tmp_path)


def test_spec_round_trips_through_json():
    spec = make_spec(
        resolution=7,
        extent=2.0,
        center=(0.0, 0.0, 0.0, 10.0),
        inverses=("extended", "damped"),
        step_rules=("fixed", "adaptive"),
        bases=("fourier:1,2", "legendre:2,4"),
    )
    assert len(spec.settings) == 8
    again = type(spec).from_json(spec.to_json())
    assert again == spec and again.to_json() == spec.to_json()
    np.testing.assert_array_equal(spec.axis_values(1), np.linspace(-2.0, 2.0, 7) + 10.0)
    # λ0 carried to a richer basis keeps the coefficients the default basis has.
    legendre = [s for s in spec.settings if s.basis == "legendre:2,4"][0]
    assert legendre.lam0[0] == spec.settings[0].lam0[0]
    assert len(legendre.lam0) == basis_from_spec("legendre:2,4").size


@pytest.mark.parametrize(
    ("resolution", "workers", "tile_rows"),
    [(4096, 2, 16), (4096, 256, 4), (129, 2, 16), (9, 1, 2), (9, 64, 1)],
)
def test_the_default_chunk_is_whole_rows_for_a_few_tasks_a_worker(resolution, workers, tile_rows):
    """About four tasks a worker, at most 65,536 points (16 rows of 4096²), whole rows, one
    row at least."""
    spec = make_spec(resolution=resolution, workers=workers)
    assert spec.tile_shape == (tile_rows, resolution)


def test_a_resumed_store_keeps_its_own_chunk_when_none_is_given(tmp_path, cache_dir):
    """The default chunk follows the workers, so a store resumed by another worker count
    would change its tiles: the command reads the stored chunk instead.  (The command runs
    in its own process: it sets up the compilation cache, which this one must not use.)"""
    store = tmp_path / "a.zarr"
    base = ["atlas", "--out", str(store), "--resolution", "9", "--no-pictures", "--json"]
    for workers in ("1", "2"):
        proc = _cli([*base, "--no-progress", "--workers", workers], cache_dir)
        out, err = proc.communicate(timeout=SAFETY_NET)
        assert proc.returncode == 0, err
        summary = json.loads(out)
    assert summary["chunks_computed"] == 0 and summary["chunks_reused"] == read_spec(store).n_tasks
    assert read_spec(store).tile_shape == (2, 9)  # 81 points / (4 tasks × 1 worker): 2 rows


def test_an_atlas_of_tool_targets_is_the_atlas_of_platform_starts_reflected(
    tmp_path, threads_client
):
    """A mobile manipulator's platform moves the same way wherever it starts in the plane
    (``G`` and the arm do not depend on ``x, y``), so solving from ``q0 = (d, 0)`` for the
    target ``y_d`` is solving from the origin for ``y_d − d``: the atlas over targets
    around ``y_d`` is the atlas over starts around the origin, reflected through its
    centre.  Each point also equals a solve of its own."""
    common = dict(system="unicycle-3link", resolution=7, extent=1.5, target=(0.6, 0.4))
    over_targets = make_spec(axes=("ee_x", "ee_y"), **common)
    over_starts = make_spec(**common)
    assert over_targets.over_targets and not over_starts.over_targets
    a, b = tmp_path / "targets.zarr", tmp_path / "starts.zarr"
    run_atlas(over_targets, a, client=threads_client, progress=False)
    run_atlas(over_starts, b, client=threads_client, progress=False)
    ta, sb = open_atlas(a).isel(setting=0), open_atlas(b).isel(setting=0)
    assert list(ta["status"].dims) == ["ee_y", "ee_x"]
    np.testing.assert_allclose(ta["ee_x"].values, 0.6 + np.linspace(-1.5, 1.5, 7))
    for name in ("status", "iterations"):
        np.testing.assert_array_equal(ta[name].values, sb[name].values[::-1, ::-1])
    # one point alone: the target at the grid's corner, from the platform at rest at 0
    from endoik.robots.manipulators import manipulator

    mm = manipulator("unicycle-3link")
    spec = read_spec(a)
    system = mm.system
    basis = basis_from_spec(spec.settings[0].basis)
    lam0 = np.asarray(spec.settings[0].lam0)
    problem = ek.Problem.create(
        system, np.zeros(system.n_states), target=[0.6 - 1.5, 0.4 - 1.5], basis=basis
    )
    solver = ek.JacobianIK(ek.Pseudoinverse(), gamma=1.0, tol=1e-6, max_iter=500, record=False)
    alone = ek.solve(problem, solver, lam0)
    point = ta.isel(ee_y=0, ee_x=0)
    assert int(point["status"]) == int(alone.status_code)
    assert int(point["iterations"]) == int(alone.iterations)
    with pytest.raises(InputError, match="axes"):
        make_spec(axes=("ee_x", "y"), **common)
