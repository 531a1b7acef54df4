"""Running an atlas on Dask: tasks are tiles, the client writes the store as they finish.

By default the sweep starts an embedded ``dask.distributed.LocalCluster`` with
one single-threaded worker process per core; ``scheduler="tcp://host:8786"``
uses an existing cluster instead (its workers need endoik installed, not the
store: results come back to the client, which alone writes).  A worker that
dies mid-task loses nothing: the scheduler gives its task to another worker.
At most a few tasks per worker are in flight, so a sweep of millions of
points needs little memory on the client.
"""

from __future__ import annotations

import time
import uuid
from dataclasses import dataclass
from pathlib import Path

from ...common.errors import InputError
from ...common.validate import integer_at_least
from ..cluster import connect, progress_bar
from .build import check_sizes
from .compute import solve_tile
from .spec import AtlasSpec
from .store import AtlasStore


@dataclass(frozen=True)
class AtlasRun:
    """What one run of a sweep did.

    Attributes
    ----------
    path : Path
        The store.
    spec : AtlasSpec
    chunks_total, chunks_computed, chunks_reused : int
        Tasks in the sweep, computed by this run, and found finished in the store.
    points_computed : int
        Grid points solved by this run.
    sweep_seconds : float
        Wall time of the computing part (cluster start included).
    startup_seconds : float
        Of which until the first task's result arrived (start of the cluster and
        of the workers, compilation).
    steady_seconds : float
        From the first result to the last: the steady part of the sweep, whose
        rate is what a longer sweep would run at.
    workers : int
        Workers that the sweep ran on (0 if nothing was computed).
    """

    path: Path
    spec: AtlasSpec
    chunks_total: int
    chunks_computed: int
    chunks_reused: int
    points_computed: int
    sweep_seconds: float
    startup_seconds: float
    steady_seconds: float
    workers: int


def run_atlas(
    spec: AtlasSpec,
    path,
    *,
    client=None,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: bool = True,
) -> AtlasRun:
    """Compute the tasks of ``spec`` missing from the store at ``path``.

    Parameters
    ----------
    spec : AtlasSpec
    path : path-like
        The zarr store; created if absent, resumed if it holds the same sweep.
        A resumed store's finished tiles are read back first; a damaged one is
        named in a :class:`~endoik.apps.atlas.store.DamagedTileWarning` and
        computed again (:meth:`AtlasStore.recover`).
    client : distributed.Client, optional
        Use this client (and its cluster) as it is.
    scheduler : str, optional
        Address of an existing Dask scheduler.
    workers : int, optional
        Worker processes of the embedded LocalCluster (default: the CPU count).
    progress : bool
        Show a progress bar with the estimated time left (on stderr).
    """
    start = time.perf_counter()
    if workers is not None:
        integer_at_least(workers, "workers", 1)
        if scheduler is not None or client is not None:
            raise InputError("workers", "no worker count for an existing cluster", workers)
    check_sizes(spec)
    store = AtlasStore.open(path, spec)
    store.recover()  # damaged finished tiles: warned about, then computed again
    todo = store.missing()
    reused = spec.n_tasks - len(todo)
    n_workers = 0
    first = last = start
    if todo:
        with connect(client, scheduler, workers) as c:
            n_workers = max(1, len(c.scheduler_info(n_workers=-1).get("workers", {})))
            first, last = _sweep(c, spec, store, todo, progress)
    points = sum(_tile_points(spec, t) for t in todo)
    return AtlasRun(
        path=Path(path),
        spec=spec,
        chunks_total=spec.n_tasks,
        chunks_computed=len(todo),
        chunks_reused=reused,
        points_computed=points,
        sweep_seconds=time.perf_counter() - start,
        startup_seconds=first - start,
        steady_seconds=last - first,
        workers=n_workers,
    )


def _tile_points(spec: AtlasSpec, task) -> int:
    rows, cols = spec.tile_slices(task[1], task[2])
    return (rows.stop - rows.start) * (cols.stop - cols.start)


def _sweep(client, spec: AtlasSpec, store: AtlasStore, todo, progress: bool):
    """Submit the tasks in a sliding window and write each result as it arrives.

    Returns the times (``perf_counter``) at which the first result arrived and
    the last one was written.
    """
    from distributed import as_completed

    spec_json = spec.to_json()
    threads = sum(client.nthreads().values()) or 1
    window = max(8, 4 * threads)
    queue = list(reversed(todo))
    tag = f"endoik-atlas-{uuid.uuid4().hex[:12]}"  # unique to this run

    def submit():
        task = queue.pop()
        return client.submit(
            solve_tile,
            spec_json,
            *task,
            key=f"{tag}-{task[0]}-{task[1]}-{task[2]}",
            pure=False,
            retries=1,
        ), task

    pending, first = {}, None
    for _ in range(min(window, len(queue))):
        future, task = submit()
        pending[future] = task
    total_points = sum(_tile_points(spec, t) for t in todo)
    with progress_bar(progress, total_points, "atlas", "points") as advance:
        stream = as_completed(list(pending))
        for future in stream:
            task = pending.pop(future)
            result = future.result()
            first = first or time.perf_counter()
            store.write(task, result)
            future.release()
            advance(_tile_points(spec, task))
            if queue:
                nxt, t = submit()
                pending[nxt] = t
                stream.add(nxt)
    return first, time.perf_counter()
