"""``endoik plan DIR --out RESULTS``: many scenes on a Dask cluster, resumed after a kill.

Each scene's result is written whole (a temporary file, then a rename) as its task
finishes; a rerun plans only the scenes without one.  A process killed part-way
leaves whole results only, and the rerun writes each missing one exactly once: the files
written before the kill are the same files (inode and modification time) after it.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from endoik.apps.batch import run_batch, scene_paths
from endoik.common.errors import InputError
from endoik.planning.scene import builtin_text

distributed = pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def one_worker(tmp_path_factory):
    """A cluster of one worker process (planning compiles there, not in this process),
    with its own compilation cache."""
    from endoik.apps.cluster import connect

    old = os.environ.get("ENDOIK_CACHE_DIR")
    os.environ["ENDOIK_CACHE_DIR"] = str(tmp_path_factory.mktemp("batch-cache"))
    try:
        with connect(None, None, 1) as client:
            yield client
    finally:
        if old is None:
            os.environ.pop("ENDOIK_CACHE_DIR", None)
        else:
            os.environ["ENDOIK_CACHE_DIR"] = old


def scene_folder(path, names=("a", "b", "c")):
    path.mkdir()
    for n in names:
        (path / f"{n}.toml").write_text(builtin_text("corridor"))
    (path / "notes.txt").write_text("not a scene")
    return path


def plan_many(scenes, out) -> list[str]:
    """The command line ``endoik plan SCENES --out OUT`` in a fresh interpreter."""
    return [sys.executable, "-c", "from endoik.cli import main; main()", "plan", str(scenes)] + [
        "--out",
        str(out),
    ]


def stamps(out):
    return {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in out.glob("*.json")}


def test_a_folder_is_planned_and_a_rerun_plans_only_what_is_missing(tmp_path, one_worker):
    scenes = scene_folder(tmp_path / "scenes")
    (scenes / "broken.toml").write_text('system = "car"\n')
    out = tmp_path / "results"
    run = run_batch([scenes], out, client=one_worker, progress=False, pictures=False)
    assert (run.scenes, run.planned, run.reused) == (4, 4, 0)
    assert run.statuses == {"converged": 3, "bad_input": 1}
    broken = json.loads((out / "broken.json").read_text())
    assert "start" in broken["message"]
    a = json.loads((out / "a.json").read_text())
    assert a["status"] == "converged" and a["source"].endswith("a.toml")
    rows = (out / "summary.csv").read_text().splitlines()
    assert rows[0].startswith("scene,status,") and len(rows) == 5
    assert "3 converged" in (out / "summary.md").read_text()

    before = stamps(out)
    (out / "b.json").unlink()
    (out / "c.json").write_text('{"status": ')  # a torn file is not a result
    again = run_batch([scenes], out, client=one_worker, progress=False, pictures=False)
    assert (again.planned, again.reused) == (2, 2)
    after = stamps(out)
    assert after["a.json"] == before["a.json"] and after["broken.json"] == before["broken.json"]
    assert json.loads((out / "c.json").read_text())["status"] == "converged"


def test_a_run_killed_part_way_is_resumed_and_every_result_is_written_once(tmp_path):
    scenes = scene_folder(tmp_path / "scenes", names=("a", "b", "c", "d"))
    out = tmp_path / "results"
    cmd = plan_many(scenes, out) + ["--workers", "1", "--no-progress"]
    env = dict(os.environ, ENDOIK_CACHE_DIR=str(tmp_path / "cache"))
    proc = subprocess.Popen(cmd, env=env, start_new_session=True)
    deadline = time.monotonic() + 600
    while not list(out.glob("*.json")) and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)  # the client and its workers
    proc.wait()
    done = stamps(out)
    assert 1 <= len(done) < 4  # killed part-way (one scene is seconds; four are more)
    assert all(json.loads((out / n).read_text())["status"] for n in done)  # whole files
    rerun = subprocess.run(cmd + ["--json"], env=env, capture_output=True, text=True)
    assert rerun.returncode == 0, rerun.stderr
    report = json.loads(rerun.stdout)
    assert report["reused"] == len(done) and report["planned"] == 4 - len(done)
    after = stamps(out)
    assert sorted(after) == ["a.json", "b.json", "c.json", "d.json"]
    assert all(after[n] == done[n] for n in done)  # not written again
    assert not list(out.glob(".*.tmp"))
    assert (out / "sheet.png").stat().st_size > 0


def test_scenes_are_named_by_folder_glob_file_and_name_and_clashes_are_refused(tmp_path):
    scenes = scene_folder(tmp_path / "scenes")
    found = scene_paths([scenes / "*.toml", "corridor"])
    assert sorted(found) == ["a", "b", "c", "corridor"]
    other = tmp_path / "other"
    other.mkdir()
    (other / "a.toml").write_text(builtin_text("corridor"))
    with pytest.raises(InputError, match="two named 'a'"):
        scene_paths([scenes, other])
    with pytest.raises(InputError, match="scene"):
        scene_paths([tmp_path / "nothing*.toml"])


@pytest.mark.parametrize(
    ("extra", "word"),
    [
        (["--plot", "x.png"], "--plot"),
        (["--workers", "0"], "workers"),
        (["--set", "refine.chunk=0"], "refine.chunk"),
    ],
)
def test_bad_batch_options_are_one_line_on_stderr(tmp_path, extra, word):
    scenes = scene_folder(tmp_path / "scenes")
    done = subprocess.run(
        plan_many(scenes, tmp_path / "r") + extra,
        capture_output=True,
        text=True,
    )
    assert done.returncode == 2
    assert len(done.stderr.strip().splitlines()) == 1 and word in done.stderr, done.stderr
